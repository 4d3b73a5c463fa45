// encode.hpp — linear radiance to 8-bit output, one channel at a time.
// Clamp to [0,1], then either x*255 rounded to nearest (linear output) or
// the sRGB transfer curve rounded to nearest (--srgb). NaN encodes as 0.
#pragma once
#include <array>
#include <cstdint>
#include <cstring>

namespace shadelab {

// Byte k+1 starts where the sRGB curve reaches (k + 0.5)/255: the 255
// thresholds are the inverse curve of those points, computed in double.
// A plain array rather than a function, so the span loops see no call.
extern const std::array<float, 255> srgb_thresholds;

template <bool Srgb>
inline uint8_t encode_8bit(float x) {
    if constexpr (Srgb) {
        // Binary search over the thresholds: exact rounding, no pow per
        // pixel. Before the step of size s, lo is a multiple of 2s and at
        // most 256 - 2s, so lo + s - 1 <= 254 is always a valid index; the
        // steps are written out so that g++ vectorises the search.
        const float* t = srgb_thresholds.data();
        int lo = 0;
        lo += x >= t[lo + 127] ? 128 : 0;
        lo += x >= t[lo + 63] ? 64 : 0;
        lo += x >= t[lo + 31] ? 32 : 0;
        lo += x >= t[lo + 15] ? 16 : 0;
        lo += x >= t[lo + 7] ? 8 : 0;
        lo += x >= t[lo + 3] ? 4 : 0;
        lo += x >= t[lo + 1] ? 2 : 0;
        lo += x >= t[lo] ? 1 : 0;
        return static_cast<uint8_t>(lo);  // NaN compares false: 0
    } else {
        const float c = !(x > 0.0f) ? 0.0f : (x < 1.0f ? x : 1.0f);  // NaN -> 0
        return static_cast<uint8_t>(c * 255.0f + 0.5f);
    }
}

// Linear encoding of three channel rows into interleaved RGB bytes,
// out[3x + c] = encode_8bit<false>(channel c at x), eight pixels at a time.
// The same clamp and the same c*255 + 0.5 as encode_8bit, written on GCC
// vector lanes: the auto-vectorised loop spent 10 instructions a pixel
// narrowing 32-bit lanes to bytes (masks and saturating packs, since g++
// cannot see the values are in 0..255), where one byte shuffle does.
// Test: Output.LinearRowMatchesChannelByChannel.
namespace encode_lanes {
using Floats = float __attribute__((vector_size(32)));
using Ints = int32_t __attribute__((vector_size(32)));
using Bytes = uint8_t __attribute__((vector_size(32)));

inline Floats load(const float* p) {
    Floats v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

// encode_8bit<false> on eight values (0..255 in each 32-bit lane).
inline Ints linear_8bit(Floats x) {
    const Floats zero{}, one = zero + 1.0f;
    const Floats c = x > zero ? (x < one ? x : one) : zero;  // NaN -> 0
    return __builtin_convertvector(c * 255.0f + 0.5f, Ints);
}
}  // namespace encode_lanes

// Eight pixels into 24 bytes at out, plus 8 bytes after them that the
// next eight overwrite (Spill) or not (the last full eight of a row).
template <bool Spill>
inline void encode_linear_eight(const float* r, const float* g, const float* b, uint8_t* out) {
    using namespace encode_lanes;
    // One pixel per 32-bit lane, r | g << 8 | b << 16; then the first three
    // bytes of every lane, in order.
    const Ints rgb = linear_8bit(load(r)) | linear_8bit(load(g)) << 8 | linear_8bit(load(b)) << 16;
    Bytes bytes;
    std::memcpy(&bytes, &rgb, sizeof bytes);
    // (__builtin_shufflevector: g++ 12 and clang both have it.)
    const Bytes packed = __builtin_shufflevector(bytes, bytes, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, 16, 17, 18, 20,
                                                 21, 22, 24, 25, 26, 28, 29, 30, 3, 7, 11, 15, 19, 23, 27, 31);
    std::memcpy(out, &packed, Spill ? 32 : 24);
}

inline void encode_linear_row(const float* __restrict r, const float* __restrict g, const float* __restrict b, int n,
                              uint8_t* __restrict out) {
    int x = 0;
    // A 32-byte store while 32 bytes of the row remain (11 pixels or more).
    for (; x + 11 <= n; x += 8) encode_linear_eight<true>(r + x, g + x, b + x, out + 3 * x);
    for (; x + 8 <= n; x += 8) encode_linear_eight<false>(r + x, g + x, b + x, out + 3 * x);
    for (; x < n; ++x) {
        out[3 * x] = encode_8bit<false>(r[x]);
        out[3 * x + 1] = encode_8bit<false>(g[x]);
        out[3 * x + 2] = encode_8bit<false>(b[x]);
    }
}

}  // namespace shadelab
