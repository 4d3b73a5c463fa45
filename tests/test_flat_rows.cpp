// test_flat_rows.cpp — the flat row shader (shade_rows.cpp, flat_row: blocks
// of 16 pixels of one tag stored whole, mixed blocks pixel by pixel) against
// the general row path, which a frame asked for its linear radiance takes.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "shadelab/geometry.hpp"
#include "shadelab/render.hpp"

using namespace shadelab;

namespace {

Material flat_material(glm::vec3 kd) {
    Material m;
    m.kd = kd, m.ks = glm::vec3(0.4f), m.ns = 20.0f, m.ka = glm::vec3(0.2f);
    return m;
}

// A quad from (x0, y0) to (x1, y1) in the plane z, facing +z (or -z: seen
// from the back).
void add_quad(Mesh& mesh, float x0, float y0, float x1, float y1, float z, bool facing, const Material& mat) {
    const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(), {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}});
    mesh.normals.insert(mesh.normals.end(), 4, glm::vec3(0, 0, facing ? 1.0f : -1.0f));
    const uint32_t m = static_cast<uint32_t>(mesh.materials.size());
    mesh.materials.push_back(mat);
    if (facing) mesh.triangles.push_back({base, base + 1, base + 2}), mesh.triangles.push_back({base, base + 2, base + 3});
    else mesh.triangles.push_back({base, base + 2, base + 1}), mesh.triangles.push_back({base, base + 3, base + 2});
    mesh.material_of.insert(mesh.material_of.end(), 2, m);
}

// One scene of the test: a dense sphere (runs of a few pixels) in front
// of quads (whole-row runs, edges at any x), some seen from the back, on a
// background, in a w x h image.
Scene flat_scene(std::mt19937& rng, int w, int h, bool two_sided, bool srgb) {
    Scene s;
    s.settings.width = w, s.settings.height = h;
    s.settings.camera_given = true, s.settings.lights_given = true;
    s.settings.shading = Shading::flat;
    s.settings.two_sided = two_sided, s.settings.srgb = srgb;
    s.settings.background = {0.2f, 0.3f, 0.4f};
    s.settings.ambient = glm::vec3(0.1f);
    s.settings.point_lights = {{{1, 2, 3}, {9, 8, 7}}};
    std::uniform_real_distribution<float> at(-2.5f, 2.5f), size(0.05f, 3.0f);
    for (int q = 0; q < 6; ++q) {
        const float x = at(rng), y = at(rng);
        add_quad(s.mesh, x, y, x + size(rng), y + size(rng), -0.1f * static_cast<float>(q), rng() % 3 != 0,
                 flat_material(glm::vec3(0.1f * static_cast<float>(q + 1), 0.5f, 0.9f)));
    }
    if (rng() % 2) {
        Mesh sphere = make_uv_sphere(40, 20);
        for (glm::vec3& p : sphere.positions) p = 0.6f * p + glm::vec3(at(rng) * 0.3f, 0.0f, 0.5f);
        append_mesh(s.mesh, sphere);
    }
    return s;
}

}  // namespace

// flat_row gives the bytes and counts of the general row path (the same
// triangle colours, encoded per pixel there), in images 1 to 70 pixels
// wide (rows shorter than a block, rows that end inside a block or on its
// edge: W = 16, 17, 32, 33 are all reached), and 1920 wide; one- and
// two-sided, linear and sRGB encoding, back faces, runs of one pixel to
// whole rows.
TEST(FlatRows, BlocksGiveTheGeneralPathsBytes) {
    std::mt19937 rng(29);
    for (int image = 0; image < 160; ++image) {
        const int w = image % 20 == 19 ? 1920 : 1 + image % 70, h = 1 + static_cast<int>(rng() % 40);
        const Scene s = flat_scene(rng, w, h, image % 2 == 0, image % 3 == 0);
        RenderStats rows, general;
        const Image flat = render(s, &rows);
        std::vector<glm::vec3> linear;
        const Image reference = render(s, &general, &linear);
        ASSERT_EQ(flat.rgb, reference.rgb) << "image " << image << " " << w << "x" << h;
        EXPECT_EQ(rows.pixels_covered, general.pixels_covered) << image;
        EXPECT_EQ(rows.nonfinite_pixels, general.nonfinite_pixels) << image;
    }
}
