// texture_inputs.hpp — the texture maps' part of the shading inputs: per
// run of pixels showing one triangle, each pixel's texture footprint from
// the exact screen derivatives (raster/screen_gradients.hpp), the filtered
// texels (shade/texture_passes.hpp: SoA passes per map and run; a
// secondary ray's hit through scene/texture_filter.hpp), and what they change.
//
// Shading modes follow fixed-function OpenGL with a modulated texture
// (GL_MODULATE, separate specular colour):
//   Phong   every map per pixel: Ka, Kd, Ks, Ns and Ke multiplied by their
//           texels, the normal bent by bump or normal maps, then lit;
//   Gouraud the diffuse (ambient + diffuse) and the specular light are lit
//           per vertex and interpolated apart; per pixel the diffuse is
//           multiplied by the map_Kd texel and the specular added;
//   flat    the same with one diffuse and one specular colour per triangle.
#pragma once
#include <cstddef>
#include <cstdint>

#include "shade/shade_rows.hpp"

namespace shadelab {

// Phong: multiplies the material slots of pixels [k0, k1) (a run of
// triangle t; `first` is the run's span start in the visibility buffer)
// by their texels and bends their normals (NX..NZ, already interpolated,
// flipped for a back face). With `extended`, map_Ke scales KER..KEB too.
void texture_phong_run(const ShadeFrame& job, uint32_t t, int k0, int k1, size_t first, float* const* a,
                       bool extended);

// A secondary ray's hit at barycentrics (b1, b2) of triangle t, slot k:
// the same maps with a point footprint (rays carry no differentials, so
// the finest level is read).
void texture_hit(const ShadeFrame& job, uint32_t t, float b1, float b2, float* const* a, int k);

// Gouraud and flat: pixel k of [k0, k1) becomes diffuse * texel + specular,
// with diffuse in OR..OB and specular in KSR..KSB (the texel is map_Kd's,
// 1 for a material without one).
void modulate_run(const ShadeFrame& job, uint32_t t, int k0, int k1, size_t first, float* const* a);

}  // namespace shadelab
