// setup_lanes.hpp — the setup of up to 8 triangles at once, in AVX2 lanes.
//
// On a dense mesh most triangles are the rasterizer's local ones (bin.hpp),
// a pixel or less in size, and about 40 % of those cover no pixel centre
// (2M sphere). Set up one by one, each paid for its area, bounds, edges and
// coverage test before that was known (setup_triangle was 31 % of the 2M
// sphere's frame). Here eight triangles share those tests in int32 lanes,
// and their edges, bounds and interpolation planes are made in the same
// lanes by the same operations as setup_triangle's, so the setups are bit
// for bit set_up_triangle's (test_setup_lanes.cpp); those that cover a
// pixel are then stored one by one.
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "raster/bin.hpp"
#include "raster/raster.hpp"
#include "raster/transform.hpp"

namespace shadelab {

inline constexpr int setup_batch_size = 8;  // int32 lanes of an AVX2 vector

// Corners' bounds below this many 1/256 pixels (64 pixels) on both axes
// make a triangle "compact": every quantity below is then exact in int32.
// Differences of its coordinates are < L = 2^14, so twice its area is below
// 2 L^2 = 2^29; a candidate pixel centre lies within its bounds, so an edge
// value there, ea (cx - Px) + eb (cy - Py), is below 2 L^2 as well. It also
// makes setup_triangle's own int32 test for a small triangle
// (small_edge_origins: |E| + w|e_a| + h|e_b| < 2^31, at most 4 L^2 + 1 here)
// always pass, so "small" means the same here as there.
inline constexpr int32_t compact_extent = 1 << 14;

// Whether a triangle with these corners' bounds is compact (both axes).
inline bool is_compact(const CornerBox& box) {
    const __m128i short_enough = _mm_cmpgt_epi32(_mm_set1_epi32(compact_extent), _mm_sub_epi32(box.hi, box.lo));
    return (_mm_movemask_ps(_mm_castsi128_ps(short_enough)) & 3) == 3;
}

// Triangles waiting for their setup, in input order: each one's index and
// its corners' window positions (corner j of triangle k in x[j][k], y[j][k]).
struct SetupBatch {
    int count = 0;
    alignas(32) int32_t x[3][setup_batch_size];
    alignas(32) int32_t y[3][setup_batch_size];
    alignas(32) float q[3][setup_batch_size];  // the corners' 1/w
    uint32_t index[setup_batch_size];
};

// Appends triangle `index` (inside every clip plane, so its corners have
// window positions); the caller flushes a full batch first.
inline void add_to_batch(SetupBatch& b, const ClipSpaceVertices& v, const std::vector<glm::uvec3>& triangles,
                         uint32_t index) {
    const glm::uvec3 tri = triangles[index];
    const int k = b.count++;
    const WindowVertex &c0 = v.window[tri.x], &c1 = v.window[tri.y], &c2 = v.window[tri.z];
    b.x[0][k] = c0.x, b.x[1][k] = c1.x, b.x[2][k] = c2.x;
    b.y[0][k] = c0.y, b.y[1][k] = c1.y, b.y[2][k] = c2.y;
    b.q[0][k] = c0.q, b.q[1][k] = c1.q, b.q[2][k] = c2.q;
    b.index[k] = index;
}

// set_up_triangle of each of the batch's triangles (window_corners of
// `triangles`, for a width x height viewport, `cull` dropping back faces):
// bit k of the result is set when triangle k covers a pixel centre, and
// then setups[k] and tags[k] are exactly what set_up_triangle gives it.
// Triangles whose corners' bounds reach 64 pixels (beyond the lanes' exact
// int32 range) are set up by set_up_triangle itself.
uint32_t set_up_batch(const SetupBatch& b, const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& v,
                      int width, int height, bool cull, TriangleSetup setups[setup_batch_size],
                      uint32_t tags[setup_batch_size]);

}  // namespace shadelab
