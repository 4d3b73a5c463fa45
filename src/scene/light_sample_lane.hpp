// light_sample_lane.hpp — area-light sampling for one receiver point: the
// stratum's jitter, the point drawn on the light and the sample's weight.
//
// The one home of these formulas. Each is one template over the lane type
// T: the scalar API (sample_light, sample_weight, stratified_sample in
// area_light.cpp, which the reference paths, media and the tests call) is
// the double instantiation, the reference; the renderer's span loop
// (sample_light_span) is the float one, the same operations in float lanes.
// The jitter is integer and exact-product arithmetic, so both give the same
// (u1, u2) bit for bit; the point and the weight in float are within a few
// float ulps of the double reference (test AreaLightSpan.FloatLanesMatchTheDoubleReference).
// They are inline and branch-free (selects, not early returns), so the
// span loop over points, which calls them once per point, is vectorised by
// g++: the hash in 32-bit integer lanes, the geometry and the weight in
// 8 float lanes (AVX2) where the double reference had 4 double lanes with a
// double division and square root per sample. The weight is also written
// for explicit eight-float lanes (sample_weight_of, T = Lanes): the traced
// path's fused kernel (shade/sampled_light.cpp) weighs the samples there,
// with the span loop's bits (test SampledLanes.LaneWeightIsTheFloatWeight).
// Internal to src/scene (and the shade stage that samples lights).
#pragma once
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include <glm/glm.hpp>
#include <type_traits>

#include "base/lanes.hpp"
#include "scene/area_light.hpp"

namespace shadelab::lane {

// Where sample i of a StrataLayout lies: its index, its row (first cell,
// cells in the row) and its column. The same for every point that draws
// sample i; only the jitter differs.
struct Stratum {
    int64_t idx, count, start, cells, col;
};

// [0,1) from the top 24 bits of a hash: exact in a float. (h >> 8 fits an
// int32, whose conversion to double has a vector instruction.)
inline double unit_from_hash(uint32_t h) { return double(int32_t(h >> 8)) * 0x1p-24; }

// The float nearest t >= 0, nudged by one ulp so that lo <= x*den < hi still
// holds after rounding (the products are exact in double for the sizes
// stratified_sample uses; hi >= 1, so a step down starts from x > 0, and the
// step up from x >= 0 is the next float up: nextafter's answers, as bits).
inline float keep_in_stratum(double t, double lo, double hi, double den) {
    uint32_t bits = std::bit_cast<uint32_t>(float(t));
    bits -= double(std::bit_cast<float>(bits)) * den >= hi ? 1u : 0u;
    bits += double(std::bit_cast<float>(bits)) * den < lo ? 1u : 0u;
    return std::bit_cast<float>(bits);
}

// x / d; for Pow2 (d a power of two) as x * (1/d): the same bits (both only
// scale by a power of two), without a division per point in the span loop.
template <bool Pow2>
inline double divide(double x, double d) {
    if constexpr (Pow2) return x * (1.0 / d);
    return x / d;
}

inline bool power_of_two(int64_t v) { return v > 0 && (v & (v - 1)) == 0; }

// The two hashes of a stratum's jitter, hash_seed(seed, idx, 0) and
// hash_seed(seed, idx, 1): the first two blocks are common to both. From
// the span's forms (rotl(a ^ b, 13) = rotl(a, 13) ^ rotl(b, 13)):
// span_sequence(seed), the stratum's rotated key rotl(murmur3_key(idx), 13)
// (once per span), and one rotation of h shared by the last blocks, whose
// keys are murmur3_key(0) = 0 and murmur3_key(1). Exact integer identities:
// test AreaLightHash.SpanFormIsHashSeed.
struct JitterHashes {
    uint32_t x, y;
};
constexpr uint32_t rotated_key(uint32_t k) { return std::rotl(murmur3_key(k), 13); }
inline JitterHashes jitter_hashes_of_span(uint32_t span_sequence, uint32_t rotated_idx_key) {
    const uint32_t r = std::rotl(murmur3_step(span_sequence ^ rotated_idx_key), 13);
    static_assert(murmur3_key(0u) == 0u);
    return {murmur3_final(murmur3_step(r)), murmur3_final(murmur3_step(r ^ rotated_key(1u)))};
}
inline JitterHashes jitter_hashes(uint32_t sequence, int64_t idx) {
    return jitter_hashes_of_span(std::rotl(sequence, 13), rotated_key(uint32_t(idx)));
}

// The jittered point of stratum s for its hashes (jitter_hashes), in [0,1)².
// Pow2: s.cells and s.count are powers of two (n = 4, 8, 16, 64 ...).
template <bool Pow2 = false>
inline glm::vec2 jittered(const Stratum& s, JitterHashes hash) {
    const double jx = unit_from_hash(hash.x);
    const double jy = unit_from_hash(hash.y);
    const double x = divide<Pow2>(double(s.col) + jx, double(s.cells));
    const double y = divide<Pow2>(double(s.start) + jy * double(s.cells), double(s.count));
    return {keep_in_stratum(x, double(s.col), double(s.col + 1), double(s.cells)),
            keep_in_stratum(y, double(s.start), double(s.start + s.cells), double(s.count))};
}

// jittered<true>'s bits in 32-bit integer and float lanes (8 points per
// AVX2 vector where the double form has 4), when both s.cells and s.count
// are powers of two up to 128 (jitter_in_int_lanes): x·cells·2²⁴ =
// col·2²⁴ + m and y·count·2²⁴ = start·2²⁴ + m·cells are integers below 2³¹,
// so their one int→float conversion rounds exactly as float(double) does in
// keep_in_stratum, the power-of-two scales are exact in float, and the
// stratum tests become one compare each (below). Test AreaLightSpan.LanesAreTheFloatFormulaBitForBit.
inline bool jitter_in_int_lanes(const Stratum& s) {
    return power_of_two(s.cells) && power_of_two(s.count) && s.count <= 128;
}

// jittered_in_int_lanes before its power-of-two scales (int_lane_scales):
// x = vx'·scale.x with vx' = vx stepped down by one ulp or not, the same
// bits as x = vx·scale stepped down (a power-of-two scale of a normal float,
// or of 0 which is never stepped down). A caller may fold the scales into
// what multiplies x (sample_aligned_rect_span).
inline glm::vec2 int_lane_scales(const Stratum& s) {
    return {0x1p-24f / float(int32_t(s.cells)), 0x1p-24f / float(int32_t(s.count))};
}
inline glm::vec2 unscaled_in_int_lanes(const Stratum& s, JitterHashes hash) {
    const auto col = int32_t(s.col), start = int32_t(s.start), cells = int32_t(s.cells);
    const auto mx = int32_t(hash.x >> 8);
    const auto my = int32_t(hash.y >> 8);
    const float vx = float(col * (1 << 24) + mx), vy = float(start * (1 << 24) + my * cells);
    // keep_in_stratum's tests, in float and unscaled: x·cells = vx·2⁻²⁴ exactly (a
    // power-of-two scale of a normal float), so x·cells >= hi is
    // vx >= hi·2²⁴. The test x·cells < lo is never true: lo·2²⁴ is a float
    // <= the integer vx rounds from, and rounding is monotonic (nor after
    // the step down, from vx >= hi·2²⁴ >= (lo + 1)·2²⁴).
    const uint32_t down_x = vx >= float(col + 1) * 0x1p24f ? 1u : 0u;
    const uint32_t down_y = vy >= float(start + cells) * 0x1p24f ? 1u : 0u;
    return {std::bit_cast<float>(std::bit_cast<uint32_t>(vx) - down_x),
            std::bit_cast<float>(std::bit_cast<uint32_t>(vy) - down_y)};
}
inline glm::vec2 jittered_in_int_lanes(const Stratum& s, JitterHashes hash) {
    return unscaled_in_int_lanes(s, hash) * int_lane_scales(s);
}

// Concentric map of [0,1)² onto the unit disk (Shirley & Chiu 1997, "A low
// distortion map between disk and square"): area-preserving, so uniform in
// the square is uniform on the disk, and strata stay compact.
inline glm::dvec2 concentric_disk(double u1, double u2) {
    constexpr double pi = std::numbers::pi;
    const double a = 2 * u1 - 1, b = 2 * u2 - 1;
    if (a == 0 && b == 0) return {0, 0};
    double r, phi;
    if (std::abs(a) > std::abs(b)) {
        r = a;
        phi = pi / 4 * (b / a);
    } else {
        r = b;
        phi = pi / 2 - pi / 4 * (a / b);
    }
    return {r * std::cos(phi), r * std::sin(phi)};
}

// a·b as fma(a.z, b.z, fma(a.y, b.y, a.x·b.x)): the contraction g++ picks
// for glm::dot in straight-line code, written out so that the scalar, the
// vectorised and the SLP-vectorised (disk) instantiations all round alike.
template <class T>
inline T fma_dot(glm::vec<3, T> a, glm::vec<3, T> b) {
    return std::fma(a.z, b.z, std::fma(a.y, b.y, a.x * b.x));
}

// origin + s·ea + t·eb, rounded as fma(t, eb, fma(s, ea, origin)), per axis.
template <class T>
inline glm::vec<3, T> on_plane(glm::vec<3, T> origin, T s, glm::vec<3, T> ea, T t, glm::vec<3, T> eb) {
    glm::vec<3, T> y;
    for (int c = 0; c < 3; ++c) y[c] = std::fma(t, eb[c], std::fma(s, ea[c], origin[c]));
    return y;
}

// The point at (u1, u2) of a non-degenerate light of shape S (origin, ea, eb:
// PreparedLight's origin, a, b, in the lane type T), uniform by area: rect
// bilinear; disk through the concentric map; triangle through the sqrt
// parametrisation, barycentrics (1-√u1, √u1(1-u2), √u1·u2).
template <AreaShape S, class T>
inline glm::vec3 point_on_light(glm::vec<3, T> origin, glm::vec<3, T> ea, glm::vec<3, T> eb, float u1, float u2) {
    const T a = u1, b = u2;
    if constexpr (S == AreaShape::disk) {
        const glm::dvec2 d = concentric_disk(a, b);
        return glm::vec3(on_plane(origin, T(d.x), ea, T(d.y), eb));
    } else if constexpr (S == AreaShape::rect) {
        return glm::vec3(on_plane(origin, a, ea, b, eb));
    } else {
        const T su = std::sqrt(a);
        return glm::vec3(on_plane(origin, su * (1 - b), ea, su * b, eb));
    }
}

// The few operations sample_weight needs, for each number type it runs in:
// double (the reference), float (the span loop, which g++ vectorises) and
// Lanes, eight floats (the traced path's fused kernel, sampled_light.cpp).
// For the scalar types they are std's; on Lanes the instructions with the
// same results (lanes.hpp: vmaxps/vminps with swapped operands are std::max
// and std::min, NaN and signed zeros included; one vfmadd is std::fma; the
// sign bit cleared is std::abs). A comparison gives a bool or a lane mask.
template <class T>
inline T fma_of(T a, T b, T c) { return std::fma(a, b, c); }
inline Lanes fma_of(Lanes a, Lanes b, Lanes c) { return _mm256_fmadd_ps(a, b, c); }
template <class T>
inline T sqrt_t(T x) { return std::sqrt(x); }
inline Lanes sqrt_t(Lanes x) { return sqrt_of(x); }
template <class T>
inline T min_t(T a, T b) { return std::min(a, b); }
inline Lanes min_t(Lanes a, Lanes b) { return min_of(a, b); }
template <class T>
inline T max_t(T a, T b) { return std::max(a, b); }
inline Lanes max_t(Lanes a, Lanes b) { return max_of(a, b); }
template <class T>
inline T abs_t(T x) { return std::abs(x); }
inline Lanes abs_t(Lanes x) { return float_of_bits(bits_of(x) & 0x7fffffff); }
template <class T>
inline T splat_t(double x) { return T(x); }
template <>
inline Lanes splat_t<Lanes>(double x) { return splat<Lanes>(float(x)); }
// valid ? float(x) : 0
inline float float_if(bool valid, double x) { return valid ? float(x) : 0.0f; }
inline float float_if(bool valid, float x) { return valid ? x : 0.0f; }
inline Lanes float_if(IntLanes valid, Lanes x) { return keep_if(valid, x); }

// The weight of one of n samples drawn with density pdf_area, the light's
// unit normal (nx, ny, nz), for d = p - y (p the receiver point, y the
// sample; area_light.hpp, sample_weight):
//   G = cosθ_light / r² / pdf_area / n, capped at 2π,
// r = |d|, cosθ_light = min(1, n_l·d/r) (|·| when two_sided).
// 0 for r = 0, r² not finite in T, cosθ_light <= 0, and where `sizes_ok`
// (n >= 1, 0 < pdf_area <= FLT_MAX: weight_sizes_ok) fails.
// In float lanes a sample more than about 7·10¹² away (where r·r² overflows)
// also weighs 0: it stands for less than 1/(r²·pdf·n) of the hemisphere.
// TwoSided is a template parameter: a select on a loop-invariant bool does
// not vectorise. T: double, float or Lanes (one formula for all three).
inline bool weight_sizes_ok(float pdf_area, int n) { return (n >= 1) & (pdf_area > 0) & (pdf_area <= FLT_MAX); }

template <bool TwoSided, class T>
inline auto sample_weight_of(T dx, T dy, T dz, T nx, T ny, T nz, T pdf_area, T n, bool sizes_ok) {
    const T two_pi = splat_t<T>(2 * std::numbers::pi);
    const T zero = splat_t<T>(0.0);
    // fma_dot's rounding: fma(z, z', fma(y, y', x·x')).
    const T r2 = fma_of(dz, dz, fma_of(dy, dy, dx * dx));
    const T r = sqrt_t(r2);
    // r·cosθ_light = n_l·d, kept as one division below.
    const T c = fma_of(nz, dz, fma_of(ny, dy, nx * dx));
    const T r_cos_l = min_t(r, TwoSided ? abs_t(c) : max_t(zero, c));
    // Area-to-solid-angle conversion (inverse-square law): dω = cosθ_light dA / r²,
    // dA = 1/(pdf·n) per sample; capped at the hemisphere's 2π.
    const T g = r_cos_l / (r * r2 * pdf_area * n);
    // & rather than &&: one select, no branches (g++ does not if-convert
    // the short-circuit form of the float instantiation).
    const T finite_max = splat_t<T>(double(std::numeric_limits<std::conditional_t<std::is_same_v<T, double>, double, float>>::max()));
    const auto valid = (r2 > zero) & (r2 <= finite_max) & (r_cos_l > zero);
    if constexpr (std::is_same_v<T, Lanes>) return float_if(valid & (sizes_ok ? -1 : 0), min_t(g, two_pi));
    else return float_if(sizes_ok & valid, min_t(g, two_pi));
}

// The same for the sample at y and the receiver at p, in the number type T
// (double: the reference; float: the span loop).
template <bool TwoSided, class T>
inline float sample_weight(float pdf_area, int n, glm::vec3 normal, glm::vec3 y, glm::vec3 p) {
    using V = glm::vec<3, T>;
    const V d = V(p) - V(y);
    return sample_weight_of<TwoSided, T>(d.x, d.y, d.z, T(normal.x), T(normal.y), T(normal.z), T(pdf_area), T(n),
                                         weight_sizes_ok(pdf_area, n));
}

}  // namespace shadelab::lane
