// test_textured.cpp — texture maps end to end: MTL map statements, material
// binding, the textured row shaders of every shading mode, cut-outs, normal
// maps, exact footprints, determinism, and the real textured models.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "raster/raster.hpp"
#include "raster/screen_gradients.hpp"
#include "raster/transform.hpp"
#include "shadelab/error.hpp"
#include "shadelab/image.hpp"
#include "shadelab/obj_load.hpp"
#include "shadelab/plan.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene.hpp"
#include "shadelab/scene_file.hpp"
#include "temp_dir.hpp"

namespace shadelab {
namespace {

void write_text(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

// A PNG of w x h pixels, row 0 at the top, from a colour per pixel.
template <class Colour>
void write_texture(const std::string& path, int w, int h, Colour&& colour) {
    Image img;
    img.width = w, img.height = h;
    img.rgb.resize(static_cast<size_t>(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const glm::ivec3 c = colour(x, y);
            for (int k = 0; k < 3; ++k) img.at(x, y)[k] = static_cast<uint8_t>(c[k]);
        }
    write_png(path, img);
}

// The unit quad z = 0, corners (-1,-1)..(1,1), vt (0,0) at the bottom left.
const char* quad_obj =
    "mtllib quad.mtl\nusemtl tex\n"
    "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
    "f 1/1/1 2/2/1 3/3/1 4/4/1\n";

// A scene that shows the quad filling most of a 64x64 image, lit head-on
// by a white directional light: a pixel is Kd x texel (linear output).
std::string quad_scene(const std::string& shading, const std::string& extra = "") {
    return "size 64 64\nbackground 0 0 0\ncamera eye 0 0 2.5 target 0 0 0 up 0 1 0 fov 45 near 0.1 far 100\n"
           "model quad.obj\nambient 0 0 0\nlight directional direction 0 0 -1 radiance 1 1 1\n"
           "shading " + shading + "\n" + extra;
}

Scene load(const std::string& dir, const std::string& scn, std::vector<std::string>* warnings = nullptr) {
    write_text(dir + "/s.scn", scn);
    std::vector<std::string> local;
    return load_scene(parse_scene_file(dir + "/s.scn"), warnings ? warnings : &local);
}

// A 2x2 texture: red, green on the top row; blue, white below.
glm::ivec3 quadrant_colour(int x, int y) {
    static const glm::ivec3 c[2][2] = {{{255, 0, 0}, {0, 255, 0}}, {{0, 0, 255}, {255, 255, 255}}};
    return c[y][x];
}

void expect_pixel(const Image& img, int x, int y, glm::ivec3 want, int tolerance = 1) {
    const uint8_t* p = img.at(x, y);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(p[k], want[k], tolerance) << "pixel " << x << "," << y << " channel " << k;
}

TEST(Textured, QuadrantsLandWhereTheImageHasThemInEveryShadingMode) {
    TempDir dir("shadelab_tex_");
    write_texture(dir.path() + "/t.png", 2, 2, quadrant_colour);
    write_text(dir.path() + "/quad.obj", quad_obj);
    write_text(dir.path() + "/quad.mtl", "newmtl tex\nKd 1 1 1\nKs 0 0 0\nKa 0 0 0\nmap_Kd t.png\n");
    for (const char* mode : {"phong", "gouraud", "flat"}) {
        const Scene s = load(dir.path(), quad_scene(mode, "filter nearest\n"));
        ASSERT_TRUE(make_plan(s).textured) << mode;
        const Image img = render(s);
        // Image row 0 is the top: the texture's top row (red, green) shows there.
        expect_pixel(img, 20, 20, {255, 0, 0});
        expect_pixel(img, 44, 20, {0, 255, 0});
        expect_pixel(img, 20, 44, {0, 0, 255});
        expect_pixel(img, 44, 44, {255, 255, 255});
    }
}

TEST(Textured, MapOptionsScaleOffsetAndClamp) {
    TempDir dir("shadelab_tex_");
    write_texture(dir.path() + "/t.png", 2, 2, quadrant_colour);
    write_text(dir.path() + "/quad.obj", quad_obj);
    // -s 2 2 repeats the image twice across the quad: the pixel near the
    // image's top-left is red again one tile later.
    write_text(dir.path() + "/quad.mtl", "newmtl tex\nKd 1 1 1\nKs 0 0 0\nKa 0 0 0\nmap_Kd -s 2 2 1 t.png\n");
    const Image tiled = render(load(dir.path(), quad_scene("phong", "filter nearest\n")));
    expect_pixel(tiled, 14, 14, {255, 0, 0});
    expect_pixel(tiled, 26, 14, {0, 255, 0});
    expect_pixel(tiled, 38, 14, {255, 0, 0});
    // -clamp on with -s 2 2: beyond s = 1 the edge texel repeats.
    write_text(dir.path() + "/quad.mtl",
               "newmtl tex\nKd 1 1 1\nKs 0 0 0\nKa 0 0 0\nmap_Kd -clamp on -s 2 2 1 t.png\n");
    const Image clamped = render(load(dir.path(), quad_scene("phong", "filter nearest\n")));
    expect_pixel(clamped, 38, 14, {0, 255, 0});
    expect_pixel(clamped, 50, 14, {0, 255, 0});
}

TEST(Textured, WindowsPathsSpacesAndMissingImages) {
    TempDir dir("shadelab_tex_");
    std::filesystem::create_directories(dir.path() + "/sub dir");
    write_texture(dir.path() + "/sub dir/my tex.png", 2, 2, quadrant_colour);
    write_text(dir.path() + "/quad.obj", quad_obj);
    write_text(dir.path() + "/quad.mtl", "newmtl tex\nKd 1 1 1\nmap_Kd .\\sub dir\\my tex.png\r\nnewmtl other\nKd 0.5 0.5 0.5\nmap_Ks gone.png\n");
    std::vector<std::string> warnings;
    const Mesh mesh = load_obj(dir.path() + "/quad.obj", {}, &warnings);
    ASSERT_EQ(mesh.textures.size(), 1u);
    EXPECT_TRUE(mesh.materials[0].map_kd.present());
    EXPECT_EQ(mesh.textures[0]->levels[0].width, 2);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("quad.mtl:6"), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("map_Ks"), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("constant"), std::string::npos) << warnings[0];
    EXPECT_FALSE(mesh.materials[1].map_ks.present());
}

TEST(Textured, MapKdWithoutKdShowsTheTextureAsItIs) {
    TempDir dir("shadelab_tex_");
    write_texture(dir.path() + "/t.png", 1, 1, [](int, int) { return glm::ivec3(255); });
    write_text(dir.path() + "/quad.obj", quad_obj);
    write_text(dir.path() + "/quad.mtl", "newmtl tex\nmap_Kd t.png\nnewmtl plain\n");
    std::vector<std::string> warnings;
    const Mesh mesh = load_obj(dir.path() + "/quad.obj", {}, &warnings);
    EXPECT_EQ(mesh.materials[0].kd, glm::vec3(1.0f));
    EXPECT_EQ(mesh.materials[1].kd, glm::vec3(0.0f));  // no Kd and no map: Kd 0, as before
}

TEST(Textured, UntexturedScenesDoNoTextureWork) {
    TempDir dir("shadelab_tex_");
    write_text(dir.path() + "/quad.obj", quad_obj);
    write_text(dir.path() + "/quad.mtl", "newmtl tex\nKd 1 1 1\n");
    const EffectPlan plan = make_plan(load(dir.path(), quad_scene("phong")));
    EXPECT_FALSE(plan.textured);
    EXPECT_FALSE(plan.cutout);
    EXPECT_TRUE(plan.used_textures.empty());
}

TEST(Textured, CutOutShowsWhatIsBehind) {
    TempDir dir("shadelab_tex_");
    // Alpha from the red channel of a grey map: left half 0 (a hole), right half 1.
    write_texture(dir.path() + "/a.png", 2, 1, [](int x, int) { return glm::ivec3(x == 0 ? 0 : 255); });
    write_text(dir.path() + "/quad.obj",
               "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv -2 -2 -1\nv 2 -2 -1\nv 2 2 -1\nv -2 2 -1\n"
               "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
               "usemtl leaf\nf 1/1/1 2/2/1 3/3/1 4/4/1\nusemtl wall\nf 5/1/1 6/2/1 7/3/1 8/4/1\n");
    write_text(dir.path() + "/quad.mtl",
               "newmtl leaf\nKd 1 0 0\nKs 0 0 0\nKa 0 0 0\nmap_d a.png\nnewmtl wall\nKd 0 0 1\nKs 0 0 0\nKa 0 0 0\n");
    for (const char* mode : {"phong", "flat"}) {
        const Scene s = load(dir.path(), quad_scene(mode, "filter nearest\n"));
        EXPECT_TRUE(make_plan(s).cutout);
        const Image img = render(s);
        expect_pixel(img, 20, 32, {0, 0, 255});  // through the hole: the wall
        expect_pixel(img, 44, 32, {255, 0, 0});  // the leaf
    }
}

// A normal map whose every texel says "tilted by 30 degrees about +Y"
// shades a flat quad exactly as a quad whose normals are so tilted.
TEST(Textured, NormalMapOfAConstantTiltEqualsTheTiltedNormal) {
    TempDir dir("shadelab_tex_");
    const double a = glm::radians(30.0);
    const glm::dvec3 tilt(std::sin(a), 0.0, std::cos(a));  // tangent space: +X is +u
    const glm::ivec3 texel(glm::round((tilt * 0.5 + 0.5) * 255.0));
    write_texture(dir.path() + "/n.png", 1, 1, [&](int, int) { return texel; });
    const glm::dvec3 decoded = glm::dvec3(texel) / 255.0 * 2.0 - 1.0;
    const glm::dvec3 n = glm::normalize(decoded);
    write_text(dir.path() + "/quad.obj", quad_obj);
    write_text(dir.path() + "/quad.mtl", "newmtl tex\nKd 1 1 1\nKs 0 0 0\nKa 0 0 0\nnorm n.png\n");
    const std::string light = "light directional direction -0.6 0 -0.8 radiance 1 1 1\n";
    std::string scn = quad_scene("phong", "filter nearest\n");
    scn.replace(scn.find("light directional"), std::string("light directional direction 0 0 -1 radiance 1 1 1\n").size(), light);
    std::vector<glm::vec3> mapped, tilted;
    render(load(dir.path(), scn), nullptr, &mapped);
    char vn[128];
    std::snprintf(vn, sizeof vn, "vn %.9f %.9f %.9f\n", n.x, n.y, n.z);
    std::string obj = quad_obj;
    obj.replace(obj.find("vn 0 0 1\n"), 9, vn);
    write_text(dir.path() + "/quad.obj", obj);
    write_text(dir.path() + "/quad.mtl", "newmtl tex\nKd 1 1 1\nKs 0 0 0\nKa 0 0 0\n");
    render(load(dir.path(), scn), nullptr, &tilted);
    const size_t centre = 32 * 64 + 32;
    EXPECT_GT(mapped[centre].r, 0.5f);
    EXPECT_NEAR(mapped[centre].r, tilted[centre].r, 1e-4f);
}

TEST(Textured, ImagesAreTheSameForAnyThreadCount) {
    TempDir dir("shadelab_tex_");
    write_texture(dir.path() + "/t.png", 37, 23, [](int x, int y) { return glm::ivec3(7 * x % 256, 11 * y % 256, (x ^ y) * 5 % 256); });
    write_text(dir.path() + "/quad.obj", quad_obj);
    write_text(dir.path() + "/quad.mtl", "newmtl tex\nKd 1 1 1\nKs 0.5 0.5 0.5\nmap_Kd t.png\nmap_Ks t.png\n");
    for (const char* filter : {"trilinear", "anisotropic"}) {
        std::string scn = quad_scene("phong", std::string("filter ") + filter + "\n");
        scn.replace(scn.find("eye 0 0 2.5"), 11, "eye 0 -2 1");
        scn += "threads 1\n";
        const Image one = render(load(dir.path(), scn));
        scn.replace(scn.find("threads 1"), 9, "threads 2");
        const Image two = render(load(dir.path(), scn));
        EXPECT_EQ(one.rgb, two.rgb) << filter;
    }
}

// The footprint comes from exact derivatives: on a tilted triangle they
// match finite differences of the perspective-correct barycentrics.
TEST(Textured, ScreenGradientsMatchFiniteDifferences) {
    Camera cam;
    cam.eye = {0.3, -2.0, 1.2};
    const int W = 200, H = 150;
    const glm::dmat4 M = world_to_clip(cam, W, H);
    const glm::dvec4 c0 = M * glm::dvec4(-1, -1, 0, 1), c1 = M * glm::dvec4(1, -1, 0.2, 1), c2 = M * glm::dvec4(0, 1, -0.3, 1);
    const ScreenGradients g = screen_gradients(c0, c1, c2, W, H);
    // Barycentrics (perspective-correct) at a window point, directly.
    const auto bary = [&](double x, double y) {
        const double nx = 2.0 * x / W - 1.0, ny = 2.0 * y / H - 1.0;
        const glm::dmat3 m(c0.x, c1.x, c2.x, c0.y, c1.y, c2.y, c0.w, c1.w, c2.w);
        const glm::dvec3 c = glm::dvec3(nx, ny, 1.0) * glm::inverse(m);
        const double q = c.x + c.y + c.z;
        return glm::dvec3(q, c.y / q, c.z / q);
    };
    const double x = 100.5, y = 70.5, h = 1e-3;
    const glm::dvec3 at = bary(x, y);
    const BarycentricDerivatives d = barycentric_derivatives(g, static_cast<float>(at.x), static_cast<float>(at.y),
                                                             static_cast<float>(at.z));
    const glm::dvec3 dx = (bary(x + h, y) - bary(x - h, y)) / (2 * h), dy = (bary(x, y + h) - bary(x, y - h)) / (2 * h);
    EXPECT_NEAR(d.b1x, dx.y, 1e-4 * std::abs(dx.y) + 1e-7);
    EXPECT_NEAR(d.b2x, dx.z, 1e-4 * std::abs(dx.z) + 1e-7);
    EXPECT_NEAR(d.b1y, dy.y, 1e-4 * std::abs(dy.y) + 1e-7);
    EXPECT_NEAR(d.b2y, dy.z, 1e-4 * std::abs(dy.z) + 1e-7);
    // Seen exactly edge-on (the plane through the eye): no gradient, no NaN.
    const ScreenGradients none = screen_gradients(c0, c0, c0, W, H);
    EXPECT_EQ(none.qx, 0.0f);
    EXPECT_EQ(none.ux, 0.0f);
}

TEST(Textured, MaterialBindingByNameAndItsErrors) {
    TempDir dir("shadelab_tex_");
    write_texture(dir.path() + "/t.png", 2, 2, quadrant_colour);
    write_text(dir.path() + "/bare.obj", "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\n");
    write_text(dir.path() + "/m.mtl", "newmtl first\nKd 1 0 0\nnewmtl second\nKd 0 1 0\nmap_Kd t.png\n");
    write_text(dir.path() + "/s.scn", "model bare.obj material m.mtl:second\n");
    std::vector<std::string> warnings;
    const Scene s = load_scene(parse_scene_file(dir.path() + "/s.scn"), &warnings);
    ASSERT_EQ(s.mesh.materials.size(), 1u);
    EXPECT_EQ(s.mesh.materials[0].name, "second");
    EXPECT_TRUE(s.mesh.materials[0].map_kd.present());
    EXPECT_EQ(s.mesh.textures.size(), 1u);
    write_text(dir.path() + "/s.scn", "model bare.obj material m.mtl\n");
    EXPECT_EQ(load_scene(parse_scene_file(dir.path() + "/s.scn"), &warnings).mesh.materials[0].name, "first");
    write_text(dir.path() + "/s.scn", "model bare.obj material m.mtl:third\n");
    try {
        load_scene(parse_scene_file(dir.path() + "/s.scn"), &warnings);
        ADD_FAILURE() << "no error for a missing material";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("m.mtl"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("third"), std::string::npos) << e.what();
    }
}

// Colour spread of an image: a flat grey model has none.
double colour_spread(const Image& img) {
    double sum = 0;
    for (size_t i = 0; i + 2 < img.rgb.size(); i += 3)
        sum += std::abs(img.rgb[i] - img.rgb[i + 1]) + std::abs(img.rgb[i + 1] - img.rgb[i + 2]);
    return sum / (img.rgb.size() / 3);
}

TEST(Textured, SpiderLoadsItsFiveJpegsThroughWindowsPaths) {
    std::vector<std::string> warnings;
    const Scene s = load_scene(describe_lone_obj("../shared/models/spider/spider.obj"), &warnings);
    for (const std::string& w : warnings) EXPECT_EQ(w.find("map_"), std::string::npos) << w;
    EXPECT_EQ(s.mesh.textures.size(), 5u);
    const EffectPlan plan = make_plan(s);
    EXPECT_TRUE(plan.textured);
    EXPECT_NE(describe_plan(plan, s).find("wal67ar_small.jpg"), std::string::npos);
}

TEST(Textured, SpotSceneShowsItsTexture) {
    std::vector<std::string> warnings;
    Scene s = load_scene(parse_scene_file("models/spot.scn"), &warnings);
    EXPECT_TRUE(warnings.empty()) << warnings.front();
    s.settings.width = 160, s.settings.height = 120;
    const Image textured = render(s);
    s.mesh.materials[0].map_kd = TextureMap{};
    const Image plain = render(s);
    EXPECT_GT(colour_spread(textured), colour_spread(plain) + 2.0);
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// Degenerate UVs (every corner at the same texel), a huge -s and an
// enormous bump multiplier: the bump and normal maps fall back to the
// geometric frame, the filters to finite texels; no pixel is NaN.
TEST(Textured, DegenerateUvsAndHugeOptionsStayFinite) {
    TempDir dir("shadelab_tex_");
    write_texture(dir.path() + "/h.png", 8, 8, [](int x, int y) { return glm::ivec3((x * 37 + y * 91) % 256); });
    write_text(dir.path() + "/quad.obj",
               "mtllib quad.mtl\nusemtl tex\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0.5 0.5\nvn 0 0 1\n"
               "f 1/1/1 2/1/1 3/1/1 4/1/1\nusemtl huge\nf 1/1/1 3/1/1 2/1/1\n");
    write_text(dir.path() + "/quad.mtl",
               "newmtl tex\nKd 1 1 1\nmap_Kd h.png\nbump -bm 1e30 h.png\nnorm h.png\n"
               "newmtl huge\nKd 1 1 1\nmap_Kd -s 1e30 1e30 1 -o 1e30 -1e30 h.png\nbump -s 1e-30 1e-30 1 h.png\n");
    for (const char* filter : {"nearest", "bilinear", "trilinear", "anisotropic"})
        for (const char* mode : {"phong", "gouraud", "flat"}) {
            RenderStats st;
            render(load(dir.path(), quad_scene(mode, std::string("filter ") + filter + "\ntwo-sided on\n")), &st);
            EXPECT_EQ(st.nonfinite_pixels, 0u) << filter << " " << mode;
            EXPECT_GT(st.pixels_covered, 0u);
        }
}

}  // namespace
}  // namespace shadelab
