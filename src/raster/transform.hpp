// transform.hpp — the transform stage: world-space vertices in, clip-space
// vertices out (OpenGL conventions: view looks down -Z, clip z in [-w, w]).
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "base/parallel.hpp"
#include "raster/clip.hpp"
#include "raster/raster.hpp"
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
struct ClipSpaceVertices {
    std::vector<glm::dvec4> clip;
    std::vector<WindowVertex> window;
};

// Vertices per chunk of the transform stage, its unit of work (as
// min_parallel_items: fewer vertices run on one thread).
inline constexpr size_t transform_chunk_vertices = 16384;

// n vertices: each one's clip position world_to_clip * (p, 1), outcode and
// (when inside) window corner, four at a time in double lanes (the last
// 1-3 padded into one more group of four).
void transform_range(const glm::vec3* positions, size_t n, const glm::dmat4& world_to_clip, int width, int height,
                     glm::dvec4* clip, WindowVertex* window);

// The stage: every position through `world_to_clip` for a width x height
// viewport, on up to `threads` workers of `pool`.
void transform_vertices(const std::vector<glm::vec3>& positions, const glm::dmat4& world_to_clip, int width,
                        int height, WorkerPool& pool, int threads, ClipSpaceVertices& out);

}  // namespace shadelab
