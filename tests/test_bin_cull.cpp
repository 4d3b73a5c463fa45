// test_bin_cull.cpp — the bin stage's culling and rejection, read from the
// transform stage's WindowVertex records (corner and outcode in one record),
// decide what the one-by-one path decides: each vertex's outcode from
// outcode() and its corner from to_raster_vertex(), then per unclipped
// triangle its signed area (zero: dropped; negative with culling: culled)
// and set_up_triangle on its window_corners.
#include <gtest/gtest.h>

#include <vector>

#include "base/parallel.hpp"
#include "raster/bin.hpp"
#include "raster/clip.hpp"
#include "raster/transform.hpp"
#include "shadelab/geometry.hpp"

using namespace shadelab;

namespace {

// What the one-by-one path decides for the unclipped triangles of a mesh.
struct Reference {
    uint64_t culled = 0, zero_area = 0, outside = 0, unclipped = 0;
    std::vector<bool> listed;   // per triangle: set_up_triangle covers a pixel centre
    std::vector<bool> dropped;  // per triangle: no area, or culled
};

Reference decide_one_by_one(const Mesh& mesh, const glm::dmat4& m, int W, int H, bool cull) {
    const ClipVolume volume = make_clip_volume(W, H);
    std::vector<RasterVertex> corner(mesh.positions.size());
    std::vector<uint32_t> code(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::dvec4 clip = m * glm::dvec4(glm::dvec3(mesh.positions[i]), 1.0);
        code[i] = outcode(clip, volume);
        if (code[i] == 0) corner[i] = to_raster_vertex(clip, glm::dvec2(0.0), W, H);
    }
    Reference ref;
    ref.listed.assign(mesh.triangles.size(), false);
    ref.dropped.assign(mesh.triangles.size(), false);
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
        const glm::uvec3 tri = mesh.triangles[t];
        if (code[tri.x] & code[tri.y] & code[tri.z]) {
            ++ref.outside;
            continue;
        }
        if ((code[tri.x] | code[tri.y] | code[tri.z]) != 0) continue;  // clipped: not compared here
        ++ref.unclipped;
        RasterVertex c[3] = {corner[tri.x], corner[tri.y], corner[tri.z]};
        c[0].b1 = 0, c[0].b2 = 0, c[1].b1 = 1, c[1].b2 = 0, c[2].b1 = 0, c[2].b2 = 1;
        const int64_t area = twice_signed_area(c[0], c[1], c[2]);
        ref.zero_area += area == 0;
        ref.culled += cull && area < 0;
        ref.dropped[t] = area == 0 || (cull && area < 0);
        TriangleSetup s;
        uint32_t tag;
        ref.listed[t] = set_up_triangle(c[0], c[1], c[2], W, H, cull, static_cast<uint32_t>(t), s, tag);
    }
    return ref;
}

// A sphere seen from outside, whole, plus its triangles wound the other way
// (two-sided: half of them face the eye) and degenerate ones (a repeated
// corner): every case of the area test.
Mesh test_mesh() {
    Mesh mesh = make_uv_sphere(160, 80);
    const size_t n = mesh.triangles.size();
    for (size_t t = 0; t < n; t += 3) {
        const glm::uvec3 tri = mesh.triangles[t];
        mesh.triangles.push_back({tri.x, tri.z, tri.y});
        mesh.triangles.push_back({tri.x, tri.x, tri.y});
    }
    mesh.material_of.assign(mesh.triangles.size(), 0u);
    return mesh;
}

}  // namespace

TEST(BinCull, RecordsDecideWhatTheOneByOnePathDecides) {
    const Mesh mesh = test_mesh();
    const int W = 257, H = 181;
    WorkerPool pool;
    for (const double distance : {3.0, 1.6}) {  // 1.6: part of the sphere outside the view
        Camera camera;
        camera.eye = {0.3, 0.2, distance};
        const glm::dmat4 m = world_to_clip(camera, W, H);
        for (const bool cull : {true, false}) {
            const Reference ref = decide_one_by_one(mesh, m, W, H, cull);
            ClipSpaceVertices v;
            Bins bins;
            transform_vertices(mesh.positions, m, W, H, pool, 2, v);
            setup_and_bin(mesh.triangles, v, W, H, cull, pool, 2, bins);
            uint64_t culled = 0, zero_area = 0, outside = 0, clipped = 0;
            std::vector<bool> listed(mesh.triangles.size(), false);
            for (int c = 0; c < bins.chunks; ++c) {
                const BinnedRange& r = bins.ranges[c];
                culled += r.culled, zero_area += r.zero_area, outside += r.outside, clipped += r.clipped;
                for (const auto& list : r.strips)
                    for (const uint32_t e : list) listed[e & local_bit ? e & ~local_bit : r.tags[e] & ~back_bit] = true;
            }
            ASSERT_EQ(clipped, 0u) << "the near plane is not crossed: every triangle is compared";
            EXPECT_EQ(culled, ref.culled) << distance << (cull ? " culled" : "");
            EXPECT_EQ(zero_area, ref.zero_area) << distance;
            EXPECT_GE(outside, ref.outside) << distance;  // plus those beside the viewport
            EXPECT_GT(ref.zero_area, 0u);
            EXPECT_GT(ref.unclipped, mesh.triangles.size() / 2);
            if (cull) {
                EXPECT_GT(ref.culled, ref.unclipped / 4);
            }
            // A local triangle is listed when its corners' bounds hold a
            // pixel centre; set_up_triangle also asks for one inside it.
            // So: every triangle set_up_triangle draws is listed, and none
            // culled or without area is.
            for (size_t t = 0; t < mesh.triangles.size(); ++t) {
                if (ref.listed[t]) {
                    ASSERT_TRUE(listed[t]) << t;
                }
                if (ref.dropped[t]) {
                    ASSERT_FALSE(listed[t]) << t;
                }
            }
        }
    }
}
