// shadowed_lanes.hpp — the traced path's shadowed point and directional
// lights (hard shadows) added to a block of points in one pass on explicit
// eight-float lanes, for the plain materials: the same bits as one
// add_light<R, LightKind::weighted_*, ...> pass (shade.hpp) per light.
//
// direct_light.cpp traces the visibility of every shadowed light first
// (one weight array per light, 0 or 1 per point), then adds the lights
// here. One pass per light read the block's inputs again for every light
// and stored and reloaded the sums; here eight points' inputs are loaded
// once, the sums stay in registers through all the lights, and each
// light is added in the order the passes add them (point lights, then
// directional ones), so each sum rounds as before: ((out + light 0) +
// light 1) .... The formulas are shade.hpp's templates (add_light_lanes),
// on Lanes in the order add_light applies them, so each lane rounds as
// add_light's vector body does. add_light's scalar epilogue (the last
// n % 4 points) fuses multiply-adds differently, so the last n % 8 points
// are left to add_light itself, light by light: the block's answer is the
// passes', bit for bit (test ShadowedLanes.AreThePassesBitForBit).
#pragma once
#include "shade/shade.hpp"

namespace shadelab {

// Shadowed light l of `sh` (l < point_count: a point light, else a
// directional one) as add_light takes it: position or direction, and
// intensity or radiance; its weights are the caller's.
inline LightSource shadowed_source(const LightArrays& sh, int l) {
    LightSource src;
    if (l < sh.point_count) {
        src.lx = sh.pos_x[l], src.ly = sh.pos_y[l], src.lz = sh.pos_z[l];
        src.er = sh.int_r[l], src.eg = sh.int_g[l], src.eb = sh.int_b[l];
    } else {
        const int d = l - sh.point_count;
        src.lx = sh.dir_x[d], src.ly = sh.dir_y[d], src.lz = sh.dir_z[d];
        src.er = sh.rad_r[d], src.eg = sh.rad_g[d], src.eb = sh.rad_b[d];
    }
    return src;
}

// One pass of shadowed light l over the n points with per-point weights w
// (its visibility), added to out: the extended materials' path, and the
// last n % 8 points of add_shadowed_lanes.
template <Reflection R, bool Normalized, bool Extended>
inline void add_shadowed_pass(const ShadePoints& s, int n, const LightArrays& sh, int l, const float* w,
                              const LightArrays& lights, float* out_r, float* out_g, float* out_b) {
    LightSource src = shadowed_source(sh, l);
    src.weight = w;
    if (l < sh.point_count)
        add_light<R, LightKind::weighted_point, true, true, Normalized, Extended, true>(s, n, src, lights, out_r,
                                                                                      out_g, out_b);
    else
        add_light<R, LightKind::weighted_directional, true, true, Normalized, Extended, true>(s, n, src, lights,
                                                                                            out_r, out_g, out_b);
}

// Adds every light of `shadowed` (its point lights, then its directional
// ones; light l's per-point weights at weights + l * n) to the sums out at
// the n points, with the points' own eyes (s.ex/ey/ez) and lights' La
// unused: add_light<R, weighted_point or weighted_directional, true, true,
// Normalized, false, true> for each light in turn, bit for bit.
// A light whose weights are 0 on all eight points of a group is skipped
// there where that cannot change a bit (shadowed_lanes.cpp). Compiled once, in
// shadowed_lanes.cpp, for both lobes, plain and normalised: the code the
// renderer runs is the code the test checks.
template <Reflection R, bool Normalized>
void add_shadowed_lanes(const ShadePoints& points, int n, const LightArrays& shadowed, const float* weights,
                        const LightArrays& lights, float* out_r, float* out_g, float* out_b);

extern template void add_shadowed_lanes<Reflection::phong, false>(const ShadePoints&, int, const LightArrays&,
                                                                  const float*, const LightArrays&, float*, float*,
                                                                  float*);
extern template void add_shadowed_lanes<Reflection::phong, true>(const ShadePoints&, int, const LightArrays&,
                                                                 const float*, const LightArrays&, float*, float*,
                                                                 float*);
extern template void add_shadowed_lanes<Reflection::blinn, false>(const ShadePoints&, int, const LightArrays&,
                                                                  const float*, const LightArrays&, float*, float*,
                                                                  float*);
extern template void add_shadowed_lanes<Reflection::blinn, true>(const ShadePoints&, int, const LightArrays&,
                                                                 const float*, const LightArrays&, float*, float*,
                                                                 float*);

}  // namespace shadelab
