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

// Per vertex: its clip-space position, its outcode against the clip volume
// (clip.hpp; 0 = inside every plane) and, when inside, its window
// fixed-point position (raster.hpp).
struct ClipSpaceVertices {
    std::vector<glm::dvec4> clip;
    std::vector<RasterVertex> window;
    std::vector<uint8_t> outcodes;
};

// Vertices per chunk of the transform stage, its unit of work (as
// min_parallel_items: fewer vertices run on one thread).
inline constexpr size_t transform_chunk_vertices = 16384;

// One vertex: its clip position, outcode and (when inside) window corner.
void transform_one(const glm::vec3& position, const glm::dmat4& world_to_clip, const ClipVolume& volume, int width,
                   int height, glm::dvec4& clip, uint8_t& outcode, RasterVertex& window);

// n vertices, four at a time in double lanes (the same bits as
// transform_one for each), the rest one by one.
void transform_range(const glm::vec3* positions, size_t n, const glm::dmat4& world_to_clip, int width, int height,
                     glm::dvec4* clip, uint8_t* outcodes, RasterVertex* window);

// The stage: every position through `world_to_clip` for a width x height
// viewport, on up to `threads` workers of `pool`.
void transform_vertices(const std::vector<glm::vec3>& positions, const glm::dmat4& world_to_clip, int width,
                        int height, WorkerPool& pool, int threads, ClipSpaceVertices& out);

}  // namespace shadelab
