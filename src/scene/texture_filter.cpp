// texture_filter.cpp — nearest, bilinear, trilinear and anisotropic reads
// of a texture (conventions in texture.hpp), one footprint at a time: for
// secondary-ray hits, alpha cutouts and tests. The shade stage's runs read
// many pixels at once through shade/texture_passes.cpp; both use the same
// inline level-of-detail and fetch arithmetic (texture_lod.hpp,
// texture_fetch.hpp), so they return the same numbers. No allocation.
#include "scene/texture_filter.hpp"

#include <algorithm>
#include <cmath>

#include "scene/texture_fetch.hpp"
#include "scene/texture_lod.hpp"

namespace shadelab {

namespace {

bool finite2(glm::vec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

// One read of the filter's kind at (s, t) with the wrap mode as a template
// argument (texture_fetch.hpp).
template <bool Clamp>
glm::vec4 fetch(const Texture& t, TextureFilter filter, glm::vec2 st, const TextureLod& lod) {
    const int top = static_cast<int>(t.levels.size()) - 1;
    switch (filter) {
        case TextureFilter::nearest: return to_vec4(nearest_fetch<Clamp>(t.levels[0], st.x, st.y));
        case TextureFilter::bilinear: return to_vec4(bilinear_fetch<Clamp>(t.levels[0], st.x, st.y));
        case TextureFilter::trilinear: break;
        case TextureFilter::anisotropic: break;
    }
    if (lod.probes == 1) return to_vec4(trilinear_fetch<Clamp>(t.levels.data(), top, st.x, st.y, lod.lambda));
    return to_vec4(anisotropic_fetch<Clamp>(t.levels.data(), top, st, lod.lambda, lod.probes, lod.axis));
}

}  // namespace

TextureLod texture_lod(const Texture& texture, const TextureMap& map, const UvFootprint& f, TextureFilter filter,
                       int max_aniso) {
    if (texture.levels.empty() || filter == TextureFilter::nearest || filter == TextureFilter::bilinear) return {};
    const MipLevel& base = texture.levels[0];
    const glm::vec2 size(static_cast<float>(base.width), static_cast<float>(base.height));
    // Derivatives of (s, t) and, scaled by the level's size, in texels.
    const glm::vec2 ax = f.dx * map.scale, ay = f.dy * map.scale;
    const FootprintLengths l = footprint_lengths(ax, ay, size);
    const float top = static_cast<float>(texture.levels.size() - 1);
    if (filter == TextureFilter::trilinear) return {lambda_from_rho2(std::max(l.lx2, l.ly2), top), 1, glm::vec2(0.0f)};
    const MipLevel& coarsest = texture.levels.back();
    const float n = static_cast<float>(std::clamp(max_aniso, 1, max_anisotropy));
    const AnisoLod a = aniso_lod(l, ax, ay, n, top, coarsest.width == 1 && coarsest.height == 1);
    return {a.lambda, static_cast<int>(a.probes), a.axis};
}

glm::vec4 sample_texture(const Texture& texture, const TextureMap& map, const UvFootprint& f, TextureFilter filter,
                         int max_aniso) {
    if (texture.levels.empty()) return glm::vec4(0.0f);
    const glm::vec2 st = f.uv * map.scale + map.offset;
    if (!finite2(st)) return texture.levels[0].texels[0];
    const TextureLod lod = texture_lod(texture, map, f, filter, max_aniso);
    return map.clamp ? fetch<true>(texture, filter, st, lod) : fetch<false>(texture, filter, st, lod);
}

glm::vec2 height_gradient(const Texture& texture, const TextureMap& map, glm::vec2 uv) {
    if (texture.levels.empty()) return glm::vec2(0.0f);
    const MipLevel& base = texture.levels[0];
    const glm::vec2 st = uv * map.scale + map.offset;
    if (!finite2(st)) return glm::vec2(0.0f);
    const glm::vec2 ds(1.0f / static_cast<float>(base.width), 0.0f), dt(0.0f, 1.0f / static_cast<float>(base.height));
    const auto red = [&](glm::vec2 p) {
        return map.clamp ? bilinear_fetch<true>(base, p.x, p.y)[0] : bilinear_fetch<false>(base, p.x, p.y)[0];
    };
    const float hs = red(st + ds) - red(st - ds);
    const float ht = red(st + dt) - red(st - dt);
    // dh/ds = difference / (2 texels); d/du = d/ds * scale (the chain rule through -s).
    const glm::vec2 g = glm::vec2(hs * static_cast<float>(base.width), ht * static_cast<float>(base.height)) *
                        0.5f * map.scale * map.bump_multiplier;
    return finite2(g) ? g : glm::vec2(0.0f);
}

}  // namespace shadelab
