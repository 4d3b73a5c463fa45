// texture_fetch.hpp — the texel reads themselves: nearest, bilinear and
// trilinear on a mip chain's vec4 texels, inline, templated on the wrap
// mode so a caller picks it once per run, not per texel. The scalar
// filter (texture_filter.cpp) and the shade stage's fetch passes
// (shade/texture_passes.cpp) both read through these.
//
// The four channels are one GCC vector (one SSE register): a bilinear blend
// is then three multiply-adds on registers, not twelve scalar ones. The
// blend is written as glm::mix is, a·(1 − f) + b·f, so it rounds the same.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstring>

#include <glm/glm.hpp>

#include "shadelab/texture.hpp"

namespace shadelab {

using Texel4 = float __attribute__((vector_size(16)));

inline Texel4 load_texel(const glm::vec4* p) {
    Texel4 v;
    std::memcpy(&v, p, sizeof v);  // glm::vec4 is only 4-byte aligned: an unaligned load
    return v;
}
inline glm::vec4 to_vec4(Texel4 v) { return {v[0], v[1], v[2], v[3]}; }
inline Texel4 lerp_texel(Texel4 a, Texel4 b, float f) { return a * (1.0f - f) + b * f; }

// A coordinate brought into [0, 1]: repeat by floor-mod (exact for any
// finite s: s - floor(s) never leaves [0, 1]), or clamp to the edge.
template <bool Clamp>
inline float fold(float s) {
    return Clamp ? std::clamp(s, 0.0f, 1.0f) : s - std::floor(s);
}

// The two texels a bilinear read blends along one axis and the weight of
// the second: texel centres are at (i + 1/2)/n, so x = s*n - 1/2.
struct TexelPair {
    int i0, i1;
    float f;
};
template <bool Clamp>
inline TexelPair pair_at(float s, int n) {
    const float x = fold<Clamp>(s) * static_cast<float>(n) - 0.5f;  // in [-1/2, n - 1/2]
    const float fl = std::floor(x);
    const int i = static_cast<int>(fl);
    // Only the first texel can fall off the low edge, the second off the high one.
    if constexpr (Clamp) return {std::max(i, 0), std::min(i + 1, n - 1), x - fl};
    return {i < 0 ? n - 1 : i, i + 1 >= n ? 0 : i + 1, x - fl};
}

template <bool Clamp>
inline Texel4 nearest_fetch(const MipLevel& l, float s, float t) {
    const int i = std::min(static_cast<int>(fold<Clamp>(s) * static_cast<float>(l.width)), l.width - 1);
    const int j = std::min(static_cast<int>(fold<Clamp>(t) * static_cast<float>(l.height)), l.height - 1);
    return load_texel(l.texels.data() + static_cast<size_t>(j) * l.width + i);
}

template <bool Clamp>
inline Texel4 bilinear_fetch(const MipLevel& l, float s, float t) {
    const TexelPair px = pair_at<Clamp>(s, l.width), py = pair_at<Clamp>(t, l.height);
    const glm::vec4* r0 = l.texels.data() + static_cast<size_t>(py.i0) * l.width;
    const glm::vec4* r1 = l.texels.data() + static_cast<size_t>(py.i1) * l.width;
    const Texel4 a = lerp_texel(load_texel(r0 + px.i0), load_texel(r0 + px.i1), px.f);
    const Texel4 b = lerp_texel(load_texel(r1 + px.i0), load_texel(r1 + px.i1), px.f);
    return lerp_texel(a, b, py.f);
}

// Bilinear reads of the two levels around lambda (in [0, top]), blended by
// its fraction (OpenGL's LINEAR_MIPMAP_LINEAR); one read where the
// fraction is 0 (magnification: most of a near surface).
template <bool Clamp>
inline Texel4 trilinear_fetch(const MipLevel* levels, int top, float s, float t, float lambda) {
    const int l0 = std::min(static_cast<int>(lambda), top);
    const float frac = lambda - static_cast<float>(l0);
    const Texel4 a = bilinear_fetch<Clamp>(levels[l0], s, t);
    if (l0 >= top || !(frac > 0.0f)) return a;
    return lerp_texel(a, bilinear_fetch<Clamp>(levels[l0 + 1], s, t), frac);
}

// N trilinear probes evenly spaced across the footprint's major axis,
// averaged; a probe whose position is not finite reads the centre.
template <bool Clamp>
inline Texel4 anisotropic_fetch(const MipLevel* levels, int top, glm::vec2 st, float lambda, int probes,
                                glm::vec2 axis) {
    Texel4 sum = {0.0f, 0.0f, 0.0f, 0.0f};
    const float step = 1.0f / static_cast<float>(probes);
    for (int k = 0; k < probes; ++k) {
        glm::vec2 p = st + axis * ((static_cast<float>(k) + 0.5f) * step - 0.5f);
        if (!(std::isfinite(p.x) && std::isfinite(p.y))) p = st;
        sum += trilinear_fetch<Clamp>(levels, top, p.x, p.y, lambda);
    }
    return sum * step;
}

}  // namespace shadelab
