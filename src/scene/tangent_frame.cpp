// tangent_frame.cpp — per-triangle UV derivatives and per-vertex tangent
// frames (Lengyel 2001, "Computing Tangent Space Basis Vectors for an
// Arbitrary Mesh").
#include "scene/tangent_frame.hpp"

#include <cmath>

#include "shadelab/geometry.hpp"

namespace shadelab {

namespace {

bool finite3(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

UvDerivatives uv_derivatives(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec2& uv0,
                             const glm::dvec2& uv1, const glm::dvec2& uv2) {
    const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
    const glm::dvec2 d1 = uv1 - uv0, d2 = uv2 - uv0;
    // Solve e1 = d1.u dP/du + d1.v dP/dv, e2 likewise (Lengyel 2001).
    const double det = d1.x * d2.y - d2.x * d1.y;
    if (!(std::fabs(det) > 1e-20)) return {};  // no usable UV mapping on this triangle
    UvDerivatives d;
    d.dpdu = (d2.y * e1 - d1.y * e2) / det;
    d.dpdv = (d1.x * e2 - d2.x * e1) / det;
    if (!finite3(d.dpdu) || !finite3(d.dpdv)) return {};
    d.usable = true;
    return d;
}

std::vector<glm::vec4> vertex_tangent_frames(const Mesh& mesh) {
    const size_t nv = mesh.positions.size();
    std::vector<glm::dvec3> tsum(nv, glm::dvec3(0.0)), bsum(nv, glm::dvec3(0.0));
    if (mesh.texcoords.size() == nv) {
        for (const glm::uvec3& t : mesh.triangles) {
            const glm::dvec3 p0(mesh.positions[t.x]), p1(mesh.positions[t.y]), p2(mesh.positions[t.z]);
            const UvDerivatives d = uv_derivatives(p0, p1, p2, mesh.texcoords[t.x], mesh.texcoords[t.y],
                                                   mesh.texcoords[t.z]);
            if (!d.usable) continue;
            // Each triangle adds the directions of dP/du and dP/dv weighted
            // by its area in space, whatever the scale of its UVs.
            const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
            const double area = 0.5 * glm::length(glm::cross(e1, e2));
            const double len = glm::length(d.dpdu), len_v = glm::length(d.dpdv);
            if (!(len > 0.0) || !std::isfinite(len) || !std::isfinite(area)) continue;
            const double wv = len_v > 0.0 ? area / len_v : 0.0;  // dP/dv is finite (usable)
            for (int k = 0; k < 3; ++k) {
                tsum[t[k]] += d.dpdu * (area / len);
                bsum[t[k]] += d.dpdv * wv;
            }
        }
    }
    std::vector<glm::vec4> out(nv);
    for (size_t v = 0; v < nv; ++v) {
        const glm::dvec3 n(mesh.normals[v]);
        // Gram-Schmidt: the tangent must lie in the shading plane.
        const glm::dvec3 t = tsum[v] - n * glm::dot(n, tsum[v]);
        const double len = glm::length(t);
        if (!(len > 1e-12) || !std::isfinite(len)) {
            out[v] = glm::vec4(fallback_tangent(mesh.normals[v]), 1.0f);
            continue;
        }
        // Handedness: is the v direction on the side of cross(N, T)?
        const double side = glm::dot(glm::cross(n, t), bsum[v]);
        out[v] = glm::vec4(glm::vec3(t / len), side < 0.0 ? -1.0f : 1.0f);
    }
    return out;
}

std::vector<glm::vec3> vertex_tangents(const Mesh& mesh) {
    const std::vector<glm::vec4> frames = vertex_tangent_frames(mesh);
    std::vector<glm::vec3> out(frames.size());
    for (size_t v = 0; v < frames.size(); ++v) out[v] = glm::vec3(frames[v]);
    return out;
}

}  // namespace shadelab
