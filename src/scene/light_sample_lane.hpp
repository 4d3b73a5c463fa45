// light_sample_lane.hpp — area-light sampling for one receiver point: the
// stratum's jitter, the point drawn on the light and the sample's weight.
//
// The one home of these formulas. The scalar API (sample_light,
// sample_weight, stratified_sample in area_light.cpp, which the reference
// renderer and the tests call) and the renderer's span loop
// (sample_light_span) both call these functions, so both compute the same
// bits. They are inline and branch-free (selects, not early returns), so the
// span loop over points, which calls them once per point, is vectorised by
// g++: the hash in 32-bit integer lanes, the geometry in double lanes (the
// double arithmetic keeps huge and tiny scenes in range; area_light.cpp).
// Internal to src/scene (and the shade stage that samples lights).
#pragma once
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <numbers>

#include <glm/glm.hpp>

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

// The jittered point of stratum s for the sequence `seed`, in [0,1)².
// Pow2: s.cells and s.count are powers of two (n = 4, 8, 16, 64 ...).
template <bool Pow2 = false>
inline glm::vec2 jittered(const Stratum& s, uint32_t seed) {
    const double jx = unit_from_hash(hash_seed(seed, uint32_t(s.idx), 0u));
    const double jy = unit_from_hash(hash_seed(seed, uint32_t(s.idx), 1u));
    const double x = divide<Pow2>(double(s.col) + jx, double(s.cells));
    const double y = divide<Pow2>(double(s.start) + jy * double(s.cells), double(s.count));
    return {keep_in_stratum(x, double(s.col), double(s.col + 1), double(s.cells)),
            keep_in_stratum(y, double(s.start), double(s.start + s.cells), double(s.count))};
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

// The point at (u1, u2) of a non-degenerate light of shape S (origin, ea, eb:
// PreparedLight's origin, a, b), uniform by area: rect bilinear; disk through the concentric map; triangle
// through the sqrt parametrisation, barycentrics (1-√u1, √u1(1-u2), √u1·u2).
template <AreaShape S>
inline glm::vec3 point_on_light(glm::dvec3 origin, glm::dvec3 ea, glm::dvec3 eb, float u1, float u2) {
    const double a = u1, b = u2;
    glm::dvec3 y;
    if constexpr (S == AreaShape::disk) {
        const glm::dvec2 d = concentric_disk(a, b);
        y = origin + d.x * ea + d.y * eb;
    } else if constexpr (S == AreaShape::rect) {
        y = origin + a * ea + b * eb;
    } else {
        const double su = std::sqrt(a);
        y = origin + su * (1 - b) * ea + su * b * eb;
    }
    return glm::vec3(y);
}

// The weight of one of n samples drawn with density pdf_area, the light's
// unit normal `normal`, at receiver point p (area_light.hpp, sample_weight):
//   G = cosθ_light / r² / pdf_area / n, capped at 2π,
// r = |p - y|, cosθ_light = min(1, n_l·(p - y)/r) (|·| when two_sided).
// 0 for r = 0, r not finite, cosθ_light <= 0, n < 1 or pdf_area <= 0.
// TwoSided is a template parameter: a select on a loop-invariant bool does
// not vectorise.
template <bool TwoSided>
inline float sample_weight(float pdf_area, int n, glm::vec3 normal, glm::vec3 y, glm::vec3 p) {
    constexpr double two_pi = 2 * std::numbers::pi;
    const glm::dvec3 d = glm::dvec3(p) - glm::dvec3(y);
    const double r2 = glm::dot(d, d);
    const double r = std::sqrt(r2);
    // r·cosθ_light = n_l·d, kept as one division below.
    const double c = glm::dot(glm::dvec3(normal), d);
    const double r_cos_l = std::min(r, TwoSided ? std::abs(c) : std::max(0.0, c));
    // Area-to-solid-angle conversion (inverse-square law): dω = cosθ_light dA / r²,
    // dA = 1/(pdf·n) per sample; capped at the hemisphere's 2π.
    const double g = r_cos_l / (r * r2 * double(pdf_area) * double(n));
    const bool valid = n >= 1 && pdf_area > 0 && pdf_area <= FLT_MAX && r2 > 0 && r2 <= DBL_MAX && r_cos_l > 0;
    return valid ? float(std::min(g, two_pi)) : 0.0f;
}

}  // namespace shadelab::lane
