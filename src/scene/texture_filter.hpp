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

}  // namespace shadelab
