// shadowed_lanes.cpp — the shadowed lights on lanes (shadowed_lanes.hpp).
#include "shade/shadowed_lanes.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include "shade/sampled_light.hpp"

namespace shadelab {

namespace {

// Shadowed light l in every lane.
inline LaneLight shadowed_light(const LightArrays& sh, int l) {
    const LightSource src = shadowed_source(sh, l);
    return lane_light(src.lx, src.ly, src.lz, src.er, src.eg, src.eb);
}

// ---- a light dark on all eight points of a group: skipped where exact ----
// There each lane adds E·(falloff·0)·r: ±0 where r (Kd·Lambert + Ks·lobe)
// is finite, and sum + ±0 is sum, bit for bit, unless the sum is −0 (−0 +
// +0 is +0) or NaN. Where an input is NaN or huge, r can be NaN or ∞, and
// NaN·0 = ∞·0 = NaN is what add_light adds (tests/bench/HISTORY.md, the kernel10/kernel11
// entries): so a light is skipped only where the inputs keep every step of
// r finite. With |p|, |eye| and a point light's position within 1e18, r²
// and |V|² stay below 1.2e37, so |L|, |V| <= 1 (also where r² <=
// tiny_length2); a directional light's direction is a unit vector (within
// 2). With |N| within 1e18, N·L and N·V stay within 6e18 and Phong's
// 2(N·L)(N·V) within 4e37; N·H/|H| within 3e18 (where |H|² <= tiny_length2
// too, before its mask); spec_pow's x is then finite, and 0 <= Ns <= 1e18
// keeps y = Ns·log2(x) finite (the lobe in [0, 1]); Kd, Ks within 1e18 keep
// r below 1.2e37. The light's E is within 1e30 (render.cpp caps it at
// max_light). Each bound is a test that NaN fails.

// The largest |x| of the values as bits, as unsigned integers: NaN's are
// above every finite value's and ∞'s, so one compare with a bound's bits
// tests them all (a float compare of a maximum would let NaN through).
inline __m256i magnitude_bits(Lanes x) {
    return std::bit_cast<__m256i>(bits_of(x) & 0x7fffffff);
}
inline __m256i largest(__m256i a, Lanes x) { return _mm256_max_epu32(a, magnitude_bits(x)); }
inline __m256i largest(__m256i a, const Triple<Lanes>& v) { return largest(largest(largest(a, v.x), v.y), v.z); }
inline bool all_at_most(__m256i bits, float bound) {
    const __m256i b = _mm256_set1_epi32(std::bit_cast<int32_t>(bound));
    return _mm256_testc_si256(_mm256_cmpeq_epi32(_mm256_min_epu32(bits, b), bits), _mm256_set1_epi32(-1)) != 0;
}

// The weights +0 on all eight points: the light is dark there.
inline bool dark(Lanes w) {
    const __m256i b = std::bit_cast<__m256i>(w);
    return _mm256_testz_si256(b, b) != 0;
}

// The group's inputs within the bounds above: every |x| <= 1e18, and Ns
// also not negative (its bits, not |Ns|'s: −0 and every Ns < 0 fail).
inline bool inputs_in_bounds(const LanePoints& pt) {
    __m256i m = std::bit_cast<__m256i>(pt.ns);
    for (const Triple<Lanes>* v : {&pt.p, &pt.eye, &pt.n, &pt.kd, &pt.ks}) m = largest(m, *v);
    return all_at_most(m, 1e18f);
}

// The sums +0 or finite and positive (their bits: −0 and every negative sum
// fail): adding ±0 leaves each as it is.
inline bool zero_leaves_sums_unchanged(const Triple<Lanes>& sum) {
    const __m256i m = _mm256_max_epu32(_mm256_max_epu32(std::bit_cast<__m256i>(sum.x), std::bit_cast<__m256i>(sum.y)),
                                       std::bit_cast<__m256i>(sum.z));
    return all_at_most(m, 3.4028235e38f);
}

// The lights of `sh` that may be skipped where dark (light l: bit l; only
// the first 64): their position or direction and E within the bounds.
inline uint64_t skippable_lights(const LightArrays& sh) {
    uint64_t bits = 0;
    const auto in = [](float x, float bound) { return std::abs(x) <= bound; };
    for (int l = 0; l < std::min(sh.point_count + sh.directional_count, 64); ++l) {
        const LightSource src = shadowed_source(sh, l);
        const float bound = l < sh.point_count ? 1e18f : 2.0f;
        const bool ok = in(src.lx, bound) && in(src.ly, bound) && in(src.lz, bound) && in(src.er, 1e30f) &&
                        in(src.eg, 1e30f) && in(src.eb, 1e30f);
        bits |= uint64_t{ok} << l;
    }
    return bits;
}

// Points [i, i + 8): every shadowed light added to the sums out, which
// are loaded once and stored once. A light dark on all eight is skipped
// where that is exact (above); the inputs' bounds are tested once, at the
// group's first dark light.
template <Reflection R, bool Normalized>
[[gnu::always_inline]] inline void shadowed_eight(const ShadePoints& s, int n, const LightArrays& sh,
                                                  const float* weights, uint64_t skippable, int i, float* out_r,
                                                  float* out_g, float* out_b) {
    const auto in = [i](const float* a) { return load_lanes(a + i); };
    const LanePoints pt{{in(s.px), in(s.py), in(s.pz)}, {in(s.nx), in(s.ny), in(s.nz)},
                        {in(s.kd_r), in(s.kd_g), in(s.kd_b)}, {in(s.ks_r), in(s.ks_g), in(s.ks_b)},
                        {in(s.ex), in(s.ey), in(s.ez)}, in(s.ns)};
    Triple<Lanes> sum{in(out_r), in(out_g), in(out_b)};
    const int lights = sh.point_count + sh.directional_count;
    const auto weight = [&](int l) { return in(weights + static_cast<size_t>(l) * static_cast<size_t>(n)); };
    uint64_t skip = 0;  // the lights dark on all eight points, where skipping them is exact
    for (int l = 0; l < std::min(lights, 64); ++l) skip |= uint64_t{dark(weight(l))} << l;
    skip &= skippable;
    if (skip != 0 && !inputs_in_bounds(pt)) skip = 0;
    for (int l = 0; l < lights; ++l) {
        const Lanes w = weight(l);
        const bool dark_and_skippable = l < 64 && (skip >> l & 1) != 0;  // lights past the 64th are never skipped
        if (dark_and_skippable && zero_leaves_sums_unchanged(sum)) continue;
        if (l < sh.point_count)
            add_light_lanes<R, LightKind::weighted_point, true, true, Normalized>(pt, shadowed_light(sh, l), sum, w);
        else
            add_light_lanes<R, LightKind::weighted_directional, true, true, Normalized>(pt, shadowed_light(sh, l), sum,
                                                                                        w);
    }
    store_lanes(out_r + i, sum.x);
    store_lanes(out_g + i, sum.y);
    store_lanes(out_b + i, sum.z);
}

// The last points [i, n) as the passes do them: add_light per light.
template <Reflection R, bool Normalized>
void shadowed_tail(const ShadePoints& s, int n, const LightArrays& sh, const float* weights, int i,
                   const LightArrays& lights, float* out_r, float* out_g, float* out_b) {
    const ShadePoints t = points_from(s, i);
    for (int l = 0; l < sh.point_count + sh.directional_count; ++l)
        add_shadowed_pass<R, Normalized, false>(t, n - i, sh, l, weights + static_cast<size_t>(l) * static_cast<size_t>(n) + i,
                                                lights, out_r + i, out_g + i, out_b + i);
}

}  // namespace

template <Reflection R, bool Normalized>
void add_shadowed_lanes(const ShadePoints& points, int n, const LightArrays& shadowed, const float* weights,
                        const LightArrays& lights, float* out_r, float* out_g, float* out_b) {
    // Local copies: the stores into out could otherwise alias the structs'
    // pointers, and g++ would reload them for every group.
    const ShadePoints s = points;
    const LightArrays sh = shadowed;
    const uint64_t skippable = skippable_lights(sh);
    int i = 0;
    for (; i + lane_count <= n; i += lane_count)
        shadowed_eight<R, Normalized>(s, n, sh, weights, skippable, i, out_r, out_g, out_b);
    if (i < n) shadowed_tail<R, Normalized>(s, n, sh, weights, i, lights, out_r, out_g, out_b);
}

template void add_shadowed_lanes<Reflection::phong, false>(const ShadePoints&, int, const LightArrays&, const float*,
                                                           const LightArrays&, float*, float*, float*);
template void add_shadowed_lanes<Reflection::phong, true>(const ShadePoints&, int, const LightArrays&, const float*,
                                                          const LightArrays&, float*, float*, float*);
template void add_shadowed_lanes<Reflection::blinn, false>(const ShadePoints&, int, const LightArrays&, const float*,
                                                           const LightArrays&, float*, float*, float*);
template void add_shadowed_lanes<Reflection::blinn, true>(const ShadePoints&, int, const LightArrays&, const float*,
                                                          const LightArrays&, float*, float*, float*);

}  // namespace shadelab
