// texture_taps.hpp — trilinear reads of many pixels at once, split so most
// of the work vectorises: a taps pass finds, for a chunk of pixels, the two
// levels, the four texel offsets in each and the blend weights (plain
// arithmetic over arrays: g++ vectorises it), then a fetch loop per pixel
// only loads the 8 texels and blends them on 4-channel registers.
//
// The numbers are those of trilinear_fetch (texture_fetch.hpp) bit for bit:
// the same expressions, in the same order. It relies on the mip chain's
// sizes (texture.hpp): level l is max(1, width >> l) by max(1, height >> l),
// which chain_is_standard checks once per run.
#pragma once
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "scene/texture_fetch.hpp"

namespace shadelab {

// Pixels per chunk: its taps (about 4.6 KB) stay in the L1 cache between
// the two passes.
inline constexpr int tap_chunk = 64;

// One level's bilinear taps: byte offsets of texels (i0, j0), (i1, j0),
// (i0, j1), (i1, j1) in the level, the weights fx, fy of i1 and j1 and
// gx = 1 - fx, gy = 1 - fy of i0 and j0 (found here, vectorised, so the
// fetch only broadcasts them).
struct LevelTaps {
    int32_t o00[tap_chunk], o01[tap_chunk], o10[tap_chunk], o11[tap_chunk];
    float fx[tap_chunk], fy[tap_chunk], gx[tap_chunk], gy[tap_chunk];
};
struct TrilinearTaps {
    int32_t level[tap_chunk];  // the finer level l0
    float frac[tap_chunk];     // the coarser level's weight; 0: one level read
    float keep[tap_chunk];     // 1 - frac
    LevelTaps lo, hi;
};

// Whether the levels have the sizes the taps pass computes by shifts, and
// level 0's bytes fit the taps' 32-bit byte offsets.
inline bool chain_is_standard(const Texture& t) {
    const MipLevel& base = t.levels[0];
    const int longest = std::max(base.width, base.height);
    const bool small = static_cast<uint64_t>(base.width) * static_cast<uint64_t>(base.height) < (uint64_t{1} << 27);
    return small && longest > 0 &&
           t.levels.size() == static_cast<size_t>(std::bit_width(static_cast<unsigned>(longest)));
}

// The taps of (s, t) on level l (of size w x h), for pixel k: pair_at's
// arithmetic (texture_fetch.hpp) for both axes.
template <bool Clamp>
inline void level_taps(float s, float t, int w, int h, LevelTaps& taps, int k) {
    const float x = fold<Clamp>(s) * static_cast<float>(w) - 0.5f, y = fold<Clamp>(t) * static_cast<float>(h) - 0.5f;
    const float flx = std::floor(x), fly = std::floor(y);
    const int i = static_cast<int>(flx), j = static_cast<int>(fly);
    const int i0 = Clamp ? std::max(i, 0) : (i < 0 ? w - 1 : i), i1 = Clamp ? std::min(i + 1, w - 1) : (i + 1 >= w ? 0 : i + 1);
    const int j0 = Clamp ? std::max(j, 0) : (j < 0 ? h - 1 : j), j1 = Clamp ? std::min(j + 1, h - 1) : (j + 1 >= h ? 0 : j + 1);
    constexpr int texel = sizeof(glm::vec4);
    taps.o00[k] = (j0 * w + i0) * texel, taps.o01[k] = (j0 * w + i1) * texel;
    taps.o10[k] = (j1 * w + i0) * texel, taps.o11[k] = (j1 * w + i1) * texel;
    taps.fx[k] = x - flx, taps.fy[k] = y - fly;
    taps.gx[k] = 1.0f - taps.fx[k], taps.gy[k] = 1.0f - taps.fy[k];
}

// The taps pass over pixels [0, m) of a chunk: (s, t) and lambda in [0, top]
// per pixel; width x height the size of level 0. The arrays are __restrict
// parameters so g++ vectorises the loop (see shade_rows.cpp).
template <bool Clamp>
inline void trilinear_taps(const float* __restrict s, const float* __restrict t, const float* __restrict lambda,
                           int m, int width, int height, int top, TrilinearTaps& __restrict taps) {
    for (int k = 0; k < m; ++k) {
        const int l0 = std::max(std::min(static_cast<int>(lambda[k]), top), 0);
        const float frac = lambda[k] - static_cast<float>(l0);
        const bool two = l0 < top && frac > 0.0f;
        const int l1 = two ? l0 + 1 : l0;
        taps.level[k] = l0, taps.frac[k] = two ? frac : 0.0f, taps.keep[k] = 1.0f - taps.frac[k];
        level_taps<Clamp>(s[k], t[k], std::max(width >> l0, 1), std::max(height >> l0, 1), taps.lo, k);
        level_taps<Clamp>(s[k], t[k], std::max(width >> l1, 1), std::max(height >> l1, 1), taps.hi, k);
    }
}

// a·g + b·f with g = 1 - f given: lerp_texel's arithmetic, its 1 - f found
// in the taps pass.
inline Texel4 blend(Texel4 a, Texel4 b, float g, float f) { return a * g + b * f; }
inline Texel4 texel_at(const unsigned char* p, int32_t offset) {
    return load_texel(reinterpret_cast<const glm::vec4*>(p + offset));
}

// The bilinear read of pixel k's taps on the level whose texels start at p.
inline Texel4 tap_fetch(const glm::vec4* level, const LevelTaps& taps, int k) {
    const unsigned char* p = reinterpret_cast<const unsigned char*>(level);
    const float fx = taps.fx[k], gx = taps.gx[k];
    const Texel4 a = blend(texel_at(p, taps.o00[k]), texel_at(p, taps.o01[k]), gx, fx);
    const Texel4 b = blend(texel_at(p, taps.o10[k]), texel_at(p, taps.o11[k]), gx, fx);
    return blend(a, b, taps.gy[k], taps.fy[k]);
}

// Pixel k's trilinear texel from its taps (levels: the chain's first level).
inline Texel4 trilinear_tap_fetch(const MipLevel* levels, const TrilinearTaps& taps, int k) {
    const int l0 = taps.level[k];
    const Texel4 a = tap_fetch(levels[l0].texels.data(), taps.lo, k);
    if (!(taps.frac[k] > 0.0f)) return a;
    return blend(a, tap_fetch(levels[l0 + 1].texels.data(), taps.hi, k), taps.keep[k], taps.frac[k]);
}

}  // namespace shadelab
