// transform.hpp — the transform stage: world-space vertices in, clip-space
// vertices out (OpenGL conventions: view looks down -Z, clip z in [-w, w]).
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "base/parallel.hpp"
#include "raster/clip.hpp"
#include "raster/raster.hpp"
#include "raster/shared_positions.hpp"
#include "shadelab/scene.hpp"

namespace shadelab {

// View matrix: right-handed, camera looks down its -Z (glm::lookAt).
glm::dmat4 view_matrix(const Camera& camera);

// Projection: vertical fov in degrees, as glm::perspective (clip z in [-w, w]).
glm::dmat4 projection_matrix(const Camera& camera, int width, int height);

// Projection * view, the world -> clip transform.
glm::dmat4 world_to_clip(const Camera& camera, int width, int height);

// Per vertex: its clip-space position, and its outcode against the clip
// volume (clip.hpp; 0 = inside every plane) with, when inside, its window
// fixed-point position, in one record (raster.hpp's WindowVertex).
// `triangles` are the triangles as indices into these records: the mesh's
// own, or its triangles renumbered to its distinct positions
// (transform_mesh); null after transform_vertices, which renumbers nothing.
struct ClipSpaceVertices {
    std::vector<glm::dvec4> clip;
    std::vector<WindowVertex> window;
    const std::vector<glm::uvec3>* triangles = nullptr;
};

// The triangles whose corners index `v` (a triangle's index is the same in
// both): v.triangles, or the mesh's own when the transform renumbered none.
inline const std::vector<glm::uvec3>& corner_triangles(const ClipSpaceVertices& v,
                                                      const std::vector<glm::uvec3>& mesh_triangles) {
    return v.triangles ? *v.triangles : mesh_triangles;
}

// Vertices per chunk of the transform stage, its unit of work (as
// min_parallel_items: fewer vertices run on one thread).
inline constexpr size_t transform_chunk_vertices = 16384;

// n vertices: each one's clip position world_to_clip * (p, 1), outcode and
// (when inside) window corner, four at a time in double lanes (the last
// 1-3 padded into one more group of four).
void transform_range(const glm::vec3* positions, size_t n, const glm::dmat4& world_to_clip, int width, int height,
                     glm::dvec4* clip, WindowVertex* window);

// Every position through `world_to_clip` for a width x height viewport, on
// up to `threads` workers of `pool` (out.triangles: null).
void transform_vertices(const std::vector<glm::vec3>& positions, const glm::dmat4& world_to_clip, int width,
                        int height, WorkerPool& pool, int threads, ClipSpaceVertices& out);

// The stage for a mesh: as transform_vertices, but a mesh that repeats its
// positions has each distinct one transformed once (shared_positions.hpp;
// `sharing` is worked out again when it was for other arrays, or when the
// positions changed), and out.triangles says which triangles index `out`.
void transform_mesh(const Mesh& mesh, const glm::dmat4& world_to_clip, int width, int height, WorkerPool& pool,
                    int threads, SharedPositions& sharing, ClipSpaceVertices& out);

}  // namespace shadelab
