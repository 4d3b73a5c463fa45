// sampled_light.hpp — one area-light sample added to a block of points on
// explicit eight-float lanes: add_light<R, LightKind::sampled, ...,
// ViewGiven> (shade.hpp) for the plain materials, the same bits.
//
// The traced path lights every point of a block with N samples of each area
// light, one add_light call per sample (direct_light.cpp). That loop is the
// largest cost of a rect-light frame, and g++'s vectorisation of it pays
// twice for the lane-friendly forms of shade.hpp's templates: each
// max_of/min_of and one_if of the float instantiation becomes a compare and
// a blend in its vector body, where the Lanes instantiation is one
// vmaxps/vminps/vandps (lanes.hpp), and its many arrays spill their pointers.
// Here the same templates (light_at, lambert, isotropic_specular) run on
// Lanes, eight points at a time, in the order add_light applies them, so
// each lane rounds as add_light's vector body does. add_light's scalar
// epilogue (the last n % 4 points) fuses multiply-adds differently, so the
// last n % 8 points are left to add_light itself: the block's answer is
// add_light's, bit for bit (test SampledLanes.AreAddLightBitForBit).
//
// Unshadowed lights on plain materials go one step further
// (add_weighed_sample_lanes): the span loop writes only the sample points,
// and the kernel makes each weight itself on lanes (lane::sample_weight_of,
// the span loop's formula and bits), so the weights are neither stored nor
// reloaded and the weight's square root and division overlap the lobe's
// (test SampledLanes.FusedWeightsAreTheSpanLoopsBitForBit).
#pragma once
#include "scene/area_light.hpp"
#include "scene/light_sample_lane.hpp"
#include "shade/shade.hpp"

namespace shadelab {

// Array p from element i on; an absent (null) array stays absent:
// offsetting a null pointer is undefined.
inline const float* from_element(const float* p, int i) { return p ? p + i : nullptr; }

// The points' arrays and the sample's arrays from point i on: add_light's
// view of the block's last points.
inline ShadePoints points_from(const ShadePoints& s, int i) {
    const auto at = [i](const float* p) { return from_element(p, i); };
    ShadePoints t = s;
    t.px = at(s.px), t.py = at(s.py), t.pz = at(s.pz), t.nx = at(s.nx), t.ny = at(s.ny), t.nz = at(s.nz);
    t.ka_r = at(s.ka_r), t.ka_g = at(s.ka_g), t.ka_b = at(s.ka_b);
    t.kd_r = at(s.kd_r), t.kd_g = at(s.kd_g), t.kd_b = at(s.kd_b);
    t.ks_r = at(s.ks_r), t.ks_g = at(s.ks_g), t.ks_b = at(s.ks_b), t.ns = at(s.ns);
    t.tx = at(s.tx), t.ty = at(s.ty), t.tz = at(s.tz), t.alpha_t = at(s.alpha_t), t.alpha_b = at(s.alpha_b);
    t.kt_r = at(s.kt_r), t.kt_g = at(s.kt_g), t.kt_b = at(s.kt_b);
    t.ke_r = at(s.ke_r), t.ke_g = at(s.ke_g), t.ke_b = at(s.ke_b), t.ke_both = at(s.ke_both);
    t.ex = at(s.ex), t.ey = at(s.ey), t.ez = at(s.ez), t.vx = at(s.vx), t.vy = at(s.vy), t.vz = at(s.vz);
    return t;
}
inline LightSource sample_from(const LightSource& src, int i) {
    // The fused path's src.weight is null (the weights are made in the kernel).
    const auto at = [i](const float* p) { return from_element(p, i); };
    LightSource t = src;
    t.sx = at(src.sx), t.sy = at(src.sy), t.sz = at(src.sz), t.weight = at(src.weight);
    return t;
}

// add_light<R, LightKind::sampled, true, true, Normalized, false, true, true>
// (s, n, src, lights, out) with the same bits: full groups of eight on
// lanes, the rest through add_light. Plain materials only (Extended reads
// the Ward and translucency arrays: that stays add_light's). Compiled once,
// in sampled_light.cpp, for both lobes, plain and normalised: the code the
// renderer runs is the code the test checks (inlined into two callers, g++
// could fuse the multiply-adds of each copy differently).
template <Reflection R, bool Normalized>
void add_sample_lanes(const ShadePoints& points, int n, const LightSource& sample, const LightArrays& lights,
                      float* out_r, float* out_g, float* out_b);

extern template void add_sample_lanes<Reflection::phong, false>(const ShadePoints&, int, const LightSource&,
                                                         const LightArrays&, float*, float*, float*);
extern template void add_sample_lanes<Reflection::phong, true>(const ShadePoints&, int, const LightSource&,
                                                         const LightArrays&, float*, float*, float*);
extern template void add_sample_lanes<Reflection::blinn, false>(const ShadePoints&, int, const LightSource&,
                                                         const LightArrays&, float*, float*, float*);
extern template void add_sample_lanes<Reflection::blinn, true>(const ShadePoints&, int, const LightSource&,
                                                         const LightArrays&, float*, float*, float*);

// The same with the sample weights computed in the kernel (fused: the span
// loop then writes only the points, sample_light_span with no weight
// array): for each point the weight of the sample at (src.sx, sy, sz) on
// `light` (prepared, not degenerate), one of `samples`, by
// lane::sample_weight_of on lanes, the formula and the bits of the span
// loop's float weights; then add_light's sum as above. src.weight is not
// read; `weight` is scratch for the last n % 8 points (their weights are
// written there and added through add_light). Unshadowed lights only: with
// shadows the weights are needed before the rays.
template <Reflection R, bool Normalized>
void add_weighed_sample_lanes(const ShadePoints& points, int n, const LightSource& sample, const PreparedLight& light,
                              int samples, float* weight, const LightArrays& lights, float* out_r, float* out_g,
                              float* out_b);

extern template void add_weighed_sample_lanes<Reflection::phong, false>(const ShadePoints&, int, const LightSource&,
                                                                    const PreparedLight&, int, float*,
                                                                    const LightArrays&, float*, float*, float*);
extern template void add_weighed_sample_lanes<Reflection::phong, true>(const ShadePoints&, int, const LightSource&,
                                                                    const PreparedLight&, int, float*,
                                                                    const LightArrays&, float*, float*, float*);
extern template void add_weighed_sample_lanes<Reflection::blinn, false>(const ShadePoints&, int, const LightSource&,
                                                                    const PreparedLight&, int, float*,
                                                                    const LightArrays&, float*, float*, float*);
extern template void add_weighed_sample_lanes<Reflection::blinn, true>(const ShadePoints&, int, const LightSource&,
                                                                    const PreparedLight&, int, float*,
                                                                    const LightArrays&, float*, float*, float*);

}  // namespace shadelab
