// normal_map.hpp — the shading normal perturbed by a texture: a
// tangent-space normal map or a bump (height) map. Inline: called per
// shaded pixel.
#pragma once
#include <cmath>

#include <glm/glm.hpp>

#include "shadelab/vector_math.hpp"

namespace shadelab {

// A tangent-space normal map (Peercy, Airey, Cabral 1997), OpenGL
// convention (+Y, green, points along increasing v): m = 2 * texel - 1,
// n' = normalize(m.x T + m.y B + m.z N). `n` is the unit shading normal,
// `frame` the interpolated tangent frame (xyz tangent, w handedness, as
// vertex_tangent_frames makes them); T is made orthogonal to n again
// (interpolation tilts it) and B = w * cross(n, T). Returns n where the
// frame or the result has no direction (or is not finite).
inline glm::vec3 normal_from_map(glm::vec3 n, glm::vec4 frame, glm::vec3 texel) {
    const glm::vec3 m = 2.0f * texel - 1.0f;
    const glm::vec3 t0(frame);
    glm::vec3 t, out;
    if (!unit_vector(t0 - n * glm::dot(n, t0), t)) return n;
    const glm::vec3 b = (frame.w < 0.0f ? -1.0f : 1.0f) * glm::cross(n, t);
    return unit_vector(m.x * t + m.y * b + m.z * n, out) ? out : n;
}

// A bump map (Blinn 1978, "Simulation of Wrinkled Surfaces"): the surface
// moved by h along its unit normal has P'_u x P'_v = P_u x P_v +
// h_u (N x P_v) - h_v (N x P_u) (the h N_u terms dropped, h being small).
// With the unit shading normal n for N and divided by |P_u x P_v|:
// n' = normalize(n + s (h_u (n x P_v) - h_v (n x P_u)) / |P_u x P_v|),
// where s = -1 when P_u x P_v faces away from n (mirrored UVs), so a
// height rising along +u always tilts n' towards -u. `dpdu`, `dpdv` are
// the triangle's UV derivatives, `dh_duv` the height's gradient
// (height_gradient). Returns n where the UV frame is degenerate.
inline glm::vec3 normal_from_bump(glm::vec3 n, glm::vec3 dpdu, glm::vec3 dpdv, glm::vec2 dh_duv) {
    const glm::vec3 g = glm::cross(dpdu, dpdv);
    const float area = std::sqrt(glm::dot(g, g));
    if (!(area > 0.0f) || !std::isfinite(area)) return n;
    const float s = (glm::dot(g, n) < 0.0f ? -1.0f : 1.0f) / area;
    const glm::vec3 d = dh_duv.x * glm::cross(n, dpdv) - dh_duv.y * glm::cross(n, dpdu);
    glm::vec3 out;
    return unit_vector(n + s * d, out) ? out : n;
}

}  // namespace shadelab
