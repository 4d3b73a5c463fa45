// test_render.cpp — the frame end to end: z-buffer, shading modes,
// culling, determinism, the effect plan, transforms and output encoding.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <vector>
#include <cmath>

#include "shadelab/geometry.hpp"
#include "shadelab/render.hpp"
#include "raster/transform.hpp"
#include "base/encode.hpp"

using namespace shadelab;

namespace {

Material plain(glm::vec3 kd, glm::vec3 ks = glm::vec3(0.0f), float ns = 32.0f, glm::vec3 ka = glm::vec3(0.0f)) {
    Material m;
    m.kd = kd;
    m.ks = ks;
    m.ns = ns;
    m.ka = ka;
    return m;
}

// A quad in the plane z = z, from (x0,y0) to (x1,y1), facing +Z, one material.
void add_quad(Mesh& mesh, float x0, float y0, float x1, float y1, float z, const Material& mat) {
    const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(), {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}});
    mesh.normals.insert(mesh.normals.end(), 4, glm::vec3(0, 0, 1));
    const uint32_t m = static_cast<uint32_t>(mesh.materials.size());
    mesh.materials.push_back(mat);
    mesh.triangles.push_back({base, base + 1, base + 2});
    mesh.triangles.push_back({base, base + 2, base + 3});
    mesh.material_of.insert(mesh.material_of.end(), 2, m);
}

Scene base_scene(int w = 64, int h = 48) {
    Scene s;
    s.settings.width = w;
    s.settings.height = h;
    s.settings.camera_given = true;
    s.settings.ambient = glm::vec3(0.0f);
    s.settings.background = glm::vec3(0.0f);
    s.settings.lights_given = true;
    return s;
}

const uint8_t* pixel(const Image& img, int x, int y) { return img.at(x, y); }

}  // namespace

TEST(Transform, ViewAndProjectionHandValues) {
    Camera cam;  // eye (0,0,3) looking at the origin
    const glm::dmat4 v = view_matrix(cam);
    const glm::dvec4 origin = v * glm::dvec4(0, 0, 0, 1);
    EXPECT_NEAR(origin.z, -3.0, 1e-12);  // in front of the camera is -Z
    const glm::dmat4 p = projection_matrix(cam, 200, 100);
    const double f = 1.0 / std::tan(glm::radians(45.0) / 2);
    EXPECT_NEAR(p[1][1], f, 1e-12);
    EXPECT_NEAR(p[0][0], f / 2.0, 1e-12);  // aspect 2
    // A point on the near plane maps to z_ndc = -1, on the far plane to +1.
    const glm::dvec4 n = p * glm::dvec4(0, 0, -cam.near, 1), fr = p * glm::dvec4(0, 0, -cam.far, 1);
    EXPECT_NEAR(n.z / n.w, -1.0, 1e-12);
    EXPECT_NEAR(fr.z / fr.w, 1.0, 1e-9);
    EXPECT_NEAR(n.w, cam.near, 1e-15);  // w = distance along the view axis
}

TEST(ZBuffer, NearerSurfaceWinsInEitherOrder) {
    for (int order = 0; order < 2; ++order) {
        Scene s = base_scene();
        s.settings.ambient = glm::vec3(1.0f);
        const Material red = plain(glm::vec3(0), glm::vec3(0), 1, {1, 0, 0}), blue = plain(glm::vec3(0), glm::vec3(0), 1, {0, 0, 1});
        if (order == 0) {
            add_quad(s.mesh, -1, -1, 1, 1, 0.0f, red);
            add_quad(s.mesh, -1, -1, 1, 1, 0.5f, blue);
        } else {
            add_quad(s.mesh, -1, -1, 1, 1, 0.5f, blue);
            add_quad(s.mesh, -1, -1, 1, 1, 0.0f, red);
        }
        const Image img = render(s);
        const uint8_t* c = pixel(img, 32, 24);
        EXPECT_EQ(c[0], 0);
        EXPECT_EQ(c[2], 255) << "order " << order;
    }
}

TEST(ZBuffer, NearCoincidentSurfacesResolveAtRealisticNearFar) {
    // Surfaces 1e-4 apart, 3 units away, near 0.1 far 100 (ratio 1000).
    for (int order = 0; order < 2; ++order) {
        Scene s = base_scene(128, 96);
        s.settings.ambient = glm::vec3(1.0f);
        const Material red = plain(glm::vec3(0), glm::vec3(0), 1, {1, 0, 0}), blue = plain(glm::vec3(0), glm::vec3(0), 1, {0, 0, 1});
        const float gap = 1e-4f;
        if (order == 0) {
            add_quad(s.mesh, -5, -5, 5, 5, 0.0f, red);
            add_quad(s.mesh, -5, -5, 5, 5, gap, blue);
        } else {
            add_quad(s.mesh, -5, -5, 5, 5, gap, blue);
            add_quad(s.mesh, -5, -5, 5, 5, 0.0f, red);
        }
        const Image img = render(s);
        int wrong = 0;
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) wrong += pixel(img, x, y)[2] != 255;
        EXPECT_EQ(wrong, 0) << "order " << order;
    }
}

TEST(ShadingModes, FlatGivesOneColourPerTriangleLitAtCentroid) {
    Scene s = base_scene(96, 96);
    s.settings.shading = Shading::flat;
    s.settings.point_lights = {{{0.3f, 0.2f, 0.8f}, glm::vec3(1.0f)}};
    const Material m = plain(glm::vec3(0.8f));
    // One triangle facing the camera; its centroid is (0, -1/3, 0).
    s.mesh.positions = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};
    s.mesh.normals = {glm::normalize(glm::vec3(-1, 0, 1)), glm::normalize(glm::vec3(1, 0, 1)), {0, 0, 1}};
    s.mesh.triangles = {{0, 1, 2}};
    s.mesh.material_of = {0};
    s.mesh.materials = {m};
    std::vector<glm::vec3> lin;
    render(s, nullptr, &lin);
    // Hand value at the centroid with the face normal (0,0,1).
    const glm::vec3 c(0.0f, -1.0f / 3.0f, 0.0f), lp(0.3f, 0.2f, 0.8f);
    const glm::vec3 d = lp - c;
    const float want = 0.8f * (d.z / glm::length(d)) / glm::dot(d, d);
    int covered = 0;
    for (const glm::vec3& v : lin)
        if (v != glm::vec3(0.0f)) {
            ++covered;
            EXPECT_NEAR(v.r, want, 1e-6f);
        }
    EXPECT_GT(covered, 500);
}

TEST(ShadingModes, GouraudIsPerspectiveCorrectInterpolationOfVertexColours) {
    // A tilted triangle; each vertex gets a different colour from a light.
    Scene s = base_scene(128, 128);
    s.settings.shading = Shading::gouraud;
    s.settings.point_lights = {{{-1.0f, 1.5f, 1.0f}, glm::vec3(2.0f)}};
    s.mesh.positions = {{-1.2f, -1.0f, -1.5f}, {1.2f, -1.0f, 0.5f}, {0.0f, 1.1f, -0.5f}};
    s.mesh.normals = {glm::normalize(glm::vec3(-1, 0, 2)), glm::normalize(glm::vec3(1, -0.5f, 2)),
                      glm::normalize(glm::vec3(0, 1, 1))};
    s.mesh.triangles = {{0, 1, 2}};
    s.mesh.material_of = {0};
    s.mesh.materials = {plain(glm::vec3(0.7f))};
    std::vector<glm::vec3> lin;
    render(s, nullptr, &lin);
    // Vertex colours by hand (Lambert, inverse square, clamped to [0,1]).
    glm::vec3 vc[3];
    for (int k = 0; k < 3; ++k) {
        const glm::vec3 d = s.settings.point_lights[0].position - s.mesh.positions[k];
        const float e = 2.0f / glm::dot(d, d);
        vc[k] = glm::vec3(std::min(1.0f, 0.7f * e * std::max(0.0f, glm::dot(s.mesh.normals[k], glm::normalize(d)))));
    }
    // For each pixel centre: intersect the eye ray with the triangle's plane
    // and take the exact barycentric coordinates of the hit.
    const glm::dmat4 inv = glm::inverse(world_to_clip(s.settings.camera, 128, 128));
    const glm::dvec3 a(s.mesh.positions[0]), b(s.mesh.positions[1]), c(s.mesh.positions[2]);
    const glm::dvec3 n = glm::cross(b - a, c - a);
    int checked = 0;
    double worst = 0;
    for (int row = 0; row < 128; ++row)
        for (int x = 0; x < 128; ++x) {
            const glm::vec3 got = lin[static_cast<size_t>(row) * 128 + x];
            if (got == glm::vec3(0.0f)) continue;
            const double nx = (x + 0.5) / 64.0 - 1.0, ny = (127 - row + 0.5) / 64.0 - 1.0;
            glm::dvec4 p0 = inv * glm::dvec4(nx, ny, -1, 1), p1 = inv * glm::dvec4(nx, ny, 1, 1);
            const glm::dvec3 o = glm::dvec3(p0) / p0.w, e = glm::dvec3(p1) / p1.w;
            const double t = glm::dot(a - o, n) / glm::dot(e - o, n);
            const glm::dvec3 hit = o + t * (e - o);
            const double area = glm::dot(n, n);
            const double b1 = glm::dot(glm::cross(hit - a, c - a), n) / area;
            const double b2 = glm::dot(glm::cross(b - a, hit - a), n) / area;
            const double want = (1 - b1 - b2) * vc[0].r + b1 * vc[1].r + b2 * vc[2].r;
            worst = std::max(worst, std::abs(want - got.r));
            ++checked;
        }
    EXPECT_GT(checked, 2000);
    EXPECT_LT(worst, 2e-4);
}

TEST(ShadingModes, PhongShowsHighlightInsideBigTriangleThatGouraudMisses) {
    // A big square of two triangles; the highlight is at its centre, far
    // from every vertex.
    auto make = [](Shading mode) {
        Scene s = base_scene(96, 96);
        s.settings.shading = mode;
        s.settings.point_lights = {{{0.0f, 0.0f, 2.0f}, glm::vec3(4.0f)}};
        add_quad(s.mesh, -1, -1, 1, 1, 0.0f, plain(glm::vec3(0.1f), glm::vec3(0.8f), 200.0f));
        return s;
    };
    std::vector<glm::vec3> phong, gouraud;
    render(make(Shading::phong), nullptr, &phong);
    render(make(Shading::gouraud), nullptr, &gouraud);
    const size_t centre = 48 * 96 + 48;
    EXPECT_GT(phong[centre].r, 0.5f);
    EXPECT_LT(gouraud[centre].r, 0.1f);
}

TEST(Faces, CullingDropsBackFacesOnly) {
    for (bool cull : {false, true}) {
        Scene s = base_scene();
        s.settings.cull = cull;
        s.settings.ambient = glm::vec3(1.0f);
        add_quad(s.mesh, -1, -1, 1, 1, 0.0f, plain(glm::vec3(0), glm::vec3(0), 1, {1, 1, 1}));
        std::swap(s.mesh.triangles[0].y, s.mesh.triangles[0].z);  // first triangle now clockwise
        RenderStats st;
        render(s, &st);
        EXPECT_EQ(st.triangles_culled, cull ? 1u : 0u);
        EXPECT_EQ(st.pixels_covered > 0, true);
    }
}

TEST(Faces, TwoSidedLightsBackFacesWithFlippedNormal) {
    // The camera looks at the back of a quad lit from behind the quad (the camera's side).
    for (bool two_sided : {false, true}) {
        Scene s = base_scene();
        s.settings.two_sided = two_sided;
        s.settings.point_lights = {{{0, 0, 2}, glm::vec3(4.0f)}};
        add_quad(s.mesh, -1, -1, 1, 1, 0.0f, plain(glm::vec3(0.5f)));
        for (auto& t : s.mesh.triangles) std::swap(t.y, t.z);  // faces away from the camera
        for (auto& n : s.mesh.normals) n = -n;                 // normals point away too
        std::vector<glm::vec3> lin;
        render(s, nullptr, &lin);
        const float centre = lin[24 * 64 + 32].r;
        if (two_sided) EXPECT_GT(centre, 0.2f);
        else EXPECT_EQ(centre, 0.0f);  // one-sided: the normal faces away from the light
    }
}

TEST(Determinism, SameBytesForAnyThreadCount) {
    for (Shading mode : {Shading::flat, Shading::gouraud, Shading::phong}) {
        Scene s = base_scene(203, 117);  // odd sizes: strips and rows that do not divide evenly
        s.mesh = make_uv_sphere(48, 24);
        Mesh plane = make_plane();
        append_mesh(s.mesh, plane);
        s.settings.shading = mode;
        s.settings.ambient = glm::vec3(0.1f);
        s.settings.point_lights = {{{3, 3, 3}, {14, 13, 12}}, {{-4, 1, 2}, {3, 4, 6}}};
        s.settings.directional_lights = {{{0, -1, -1}, {0.3f, 0.3f, 0.3f}}};
        s.settings.threads = 1;
        const Image one = render(s);
        for (int threads : {2, 3, 8}) {
            s.settings.threads = threads;
            const Image many = render(s);
            EXPECT_EQ(one.rgb, many.rgb) << label(mode) << " threads " << threads;
        }
        // Repeated frames through one context as well.
        const EffectPlan plan = make_plan(s);
        RenderContextPtr ctx = make_render_context();
        const Image a = render_frame(s, plan, *ctx), b = render_frame(s, plan, *ctx);
        EXPECT_EQ(a.rgb, b.rgb);
        EXPECT_EQ(a.rgb, one.rgb);
    }
}

TEST(Determinism, LightingPassesSplitAcrossThreadsGiveTheSameBytes) {
    // Enough triangles and vertices that the flat and Gouraud lighting
    // passes really run on several workers (they stay on one below 16384).
    for (Shading mode : {Shading::flat, Shading::gouraud})
        for (bool two_sided : {false, true}) {
            Scene s = base_scene(160, 120);
            s.mesh = make_uv_sphere(220, 110);
            s.settings.shading = mode;
            s.settings.two_sided = two_sided;
            s.settings.ambient = glm::vec3(0.1f);
            s.settings.point_lights = {{{3, 3, 3}, {14, 13, 12}}, {{-4, 1, 2}, {3, 4, 6}}};
            s.settings.threads = 1;
            ASSERT_GT(s.mesh.triangles.size(), 40000u);
            const Image one = render(s);
            for (int threads : {2, 3, 5}) {
                s.settings.threads = threads;
                EXPECT_EQ(one.rgb, render(s).rgb) << label(mode) << " threads " << threads;
            }
        }
}

TEST(Plan, FlatAndGouraudLightOnlyWhatShows) {
    // A large sphere (above the light-everything-first threshold) with a
    // second one hidden behind it: the hidden one is never lit, the front
    // one only on its visible side, and the image equals the one without it.
    for (Shading mode : {Shading::flat, Shading::gouraud}) {
        Scene s = base_scene(96, 96);
        s.mesh = make_uv_sphere(200, 100);
        s.settings.shading = mode;
        s.settings.point_lights = {{{2, 2, 3}, glm::vec3(10.0f)}};
        RenderStats alone_stats, both_stats;
        const Image alone = render(s, &alone_stats);
        const size_t items = mode == Shading::flat ? s.mesh.triangles.size() : s.mesh.positions.size();
        EXPECT_GT(alone_stats.points_lit, 0u);
        EXPECT_LT(alone_stats.points_lit, items * 6 / 10) << label(mode);  // about half the sphere shows
        Mesh hidden = make_uv_sphere(200, 100);
        for (auto& p : hidden.positions) p = p * 0.5f + glm::vec3(0, 0, -3);  // behind the first
        append_mesh(s.mesh, hidden);
        EXPECT_EQ(alone.rgb, render(s, &both_stats).rgb) << label(mode);
        EXPECT_EQ(both_stats.points_lit, alone_stats.points_lit) << label(mode);
    }
}

TEST(Rows, GapsBetweenSurfacesStayBackgroundAndPixelsDoNotDependOnTheirNeighbours) {
    // A row is shaded from its first to its last covered pixel, gaps
    // included, and the gaps masked: two separate quads rendered together
    // must give each quad's own pixels and the background in between.
    for (Shading mode : {Shading::flat, Shading::gouraud, Shading::phong})
        for (bool srgb : {false, true}) {
            auto scene = [&](bool left, bool right) {
                Scene s = base_scene(120, 60);
                s.settings.shading = mode;
                s.settings.srgb = srgb;
                s.settings.background = {0.2f, 0.3f, 0.4f};
                s.settings.ambient = glm::vec3(0.1f);
                s.settings.point_lights = {{{0, 0.5f, 1.5f}, glm::vec3(3.0f)}};
                const Material m = plain(glm::vec3(0.6f), glm::vec3(0.5f), 20, glm::vec3(0.3f));
                if (left) add_quad(s.mesh, -1.6f, -0.5f, -0.6f, 0.5f, 0.0f, m);
                if (right) add_quad(s.mesh, 0.6f, -0.5f, 1.6f, 0.5f, 0.0f, m);
                return s;
            };
            const Image both = render(scene(true, true)), left = render(scene(true, false)),
                        right = render(scene(false, true));
            uint8_t bg[3];
            for (int c = 0; c < 3; ++c) bg[c] = encode_channel(glm::vec3(0.2f, 0.3f, 0.4f)[c], srgb);
            int from_left = 0, from_right = 0, gap = 0;
            for (int y = 0; y < 60; ++y)
                for (int x = 0; x < 120; ++x) {
                    const uint8_t *p = both.at(x, y), *l = left.at(x, y), *r = right.at(x, y);
                    const bool in_left = !std::equal(l, l + 3, bg), in_right = !std::equal(r, r + 3, bg);
                    const uint8_t* want = in_left ? l : (in_right ? r : bg);
                    ASSERT_TRUE(std::equal(p, p + 3, want)) << label(mode) << " srgb " << srgb << " at " << x << "," << y;
                    from_left += in_left, from_right += in_right, gap += !in_left && !in_right;
                }
            EXPECT_GT(from_left, 500);
            EXPECT_GT(from_right, 500);
            EXPECT_GT(gap, 1000);
        }
}

TEST(ShadingModes, GouraudLightsCornersWhenAVertexIsSharedByTwoMaterials) {
    // Two triangles of a quad share two vertices but not a material: each
    // must keep its own colour (a per-vertex colour would blend them).
    Scene s = base_scene();
    s.settings.shading = Shading::gouraud;
    s.settings.ambient = glm::vec3(1.0f);
    add_quad(s.mesh, -1, -1, 1, 1, 0.0f, plain(glm::vec3(0), glm::vec3(0), 1, {1, 0, 0}));
    s.mesh.materials.push_back(plain(glm::vec3(0), glm::vec3(0), 1, {0, 0, 1}));
    s.mesh.material_of[1] = 1;  // same vertices, other material
    const EffectPlan plan = make_plan(s);
    EXPECT_TRUE(plan.gouraud_per_corner);
    RenderStats st;
    const Image img = render(s, &st);
    EXPECT_TRUE(st.lit_corners);
    int red = 0, blue = 0, mixed = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const uint8_t* p = img.at(x, y);
            if (p[0] == 0 && p[1] == 0 && p[2] == 0) continue;  // background
            red += p[0] == 255 && p[2] == 0;
            blue += p[2] == 255 && p[0] == 0;
            mixed += p[0] != 0 && p[2] != 0;
        }
    EXPECT_GT(red, 100);
    EXPECT_GT(blue, 100);
    EXPECT_EQ(mixed, 0);
}

TEST(Plan, SimulatesOnlyWhatTheSceneCallsFor) {
    Scene s = base_scene();
    add_quad(s.mesh, -1, -1, 1, 1, 0.0f, plain(glm::vec3(0.5f)));  // Ks = 0, Ka = 0
    s.settings.point_lights = {{{0, 0, 2}, glm::vec3(1.0f)}, {{0, 0, 2}, glm::vec3(0.0f)}, {{0, 0, 1e6f}, glm::vec3(1.0f)}};
    s.settings.ambient = glm::vec3(0.3f);
    EffectPlan p = make_plan(s);
    EXPECT_FALSE(p.specular);
    EXPECT_FALSE(p.ambient);  // every Ka is zero
    EXPECT_TRUE(p.diffuse);
    ASSERT_EQ(p.active_point_lights.size(), 1u);  // zero intensity and too far are skipped
    EXPECT_EQ(p.active_point_lights[0], 0u);
    s.mesh.materials[0].ks = glm::vec3(0.5f);
    s.mesh.materials[0].ka = glm::vec3(0.5f);
    p = make_plan(s);
    EXPECT_TRUE(p.specular);
    EXPECT_TRUE(p.ambient);
    s.settings.ambient = glm::vec3(0.0f);
    EXPECT_FALSE(make_plan(s).ambient);
    EXPECT_NE(describe_plan(p, s).find("specular"), std::string::npos);
}

TEST(Plan, SkippedLightChangesNoPixel) {
    Scene s = base_scene();
    add_quad(s.mesh, -1, -1, 1, 1, 0.0f, plain(glm::vec3(0.5f), glm::vec3(0.5f), 10));
    s.settings.point_lights = {{{0, 0, 2}, glm::vec3(1.0f)}};
    const Image a = render(s);
    s.settings.point_lights.push_back({{0, 0, 1e6f}, glm::vec3(1.0f)});
    EXPECT_EQ(make_plan(s).active_point_lights.size(), 1u);
    s.settings.srgb = false;
    const Image b = render(s);
    EXPECT_EQ(a.rgb, b.rgb);
}

TEST(Output, EncodingRoundsAndClamps) {
    EXPECT_EQ(encode_channel(0.0f, false), 0);
    EXPECT_EQ(encode_channel(1.0f, false), 255);
    EXPECT_EQ(encode_channel(7.0f, false), 255);
    EXPECT_EQ(encode_channel(-1.0f, false), 0);
    EXPECT_EQ(encode_channel(std::nanf(""), false), 0);
    EXPECT_EQ(encode_channel(std::nanf(""), true), 0);
    EXPECT_EQ(encode_channel(0.5f, false), 128);  // 127.5 rounds up
    EXPECT_EQ(encode_channel(0.499f / 255.0f, false), 0);
    // sRGB: the table agrees with the curve rounded to nearest.
    for (int i = 0; i <= 10000; ++i) {
        const float x = i / 10000.0f;
        const double want = std::floor(srgb_from_linear(x) * 255.0 + 0.5);
        EXPECT_NEAR(encode_channel(x, true), want, want == std::floor(want) ? 1.0 : 0.0) << x;
    }
    EXPECT_EQ(encode_channel(1.0f, true), 255);
    EXPECT_EQ(encode_channel(0.0031308f * 0.5f, true), static_cast<int>(12.92 * 0.0031308 * 0.5 * 255 + 0.5));
}

// The eight-lane row encoder against encode_8bit channel by channel: on
// every float in [-2^-10, 1 + 2^-7] at a stride, on each rounding point
// (k + 0.5)/255 and its neighbouring floats, on NaN, infinities, huge
// values and negative zero, for row lengths 0..40 (every tail and every
// spill of the 32-byte stores), and with the bytes after the row untouched.
TEST(Output, LinearRowMatchesChannelByChannel) {
    std::vector<float> v = {std::nanf(""), -std::nanf(""), INFINITY, -INFINITY, 3e38f, -3e38f, -0.0f, 0.0f, 1.0f};
    for (uint32_t bits = 0; bits <= 0x3f820000u; bits += 4099) v.push_back(std::bit_cast<float>(bits));
    for (uint32_t bits = 0x80000000u; bits <= 0xbf800000u; bits += 1 << 20) v.push_back(std::bit_cast<float>(bits));
    for (int k = 0; k < 256; ++k) {
        float x = (k + 0.5f) / 255.0f;
        for (int step = 0; step < 4; ++step) x = std::nextafter(x, 0.0f);
        for (int step = 0; step < 9; ++step, x = std::nextafter(x, 2.0f)) v.push_back(x);
    }
    int mismatches = 0;
    for (size_t start = 0; start + 3 * 40 <= v.size(); start += 3 * 37) {
        for (int n = (start == 0 ? 0 : 40); n <= 40; ++n) {
            std::vector<uint8_t> out(3 * 40 + 8, 0xab);
            encode_linear_row(&v[start], &v[start + 40], &v[start + 80], n, out.data());
            for (int x = 0; x < n; ++x)
                for (int c = 0; c < 3; ++c) {
                    const uint8_t want = encode_8bit<false>(v[start + 40 * c + x]);
                    const int got = out[3 * x + c];
#if defined(__SANITIZE_ADDRESS__)
                    // The sanitizer build may fuse c*255 + 0.5 in one form and not the other.
                    mismatches += std::abs(got - want) > 1;
#else
                    mismatches += got != want;
#endif
                }
            for (size_t i = 3 * n; i < out.size(); ++i) mismatches += out[i] != 0xab;
        }
    }
    EXPECT_EQ(mismatches, 0);
}

TEST(HardCases, NoNaNReachesThePixelsFromDegenerateInput) {
    Scene s = base_scene();
    s.settings.point_lights = {{{0, 0, 0}, glm::vec3(5.0f)}};  // light on the surface
    add_quad(s.mesh, -1, -1, 1, 1, 0.0f, plain(glm::vec3(0.5f), glm::vec3(0.5f), 0.0f));
    // A zero-area triangle and a triangle whose normals cancel.
    const uint32_t b = static_cast<uint32_t>(s.mesh.positions.size());
    s.mesh.positions.insert(s.mesh.positions.end(), {{0, 0, 0.5f}, {0.5f, 0, 0.5f}, {1, 0, 0.5f}});
    s.mesh.normals.insert(s.mesh.normals.end(), {{0, 0, 1}, {0, 0, -1}, {0, 0, 1}});
    s.mesh.triangles.push_back({b, b + 1, b + 2});
    s.mesh.material_of.push_back(0);
    s.mesh.positions.insert(s.mesh.positions.end(), {{-0.5f, -0.5f, 0.3f}, {0.5f, -0.5f, 0.3f}, {0, 0.5f, 0.3f}});
    s.mesh.normals.insert(s.mesh.normals.end(), {{0, 0, 1}, {0, 0, -1}, {0, 0, 0}});
    s.mesh.triangles.push_back({b + 3, b + 4, b + 5});
    s.mesh.material_of.push_back(0);
    for (Shading mode : {Shading::flat, Shading::gouraud, Shading::phong})
        for (Reflection r : {Reflection::phong, Reflection::blinn}) {
            s.settings.shading = mode;
            s.settings.reflection = r;
            RenderStats st;
            std::vector<glm::vec3> lin;
            render(s, &st, &lin);
            EXPECT_EQ(st.nonfinite_pixels, 0u);
            for (const glm::vec3& v : lin) ASSERT_TRUE(std::isfinite(v.r + v.g + v.b));
        }
}

TEST(HardCases, HugeReflectancesAndLightsNeverMakeNaNOrInf) {
    // Kd = Ks = Ka = 3e38 (finite, accepted from an MTL), a light that is zero
    // in two channels (0 * Inf would be NaN), and La near FLT_MAX.
    for (Shading mode : {Shading::flat, Shading::gouraud, Shading::phong}) {
        Scene s = base_scene();
        s.settings.shading = mode;
        s.settings.ambient = glm::vec3(2e38f);
        s.settings.directional_lights = {{{0, 0, -1}, {1, 0, 0}}};
        s.settings.point_lights = {{{0, 0, 1e-3f}, glm::vec3(3e38f)}};
        add_quad(s.mesh, -1, -1, 1, 1, 0.0f, plain(glm::vec3(3e38f), glm::vec3(3e38f), 5, glm::vec3(3e38f)));
        RenderStats st;
        std::vector<glm::vec3> lin;
        render(s, &st, &lin);
        EXPECT_EQ(st.nonfinite_pixels, 0u) << label(mode);
        for (const glm::vec3& v : lin)
            ASSERT_TRUE(std::isfinite(v.r) && std::isfinite(v.g) && std::isfinite(v.b)) << label(mode);
    }
}

TEST(Stats, ClippedBackFacesAreCulledAndOffscreenTrianglesCountAsOutside) {
    // A back-facing triangle through the near plane: culled (and counted) as
    // a whole, exactly like one that needs no clipping.
    Scene s = base_scene();
    s.settings.cull = true;
    s.settings.ambient = glm::vec3(1.0f);
    s.mesh.positions = {{-1, -1, 2.0f}, {0, 1, 3.5f}, {1, -1, 2.0f}};  // clockwise seen from the eye, crosses near
    s.mesh.normals.assign(3, glm::vec3(0, 0, 1));
    s.mesh.triangles = {{0, 1, 2}};
    s.mesh.material_of = {0};
    s.mesh.materials = {plain(glm::vec3(0.5f), glm::vec3(0), 1, glm::vec3(1))};
    RenderStats st;
    render(s, &st);
    EXPECT_EQ(st.triangles_culled, 1u);
    EXPECT_EQ(st.triangles_clipped, 0u);
    EXPECT_EQ(st.pixels_covered, 0u);
    s.settings.cull = false;
    render(s, &st);
    EXPECT_EQ(st.triangles_clipped, 1u);
    EXPECT_GT(st.pixels_covered, 0u);

    // A sphere beside the view (inside the guard band, outside the image).
    Scene off = base_scene();
    off.mesh = make_uv_sphere(8, 6);
    off.settings.camera.target = {5, 0, 0};
    off.settings.point_lights = {{{0, 0, 3}, glm::vec3(1.0f)}};
    render(off, &st);
    EXPECT_EQ(st.pixels_covered, 0u);
    EXPECT_EQ(st.triangles_outside, off.mesh.triangles.size());
}

TEST(Clipping, CameraInsideAClosedMeshCoversEveryPixel) {
    Scene s = base_scene(80, 60);
    s.mesh = make_uv_sphere(32, 16);
    for (auto& n : s.mesh.normals) n = -n;
    s.settings.camera.eye = {0.1, 0.05, 0.2};  // inside the unit sphere
    s.settings.camera.target = {0, 0, -1};
    s.settings.point_lights = {{{0, 0, 0}, glm::vec3(1.0f)}};
    RenderStats st;
    render(s, &st);
    EXPECT_EQ(st.pixels_covered, 80u * 60u);
    EXPECT_GT(st.triangles_clipped + st.triangles_outside, 0u);
    EXPECT_EQ(st.nonfinite_pixels, 0u);
}
