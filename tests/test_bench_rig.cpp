// test_bench_rig.cpp — the llvmpipe benchmark rig (src/cli/bench_rig.hpp)
// that `shadelab bench` and `make bench-llvmpipe` share. The GL side of the
// yardstick (tests/bench/bench_llvmpipe.cpp) hard-codes what it reads of a
// floor scene: exactly 2 point lights, one material on every triangle, the
// default camera, Blinn-Phong without normalisation or two-sided lighting.
// These tests pin that contract, so a change to the rig that the GL shaders
// would not follow fails here (no GL needed).
#include <gtest/gtest.h>

#include <cmath>

#include "cli/bench_rig.hpp"
#include "shadelab/render.hpp"

using namespace shadelab;

TEST(BenchRig, FloorScenesInTheOrderOfTheFloorTable) {
    const std::vector<cli::FloorScene> rows = cli::floor_scenes(nullptr);
    ASSERT_EQ(rows.size(), 7u);  // bench.cpp's llvmpipe_floor_ms has one more entry, the bunny
    EXPECT_EQ(rows[0].shading, Shading::phong);
    EXPECT_EQ(rows[1].shading, Shading::flat);
    for (size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].cull, i == 6) << rows[i].name;
    const cli::MeshMaker bunny = [] { return cli::full_image_triangle(); };
    const std::vector<cli::FloorScene> with = cli::floor_scenes(&bunny);
    ASSERT_EQ(with.size(), 8u);
    EXPECT_EQ(with.back().name, "bunny 69k");
}

TEST(BenchRig, FloorSceneIsWhatTheGlShadersAssume) {
    const Scene s = cli::bench_scene(make_uv_sphere_with_about(2000), 1920, 1080, Shading::phong, 2, false, 2);
    ASSERT_EQ(s.settings.point_lights.size(), 2u);
    EXPECT_TRUE(s.settings.directional_lights.empty());
    EXPECT_TRUE(s.settings.area_lights.empty());
    ASSERT_EQ(s.mesh.materials.size(), 1u);
    for (uint32_t m : s.mesh.material_of) EXPECT_EQ(m, 0u);
    EXPECT_EQ(s.settings.reflection, Reflection::blinn);
    EXPECT_FALSE(s.settings.normalized);
    EXPECT_FALSE(s.settings.two_sided);
    EXPECT_FALSE(s.settings.srgb);
    EXPECT_FALSE(s.settings.shadows);
    EXPECT_EQ(s.settings.camera.eye, Camera{}.eye);
    EXPECT_EQ(s.settings.camera.fov_deg, 45.0);
    EXPECT_EQ(s.mesh.materials[0].ns, cli::bench_material().ns);
    // More lights come from the rig's extra six, in order.
    EXPECT_EQ(cli::bench_scene(cli::full_image_triangle(), 64, 48, Shading::phong, 8, false, 1)
                  .settings.point_lights.size(), 8u);
}

// The full-image triangle covers every pixel of the wide image the floor
// rows use (coverage is what the yardstick compares first).
TEST(BenchRig, FullImageTriangleCoversTheWideImage) {
    const Scene s = cli::bench_scene(cli::full_image_triangle(), 192, 108, Shading::phong, 2, false, 1);
    RenderStats st;
    render(s, &st);
    EXPECT_EQ(st.pixels_covered, 192u * 108u);
}
