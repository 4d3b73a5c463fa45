// frame.hpp — what the stages of one frame share (internal).
//
// A frame runs as:  transform (transform.cpp) -> clip and bin (bin.cpp)
// -> per strip: rasterize with the depth test (zbuffer.cpp), then shade
// each row (shade_rows.cpp); render.cpp drives them. RenderContext keeps
// every buffer between frames, FrameJob is one frame's read-only inputs.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "clip.hpp"
#include "parallel.hpp"
#include "raster.hpp"
#include "shade.hpp"
#include "shadelab/render.hpp"

namespace shadelab {

inline constexpr int strip_rows = 16;
inline constexpr uint32_t no_triangle = 0xffffffffu;
inline constexpr uint32_t back_bit = 0x80000000u;     // in the visibility id: drawn back-facing
inline constexpr uint32_t clipped_bit = 0x80000000u;  // in a bin entry: index into the clipped list
// Triangle ids must fit beside the back/clipped bit (31 bits), and Gouraud's
// per-corner index 3t + 2 must fit in 32 bits: the smaller bound wins.
inline constexpr size_t max_triangles = 0xffffffffu / 3;

// A triangle that clipping cut: its pieces carry their own corners.
struct ClippedPiece {
    RasterVertex v[3];
    uint32_t parent;
};

// A material's shading terms only, contiguous: what the gather reads.
struct PackedMaterial {
    glm::vec3 ka, kd, ks;
    float ns;
};

// Per-thread scratch for the shading of one row.
struct RowScratch {
    size_t stride = 0;       // floats per slot: the longest row (or lighting batch)
    std::vector<float> soa;  // every SoaSlot array, one block
    float* arr(int k) { return soa.data() + static_cast<size_t>(k) * stride; }
};
// Slots of RowScratch: the ShadePoints arrays, the kernel's outputs, the
// barycentrics, and the whole row (background included) before encoding.
enum SoaSlot { PX, PY, PZ, NX, NY, NZ, KAR, KAG, KAB, KDR, KDG, KDB, KSR, KSG, KSB, NS, OR, OG, OB, B1, B2,
               ROW_R, ROW_G, ROW_B, SLOTS };

struct RenderContext {
    // per vertex
    std::vector<glm::dvec4> clip;
    std::vector<RasterVertex> window;
    std::vector<uint8_t> outcodes;
    // per bin thread: strips of triangle entries, and clipped pieces
    std::vector<std::vector<std::vector<uint32_t>>> bins;
    std::vector<std::vector<ClippedPiece>> pieces;
    std::vector<uint64_t> bin_culled, bin_clipped, bin_outside;
    // visibility buffer, window rows (y up)
    std::vector<float> vis_q, vis_u, vis_v;
    std::vector<uint32_t> vis_id;
    // precomputed colours (flat: per triangle; Gouraud: per vertex or per corner)
    std::vector<glm::vec3> face_front, face_back, vertex_front, vertex_back;
    std::vector<uint32_t> face_front_rgb, face_back_rgb;  // flat: encoded bytes, bit 31 = not finite
    // flat/Gouraud: which triangles some pixel shows (set after each strip
    // is rasterized), and the triangles, vertices or corners worth lighting
    std::vector<uint8_t> seen, seen_vertex;
    std::vector<uint32_t> to_light;
    // lights as arrays
    std::vector<float> light_data;
    std::vector<RowScratch> scratch;
    std::vector<PackedMaterial> materials;
    Image image;
    WorkerPool pool;
    int bin_workers = 1;
    std::vector<double> raster_ms, shade_ms;       // per worker, this frame
    std::vector<uint64_t> covered, nonfinite;      // per worker, this frame
};


// Phases with less work than this run on one thread: waking the pool
// costs more than they take.
inline constexpr size_t min_parallel_items = 16384;

// Runs fn(worker) on `threads` workers of the context's pool.
template <class Fn>
inline void run_workers(RenderContext& ctx, int threads, Fn&& fn) {
    ctx.pool.run(threads, std::function<void(int)>(std::ref(fn)));
}

struct FrameJob {
    const Scene& scene;
    const EffectPlan& plan;
    RenderContext& ctx;
    int W, H, threads;
    ShadeKernel kernel;
    LightArrays lights;
    Image& image;
    std::vector<glm::vec3>* linear;
    uint8_t background[3];
};


// The stages, one file each.
void transform_vertices(FrameJob& job);                   // transform.cpp
void clip_and_bin(FrameJob& job);                         // bin.cpp
// zbuffer.cpp; with mark_seen, also sets ctx.seen[t] for every triangle t
// that the strip's pixels end up showing (flat and Gouraud light only those).
void rasterize_strip(FrameJob& job, int y0, int y1, bool mark_seen);
using RowShader = void (*)(FrameJob&, RowScratch&, int, uint64_t&, uint64_t&);
RowShader select_row_shader(const EffectPlan& plan);      // shade_rows.cpp
// The flat and Gouraud lighting passes (shade_rows.cpp), run between
// rasterizing and shading: they light only what ctx.seen marks.
void light_faces(FrameJob& job);
void light_vertices(FrameJob& job);

}  // namespace shadelab
