// geometry.hpp — polygon triangulation, vertex normals and generated models.
#pragma once
#include <cstdint>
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

// Unnormalised face normal (b-a)x(c-a): right-hand rule, length = 2*area.
glm::dvec3 face_normal_raw(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c);

// Area-weighted vertex normals: the sum of the unnormalised face cross
// products of the triangles around each vertex, then normalised. A
// zero-area triangle contributes nothing; a vertex whose sum cancels (or
// that only touches degenerate triangles) gets the face normal of its first
// non-degenerate triangle, or +Z when there is none. Never NaN.
std::vector<glm::vec3> area_weighted_normals(const std::vector<glm::vec3>& positions,
                                             const std::vector<glm::uvec3>& triangles);

// A UV sphere of radius 1 at the origin with analytic normals (n = p):
// `segments` around the axis (>= 3), `rings` from pole to pole (>= 2);
// 2*segments*(rings-1) triangles. One default material.
Mesh make_uv_sphere(int segments, int rings);

// Picks segments/rings (rings = segments/2) so that the sphere has about
// `triangles` triangles.
Mesh make_uv_sphere_with_about(int64_t triangles);

// A square in the z=0 plane, side 2, centred on the origin, normal +Z.
Mesh make_plane();

}  // namespace shadelab
