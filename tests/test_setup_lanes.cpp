// test_setup_lanes.cpp — the 8-triangle setup lanes (setup_lanes.hpp)
// against set_up_triangle, one triangle at a time.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <random>
#include <type_traits>
#include <vector>

#include <glm/glm.hpp>

#include "raster/bin.hpp"
#include "raster/raster.hpp"
#include "raster/setup_lanes.hpp"
#include "raster/transform.hpp"
#include "setup_fixture.hpp"

using namespace shadelab;

namespace {

// A corner coordinate in 1/256 pixel: within `spread` of `near`, anywhere in
// the guard band, or on its very ends (to_raster_vertex's clamp).
int32_t corner(std::mt19937& rng, int kind, int side, int32_t near, int32_t spread) {
    const int32_t lo = -(1 << 28), hi = (side + (1 << 20)) * 256;
    switch (kind) {
        case 0: return near + std::uniform_int_distribution<int32_t>(-spread, spread)(rng);
        case 1: return std::uniform_int_distribution<int32_t>(lo, hi)(rng);
        default: return std::bernoulli_distribution(0.5)(rng) ? lo + static_cast<int32_t>(rng() % 3) : hi - static_cast<int32_t>(rng() % 3);
    }
}

float corner_q(std::mt19937& rng) {
    const float special[] = {FLT_MAX, 1e-30f, 1.0f, 0.5f, 1e30f, FLT_MIN};
    if (rng() % 4 == 0) return special[rng() % 6];
    return std::exp(std::uniform_real_distribution<float>(-20.0f, 20.0f)(rng));
}

// One random triangle's corners into `v.window`, indices into `triangles`.
void add_triangle(std::mt19937& rng, int width, int height, ClipSpaceVertices& v, std::vector<glm::uvec3>& triangles) {
    // Mostly near the pixels, of under a pixel to ~100 pixels (the lanes'
    // 64-pixel limit on both sides); some across the guard band.
    const int kind = rng() % 10 < 8 ? 0 : 1 + static_cast<int>(rng() % 2);
    const int32_t spreads[] = {96, 256, 3 * 256, 6 * 256, 40 * 256, (1 << 14) / 2, (1 << 14) / 2 + 2, 100 * 256};
    const int32_t spread = spreads[rng() % 8];
    const int32_t nx = static_cast<int32_t>(rng() % (width * 256)), ny = static_cast<int32_t>(rng() % (height * 256));
    const uint32_t first = static_cast<uint32_t>(v.window.size());
    for (int k = 0; k < 3; ++k) {
        // The barycentric draw keeps the random sequence (and so the cases)
        // of the RasterVertex corners this test first used.
        WindowVertex c{corner(rng, kind, width, nx, spread), corner(rng, kind, height, ny, spread), corner_q(rng), 0};
        std::uniform_real_distribution<float>(-2.0f, 2.0f)(rng);
        v.window.push_back(c);
    }
    WindowVertex* c = &v.window[first];
    switch (rng() % 8) {
        case 0: {  // on one line (zero area) or a sliver 1 subpixel off it
            const int64_t t = rng() % 1000;
            c[2].x = static_cast<int32_t>(c[0].x + (int64_t{c[1].x} - c[0].x) * t / 1000);
            c[2].y = static_cast<int32_t>(c[0].y + (int64_t{c[1].y} - c[0].y) * t / 1000) + static_cast<int32_t>(rng() % 3) - 1;
            break;
        }
        case 1:  // a corner exactly on a pixel centre, edges through centres (the fill rule's ties)
            for (int k = 0; k < 3; ++k) c[k].x = (c[k].x & ~255) + 128, c[k].y = (c[k].y & ~255) + 128;
            break;
        case 2:  // the bounds exactly 2^14 subpixels wide (the lanes' limit) or one less
            c[1].x = c[0].x + (1 << 14) - static_cast<int32_t>(rng() % 2);
            break;
        default: break;
    }
    triangles.push_back({first, first + 1, first + 2});
}

}  // namespace

// set_up_batch gives, triangle by triangle, set_up_triangle's answer and
// setup bit for bit: batches of 1 to 8 triangles (a strip's last batch is
// short), random triangles near the pixels from under a pixel to 100
// pixels (across the lanes' 64-pixel limit), across the guard band and on
// its ends, zero-area ones and slivers, corners on pixel centres (the fill
// rule's ties), both orientations with culling on and off, viewports from
// 1x1 to 1080p (bounds clamped to them).
TEST(SetupLanes, BatchSetsUpWhatSetUpTriangleSetsUp) {
    std::mt19937 rng(8);
    int covered = 0, none = 0, small = 0, scalar_size = 0, back = 0;
    for (int batch_index = 0; batch_index < 60000; ++batch_index) {
        const int width = batch_index % 5 == 0 ? 1920 : 1 + static_cast<int>(rng() % 64);
        const int height = batch_index % 5 == 0 ? 1080 : 1 + static_cast<int>(rng() % 64);
        const bool cull = batch_index % 3 == 0;
        ClipSpaceVertices v;
        std::vector<glm::uvec3> triangles;
        const int n = batch_index % 4 == 0 ? 1 + static_cast<int>(rng() % 8) : 8;
        // A batch reused from a previous one keeps stale lanes past n.
        SetupBatch batch{};
        for (int k = 0; k < 8; ++k) add_triangle(rng, width, height, v, triangles);
        for (int k = 0; k < 8; ++k) add_to_batch(batch, v, triangles, static_cast<uint32_t>(k));
        batch.count = 0;
        for (int k = 0; k < n; ++k) add_to_batch(batch, v, triangles, static_cast<uint32_t>(7 - k));
        TriangleSetup setups[setup_batch_size];
        uint32_t tags[setup_batch_size];
        const uint32_t got = set_up_batch(batch, triangles, v, width, height, cull, setups, tags);
        ASSERT_EQ(got >> n, 0u) << batch_index;
        for (int k = 0; k < n; ++k) {
            const uint32_t index = static_cast<uint32_t>(7 - k);
            RasterVertex c[3];
            window_corners(v, triangles[index], c);
            TriangleSetup r{};
            uint32_t tag = 0;
            const bool want = set_up_triangle(c[0], c[1], c[2], width, height, cull, index, r, tag);
            const int case_index = batch_index * 8 + k;
            ASSERT_EQ((got >> k & 1) != 0, want) << case_index << ": (" << c[0].x << ", " << c[0].y << ") (" << c[1].x << ", "
                                                 << c[1].y << ") (" << c[2].x << ", " << c[2].y << ") in " << width << "x"
                                                 << height << (cull ? " culled" : "");
            if (!want) {
                ++none;
                continue;
            }
            ++covered, small += r.small_coverage != 0, back += r.back_facing;
            scalar_size += std::max(max3(c[0].x, c[1].x, c[2].x) - min3(c[0].x, c[1].x, c[2].x),
                                    max3(c[0].y, c[1].y, c[2].y) - min3(c[0].y, c[1].y, c[2].y)) >= (1 << 14);
            ASSERT_EQ(tags[k], tag) << case_index;
            fixture::expect_same_setup(setups[k], r, case_index);
        }
    }
    // The cases are reached: lanes that cover nothing and something, small
    // ones, back faces drawn, and triangles beyond the lanes' limit.
    EXPECT_GT(covered, 100000);
    EXPECT_GT(none, 100000);
    EXPECT_GT(small, 30000);
    EXPECT_GT(back, 30000);
    EXPECT_GT(scalar_size, 10000);
}
