// texture_passes.hpp — one texture map read over a run of pixels (one
// triangle) in structure-of-arrays passes:
//   1. the footprint pass: per pixel (s, t) after -o/-s and the level of
//      detail from the exact screen derivatives (scene/texture_lod.hpp),
//      one branch-free loop that g++ vectorises;
//   2. the fetch pass: per pixel the filtered texel (scene/texture_fetch.hpp),
//      its level table and sizes read once per run, the filter and the wrap
//      mode template arguments chosen once per run.
// The numbers are those of sample_texture (scene/texture_filter.hpp) for the
// same footprint: both read through the same inline functions.
#pragma once
#include <glm/glm.hpp>

#include "raster/screen_gradients.hpp"
#include "shadelab/texture.hpp"

namespace shadelab {

// What a run needs to find each pixel's footprint: the corners' texture
// coordinates (as uv0 + b1·e1 + b2·e2) and the triangle's plane gradients.
struct RunFootprint {
    glm::vec2 uv0{0.0f}, e1{0.0f}, e2{0.0f};
    ScreenGradients g;
};

// The texels of `map` (its texture `tex`) over pixels [k0, k1), filtered
// with `filter` (at most `max_aniso` probes), into a[TEX_R..TEX_B][k]; q holds the
// pixels' depth keys, a[B1], a[B2] their barycentrics; a[TEX_S..TEX_AXT] are
// overwritten on [k0, k1).
void texel_run(const Texture& tex, const TextureMap& map, const RunFootprint& r, TextureFilter filter, int max_aniso,
               int k0, int k1, const float* q, float* const* a);

}  // namespace shadelab
