// sampled_light.cpp — the area-light sample kernel on lanes (sampled_light.hpp).
#include "shade/sampled_light.hpp"

namespace shadelab {

namespace {

// add_light's body for points [i, i + 8): E·(Kd·Lambert + Ks·lobe) of the
// sample at (sx, sy, sz) with weight w (cosθ_light/r²/pdf/N), added to out.
// The view vectors are given (s.vx/vy/vz, view_vectors).
template <Reflection R, bool Normalized>
[[gnu::always_inline]] inline void add_sample_eight(const ShadePoints& s, const LightSource& src, int i,
                                                    float* out_r, float* out_g, float* out_b) {
    const auto in = [i](const float* a) { return load_lanes(a + i); };
    const Triple<Lanes> p{in(s.px), in(s.py), in(s.pz)}, nrm{in(s.nx), in(s.ny), in(s.nz)};
    const Triple<Lanes> y{in(src.sx), in(src.sy), in(src.sz)};
    const LightAt<Lanes> l = light_at<LightKind::sampled>(y, p, in(src.weight));
    const Lanes n_dot_l = dot(nrm, l.dir);
    const Lanes d = lambert(n_dot_l);
    Lanes r = in(s.kd_r) * d, g = in(s.kd_g) * d, b = in(s.kd_b) * d;
    const Triple<Lanes> v{in(s.vx), in(s.vy), in(s.vz)};
    const Lanes spec = isotropic_specular<R, Normalized>(nrm, l.dir, v, n_dot_l, in(s.ns));
    // add_light's vector body rounds Ks·spec and fuses Kd·d into the sum;
    // g++ may sink Kd·d below Ks·spec here and fuse the other product
    // (measured: other bits), unless Ks·spec is fixed as rounded first.
    Triple<Lanes> ks_spec{in(s.ks_r) * spec, in(s.ks_g) * spec, in(s.ks_b) * spec};
    asm("" : "+x"(ks_spec.x), "+x"(ks_spec.y), "+x"(ks_spec.z));
    r += ks_spec.x;
    g += ks_spec.y;
    b += ks_spec.z;
    store_lanes(out_r + i, in(out_r) + src.er * l.e * r);
    store_lanes(out_g + i, in(out_g) + src.eg * l.e * g);
    store_lanes(out_b + i, in(out_b) + src.eb * l.e * b);
}

}  // namespace

template <Reflection R, bool Normalized>
void add_sample_lanes(const ShadePoints& points, int n, const LightSource& sample, const LightArrays& lights,
                      float* out_r, float* out_g, float* out_b) {
    // Local copies: the stores into out could otherwise alias the
    // structs' pointers, and g++ would reload them for every group.
    const ShadePoints s = points;
    const LightSource src = sample;
    int i = 0;
    for (; i + lane_count <= n; i += lane_count) add_sample_eight<R, Normalized>(s, src, i, out_r, out_g, out_b);
    if (i < n)
        add_light<R, LightKind::sampled, true, true, Normalized, false, true, true>(
            points_from(s, i), n - i, sample_from(src, i), lights, out_r + i, out_g + i, out_b + i);
}

template void add_sample_lanes<Reflection::phong, false>(const ShadePoints&, int, const LightSource&, const LightArrays&,
                                                  float*, float*, float*);
template void add_sample_lanes<Reflection::phong, true>(const ShadePoints&, int, const LightSource&, const LightArrays&,
                                                  float*, float*, float*);
template void add_sample_lanes<Reflection::blinn, false>(const ShadePoints&, int, const LightSource&, const LightArrays&,
                                                  float*, float*, float*);
template void add_sample_lanes<Reflection::blinn, true>(const ShadePoints&, int, const LightSource&, const LightArrays&,
                                                  float*, float*, float*);

}  // namespace shadelab
