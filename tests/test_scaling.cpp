// test_scaling.cpp — the parallel geometry stages (chunks taken from an
// atomic counter) and the spinning worker pool: what they produce does not
// depend on the thread count or on which worker took which chunk.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "base/parallel.hpp"
#include "raster/bin.hpp"
#include "raster/transform.hpp"
#include "raster/zbuffer.hpp"
#include "render/context.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/render.hpp"

using namespace shadelab;

namespace {

// A sphere of ~60k triangles (4 bin chunks, 2 transform chunks) seen from
// inside, so part of it crosses the near plane and is clipped.
struct Inside {
    Mesh mesh = make_uv_sphere(220, 140);
    Camera camera;
    Inside() { camera.eye = {0.0, 0.0, 0.5}; }
};

Bins bin_with(const Inside& s, int threads, int W, int H, ClipSpaceVertices& v) {
    WorkerPool pool;
    Bins bins;
    transform_vertices(s.mesh.positions, world_to_clip(s.camera, W, H), W, H, pool, threads, v);
    setup_and_bin(s.mesh.triangles, v, W, H, false, pool, threads, bins);
    return bins;
}

// The triangle of strip entry `e` of `r`.
uint32_t triangle_of(const BinnedRange& r, uint32_t e) {
    return e & local_bit ? e & ~local_bit : r.tags[e] & ~back_bit;
}

}  // namespace

TEST(BinChunks, TheSameListsWhateverTheThreadCount) {
    const Inside s;
    const int W = 301, H = 203;
    ASSERT_GT(s.mesh.triangles.size(), 3 * bin_chunk_triangles);
    ClipSpaceVertices v1, vn;
    const Bins one = bin_with(s, 1, W, H, v1);
    ASSERT_EQ(one.chunks, static_cast<int>((s.mesh.triangles.size() + bin_chunk_triangles - 1) / bin_chunk_triangles));
    uint64_t clipped = 0;
    for (int c = 0; c < one.chunks; ++c) clipped += one.ranges[c].clipped;
    EXPECT_GT(clipped, 0u);  // the clipped path is part of what is compared
    for (int threads : {2, 3, 7}) {
        const Bins many = bin_with(s, threads, W, H, vn);
        ASSERT_EQ(many.chunks, one.chunks);
        EXPECT_EQ(vn.window, v1.window) << threads;
        for (int c = 0; c < one.chunks; ++c) {
            const BinnedRange &a = one.ranges[c], &b = many.ranges[c];
            EXPECT_EQ(a.tags, b.tags) << "chunk " << c << ", threads " << threads;
            EXPECT_EQ(a.strips, b.strips) << "chunk " << c << ", threads " << threads;
            ASSERT_EQ(a.setups.size(), b.setups.size());
            for (size_t i = 0; i < a.setups.size(); ++i)
                EXPECT_TRUE(a.setups[i].q0 == b.setups[i].q0 && a.setups[i].e_c[0] == b.setups[i].e_c[0] &&
                            a.setups[i].ymin == b.setups[i].ymin);
            EXPECT_EQ(a.culled + a.clipped + a.outside + a.zero_area, b.culled + b.clipped + b.outside + b.zero_area);
        }
    }
}

TEST(BinChunks, EachStripListsItsTrianglesInInputOrder) {
    // What the strict depth test needs for "the first triangle wins a tie":
    // the chunks' lists of a strip, read in chunk order, are input order.
    const Inside s;
    ClipSpaceVertices v;
    const Bins bins = bin_with(s, 3, 320, 240, v);
    size_t entries = 0, strips_from_several_chunks = 0;
    for (int strip = 0; strip < strip_count(240); ++strip) {
        uint32_t last = 0;
        int chunks_here = 0;
        for (int c = 0; c < bins.chunks; ++c) {
            chunks_here += !bins.ranges[c].strips[strip].empty();
            for (uint32_t e : bins.ranges[c].strips[strip]) {
                const uint32_t t = triangle_of(bins.ranges[c], e);
                EXPECT_GE(t, last) << "strip " << strip;
                EXPECT_GE(t, c * bin_chunk_triangles);
                EXPECT_LT(t, (c + 1) * bin_chunk_triangles);
                last = t, ++entries;
            }
        }
        strips_from_several_chunks += chunks_here > 1;
    }
    EXPECT_GT(entries, 5000u);
    EXPECT_GT(strips_from_several_chunks, 5u);  // the order across chunks is what is checked
}

TEST(Determinism, ChunkedGeometrySameBytesForAnyThreadCountInOneContext) {
    // One context, the thread count changing from frame to frame (chunks
    // left over from a larger frame must not be read), the clipped inside
    // of a sphere plus a 2k sphere: every image the one-thread image.
    Scene s;
    const Inside in;
    s.mesh = in.mesh;
    Mesh small = make_uv_sphere(40, 25);
    for (glm::vec3& p : small.positions) p = 0.2f * p + glm::vec3(0.1f, 0.0f, -0.4f);
    append_mesh(s.mesh, small);
    RenderSettings& r = s.settings;
    r.width = 257, r.height = 171;
    r.camera = in.camera, r.camera_given = true;
    r.ambient = glm::vec3(0.1f);
    r.point_lights = {{{0, 0, 0.4}, {1, 1, 1}}, {{-0.5, 0.3, 0}, {0.5, 0.6, 0.8}}};
    r.lights_given = true;
    r.threads = 1;
    const Image one = render(s);
    RenderContextPtr ctx = make_render_context();
    for (int threads : {2, 1, 3, 5, 2}) {
        r.threads = threads;
        EXPECT_EQ(render_frame(s, make_plan(s), *ctx).rgb, one.rgb) << "threads " << threads;
    }
    // Fewer triangles than one chunk after a frame of several.
    s.mesh = small;
    r.threads = 1;
    const Image small_one = render(s);
    r.threads = 2;
    EXPECT_EQ(render_frame(s, make_plan(s), *ctx).rgb, small_one.rgb);
}

TEST(WorkerPool, JobsBackToBackAndAfterTheWorkersSleptBothRun) {
    // Back to back: the workers catch each job while spinning; after a
    // pause longer than the spin window they sleep and must be woken.
    WorkerPool pool;
    for (int round = 0; round < 40; ++round) {
        std::atomic<int> sum{0};
        for (int job = 0; job < 50; ++job) pool.run(3, [&](int w) { sum.fetch_add(w + 1); });
        ASSERT_EQ(sum.load(), 50 * 6) << "round " << round;
        if (round % 4 == 0) std::this_thread::sleep_for(3 * WorkerPool::spin_window);
    }
}

TEST(VisibilitySlots, OnePassFramesKeepOneStripPerWorkerAndTwoPassFramesTheImage) {
    // Phong rasterizes and shades each strip in one go: the buffer is one
    // strip per worker (it stays in cache). Gouraud on a large mesh marks
    // what shows over the whole image first: one slot per strip.
    Scene s;
    s.mesh = make_uv_sphere(220, 110);  // above the light-everything-first threshold
    RenderSettings& r = s.settings;
    r.width = 203, r.height = 117, r.camera_given = true, r.lights_given = true;
    r.point_lights = {{{3, 3, 3}, {14, 13, 12}}};
    RenderContextPtr ctx = make_render_context();
    for (int threads : {1, 3}) {
        r.threads = threads, r.shading = Shading::phong;
        render_frame(s, make_plan(s), *ctx);
        EXPECT_EQ(ctx->vis.q.size(), static_cast<size_t>(threads) * strip_rows * 203);
        EXPECT_TRUE(ctx->vis.per_worker);
        r.shading = Shading::gouraud;
        render_frame(s, make_plan(s), *ctx);
        EXPECT_FALSE(ctx->vis.per_worker);
        EXPECT_GE(ctx->vis.q.size(), static_cast<size_t>(117) * 203);
        for (int y = 0; y < 117; ++y) ASSERT_EQ(ctx->vis.row_offset(y), static_cast<size_t>(y) * 203);
    }
    // More threads than strips: no more slots than strips (the buffer is
    // never larger than the image's), and the bytes are the one-thread bytes.
    r.shading = Shading::phong, r.width = 64, r.height = 40, r.threads = 1;  // 3 strips
    const Image one = render_frame(s, make_plan(s), *ctx);
    r.threads = 9;
    EXPECT_EQ(render_frame(s, make_plan(s), *ctx).rgb, one.rgb);
    EXPECT_EQ(ctx->vis.q.size(), static_cast<size_t>(3) * strip_rows * 64);
    // In the per-worker layout a strip's rows are contiguous inside its worker's slot.
    VisibilityBuffer vis;
    vis.resize_per_worker(10, 100, 2);
    vis.use_slot(3, 1);
    for (int y = 3 * strip_rows; y < 4 * strip_rows; ++y)
        EXPECT_EQ(vis.row_offset(y), static_cast<size_t>(strip_rows + y - 3 * strip_rows) * 10);
}
