// tangent_frame.hpp — the tangent space of a UV-mapped mesh: per triangle
// the derivatives of position along u and v, per vertex a tangent frame
// (tangent and handedness) for normal and bump maps. The one home of the
// dP/du rule: vertex_tangents (geometry.hpp, for anisotropic highlights)
// is the xyz of these frames.
#pragma once
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/mesh.hpp"

namespace shadelab {

// dP/du and dP/dv of the triangle p0 p1 p2 with texture coordinates uv0
// uv1 uv2 (the linear map from UV to the triangle's plane). `usable` is
// false where the UV triangle has (nearly) zero area or anything is not
// finite; both vectors are zero then.
struct UvDerivatives {
    glm::dvec3 dpdu{0.0}, dpdv{0.0};
    bool usable = false;
};
UvDerivatives uv_derivatives(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec2& uv0,
                             const glm::dvec2& uv1, const glm::dvec2& uv2);

// Per vertex: xyz the unit tangent along increasing u (area-weighted
// dP/du of the vertex's triangles, made orthogonal to the vertex normal),
// w = +1 or -1 so that the bitangent B = w * cross(N, T) points along
// increasing v (mirrored UVs give -1). A vertex without a usable UV
// mapping gets fallback_tangent(n) (geometry.hpp) and w = +1. Never NaN.
std::vector<glm::vec4> vertex_tangent_frames(const Mesh& mesh);

}  // namespace shadelab
