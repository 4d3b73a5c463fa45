// context.hpp — what persists from one frame to the next: the thread pool,
// the BVH of the mesh last rendered, and the scratch arenas (each stage's
// output buffers, kept so a frame after the first allocates nothing). Not a
// way to pass data between stages: render.cpp hands each stage its inputs
// and outputs explicitly.
#pragma once
#include <atomic>
#include <cstddef>
#include <vector>

#include <glm/glm.hpp>

#include "base/parallel.hpp"
#include "raster/bin.hpp"
#include "raster/transform.hpp"
#include "raster/zbuffer.hpp"
#include "shade/shade_rows.hpp"
#include "shadelab/image.hpp"
#include "shadelab/render.hpp"
#include "trace/bvh.hpp"

namespace shadelab {

// The BVH, built the first time a plan needs it, kept while the mesh it was
// built for is the one rendered.
struct BvhCache {
    Bvh bvh;
    const Mesh* mesh = nullptr;
    size_t triangles = 0;
};

struct RenderContext {
    WorkerPool pool;
    BvhCache bvh;
    // scratch arenas, one per stage output
    SharedPositions sharing;  // the distinct positions of the mesh last rendered
    ClipSpaceVertices vertices;
    Bins bins;
    VisibilityBuffer vis;
    AlphaCutouts cutouts;  // the frame's map_d materials (empty when none)
    LitColours lit;
    std::vector<RowScratch> scratch;       // per worker
    std::vector<ShadeCounters> counters;   // per worker
    std::vector<double> raster_ms, shade_ms;  // per worker
    std::vector<float> light_data, shadowed_light_data;
    std::vector<PackedMaterial> materials;
    std::vector<SurfaceOptics> optics;
    std::vector<MediumProfile> media;  // per material, when probe rays run
    Image image;
    // --aa N: the N x N samples of every pixel (rendered at N x size) before the box filter
    Image aa_image;
    std::vector<glm::vec3> aa_samples;
    // progress of the frame being rendered, for a progress bar on another thread
    std::atomic<int> strips_shaded{0};
    std::atomic<int> strips_total{0};
};

}  // namespace shadelab
