// texture_filter.hpp — reading a texture over a pixel's footprint:
// nearest, bilinear, trilinear and anisotropic filtering (texture.hpp has
// the conventions).
#pragma once
#include <glm/glm.hpp>

#include "shadelab/texture.hpp"

namespace shadelab {

// A pixel's footprint in texture coordinates: the coordinates at its
// centre and their exact screen derivatives d(uv)/dx and d(uv)/dy (per
// pixel), before the map's -o/-s are applied.
struct UvFootprint {
    glm::vec2 uv{0.0f}, dx{0.0f}, dy{0.0f};
};

// The filtered texel (linear RGBA) of `map`'s texture over footprint `f`.
// Finite for any input: non-finite coordinates read texel (0, 0), huge
// ones wrap or clamp like any other.
glm::vec4 sample_texture(const Texture& texture, const TextureMap& map, const UvFootprint& f, TextureFilter filter,
                         int max_aniso = max_anisotropy);

// The level of detail `sample_texture` uses for `filter`: lambda = log2 of
// the footprint's size in texels of level 0 (clamped to [0, levels - 1]),
// and for anisotropic filtering the probe count and the major axis in
// (s, t) (after -s) that the probes span; one probe and a zero axis
// otherwise. max_aniso is clamped to [1, max_anisotropy].
struct TextureLod {
    float lambda = 0.0f;
    int probes = 1;
    glm::vec2 axis{0.0f};
};
TextureLod texture_lod(const Texture& texture, const TextureMap& map, const UvFootprint& f, TextureFilter filter,
                       int max_aniso = max_anisotropy);

// The gradient (dh/du, dh/dv) of a bump map's height (its red channel) at
// `uv`: central differences of bilinear reads one texel of level 0 apart,
// through the map's -o/-s, times its -bm. Zero where it is not finite.
glm::vec2 height_gradient(const Texture& texture, const TextureMap& map, glm::vec2 uv);

}  // namespace shadelab
