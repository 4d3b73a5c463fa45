// bin.hpp — the clip, setup and bin stage: clip-space vertices in, triangle
// setups out (computed once per triangle, or in each of two strips, see
// local_bit), listed per strip of rows.
//
// Triangles wholly outside one clip plane are dropped; triangles inside
// every plane (the common case) are set up from their window corners; the
// rest are clipped (clip.hpp) and each piece of the fan is set up on its
// own. The triangles are cut into fixed chunks of bin_chunk_triangles in
// input order; the workers take chunks as they come free (an atomic
// counter, so a worker that woke late or was preempted takes fewer), and
// each chunk's lists depend only on its triangles. Reading the chunks'
// lists in chunk order is input order: that, and the strict depth test,
// make the image independent of the thread count and of which worker
// binned which chunk.
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "base/parallel.hpp"
#include "raster/raster.hpp"
#include "raster/transform.hpp"

namespace shadelab {

// Rows per strip: the unit of work of rasterizing and shading.
inline constexpr int strip_rows = 16;
// In a triangle tag: the triangle was drawn back-facing (bits 0..30: its index).
inline constexpr uint32_t back_bit = 0x80000000u;
// Triangle indices must fit beside the back bit (31 bits), and Gouraud's
// per-corner index 3t + 2 must fit in 32 bits: the smaller bound wins.
inline constexpr size_t max_triangles = 0xffffffffu / 3;

inline int strip_count(int height) { return (height + strip_rows - 1) / strip_rows; }
// Triangles per bin chunk: the unit of work of binning. Fixed (not a share
// of the triangles per thread), so the chunks are the same whatever the
// thread count; large enough that a strip's walk over the chunks' lists
// costs nothing beside the triangles, small enough (about 60 chunks for
// 1M triangles) that the last chunk taken leaves little imbalance.
inline constexpr size_t bin_chunk_triangles = 16384;

// A strip entry: the index of a setup in its range's `setups`, or, with
// local_bit, the index of a triangle that lies within that one strip. Such
// a triangle is set up by the strip's rasterizer (set_up_triangle, from its
// window corners): that is its only setup, and storing it would cost more
// memory traffic than making it (most triangles of a dense mesh are local).
// A compact triangle (setup_lanes.hpp) whose rows reach exactly two strips
// is local to both, and each strip sets it up in its lanes, bit for bit
// the same setup: a second setup in lanes costs less than a scalar one
// stored (160 bytes) and read back from memory (callgrind and floor_ab,
// README). Every other triangle is set up exactly once per frame.
inline constexpr uint32_t local_bit = 0x80000000u;

// What binning one chunk produced: the setups of the triangles (and
// clipped pieces) of the chunk that reach several strips, with each one's
// tag (triangle index | back_bit), and per strip its entries in input order.
struct BinnedRange {
    std::vector<TriangleSetup> setups;
    std::vector<uint32_t> tags;
    std::vector<std::vector<uint32_t>> strips;
    uint64_t culled = 0, clipped = 0, outside = 0;
    uint64_t zero_area = 0;  // no area on screen (seen edge-on, or degenerate)
};

struct Bins {
    std::vector<BinnedRange> ranges;  // one per chunk, in input order
    int chunks = 0;                   // ranges in use this frame
    int width = 0, height = 0;        // the viewport binned for
    bool cull = false;
};

// The stage. `cull` drops back faces (clipped or not, counted in `culled`).
void setup_and_bin(const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& vertices, int width,
                   int height, bool cull, WorkerPool& pool, int threads, Bins& out);

// The setup contract, shared by the bin stage and the rasterizer's local
// triangles: setup_triangle, then a back face loses depth ties; `tag` is
// index | back_bit. False when the triangle covers no pixel centre.
bool set_up_triangle(const RasterVertex& a, const RasterVertex& b, const RasterVertex& c, int width, int height,
                     bool cull, uint32_t index, TriangleSetup& s, uint32_t& tag);

// A back face loses a depth tie to a front face. On a closed mesh the two
// meet at every silhouette edge with the same q there; a back face that won
// the tie would show a point the eye cannot see (and its shadow ray would
// leave into the mesh and darken the pixel). Scaling its q plane by
// 1 - 2^-20 puts it a few float steps behind wherever the two are equal up
// to rounding; surfaces really apart by more than a millionth of their
// distance keep their order. The q·b planes scale with it, so the
// barycentrics b = (q·b)/q stay what they were.
inline constexpr float back_face_depth_scale = 1.0f - 0x1p-20f;
inline void lose_depth_ties(TriangleSetup& s) {
    for (float* plane : {&s.q0, &s.qx, &s.qy, &s.u0, &s.ux, &s.uy, &s.v0, &s.vx, &s.vy}) *plane *= back_face_depth_scale;
}

// set_up_triangle's last step, also for a setup made elsewhere (the lanes
// of setup_lanes.hpp): a back face loses depth ties. Returns its tag.
// Inline: set_up_batch calls it for every setup it stores.
inline uint32_t finish_set_up(uint32_t index, TriangleSetup& s) {
    if (s.back_facing) lose_depth_ties(s);
    return index | (s.back_facing ? back_bit : 0u);
}

// The window corners of an unclipped triangle, with the barycentrics of the
// original corners ((0,0), (1,0), (0,1)).
inline void window_corners(const ClipSpaceVertices& v, glm::uvec3 tri, RasterVertex out[3]) {
    const WindowVertex &a = v.window[tri.x], &b = v.window[tri.y], &c = v.window[tri.z];
    out[0] = {a.x, a.y, a.q, 0.0f, 0.0f}, out[1] = {b.x, b.y, b.q, 1.0f, 0.0f}, out[2] = {c.x, c.y, c.q, 0.0f, 1.0f};
}

}  // namespace shadelab
