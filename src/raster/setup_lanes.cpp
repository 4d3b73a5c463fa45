// setup_lanes.cpp — area, culling, bounds and small coverage of 8 triangles
// at once (setup_lanes.hpp).
#include "raster/setup_lanes.hpp"

#include <immintrin.h>

#include <algorithm>
#include <bit>

namespace shadelab {

namespace {

// Corners' bounds below this many 1/256 pixels (64 pixels) on both axes
// make a triangle "compact": every quantity below is then exact in int32.
// Differences of its coordinates are < L = 2^14, so twice its area is below
// 2 L^2 = 2^29; a candidate pixel centre lies within its bounds, so an edge
// value there, ea (cx - Px) + eb (cy - Py), is below 2 L^2 as well. It also
// makes setup_triangle's own int32 test for a small triangle
// (small_edge_origins: |E| + w|e_a| + h|e_b| < 2^31, at most 4 L^2 + 1 here)
// always pass, so "small" means the same here as there.
constexpr int32_t compact_extent = 1 << 14;

inline __m256i load(const int32_t* p) { return _mm256_load_si256(reinterpret_cast<const __m256i*>(p)); }
inline __m256i splat(int32_t v) { return _mm256_set1_epi32(v); }
inline uint32_t lane_bits(__m256i m) { return static_cast<uint32_t>(_mm256_movemask_ps(_mm256_castsi256_ps(m))); }

// raster.hpp's pixel_centre_lanes for one axis of 8 triangles: the pixels
// first..last whose centres lie in [lo, hi], clamped to [0, side - 1]
// (ceil((lo - 128) / 256) = q + (r > 128), floor((hi - 128) / 256) =
// q - (r < 128) for v = 256 q + r; a true compare is -1).
inline void centre_range(__m256i lo, __m256i hi, int side, __m256i& first, __m256i& last) {
    const __m256i half = splat(subpixel_one / 2), fraction = splat(subpixel_one - 1);
    const __m256i up = _mm256_cmpgt_epi32(_mm256_and_si256(lo, fraction), half);
    const __m256i down = _mm256_cmpgt_epi32(half, _mm256_and_si256(hi, fraction));
    first = _mm256_max_epi32(_mm256_setzero_si256(), _mm256_sub_epi32(_mm256_srai_epi32(lo, subpixel_bits), up));
    last = _mm256_min_epi32(splat(side - 1), _mm256_add_epi32(_mm256_srai_epi32(hi, subpixel_bits), down));
}

// The three edges of each (counter-clockwise ordered) compact triangle at
// its first candidate (xmin, ymin), with the fill rule's bias subtracted,
// and their steps per pixel: the values setup_triangle's pixel-index form
// e_a x + e_b y + e_c gives there, in int32 (exact, see compact_extent).
struct EdgeValues {
    __m256i at[3], step_x[3], step_y[3];
};

EdgeValues edge_values(const __m256i x[3], const __m256i y[3], __m256i xmin, __m256i ymin) {
    const __m256i cx = _mm256_add_epi32(_mm256_slli_epi32(xmin, subpixel_bits), splat(subpixel_one / 2));
    const __m256i cy = _mm256_add_epi32(_mm256_slli_epi32(ymin, subpixel_bits), splat(subpixel_one / 2));
    EdgeValues e;
    for (int i = 0; i < 3; ++i) {
        // Edge i runs from corner p = i+1 to q = i+2 (raster.cpp's
        // edge_lanes): ea = py - qy, eb = qx - px, and E(c) = ea (cx - px) +
        // eb (cy - py), which is ea cx + eb cy + ec (E(p) = 0).
        const int p = (i + 1) % 3, q = (i + 2) % 3;
        const __m256i ea = _mm256_sub_epi32(y[p], y[q]), eb = _mm256_sub_epi32(x[q], x[p]);
        // The fill rule's bias (raster.cpp's set_edges): 0 for an edge that
        // owns its pixels, (ea, eb) > (0, 0) lexicographically; 1 otherwise.
        const __m256i owns = _mm256_or_si256(_mm256_cmpgt_epi32(ea, _mm256_setzero_si256()),
                                             _mm256_and_si256(_mm256_cmpeq_epi32(ea, _mm256_setzero_si256()),
                                                              _mm256_cmpgt_epi32(eb, _mm256_setzero_si256())));
        const __m256i at = _mm256_add_epi32(_mm256_mullo_epi32(ea, _mm256_sub_epi32(cx, x[p])),
                                            _mm256_mullo_epi32(eb, _mm256_sub_epi32(cy, y[p])));
        e.at[i] = _mm256_sub_epi32(_mm256_sub_epi32(at, owns), splat(1));  // E - (1 + owns)
        e.step_x[i] = _mm256_slli_epi32(ea, subpixel_bits), e.step_y[i] = _mm256_slli_epi32(eb, subpixel_bits);
    }
    return e;
}

// setup_triangle's small_coverage in each lane: bit k set when candidate k
// (row by row from (xmin, ymin), `w` per row) is inside all three edges,
// i.e. the sign bit of their values' bitwise or is clear; candidates
// 0..`candidates` - 1 of a lane count, the first `passes` are visited.
__m256i small_coverage(const EdgeValues& e, __m256i w, __m256i candidates, int passes) {
    __m256i value[3] = {e.at[0], e.at[1], e.at[2]}, row_start[3] = {e.at[0], e.at[1], e.at[2]};
    __m256i column = _mm256_setzero_si256(), bit = splat(1), coverage = _mm256_setzero_si256();
    for (int k = 0; k < passes; ++k) {
        const __m256i any = _mm256_or_si256(value[0], _mm256_or_si256(value[1], value[2]));
        coverage = _mm256_or_si256(coverage, _mm256_and_si256(_mm256_cmpgt_epi32(any, splat(-1)), bit));
        bit = _mm256_add_epi32(bit, bit);
        // The next candidate: one pixel right, or the next row's first.
        column = _mm256_add_epi32(column, splat(1));
        const __m256i wrap = _mm256_cmpeq_epi32(column, w);
        column = _mm256_andnot_si256(wrap, column);
        for (int i = 0; i < 3; ++i) {
            row_start[i] = _mm256_add_epi32(row_start[i], _mm256_and_si256(wrap, e.step_y[i]));
            value[i] = _mm256_blendv_epi8(_mm256_add_epi32(value[i], e.step_x[i]), row_start[i], wrap);
        }
    }
    const __m256i wanted = _mm256_sub_epi32(_mm256_sllv_epi32(splat(1), candidates), splat(1));
    return _mm256_and_si256(coverage, wanted);
}

// What the lanes decided, per triangle k (bit k): `scalar` not compact, so
// set up by set_up_triangle; `none` compact and covering no pixel centre
// (no area, culled, between centres, or small with no candidate inside).
// For the rest, twice their signed area and their small coverage.
struct Verdicts {
    uint32_t scalar, none;
    alignas(32) int32_t area[setup_batch_size];
    alignas(32) int32_t coverage[setup_batch_size];
};

// The largest candidate count of the small lanes: the passes they need.
inline int most_candidates(__m256i candidates, __m256i small) {
    alignas(32) int32_t counts[setup_batch_size];
    _mm256_store_si256(reinterpret_cast<__m256i*>(counts), _mm256_and_si256(candidates, small));
    int most = 0;
    for (const int32_t c : counts) most = std::max(most, c);
    return most;
}

Verdicts decide(const SetupBatch& b, int width, int height, bool cull) {
    __m256i x[3], y[3];
    for (int j = 0; j < 3; ++j) x[j] = load(b.x[j]), y[j] = load(b.y[j]);
    const __m256i xlo = _mm256_min_epi32(x[0], _mm256_min_epi32(x[1], x[2]));
    const __m256i xhi = _mm256_max_epi32(x[0], _mm256_max_epi32(x[1], x[2]));
    const __m256i ylo = _mm256_min_epi32(y[0], _mm256_min_epi32(y[1], y[2]));
    const __m256i yhi = _mm256_max_epi32(y[0], _mm256_max_epi32(y[1], y[2]));
    // Corners lie in the guard band (|v| < 2^29), so the extents do not wrap.
    const __m256i compact = _mm256_and_si256(_mm256_cmpgt_epi32(splat(compact_extent), _mm256_sub_epi32(xhi, xlo)),
                                             _mm256_cmpgt_epi32(splat(compact_extent), _mm256_sub_epi32(yhi, ylo)));
    // twice_signed_area (raster.hpp), exact for a compact lane.
    const __m256i area = _mm256_sub_epi32(_mm256_mullo_epi32(_mm256_sub_epi32(x[1], x[0]), _mm256_sub_epi32(y[2], y[0])),
                                          _mm256_mullo_epi32(_mm256_sub_epi32(x[2], x[0]), _mm256_sub_epi32(y[1], y[0])));
    const __m256i back = _mm256_cmpgt_epi32(_mm256_setzero_si256(), area);
    __m256i xmin, xmax, ymin, ymax;
    centre_range(xlo, xhi, width, xmin, xmax);
    centre_range(ylo, yhi, height, ymin, ymax);
    const __m256i empty = _mm256_or_si256(_mm256_cmpgt_epi32(xmin, xmax), _mm256_cmpgt_epi32(ymin, ymax));
    const __m256i rejected = _mm256_or_si256(_mm256_or_si256(_mm256_cmpeq_epi32(area, _mm256_setzero_si256()), empty),
                                             cull ? back : _mm256_setzero_si256());
    // Candidates of a compact lane with a centre: at most 65 x 65.
    const __m256i w = _mm256_add_epi32(_mm256_sub_epi32(xmax, xmin), splat(1));
    const __m256i candidates = _mm256_mullo_epi32(w, _mm256_add_epi32(_mm256_sub_epi32(ymax, ymin), splat(1)));
    const __m256i small = _mm256_andnot_si256(rejected, _mm256_and_si256(compact, _mm256_cmpgt_epi32(splat(max_small_candidates + 1), candidates)));
    Verdicts v;
    v.scalar = ~lane_bits(compact) & ((1u << b.count) - 1);
    uint32_t none = lane_bits(rejected);
    __m256i coverage = _mm256_setzero_si256();
    if (const int passes = most_candidates(candidates, small); passes > 0) {
        // Counter-clockwise corner order, as setup_triangle's: a back face
        // swaps corners 1 and 2.
        const __m256i cx[3] = {x[0], _mm256_blendv_epi8(x[1], x[2], back), _mm256_blendv_epi8(x[2], x[1], back)};
        const __m256i cy[3] = {y[0], _mm256_blendv_epi8(y[1], y[2], back), _mm256_blendv_epi8(y[2], y[1], back)};
        coverage = _mm256_and_si256(small, small_coverage(edge_values(cx, cy, xmin, ymin), w, candidates, passes));
        none |= lane_bits(_mm256_and_si256(small, _mm256_cmpeq_epi32(coverage, _mm256_setzero_si256())));
    }
    v.none = none & ~v.scalar;
    _mm256_store_si256(reinterpret_cast<__m256i*>(v.area), area);
    _mm256_store_si256(reinterpret_cast<__m256i*>(v.coverage), coverage);
    return v;
}

}  // namespace

uint32_t set_up_batch(const SetupBatch& b, const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& v,
                      int width, int height, bool cull, TriangleSetup setups[setup_batch_size],
                      uint32_t tags[setup_batch_size]) {
    const Verdicts d = decide(b, width, height, cull);
    uint32_t covered = 0;
    // The triangles that may cover a pixel, in order; one branch each on
    // the rare scalar lane, none on the many that cover nothing.
    for (uint32_t live = ~d.none & ((1u << b.count) - 1); live != 0; live &= live - 1) {
        const int k = std::countr_zero(live);
        RasterVertex c[3];
        window_corners(v, triangles[b.index[k]], c);
        if (d.scalar >> k & 1) {
            covered |= uint32_t{set_up_triangle(c[0], c[1], c[2], width, height, cull, b.index[k], setups[k], tags[k])} << k;
            continue;
        }
        finish_set_up(c[0], c[1], c[2], d.area[k], static_cast<uint16_t>(d.coverage[k]), width, height, b.index[k],
                      setups[k], tags[k]);
        covered |= 1u << k;
    }
    return covered;
}

}  // namespace shadelab
