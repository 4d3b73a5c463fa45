// sampled_light.cpp — the area-light sample kernel on lanes (sampled_light.hpp).
#include "shade/sampled_light.hpp"

#include <cstring>

namespace shadelab {

namespace {

enum class Weigh { given, one_sided, two_sided };

// The light's part of the sample weight, in lanes once per call.
struct SampleLight {
    Lanes nx, ny, nz, pdf, count;
    bool sizes_ok;
};

// The sample points of points [i, i + 8), from the span loop's arrays.
struct GivenPoints {
    const float *sx, *sy, *sz;
    Triple<Lanes> operator()(int i) const { return {load_lanes(sx + i), load_lanes(sy + i), load_lanes(sz + i)}; }
};

// The sample points of points [i, i + 8) drawn here, on lanes: the span
// loop's jitter (lane::jitter_of, int lanes) and point on a rect or
// triangle light (plane_coords, on_plane_axis), the same operations and
// bits, without storing the points and reloading them.
template <AreaShape S>
struct DrawnPoints {
    lane::Stratum stratum;
    const uint32_t* sequences;
    Triple<Lanes> origin, ea, eb;
    Triple<Lanes> operator()(int i) const {
        lane::UintLanes seq;
        std::memcpy(&seq, sequences + i, sizeof seq);
        const lane::UnitPair<Lanes> u = lane::jitter_of(stratum, seq);
        const lane::UnitPair<Lanes> st = lane::plane_coords<S>(u.x, u.y);
        return {lane::on_plane_axis(origin.x, st.x, ea.x, st.y, eb.x), lane::on_plane_axis(origin.y, st.x, ea.y, st.y, eb.y),
                lane::on_plane_axis(origin.z, st.x, ea.z, st.y, eb.z)};
    }
};

// add_light's body for points [i, i + 8): E·(Kd·Lambert + Ks·lobe) of the
// sample at points(i) with weight w (cosθ_light/r²/pdf/N), added to the
// sums out[i, i + 8), which are returned (the caller stores them).
// The view vectors are given (s.vx/vy/vz, view_vectors).
// Weigh: the sample's weight is computed here from the light (sample_weight_of
// on lanes, the span loop's formula) instead of read from src.weight.
template <Reflection R, bool Normalized, Weigh W, class Points>
[[gnu::always_inline]] inline Triple<Lanes> sample_eight(const ShadePoints& s, const LightSource& src,
                                                         const SampleLight& light, const Points& points, int i,
                                                         const float* out_r, const float* out_g, const float* out_b) {
    const auto in = [i](const float* a) { return load_lanes(a + i); };
    const Triple<Lanes> p{in(s.px), in(s.py), in(s.pz)}, nrm{in(s.nx), in(s.ny), in(s.nz)};
    const Triple<Lanes> y = points(i);
    Lanes weight;
    if constexpr (W == Weigh::given) weight = in(src.weight);
    else weight = lane::sample_weight_of<W == Weigh::two_sided>(p.x - y.x, p.y - y.y, p.z - y.z, light.nx, light.ny,
                                                                  light.nz, light.pdf, light.count, light.sizes_ok);
    const LightAt<Lanes> l = light_at<LightKind::sampled>(y, p, weight);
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
    return {in(out_r) + src.er * l.e * r, in(out_g) + src.eg * l.e * g, in(out_b) + src.eb * l.e * b};
}

inline void store_eight(const Triple<Lanes>& sum, int i, float* out_r, float* out_g, float* out_b) {
    store_lanes(out_r + i, sum.x);
    store_lanes(out_g + i, sum.y);
    store_lanes(out_b + i, sum.z);
}

// The groups [i, i + 8) and [i + 8, i + 16) in one basic block, both
// computed before either is stored: a group is one chain of five divides
// and square roots (the weight's, light_at's, the lobe's), about 100 cycles
// of latency, and the out-of-order window holds little more than one group.
// Side by side (and with the file compiled by g++'s first scheduler, the
// Makefile's KERNEL_SCHEDULE) the divider works on both chains at once.
// The stores come last because g++ cannot tell that they alias none of
// the second group's inputs; the sums of the two groups are disjoint.
// Each lane's operations are those of sample_eight alone: the same bits.
template <Reflection R, bool Normalized, Weigh W, class Points>
[[gnu::always_inline]] inline int add_sample_groups(const ShadePoints& s, const LightSource& src,
                                                    const SampleLight& light, const Points& points, int n,
                                                    float* out_r, float* out_g, float* out_b) {
    int i = 0;
    for (; i + 2 * lane_count <= n; i += 2 * lane_count) {
        const Triple<Lanes> a = sample_eight<R, Normalized, W>(s, src, light, points, i, out_r, out_g, out_b);
        const Triple<Lanes> b =
            sample_eight<R, Normalized, W>(s, src, light, points, i + lane_count, out_r, out_g, out_b);
        store_eight(a, i, out_r, out_g, out_b);
        store_eight(b, i + lane_count, out_r, out_g, out_b);
    }
    if (i + lane_count <= n) {
        store_eight(sample_eight<R, Normalized, W>(s, src, light, points, i, out_r, out_g, out_b), i, out_r, out_g,
                    out_b);
        i += lane_count;
    }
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
    const int i = add_sample_groups<R, Normalized, Weigh::given>(s, src, SampleLight{}, GivenPoints{src.sx, src.sy, src.sz},
                                                                 n, out_r, out_g, out_b);
    if (i < n)
        add_light<R, LightKind::sampled, true, true, Normalized, false, true, true>(
            points_from(s, i), n - i, sample_from(src, i), lights, out_r + i, out_g + i, out_b + i);
}

namespace {

// The light's part of the weight on lanes (SampleLight).
SampleLight sample_light_lanes(const PreparedLight& light, int samples) {
    return {splat<Lanes>(light.normal.x), splat<Lanes>(light.normal.y), splat<Lanes>(light.normal.z),
            splat<Lanes>(light.pdf_area), splat<Lanes>(float(samples)), lane::weight_sizes_ok(light.pdf_area, samples)};
}

// The full groups of eight, weighed here, for either sidedness; returns
// the first point left over.
template <Reflection R, bool Normalized, class Points>
[[gnu::always_inline]] inline int add_weighed_groups(const ShadePoints& s, int n, const LightSource& src, const PreparedLight& light, int samples,
                       const Points& points, float* out_r, float* out_g, float* out_b) {
    const SampleLight at = sample_light_lanes(light, samples);
    return light.two_sided
               ? add_sample_groups<R, Normalized, Weigh::two_sided>(s, src, at, points, n, out_r, out_g, out_b)
               : add_sample_groups<R, Normalized, Weigh::one_sided>(s, src, at, points, n, out_r, out_g, out_b);
}

// Points [i, n) as the span loop and add_light do them: their sample
// points are in src.sx/sy/sz; the weights (the float instantiation of the
// same formula) go to `weight`.
template <Reflection R, bool Normalized>
void add_weighed_tail(const ShadePoints& s, int i, int n, const LightSource& src, const PreparedLight& light,
                      int samples, float* weight, const LightArrays& lights, float* out_r, float* out_g,
                      float* out_b) {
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

// The full groups of eight with their points drawn here; returns the first
// point left over.
template <AreaShape S, Reflection R, bool Normalized>
int add_drawn_groups(const ShadePoints& s, int n, const LightSource& src, const PreparedLight& light,
                     const lane::Stratum& stratum, const uint32_t* sequences, float* out_r, float* out_g,
                     float* out_b) {
    const auto lanes_of = [](glm::vec3 v) {
        return Triple<Lanes>{splat<Lanes>(v.x), splat<Lanes>(v.y), splat<Lanes>(v.z)};
    };
    const DrawnPoints<S> points{stratum, sequences, lanes_of(glm::vec3(light.origin)), lanes_of(glm::vec3(light.a)),
                                lanes_of(glm::vec3(light.b))};
    return add_weighed_groups<R, Normalized>(s, n, src, light, int(stratum.count), points, out_r, out_g, out_b);
}

}  // namespace

template <Reflection R, bool Normalized>
void add_weighed_sample_lanes(const ShadePoints& points, int n, const LightSource& sample, const PreparedLight& light,
                              int samples, float* weight, const LightArrays& lights, float* out_r, float* out_g,
                              float* out_b) {
    const ShadePoints s = points;
    const LightSource src = sample;
    const int i = add_weighed_groups<R, Normalized>(s, n, src, light, samples, GivenPoints{src.sx, src.sy, src.sz},
                                                    out_r, out_g, out_b);
    if (i < n) add_weighed_tail<R, Normalized>(s, i, n, src, light, samples, weight, lights, out_r, out_g, out_b);
}

template <Reflection R, bool Normalized>
void add_drawn_sample_lanes(const ShadePoints& points, int n, const LightSource& sample, const PreparedLight& light,
                            const StrataLayout& strata, int i, const uint32_t* sequences,
                            const SampleScratch& scratch, const LightArrays& lights, float* out_r, float* out_g,
                            float* out_b) {
    const ShadePoints s = points;
    LightSource src = sample;
    src.sx = scratch.sx, src.sy = scratch.sy, src.sz = scratch.sz, src.weight = nullptr;
    const lane::Stratum stratum = lane::stratum_of(strata, i);
    if (light.shape != AreaShape::disk && lane::jitter_in_int_lanes(stratum)) {
        const int k = light.shape == AreaShape::rect
                          ? add_drawn_groups<AreaShape::rect, R, Normalized>(s, n, src, light, stratum, sequences,
                                                                             out_r, out_g, out_b)
                          : add_drawn_groups<AreaShape::triangle, R, Normalized>(s, n, src, light, stratum, sequences,
                                                                                 out_r, out_g, out_b);
        if (k == n) return;
        // The last points through the span loop and add_light.
        sample_light_span(light, strata, i, n - k, sequences + k, s.px + k, s.py + k, s.pz + k, scratch.sx + k,
                          scratch.sy + k, scratch.sz + k, nullptr);
        return add_weighed_tail<R, Normalized>(s, k, n, src, light, int(strata.count), scratch.weight, lights, out_r,
                                               out_g, out_b);
    }
    // Disks (cos/sin) and other strata: the span loop draws the points.
    sample_light_span(light, strata, i, n, sequences, s.px, s.py, s.pz, scratch.sx, scratch.sy, scratch.sz, nullptr);
    add_weighed_sample_lanes<R, Normalized>(s, n, src, light, int(strata.count), scratch.weight, lights, out_r, out_g,
                                            out_b);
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

template void add_drawn_sample_lanes<Reflection::phong, false>(const ShadePoints&, int, const LightSource&,
                                                           const PreparedLight&, const StrataLayout&, int,
                                                           const uint32_t*, const SampleScratch&, const LightArrays&, float*,
                                                           float*, float*);
template void add_drawn_sample_lanes<Reflection::phong, true>(const ShadePoints&, int, const LightSource&,
                                                           const PreparedLight&, const StrataLayout&, int,
                                                           const uint32_t*, const SampleScratch&, const LightArrays&, float*,
                                                           float*, float*);
template void add_drawn_sample_lanes<Reflection::blinn, false>(const ShadePoints&, int, const LightSource&,
                                                           const PreparedLight&, const StrataLayout&, int,
                                                           const uint32_t*, const SampleScratch&, const LightArrays&, float*,
                                                           float*, float*);
template void add_drawn_sample_lanes<Reflection::blinn, true>(const ShadePoints&, int, const LightSource&,
                                                           const PreparedLight&, const StrataLayout&, int,
                                                           const uint32_t*, const SampleScratch&, const LightArrays&, float*,
                                                           float*, float*);

}  // namespace shadelab
