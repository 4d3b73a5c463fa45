// sampled_light.cpp — the area-light sample kernel on lanes (sampled_light.hpp).
#include "shade/sampled_light.hpp"

#include <utility>

namespace shadelab {

namespace {

enum class Weigh { given, one_sided, two_sided };

// The light's part of the sample weight, in lanes once per call.
struct SampleLight {
    Lanes nx, ny, nz, pdf, count;
    bool sizes_ok;
};

// add_light's body for points [i, i + 8): E·(Kd·Lambert + Ks·lobe) of the
// sample at (sx, sy, sz) with weight w (cosθ_light/r²/pdf/N), added to the
// sums out[i, i + 8), which are returned (the caller stores them).
// The view vectors are given (s.vx/vy/vz, view_vectors).
// Weigh: the sample's weight is computed here from the light (sample_weight_of
// on lanes, the span loop's formula) instead of read from src.weight.
template <Reflection R, bool Normalized, Weigh W>
[[gnu::always_inline]] inline Triple<Lanes> sample_eight(const ShadePoints& s, const LightSource& src,
                                                         const SampleLight& light, int i, const float* out_r,
                                                         const float* out_g, const float* out_b) {
    const auto in = [i](const float* a) { return load_lanes(a + i); };
    const Triple<Lanes> p{in(s.px), in(s.py), in(s.pz)}, nrm{in(s.nx), in(s.ny), in(s.nz)};
    const Triple<Lanes> y{in(src.sx), in(src.sy), in(src.sz)};
    Lanes weight;
    if constexpr (W == Weigh::given) weight = in(src.weight);
    else weight = lane::sample_weight_of<W == Weigh::two_sided>(p.x - y.x, p.y - y.y, p.z - y.z, light.nx, light.ny,
                                                                  light.nz, light.pdf, light.count, light.sizes_ok);
    const LightAt<Lanes> l = light_at<LightKind::sampled>(y, p, weight);
    const Lanes n_dot_l = dot(nrm, l.dir);
    const Lanes d = lambert(n_dot_l);
    Lanes r = in(s.kd_r) * d, g = in(s.kd_g) * d, b = in(s.kd_b) * d;
    const Triple<Lanes> v{in(s.vx), in(s.vy), in(s.vz)};
    // The lobe's masks ANDed before they multiply the power (spec_pow_where).
    const Lanes spec = isotropic_specular<R, Normalized, Lanes, true>(nrm, l.dir, v, n_dot_l, in(s.ns));
    // add_light's vector body rounds Ks·spec and fuses Kd·d into the sum;
    // g++ may sink Kd·d below Ks·spec here and fuse the other product
    // (measured: other bits), unless Ks·spec is fixed as rounded first.
    Triple<Lanes> ks_spec{in(s.ks_r) * spec, in(s.ks_g) * spec, in(s.ks_b) * spec};
    asm("" : "+x"(ks_spec.x), "+x"(ks_spec.y), "+x"(ks_spec.z));
    r += ks_spec.x;
    g += ks_spec.y;
    b += ks_spec.z;
    return {in(out_r) + src.er * l.e * r, in(out_g) + src.eg * l.e * g, in(out_b) + src.eb * l.e * b};
}

inline void store_eight(const Triple<Lanes>& sum, int i, float* out_r, float* out_g, float* out_b) {
    store_lanes(out_r + i, sum.x);
    store_lanes(out_g + i, sum.y);
    store_lanes(out_b + i, sum.z);
}

// Groups [i + 8k, i + 8k + 8) for k in K... in one basic block, all
// computed before any is stored: a group is one chain of five divides and
// square roots (the weight's, light_at's, the lobe's), about 100 cycles of
// latency, and the out-of-order window holds little more than one group.
// Side by side (and with the file compiled by g++'s first scheduler, the
// Makefile's KERNEL_SCHEDULE) the divider works on the chains at once. The
// stores come last because g++ cannot tell that they alias none of the
// later groups' inputs; the groups' sums are disjoint. Each lane's
// operations are those of sample_eight alone: the same bits.
template <Reflection R, bool Normalized, Weigh W, int... K>
[[gnu::always_inline]] inline void side_by_side(const ShadePoints& s, const LightSource& src, const SampleLight& light,
                                                int i, float* out_r, float* out_g, float* out_b,
                                                std::integer_sequence<int, K...>) {
    const Triple<Lanes> sum[] = {sample_eight<R, Normalized, W>(s, src, light, i + K * lane_count, out_r, out_g, out_b)...};
    (store_eight(sum[K], i + K * lane_count, out_r, out_g, out_b), ...);
}

// G groups of eight from point i on, side by side; returns the next point.
template <int G, Reflection R, bool Normalized, Weigh W>
[[gnu::always_inline]] inline int sample_groups(const ShadePoints& s, const LightSource& src, const SampleLight& light,
                                                int i, float* out_r, float* out_g, float* out_b) {
    side_by_side<R, Normalized, W>(s, src, light, i, out_r, out_g, out_b, std::make_integer_sequence<int, G>{});
    return i + G * lane_count;
}

// The full groups of the n points: three per step (three measured 0.95 of
// two on the rect row, four no faster than three: rect12), then a pair or
// a lone group for the rest. Returns the first point left over.
template <Reflection R, bool Normalized, Weigh W>
[[gnu::always_inline]] inline int add_sample_groups(const ShadePoints& s, const LightSource& src,
                                                    const SampleLight& light, int n, float* out_r, float* out_g,
                                                    float* out_b) {
    int i = 0;
    while (i + 3 * lane_count <= n) i = sample_groups<3, R, Normalized, W>(s, src, light, i, out_r, out_g, out_b);
    if (i + 2 * lane_count <= n) i = sample_groups<2, R, Normalized, W>(s, src, light, i, out_r, out_g, out_b);
    if (i + lane_count <= n) i = sample_groups<1, R, Normalized, W>(s, src, light, i, out_r, out_g, out_b);
    return i;
}

}  // namespace

template <Reflection R, bool Normalized>
void add_sample_lanes(const ShadePoints& points, int n, const LightSource& sample, const LightArrays& lights,
                      float* out_r, float* out_g, float* out_b) {
    // Local copies: the stores into out could otherwise alias the
    // structs' pointers, and g++ would reload them for every group.
    const ShadePoints s = points;
    const LightSource src = sample;
    const int i = add_sample_groups<R, Normalized, Weigh::given>(s, src, SampleLight{}, n, out_r, out_g, out_b);
    if (i < n)
        add_light<R, LightKind::sampled, true, true, Normalized, false, true, true>(
            points_from(s, i), n - i, sample_from(src, i), lights, out_r + i, out_g + i, out_b + i);
}

template <Reflection R, bool Normalized>
void add_weighed_sample_lanes(const ShadePoints& points, int n, const LightSource& sample, const PreparedLight& light,
                              int samples, float* weight, const LightArrays& lights, float* out_r, float* out_g,
                              float* out_b) {
    const ShadePoints s = points;
    const LightSource src = sample;
    const SampleLight at{splat<Lanes>(light.normal.x), splat<Lanes>(light.normal.y), splat<Lanes>(light.normal.z),
                         splat<Lanes>(light.pdf_area), splat<Lanes>(float(samples)),
                         lane::weight_sizes_ok(light.pdf_area, samples)};
    const int i = light.two_sided ? add_sample_groups<R, Normalized, Weigh::two_sided>(s, src, at, n, out_r, out_g, out_b)
                                  : add_sample_groups<R, Normalized, Weigh::one_sided>(s, src, at, n, out_r, out_g, out_b);
    if (i == n) return;
    // The last points as the span loop and add_light do them (the float
    // instantiation of the same weight formula).
    for (int k = i; k < n; ++k) {
        const glm::vec3 y(src.sx[k], src.sy[k], src.sz[k]), p(s.px[k], s.py[k], s.pz[k]);
        weight[k] = light.two_sided ? lane::sample_weight<true, float>(light.pdf_area, samples, light.normal, y, p)
                                    : lane::sample_weight<false, float>(light.pdf_area, samples, light.normal, y, p);
    }
    LightSource tail = sample_from(src, i);
    tail.weight = weight + i;
    add_light<R, LightKind::sampled, true, true, Normalized, false, true, true>(points_from(s, i), n - i, tail, lights,
                                                                                out_r + i, out_g + i, out_b + i);
}

template void add_sample_lanes<Reflection::phong, false>(const ShadePoints&, int, const LightSource&, const LightArrays&,
                                                  float*, float*, float*);
template void add_sample_lanes<Reflection::phong, true>(const ShadePoints&, int, const LightSource&, const LightArrays&,
                                                  float*, float*, float*);
template void add_sample_lanes<Reflection::blinn, false>(const ShadePoints&, int, const LightSource&, const LightArrays&,
                                                  float*, float*, float*);
template void add_sample_lanes<Reflection::blinn, true>(const ShadePoints&, int, const LightSource&, const LightArrays&,
                                                  float*, float*, float*);

template void add_weighed_sample_lanes<Reflection::phong, false>(const ShadePoints&, int, const LightSource&,
                                                             const PreparedLight&, int, float*, const LightArrays&,
                                                             float*, float*, float*);
template void add_weighed_sample_lanes<Reflection::phong, true>(const ShadePoints&, int, const LightSource&,
                                                             const PreparedLight&, int, float*, const LightArrays&,
                                                             float*, float*, float*);
template void add_weighed_sample_lanes<Reflection::blinn, false>(const ShadePoints&, int, const LightSource&,
                                                             const PreparedLight&, int, float*, const LightArrays&,
                                                             float*, float*, float*);
template void add_weighed_sample_lanes<Reflection::blinn, true>(const ShadePoints&, int, const LightSource&,
                                                             const PreparedLight&, int, float*, const LightArrays&,
                                                             float*, float*, float*);

}  // namespace shadelab
