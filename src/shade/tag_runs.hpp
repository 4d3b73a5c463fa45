// tag_runs.hpp — runs of equal triangle tags along a row of the visibility
// buffer, and a run of one 8-bit RGB colour written into an image row.
//
// The row shaders work run by run: pixels showing the same triangle (or
// none) are interpolated, lit or filled together. On a large triangle a
// run is a whole row, so finding where it ends and filling it are worth
// doing 16 pixels at a time.
#pragma once
#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <immintrin.h>

namespace shadelab {

// The 16 tags from tags[0] compared with `tag`: two AVX2 compares, lanes
// -1 where equal. Written out because g++ 12 leaves the loop form (differ
// |= tags[k] ^ tag) as a scalar xor/or chain of 16: it does not vectorise a
// reduction it has unrolled. The one test of a block for tag_run_end,
// tag_run_begin and flat_row (shade_rows.cpp).
struct SixteenCompares {
    __m256i lo, hi;
};
inline SixteenCompares sixteen_compares(const uint32_t* tags, uint32_t tag) {
    const __m256i t = _mm256_set1_epi32(static_cast<int32_t>(tag));
    return {_mm256_cmpeq_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(tags)), t),
            _mm256_cmpeq_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(tags + 8)), t)};
}

// Whether the 16 tags from tags[0] all equal `tag` (one movemask).
inline bool sixteen_equal(const uint32_t* tags, uint32_t tag) {
    const SixteenCompares c = sixteen_compares(tags, tag);
    return _mm256_movemask_epi8(_mm256_and_si256(c.lo, c.hi)) == -1;
}

// Bit k (k < 16) set when tags[k] equals `tag`.
inline uint32_t sixteen_equal_bits(const uint32_t* tags, uint32_t tag) {
    const SixteenCompares c = sixteen_compares(tags, tag);
    const uint32_t lo_bits = static_cast<uint32_t>(_mm256_movemask_ps(_mm256_castsi256_ps(c.lo)));
    const uint32_t hi_bits = static_cast<uint32_t>(_mm256_movemask_ps(_mm256_castsi256_ps(c.hi)));
    return lo_bits | hi_bits << 8;
}

// The end of the run of tags equal to tags[begin] that starts at begin:
// the first index in (begin, n] whose tag differs, or n. 16 tags at a
// time, the end read off the compare mask (its trailing ones), so a run
// costs one branch that leaves the loop, not a loop per pixel whose exit
// mispredicts at every run of a new length: on the 2k sphere the old
// search (8 one by one, blocks of 16, the rest one by one) had 30 % of the
// frame's mispredicted branches (callgrind). The last block is moved left to end
// at n (its tags before `end` are known to equal the tag), so no tag past
// n is read and no scalar loop is needed unless the span from begin is
// shorter than 16. One compare and branch per pixel was ~15 % of
// light_span on the full-image triangle, whose runs are whole rows.
inline int tag_run_end(const uint32_t* __restrict tags, int begin, int n) {
    const uint32_t tag = tags[begin];
    constexpr int block = 16;
    constexpr uint32_t all = (1u << block) - 1;
    if (n - begin < block) {
        int end = begin + 1;
        while (end < n && tags[end] == tag) ++end;
        return end;
    }
    int end = begin + 1;
    for (; end + block <= n; end += block) {
        const uint32_t same = sixteen_equal_bits(tags + end, tag);
        if (same != all) return end + std::countr_one(same);
    }
    if (end == n) return n;
    const int last = n - block;  // >= begin: tags[last, end) equal the tag
    return last + std::countr_one(sixteen_equal_bits(tags + last, tag));
}

// The mirror of tag_run_end: the start of the run of tags equal to `tag`
// that ends at `end` (tags[end - 1] is its last), not below `floor`: the
// smallest b in [floor, end] with tags[b, end) all equal to tag. Whole
// blocks of 16 as above, the rest one by one. It finds where a row's last
// covered pixel is (the background run after it): one compare and branch
// a pixel was ~5% of the frame on a small mesh, whose rows are mostly
// background.
inline int tag_run_begin(const uint32_t* __restrict tags, int floor, int end, uint32_t tag) {
    constexpr int block = 16;
    int begin = end;
    while (begin - block >= floor && sixteen_equal(tags + begin - block, tag)) begin -= block;
    while (begin > floor && tags[begin - 1] == tag) --begin;
    return begin;
}

// An encoded colour's three bytes as fill_rgb_run takes them (r lowest).
inline uint32_t packed_rgb(const uint8_t (&rgb)[3]) {
    return uint32_t{rgb[0]} | uint32_t{rgb[1]} << 8 | uint32_t{rgb[2]} << 16;
}

// Pixels [x0, x1) of an interleaved 8-bit RGB row set to the colour whose
// bytes are rgb's low three (r, g, b from the lowest). The row must have
// at least one byte after pixel x1 - 1 unless x1 is the row's last pixel
// + 1 and `last_in_row` says so: then that pixel is written byte by byte,
// so nothing spills past the row. 16 pixels (48 bytes, a whole number of
// both the 3-byte pixel and the 16-byte vector) are copied at a time from
// a pattern, the rest one 4-byte store per pixel, whose fourth byte the
// next pixel overwrites.
inline void fill_rgb_run(uint8_t* __restrict row, int x0, int x1, uint32_t rgb, bool last_in_row) {
    constexpr int block = 16;
    const int wide_end = last_in_row ? x1 - 1 : x1;
    int x = x0;
    if (wide_end - x >= block) {
        uint8_t pattern[3 * block];
        for (int k = 0; k < block; ++k) std::memcpy(pattern + 3 * k, &rgb, 3);
        for (; x + block <= wide_end; x += block) std::memcpy(row + 3 * x, pattern, sizeof pattern);
    }
    for (; x < wide_end; ++x) std::memcpy(row + 3 * x, &rgb, 4);
    if (last_in_row && x1 > x0) {
        uint8_t* last = row + 3 * (x1 - 1);
        last[0] = static_cast<uint8_t>(rgb), last[1] = static_cast<uint8_t>(rgb >> 8), last[2] = static_cast<uint8_t>(rgb >> 16);
    }
}

}  // namespace shadelab
