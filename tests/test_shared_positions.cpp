// test_shared_positions.cpp — a mesh that repeats its positions has each
// distinct one transformed once (raster/shared_positions.hpp): the sharing
// itself, and that every image stays bit for bit what the mesh's own
// vertices give, in every stage that reads clip-space corners.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "raster/shared_positions.hpp"
#include "raster/transform.hpp"
#include "render/context.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/plan.hpp"
#include "shadelab/render.hpp"

using namespace shadelab;

namespace {

// A UV sphere of 18,960 triangles, each with its own three vertices (as an
// OBJ with `s off` loads): 56,880 vertices, 9,683 distinct positions.
// Texture coordinates from the shared sphere's, two materials (one with a
// map_Kd, one with a map_d cut-out), seen from inside so that part of it
// crosses the near plane and is clipped.
Mesh split_sphere() {
    const Mesh shared = make_uv_sphere(120, 80);
    Mesh m;
    for (const glm::uvec3& t : shared.triangles) {
        const uint32_t base = static_cast<uint32_t>(m.positions.size());
        const glm::vec3 n = glm::normalize(glm::cross(shared.positions[t.y] - shared.positions[t.x],
                                                      shared.positions[t.z] - shared.positions[t.x]));
        for (const uint32_t v : {t.x, t.y, t.z}) {
            m.positions.push_back(shared.positions[v]);
            m.normals.push_back(n);
            m.texcoords.push_back(glm::vec2(shared.positions[v].x, shared.positions[v].y) * 0.5f + 0.5f);
        }
        m.triangles.push_back({base, base + 1, base + 2});
    }
    std::vector<glm::vec4> checker;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) checker.push_back((x + y) % 2 ? glm::vec4(1.0f) : glm::vec4(0.2f, 0.4f, 0.9f, 0.0f));
    m.textures = {texture_from_texels(8, 8, checker, "checker")};
    Material mapped, cut;
    mapped.map_kd.texture = 0;
    cut.kd = {0.9f, 0.5f, 0.1f};
    cut.map_d.texture = 0;
    m.materials = {mapped, cut};
    for (size_t t = 0; t < m.triangles.size(); ++t) m.material_of.push_back(t % 7 == 0 ? 1 : 0);
    return m;
}

// The same mesh with zero-area triangles appended until there are as many
// triangles as vertices: a mesh the transform does not share (no more
// vertices than triangles), with the same image.
Mesh unshared(Mesh m) {
    while (m.triangles.size() < m.positions.size()) m.triangles.push_back({0, 0, 0}), m.material_of.push_back(0);
    return m;
}

Scene scene_of(Mesh mesh, Shading shading, Interpolation interp, int threads) {
    Scene s;
    s.mesh = std::move(mesh);
    RenderSettings& r = s.settings;
    r.width = 160, r.height = 120;
    r.camera.eye = {0.2, 0.1, 0.6}, r.camera.target = {0.0, 0.0, -1.0};
    r.camera_given = true;
    r.point_lights = {{{0.0f, 0.0f, 0.0f}, {1.0f, 1.0f, 1.0f}}};
    r.lights_given = true;
    r.shading = shading, r.interp = interp, r.threads = threads;
    r.cull = false;
    return s;
}

std::vector<float> linear_of(const Scene& s, RenderContext& ctx) {
    std::vector<glm::vec3> linear;
    render_frame(s, make_plan(s), ctx, nullptr, &linear);
    std::vector<float> out(linear.size() * 3);
    std::memcpy(out.data(), linear.data(), out.size() * sizeof(float));
    return out;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace

TEST(SharedPositions, DistinctByBitsInOrderOfFirstUse) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::vector<glm::vec3> p;
    for (int i = 0; i < 6000; ++i) {  // each of 2000 positions three times, and 0 / -0 / NaN apart
        const float v = static_cast<float>(i % 2000);
        p.push_back({v, i % 2000 == 7 ? -0.0f : 0.0f, i % 2000 == 9 ? nan : 1.0f});
    }
    p.push_back({7.0f, 0.0f, 1.0f});  // the +0 twin of position 7's -0
    SharedPositions s;
    share_positions(p, 100, s);
    ASSERT_TRUE(s.shares);
    ASSERT_EQ(s.positions.size(), 2001u);
    for (size_t i = 0; i < p.size(); ++i) {
        ASSERT_LT(s.position_of[i], s.positions.size());
        ASSERT_EQ(std::memcmp(&s.positions[s.position_of[i]], &p[i], sizeof(glm::vec3)), 0) << i;
    }
    for (size_t i = 0; i < 2000; ++i) EXPECT_EQ(s.position_of[i], i);  // first uses in order
    EXPECT_EQ(s.position_of[6000], 2000u);
    EXPECT_EQ(s.position_of[2009], 9u);  // NaN equals itself by its bits
    EXPECT_TRUE(positions_unchanged(p, s, 0, p.size()));
    p[4321].y = std::nextafter(p[4321].y, 2.0f);
    EXPECT_FALSE(positions_unchanged(p, s, 4000, 5000));
    EXPECT_TRUE(positions_unchanged(p, s, 0, 4000));
}

TEST(SharedPositions, OnlyMeshesThatRepeatEnough) {
    EXPECT_FALSE(may_share_positions(100, 10));      // too small to pay for the pool's job
    EXPECT_FALSE(may_share_positions(60000, 60000));  // no more vertices than triangles
    EXPECT_TRUE(may_share_positions(60000, 20000));
    std::vector<glm::vec3> p(30000);
    for (size_t i = 0; i < p.size(); ++i) p[i] = {static_cast<float>(i < 21000 ? i : i % 1000), 0.0f, 0.0f};
    SharedPositions s;
    share_positions(p, 10000, s);  // 21000 distinct of 30000: more than two thirds
    EXPECT_FALSE(s.shares);
}

// The corners every triangle gets, shared or not, are the same records.
TEST(SharedPositions, EveryTriangleHasTheCornersOfItsOwnVertices) {
    const Mesh m = split_sphere();
    const glm::dmat4 clip = world_to_clip(Camera{}, 160, 120);
    WorkerPool pool;
    for (const int threads : {1, 2}) {
        SharedPositions sharing;
        ClipSpaceVertices own, shared;
        transform_vertices(m.positions, clip, 160, 120, pool, threads, own);
        transform_mesh(m, clip, 160, 120, pool, threads, sharing, shared);
        ASSERT_TRUE(sharing.shares);
        ASSERT_EQ(shared.triangles, &sharing.triangles);
        EXPECT_EQ(shared.window.size(), 9683u);
        for (size_t t = 0; t < m.triangles.size(); ++t)
            for (int c = 0; c < 3; ++c) {
                const uint32_t a = m.triangles[t][c], b = sharing.triangles[t][c];
                ASSERT_EQ(std::memcmp(&own.window[a], &shared.window[b], sizeof(WindowVertex)), 0) << t;
                ASSERT_EQ(std::memcmp(&own.clip[a], &shared.clip[b], sizeof(glm::dvec4)), 0) << t;
            }
    }
}

// Phong (perspective and affine, with a map_Kd and a cut-out) and Gouraud
// on the split sphere are the images of the same mesh left unshared, for
// one thread and two.
TEST(SharedPositions, ImagesAreThoseOfTheMeshsOwnVertices) {
    const Mesh split = split_sphere(), own = unshared(split);
    for (const Shading shading : {Shading::phong, Shading::gouraud})
        for (const Interpolation interp : {Interpolation::perspective, Interpolation::affine})
            for (const int threads : {1, 2}) {
                RenderContextPtr a = make_render_context(), b = make_render_context();
                const std::vector<float> shared = linear_of(scene_of(split, shading, interp, threads), *a);
                const std::vector<float> reference = linear_of(scene_of(own, shading, interp, threads), *b);
                EXPECT_TRUE(a->sharing.shares);
                EXPECT_FALSE(b->sharing.shares);
                EXPECT_TRUE(same_bits(shared, reference))
                    << static_cast<int>(shading) << " " << static_cast<int>(interp) << " " << threads;
            }
}

// A mesh changed in place between frames of one context (same arrays, same
// sizes) renders as it is now, not as the sharing first found it.
TEST(SharedPositions, PositionsChangedInPlaceAreSeen) {
    Scene s = scene_of(split_sphere(), Shading::phong, Interpolation::perspective, 2);
    RenderContextPtr ctx = make_render_context();
    linear_of(s, *ctx);
    ASSERT_TRUE(ctx->sharing.shares);
    // Pull every corner of the first 3000 triangles halfway to the centre:
    // their positions no longer equal their neighbours'.
    for (size_t v = 0; v < 9000; ++v) s.mesh.positions[v] *= 0.5f;
    const std::vector<float> changed = linear_of(s, *ctx);
    RenderContextPtr fresh = make_render_context();
    EXPECT_TRUE(same_bits(changed, linear_of(s, *fresh)));
    // And the triangles renumbered in place too.
    std::swap(s.mesh.triangles[10], s.mesh.triangles[15000]);
    const std::vector<float> swapped = linear_of(s, *ctx);
    RenderContextPtr fresh2 = make_render_context();
    EXPECT_TRUE(same_bits(swapped, linear_of(s, *fresh2)));
}
