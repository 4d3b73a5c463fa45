// texture_filter.cpp — nearest, bilinear, trilinear and anisotropic reads
// of a texture (conventions in texture.hpp). Called per shaded pixel:
// everything here is inline arithmetic on the levels, no allocation.
#include "scene/texture_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace shadelab {

namespace {

bool finite2(glm::vec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

// A coordinate brought into [0, 1]: repeat by floor-mod (exact for any
// finite s: s - floor(s) never leaves [0, 1]), or clamp to the edge.
inline float fold(float s, bool clamp) { return clamp ? std::clamp(s, 0.0f, 1.0f) : s - std::floor(s); }

// The two texels a bilinear read blends along one axis and the weight of
// the second: texel centres are at (i + 1/2)/n, so x = s*n - 1/2.
struct Pair {
    int i0, i1;
    float f;
};

inline Pair pair_at(float s, int n, bool clamp) {
    const float x = fold(s, clamp) * static_cast<float>(n) - 0.5f;  // in [-1/2, n - 1/2]
    const float fl = std::floor(x);
    Pair p{static_cast<int>(fl), static_cast<int>(fl) + 1, x - fl};
    if (p.i0 < 0) p.i0 = clamp ? 0 : n - 1;
    if (p.i1 >= n) p.i1 = clamp ? n - 1 : 0;
    return p;
}

inline glm::vec4 nearest(const MipLevel& l, glm::vec2 st, bool clamp) {
    const int i = std::min(static_cast<int>(fold(st.x, clamp) * static_cast<float>(l.width)), l.width - 1);
    const int j = std::min(static_cast<int>(fold(st.y, clamp) * static_cast<float>(l.height)), l.height - 1);
    return l.texels[static_cast<size_t>(j) * l.width + i];
}

inline glm::vec4 bilinear(const MipLevel& l, glm::vec2 st, bool clamp) {
    const Pair px = pair_at(st.x, l.width, clamp), py = pair_at(st.y, l.height, clamp);
    const glm::vec4* r0 = l.texels.data() + static_cast<size_t>(py.i0) * l.width;
    const glm::vec4* r1 = l.texels.data() + static_cast<size_t>(py.i1) * l.width;
    const glm::vec4 a = glm::mix(r0[px.i0], r0[px.i1], px.f);
    const glm::vec4 b = glm::mix(r1[px.i0], r1[px.i1], px.f);
    return glm::mix(a, b, py.f);
}

// Bilinear reads of the two levels around lambda (>= 0), blended by its
// fraction (OpenGL's LINEAR_MIPMAP_LINEAR).
inline glm::vec4 trilinear(const Texture& t, glm::vec2 st, float lambda, bool clamp) {
    const int top = static_cast<int>(t.levels.size()) - 1;
    const int l0 = std::min(static_cast<int>(lambda), top);
    const float frac = lambda - static_cast<float>(l0);
    const glm::vec4 a = bilinear(t.levels[l0], st, clamp);
    if (l0 >= top || !(frac > 0.0f)) return a;
    return glm::mix(a, bilinear(t.levels[l0 + 1], st, clamp), frac);
}

// lambda = log2(rho) clamped to [0, top]: magnification, zero and NaN
// footprints read level 0, an infinite one the coarsest level.
inline float lambda_of(float rho, int top) {
    if (!(rho > 1.0f)) return 0.0f;
    if (!(rho < std::numeric_limits<float>::infinity())) return static_cast<float>(top);
    return std::min(std::log2(rho), static_cast<float>(top));
}

// The anisotropic footprint (EXT_texture_filter_anisotropic, 1999): Pmax
// and Pmin the longer and shorter derivative in texels, N =
// min(ceil(Pmax/Pmin), max_aniso) probes, lambda = log2(Pmax/N).
TextureLod anisotropic_lod(const Texture& t, float lx, float ly, glm::vec2 ax, glm::vec2 ay, int max_aniso) {
    const int top = static_cast<int>(t.levels.size()) - 1;
    const float pmax = std::max(lx, ly), pmin = std::min(lx, ly);
    if (!(pmax > 0.0f)) return {};
    const float ratio = pmax / pmin;  // Inf for a line footprint; NaN for Inf/Inf
    const int n = ratio < static_cast<float>(max_aniso) ? static_cast<int>(std::ceil(ratio)) : max_aniso;
    TextureLod lod{lambda_of(pmax / static_cast<float>(n), top), n, lx >= ly ? ax : ay};
    // On a 1x1 level every probe reads the same texel; an axis that is not
    // finite cannot place probes.
    const MipLevel& coarsest = t.levels.back();
    const bool one_texel = lod.lambda >= static_cast<float>(top) && coarsest.width == 1 && coarsest.height == 1;
    if (lod.probes < 1 || one_texel || !finite2(lod.axis)) lod = {lod.lambda, 1, glm::vec2(0.0f)};
    return lod;
}

}  // namespace

TextureLod texture_lod(const Texture& texture, const TextureMap& map, const UvFootprint& f, TextureFilter filter,
                       int max_aniso) {
    if (texture.levels.empty() || filter == TextureFilter::nearest || filter == TextureFilter::bilinear) return {};
    const MipLevel& base = texture.levels[0];
    const glm::vec2 size(static_cast<float>(base.width), static_cast<float>(base.height));
    // Derivatives of (s, t) and, scaled by the level's size, in texels.
    const glm::vec2 ax = f.dx * map.scale, ay = f.dy * map.scale;
    float lx = glm::length(ax * size), ly = glm::length(ay * size);
    if (std::isnan(lx) || std::isnan(ly)) lx = ly = 0.0f;
    if (filter == TextureFilter::anisotropic)
        return anisotropic_lod(texture, lx, ly, ax, ay, std::clamp(max_aniso, 1, max_anisotropy));
    // rho: the larger of the two lengths (the OpenGL spec's scale factor).
    return {lambda_of(std::max(lx, ly), static_cast<int>(texture.levels.size()) - 1), 1, glm::vec2(0.0f)};
}

glm::vec4 sample_texture(const Texture& texture, const TextureMap& map, const UvFootprint& f, TextureFilter filter,
                         int max_aniso) {
    if (texture.levels.empty()) return glm::vec4(0.0f);
    const glm::vec2 st = f.uv * map.scale + map.offset;
    if (!finite2(st)) return texture.levels[0].texels[0];
    switch (filter) {
        case TextureFilter::nearest: return nearest(texture.levels[0], st, map.clamp);
        case TextureFilter::bilinear: return bilinear(texture.levels[0], st, map.clamp);
        case TextureFilter::trilinear: break;
        case TextureFilter::anisotropic: break;
    }
    const TextureLod lod = texture_lod(texture, map, f, filter, max_aniso);
    if (lod.probes == 1) return trilinear(texture, st, lod.lambda, map.clamp);
    // N probes evenly spaced across the footprint's major axis, averaged.
    glm::vec4 sum(0.0f);
    const float step = 1.0f / static_cast<float>(lod.probes);
    for (int k = 0; k < lod.probes; ++k) {
        const glm::vec2 p = st + lod.axis * ((static_cast<float>(k) + 0.5f) * step - 0.5f);
        sum += trilinear(texture, finite2(p) ? p : st, lod.lambda, map.clamp);
    }
    return sum * step;
}

glm::vec2 height_gradient(const Texture& texture, const TextureMap& map, glm::vec2 uv) {
    if (texture.levels.empty()) return glm::vec2(0.0f);
    const MipLevel& base = texture.levels[0];
    const glm::vec2 st = uv * map.scale + map.offset;
    if (!finite2(st)) return glm::vec2(0.0f);
    const glm::vec2 ds(1.0f / static_cast<float>(base.width), 0.0f), dt(0.0f, 1.0f / static_cast<float>(base.height));
    const float hs = bilinear(base, st + ds, map.clamp).r - bilinear(base, st - ds, map.clamp).r;
    const float ht = bilinear(base, st + dt, map.clamp).r - bilinear(base, st - dt, map.clamp).r;
    // dh/ds = difference / (2 texels); d/du = d/ds * scale (the chain rule through -s).
    const glm::vec2 g = glm::vec2(hs * static_cast<float>(base.width), ht * static_cast<float>(base.height)) *
                        0.5f * map.scale * map.bump_multiplier;
    return finite2(g) ? g : glm::vec2(0.0f);
}

}  // namespace shadelab
