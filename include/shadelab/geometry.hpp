// geometry.hpp — polygon triangulation, vertex normals and generated models.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/mesh.hpp"

namespace shadelab {

// Triangulates one planar (or nearly planar) simple polygon given by its
// corner positions in order. Works in the polygon's own plane (Newell
// normal): a fan where the polygon is convex, ear clipping where it is not.
// Returns triangles as index triples into `corners`, wound like the input.
// Corners that coincide or are collinear never produce NaN; a polygon of
// zero area yields no triangles.
std::vector<glm::uvec3> triangulate_polygon(const std::vector<glm::dvec3>& corners);

// The same triangles into `out` (cleared first), with the working arrays
// kept in `scratch`: no allocation once they have grown, for a loader that
// triangulates millions of faces one after another.
struct TriangulationScratch {
    std::vector<glm::dvec3> q;    // the corners in their centred frame
    std::vector<glm::dvec2> pts;  // ... projected to their plane
    std::vector<uint32_t> idx;    // the distinct corners left to clip
};
void triangulate_polygon(std::span<const glm::dvec3> corners, TriangulationScratch& scratch,
                         std::vector<glm::uvec3>& out);

// Unnormalised face normal (b-a)x(c-a): right-hand rule, length = 2*area.
glm::dvec3 face_normal_raw(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c);

// Area-weighted normals accumulated per "slot": a slot is whatever set of
// triangle corners shares one normal (a vertex; in the OBJ loader, one
// position within one smoothing group). The one place these rules live:
// - each triangle adds its unnormalised cross product (length = 2*area) to
//   the slots of its corners, so bigger faces weigh more;
// - a zero-area (or non-finite) triangle contributes nothing;
// - a slot whose sum cancels relative to the total weight it received (or
//   that received nothing) resolves to the normal of its first
//   non-degenerate triangle, or +Z when there is none. Never NaN.
class NormalAccumulator {
public:
    // A corner slot outside [0, size()) — e.g. no_slot — takes no part.
    static constexpr uint32_t no_slot = UINT32_MAX;

    explicit NormalAccumulator(size_t slots);
    size_t size() const { return sum_.size(); }

    // Adds triangle abc (wound as given) to slots.x, slots.y and slots.z.
    void add(const glm::uvec3& slots, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c);

    // The unit normal of `slot` (< size()) by the rules above.
    glm::vec3 resolve(size_t slot) const;

    // What resolve() gives a slot that received triangle abc and no other,
    // bit for bit, without the slot's storage: the loader's flat faces
    // (`s off`) give every corner such a slot.
    static glm::vec3 lone_triangle_normal(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c);

private:
    std::vector<glm::dvec3> sum_;    // sum of raw cross products
    std::vector<double> weight_;     // sum of their lengths: the scale for "cancelled"
    std::vector<glm::dvec3> first_;  // unit normal of the first non-degenerate face, or 0
};

// The unit face normal normalize((b-a)x(c-a)) (right-hand rule), computed
// in double; zero for a zero-area (or non-finite) triangle, never NaN.
glm::vec3 unit_face_normal(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c);

// Area-weighted vertex normals: NormalAccumulator with one slot per vertex.
// A triangle with an index out of range is skipped.
std::vector<glm::vec3> area_weighted_normals(const std::vector<glm::vec3>& positions,
                                             const std::vector<glm::uvec3>& triangles);

// A UV sphere of radius 1 at the origin with analytic normals (n = p):
// `segments` around the axis (>= 3), `rings` from pole to pole (>= 2);
// 2*segments*(rings-1) triangles. One default material.
Mesh make_uv_sphere(int segments, int rings);

// Per-vertex unit tangents (the direction of increasing u, dP/du, made
// orthogonal to the vertex normal), for anisotropic highlights. Where a
// vertex has no usable texture coordinates the fallback is the direction
// around the world Y axis, normalize(Y x n) (a part turned on a lathe),
// or around X where n is parallel to Y. (The xyz of the tangent frames of
// src/scene/tangent_frame.hpp, which also carry the handedness.)
std::vector<glm::vec3> vertex_tangents(const Mesh& mesh);
glm::vec3 fallback_tangent(glm::vec3 n);

// Picks segments/rings (rings = segments/2) so that the sphere has about
// `triangles` triangles.
Mesh make_uv_sphere_with_about(int64_t triangles);

// A square in the z=0 plane, side 2, centred on the origin, normal +Z.
Mesh make_plane();

}  // namespace shadelab
