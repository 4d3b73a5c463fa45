// ray_offset.hpp — the secondary-ray origin offset for one point (Wächter &
// Binder 2019, "A Fast and Robust Method for Avoiding Self-Intersection",
// Ray Tracing Gems ch. 6), the one home of the formula: offset_ray_origin
// (bvh.cpp, the scalar API) calls it, and so does offset_ray_origins (a SoA
// span, the traced lighting's block of points) in a build without AVX2; its
// AVX2 loop (ray_offset.cpp) is the same operations lane by lane, tested bit
// for bit against offset. It is inline and written with selects (no early
// return); g++ 12 still keeps the span loop scalar (it cannot mix the float
// and double lane masks), but inlined, without a call per point.
// Internal to src/trace (and the shade stage that starts rays).
#pragma once
#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>

#include <glm/glm.hpp>

namespace shadelab::ray_offset {

// Below this |coordinate| the ULPs are finer than the absolute rounding
// error of a hit point (which scales with the scene, not with the point), so
// an absolute offset is used there.
inline constexpr float origin_band = 1.0f / 32.0f;
inline constexpr float float_scale = 1.0f / 65536.0f;  // absolute offset near 0, per unit normal
inline constexpr float int_scale = 256.0f;             // ULPs per unit normal elsewhere

// x moved `ulps` representable floats away from zero (towards it if
// negative), clamped to the largest finite float. For finite x and
// |ulps| <= 256 the magnitude's bits plus ulps stay within an int32.
inline float step_ulps(float x, int32_t ulps) {
    const uint32_t bits = std::bit_cast<uint32_t>(x);
    const uint32_t sign = bits & 0x80000000u;
    const int32_t magnitude = static_cast<int32_t>(bits & 0x7fffffffu) + ulps;
    const auto clamped = static_cast<uint32_t>(std::clamp<int32_t>(magnitude, 0, 0x7f7fffff));
    return std::bit_cast<float>(sign | clamped);
}

inline bool finite(float x) { return std::abs(x) <= FLT_MAX; }
inline bool finite(double x) { return std::abs(x) <= DBL_MAX; }

// The unit normal an offset moves along: g made unit in double, divided by
// its largest |component| first (vector_math.hpp's unit_vector, written with
// selects). ok is false (the offset then leaves p as it is) when g is zero or
// not finite, or p is not finite. The checks are in float (a float is finite
// or zero exactly when its double is), so every select has float-wide lanes.
// A failing lane goes on with +Z, so no NaN reaches the float -> int
// conversion in along(). unit(-g) is exactly -unit(g) (every step is
// sign-symmetric), which is what offset_pair relies on.
inline glm::vec3 unit_normal(glm::vec3 p, glm::vec3 g, bool& ok) {
    const float largest = std::max(std::max(std::abs(g.x), std::abs(g.y)), std::abs(g.z));
    const bool unit_ok = finite(g.x) && finite(g.y) && finite(g.z) && largest > 0.0f;
    ok = unit_ok && finite(p.x) && finite(p.y) && finite(p.z);
    const glm::vec3 gs = unit_ok ? g : glm::vec3(0.0f, 0.0f, 1.0f);
    const glm::dvec3 v(gs);
    // The largest |component|, taken in float: the same number as in double.
    const double m = std::max(std::max(std::abs(gs.x), std::abs(gs.y)), std::abs(gs.z));
    const glm::dvec3 w = v / m;
    return glm::vec3(w / std::sqrt(glm::dot(w, w)));
}

// p moved along the unit normal n (p itself when !ok).
inline glm::vec3 along(glm::vec3 p, glm::vec3 n, bool ok) {
    glm::vec3 out;
    for (int i = 0; i < 3; ++i) {
        // Truncation toward zero, as in the paper: a component below 1/256
        // gets no integer offset (the others carry the step). |n[i]| <= 1.
        const auto ulps = static_cast<int32_t>(int_scale * n[i]);
        // Away from zero when the normal points the way p's sign does.
        const float far = step_ulps(p[i], p[i] < 0.0f ? -ulps : ulps);
        const float near = p[i] + float_scale * n[i];
        out[i] = std::abs(p[i]) < origin_band ? near : far;
    }
    return ok ? out : p;
}

// p moved off the surface to the side geometric normal g points to (see
// offset_ray_origin in bvh.hpp).
inline glm::vec3 offset(glm::vec3 p, glm::vec3 g) {
    bool ok;
    const glm::vec3 n = unit_normal(p, g, ok);
    return along(p, n, ok);
}

// offset(p, g) and offset(p, -g) with one normalisation.
inline void offset_pair(glm::vec3 p, glm::vec3 g, glm::vec3& with_g, glm::vec3& against_g) {
    bool ok;
    const glm::vec3 n = unit_normal(p, g, ok);
    with_g = along(p, n, ok);
    against_g = along(p, -n, ok);
}

}  // namespace shadelab::ray_offset
