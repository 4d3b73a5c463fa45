// test_traced.cpp — the traced path end to end: the effect plan's flags,
// shadow rays, area lights (rect, disk, Ke mesh lights), mirrors, glass,
// dissolve, anisotropic Ward and translucent materials, determinism.
// Scenes are built in code (or from tiny OBJ/MTL files written to a temp
// dir) and compared on linear radiance (render's `linear` output).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include <glm/gtc/matrix_transform.hpp>

#include "shade/secondary.hpp"
#include "shade/shade.hpp"
#include "shade/shade_inputs.hpp"
#include "scene/area_light.hpp"
#include "scene/lights.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/obj_load.hpp"
#include "shadelab/optics.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene_file.hpp"
#include "trace/bvh.hpp"

using namespace shadelab;
namespace fs = std::filesystem;

namespace {

using Linear = std::vector<glm::vec3>;

Material material(glm::vec3 kd, glm::vec3 ks = glm::vec3(0.0f), float ns = 32.0f, glm::vec3 ka = glm::vec3(0.0f)) {
    Material m;
    m.kd = kd, m.ks = ks, m.ns = ns, m.ka = ka;
    return m;
}

// A parallelogram corner + s·e1 + t·e2 as a div×div grid, front face (and
// normal) along e1 × e2, texture u along e1 and v along e2.
void add_quad(Mesh& mesh, glm::vec3 corner, glm::vec3 e1, glm::vec3 e2, const Material& mat, int div = 1) {
    const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
    const glm::vec3 n = glm::normalize(glm::cross(e1, e2));
    if (mesh.texcoords.size() < mesh.positions.size()) mesh.texcoords.resize(mesh.positions.size(), glm::vec2(0.0f));
    for (int j = 0; j <= div; ++j)
        for (int i = 0; i <= div; ++i) {
            const float s = float(i) / div, t = float(j) / div;
            mesh.positions.push_back(corner + s * e1 + t * e2);
            mesh.normals.push_back(n);
            mesh.texcoords.push_back({s, t});
        }
    const uint32_t m = static_cast<uint32_t>(mesh.materials.size());
    mesh.materials.push_back(mat);
    const auto v = [&](int i, int j) { return base + static_cast<uint32_t>(j * (div + 1) + i); };
    for (int j = 0; j < div; ++j)
        for (int i = 0; i < div; ++i) {
            mesh.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
            mesh.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
            mesh.material_of.insert(mesh.material_of.end(), 2, m);
        }
}

// An axis-aligned box, faces outwards.
void add_box(Mesh& mesh, glm::vec3 lo, glm::vec3 hi, const Material& mat) {
    const glm::vec3 d = hi - lo;
    const glm::vec3 X(d.x, 0, 0), Y(0, d.y, 0), Z(0, 0, d.z);
    add_quad(mesh, lo, Z, Y, mat);                           // -x
    add_quad(mesh, {hi.x, lo.y, lo.z}, Y, Z, mat);           // +x
    add_quad(mesh, lo, X, Z, mat);                           // -y
    add_quad(mesh, {lo.x, hi.y, lo.z}, Z, X, mat);           // +y
    add_quad(mesh, lo, Y, X, mat);                           // -z
    add_quad(mesh, {lo.x, lo.y, hi.z}, X, Y, mat);           // +z
}

void add_sphere(Mesh& mesh, glm::vec3 centre, float radius, const Material& mat, int segments = 32) {
    Mesh s = make_uv_sphere(segments, segments / 2);
    for (glm::vec3& p : s.positions) p = centre + radius * p;
    s.materials = {mat};
    std::fill(s.material_of.begin(), s.material_of.end(), 0u);
    append_mesh(mesh, s);
}

Scene base_scene(int w, int h) {
    Scene s;
    s.settings.width = w, s.settings.height = h;
    s.settings.camera_given = true;
    s.settings.lights_given = true;
    s.settings.ambient = glm::vec3(0.0f);
    s.settings.background = glm::vec3(0.0f);
    s.settings.shading = Shading::phong;
    return s;
}

void look(Scene& s, glm::dvec3 eye, glm::dvec3 target, glm::dvec3 up, double fov, double near = 0.05, double far = 50) {
    s.settings.camera = Camera{eye, target, up, fov, near, far};
}

PointLight point_light(glm::vec3 p, glm::vec3 i, bool shadows = true) {
    PointLight l;
    l.position = p, l.intensity = i, l.shadows = shadows;
    return l;
}

AreaLight rect_light(glm::vec3 corner, glm::vec3 e1, glm::vec3 e2, glm::vec3 radiance, int samples) {
    AreaLight l;
    l.shape = AreaShape::rect;
    l.corner = corner, l.edge1 = e1, l.edge2 = e2, l.radiance = radiance, l.samples = samples;
    return l;
}

AreaLight disk_light(glm::vec3 centre, glm::vec3 normal, float radius, glm::vec3 radiance, int samples) {
    AreaLight l;
    l.shape = AreaShape::disk;
    l.center = centre, l.normal = normal, l.radius = radius, l.radiance = radiance, l.samples = samples;
    return l;
}

Linear render_linear(const Scene& s, RenderStats* st = nullptr, Image* img = nullptr) {
    Linear lin;
    Image i = render(s, st, &lin);
    if (img) *img = std::move(i);
    return lin;
}

glm::vec3 at(const Linear& lin, const Scene& s, int x, int y) { return lin[static_cast<size_t>(y) * s.settings.width + x]; }

float max_abs_diff(const Linear& a, const Linear& b) {
    float m = 0.0f;
    for (size_t i = 0; i < a.size(); ++i) {
        const glm::vec3 d = glm::abs(a[i] - b[i]);
        m = std::max(m, std::max(d.x, std::max(d.y, d.z)));
    }
    return m;
}

bool contains(const std::vector<std::string>& v, const std::string& needle) {
    return std::any_of(v.begin(), v.end(), [&](const std::string& s) { return s.find(needle) != std::string::npos; });
}

// A fresh temp directory for OBJ/MTL files, removed at the end of the test.
struct TempDir {
    fs::path path;
    explicit TempDir(const std::string& name)
        : path(fs::temp_directory_path() / ("shadelab_traced_" + name + "_" + std::to_string(::getpid()))) {
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() { fs::remove_all(path); }
    std::string write(const std::string& file, const std::string& text) const {
        std::ofstream(path / file) << text;
        return (path / file).string();
    }
};

// ---------------------------------------------------------------------
// A lit quad facing the camera: the plain scene the features are added to.
Scene plain_scene() {
    Scene s = base_scene(48, 48);
    look(s, {0, 0, 3}, {0, 0, 0}, {0, 1, 0}, 45);
    s.settings.ambient = glm::vec3(0.1f);
    add_quad(s.mesh, {-1, -1, 0}, {2, 0, 0}, {0, 2, 0}, material({0.7f, 0.7f, 0.7f}, glm::vec3(0.3f), 20, glm::vec3(0.5f)));
    s.settings.point_lights.push_back(point_light({1, 1, 2}, glm::vec3(4.0f)));
    return s;
}

struct Flags {
    bool traced, needs_bvh, shadows, secondary, extended;
};

void expect_flags(const Scene& s, Flags f) {
    const EffectPlan plan = make_plan(s);
    EXPECT_EQ(plan.traced, f.traced);
    EXPECT_EQ(plan.needs_bvh, f.needs_bvh);
    EXPECT_EQ(plan.shadows, f.shadows);
    EXPECT_EQ(plan.secondary, f.secondary);
    EXPECT_EQ(plan.extended, f.extended);
    RenderStats st;
    render(s, &st);
    EXPECT_EQ(st.bvh_nodes > 0, f.needs_bvh);
    EXPECT_EQ(st.bvh_built, f.needs_bvh);
    EXPECT_EQ(st.shadow_rays > 0, f.shadows);
    EXPECT_EQ(st.secondary_rays > 0, f.secondary);
    EXPECT_EQ(st.rays_by_depth.size(), f.secondary ? static_cast<size_t>(s.settings.max_depth) : 0u);
    EXPECT_EQ(st.nonfinite_pixels, 0u);
}

}  // namespace

// 1. The effect plan --------------------------------------------------

TEST(TracedPlan, PlainSceneTracesNothing) {
    const Scene s = plain_scene();
    expect_flags(s, {false, false, false, false, false});
    RenderStats st;
    render(s, &st);
    EXPECT_EQ(st.bvh_nodes, 0u);
    EXPECT_EQ(st.shadow_rays, 0u);
    EXPECT_EQ(st.secondary_rays, 0u);
    EXPECT_TRUE(st.light_rays.empty());
    EXPECT_TRUE(contains(make_plan(s).skipped, "shadows are off"));
}

TEST(TracedPlan, ShadowsAloneNeedTheBvh) {
    Scene s = plain_scene();
    s.settings.shadows = true;
    expect_flags(s, {true, true, true, false, false});
    RenderStats st;
    render(s, &st);
    ASSERT_EQ(st.light_rays.size(), 1u);
    EXPECT_EQ(st.light_rays[0].rays, st.shadow_rays);
}

TEST(TracedPlan, ShadowsOnButEveryLightOptedOutTraceNothing) {
    Scene s = plain_scene();
    s.settings.shadows = true;
    s.settings.point_lights[0].shadows = false;
    expect_flags(s, {false, false, false, false, false});
}

TEST(TracedPlan, AreaLightWithoutShadowsIsTracedWithoutBvh) {
    Scene s = plain_scene();
    s.settings.area_lights.push_back(rect_light({-0.5f, -0.5f, 2}, {0, 1, 0}, {1, 0, 0}, glm::vec3(1.0f), 4));
    expect_flags(s, {true, false, false, false, false});
    RenderStats st;
    render(s, &st);
    ASSERT_EQ(st.light_rays.size(), 1u);  // the area light, no shadow rays
    EXPECT_EQ(st.light_rays[0].rays, 0u);
}

TEST(TracedPlan, MirrorWithPhongShadingTracesSecondaryRays) {
    Scene s = plain_scene();
    s.mesh.materials[0].illum = 3;
    expect_flags(s, {true, true, false, true, false});
}

TEST(TracedPlan, MirrorWithGouraudShadingSaysWhyNoRays) {
    Scene s = plain_scene();
    s.mesh.materials[0].illum = 3;
    s.settings.shading = Shading::gouraud;
    expect_flags(s, {false, false, false, false, false});
    EXPECT_TRUE(contains(make_plan(s).skipped, "mirror/glass rays: traced per pixel, with Phong shading only"));
}

TEST(TracedPlan, MaxDepthZeroTracesNoSecondaryRays) {
    Scene s = plain_scene();
    s.mesh.materials[0].illum = 7;
    s.settings.max_depth = 0;
    expect_flags(s, {false, false, false, false, false});
    EXPECT_TRUE(contains(make_plan(s).skipped, "max-depth is 0"));
}

TEST(TracedPlan, DissolveTracesSecondaryRays) {
    Scene s = plain_scene();
    s.mesh.materials[0].d = 0.5f;
    expect_flags(s, {true, true, false, true, false});
}

TEST(TracedPlan, ExtendedMaterialsNeedNoBvh) {
    for (int which = 0; which < 3; ++which) {
        SCOPED_TRACE(which);
        Scene s = plain_scene();
        Material& m = s.mesh.materials[0];
        if (which == 0) m.ke = glm::vec3(1.0f);  // emissive, but not turned into a mesh light here
        if (which == 1) m.aniso = 0.8f;
        if (which == 2) m.kt = glm::vec3(0.5f);
        expect_flags(s, {true, false, false, false, true});
    }
    // aniso 0 is not anisotropic: the plain path stays.
    Scene s = plain_scene();
    s.mesh.materials[0].aniso = 0.0f;
    expect_flags(s, {false, false, false, false, false});
}

// 2. Shadows ----------------------------------------------------------

namespace {
// The light sits at the eye: every point the camera sees, sees the light.
Scene light_at_eye_scene() {
    Scene s = base_scene(96, 72);
    look(s, {0.3, 1.5, 3.5}, {0, 0.3, 0}, {0, 1, 0}, 45);
    s.settings.ambient = glm::vec3(0.05f);
    add_quad(s.mesh, {-3, 0, 3}, {6, 0, 0}, {0, 0, -6}, material({0.6f, 0.6f, 0.5f}, glm::vec3(0.2f), 10, glm::vec3(1)), 8);
    add_sphere(s.mesh, {-0.6f, 0.5f, 0}, 0.5f, material({0.2f, 0.4f, 0.8f}, glm::vec3(0.5f), 40, glm::vec3(1)));
    add_box(s.mesh, {0.3f, 0, -0.6f}, {1.0f, 0.7f, 0.1f}, material({0.8f, 0.3f, 0.2f}, glm::vec3(0.3f), 20));
    s.settings.point_lights.push_back(point_light({0.3f, 1.5f, 3.5f}, glm::vec3(12.0f)));
    return s;
}

// Pixels where the shadowed image differs from the unshadowed one by more than 1e-5.
int shadow_differences(Scene s, float* worst = nullptr) {
    s.settings.shadows = false;
    const Linear off = render_linear(s);
    s.settings.shadows = true;
    RenderStats st;
    const Linear on = render_linear(s, &st);
    EXPECT_GT(st.shadow_rays, 1000u);
    int n = 0;
    for (size_t i = 0; i < on.size(); ++i) {
        const glm::vec3 d = glm::abs(on[i] - off[i]);
        n += std::max(d.x, std::max(d.y, d.z)) > 1e-5f;
    }
    if (worst) *worst = max_abs_diff(on, off);
    return n;
}
}  // namespace

TEST(TracedShadows, UnoccludedSceneEqualsShadowsOff) {
    // Closed meshes with back faces culled (without culling: SilhouetteBackFacesLoseDepthTies... at the end).
    Scene s = light_at_eye_scene();
    s.settings.cull = true;
    float worst = 1;
    EXPECT_EQ(shadow_differences(s, &worst), 0);
    EXPECT_LE(worst, 1e-5f);
}

namespace {
// A floor under a large roof; the light above the roof cannot reach the floor.
Scene roofed_floor() {
    Scene s = base_scene(64, 48);
    look(s, {0, 0.5, 3}, {0, 0, 0}, {0, 1, 0}, 45);
    s.settings.ambient = glm::vec3(0.2f);
    add_quad(s.mesh, {-2, 0, 2}, {4, 0, 0}, {0, 0, -4}, material({0.8f, 0.8f, 0.8f}, glm::vec3(0.5f), 20, glm::vec3(0.5f)), 4);
    add_quad(s.mesh, {-10, 1, -10}, {20, 0, 0}, {0, 0, 20}, material({0.5f, 0.5f, 0.5f}));  // faces down
    return s;
}
}  // namespace

TEST(TracedShadows, FullyBlockedLightContributesExactlyZero) {
    Scene ambient_only = roofed_floor();
    const Linear reference = render_linear(ambient_only);
    Scene s = roofed_floor();
    s.settings.point_lights.push_back(point_light({0, 2, 0}, glm::vec3(5.0f)));
    s.settings.point_lights.push_back(point_light({0.7f, 1.5f, -0.4f}, glm::vec3(3.0f)));
    s.settings.directional_lights.push_back({glm::vec3(0.2f, -1.0f, 0.1f), glm::vec3(0.7f), true});
    const Linear unshadowed = render_linear(s);
    EXPECT_GT(max_abs_diff(unshadowed, reference), 0.1f);  // the lights do reach the floor without shadows
    s.settings.shadows = true;
    RenderStats st;
    const Linear shadowed = render_linear(s, &st);
    EXPECT_GT(st.shadow_rays, 0u);
    for (size_t i = 0; i < shadowed.size(); ++i) ASSERT_EQ(shadowed[i], reference[i]) << "pixel " << i;
}

TEST(TracedShadows, PerLightShadowsOffKeepsThatLightUnshadowed) {
    Scene only_free = roofed_floor();
    only_free.settings.point_lights.push_back(point_light({0, 2, 0}, glm::vec3(5.0f), false));
    const Linear reference = render_linear(only_free);  // shadows off altogether
    Scene s = only_free;
    s.settings.point_lights.push_back(point_light({0.7f, 1.5f, -0.4f}, glm::vec3(3.0f), true));
    s.settings.shadows = true;
    const EffectPlan plan = make_plan(s);
    ASSERT_EQ(plan.point_light_shadows.size(), 2u);
    EXPECT_FALSE(plan.point_light_shadows[0]);
    EXPECT_TRUE(plan.point_light_shadows[1]);
    RenderStats st;
    const Linear mixed = render_linear(s, &st);
    ASSERT_EQ(st.light_rays.size(), 1u);  // only the shadowed light casts rays
    EXPECT_LE(max_abs_diff(mixed, reference), 1e-6f);
    EXPECT_GT(max_abs_diff(mixed, render_linear(roofed_floor())), 0.1f);
}

TEST(TracedShadows, NoAcneOnPlaneLitAtGrazingAngleAtAnyScale) {
    const float elevation = 2.0f * std::numbers::pi_v<float> / 180.0f;
    for (float scale : {1e-3f, 1.0f, 1e3f}) {
        SCOPED_TRACE(scale);
        Scene s = base_scene(96, 72);
        const double k = scale;
        look(s, glm::dvec3(0, 3, 3) * k, {0, 0, 0}, {0, 1, 0}, 45, 0.01 * k, 100 * k);
        // A finely tessellated floor: many neighbouring triangles for a ray to hit.
        add_quad(s.mesh, glm::vec3(-2, 0, 2) * scale, glm::vec3(4, 0, 0) * scale, glm::vec3(0, 0, -4) * scale,
                 material({0.8f, 0.8f, 0.8f}, glm::vec3(0.3f), 10), 24);
        const float d = 10.0f * scale;
        s.settings.point_lights.push_back(
            point_light({0, d * std::tan(elevation), -d}, glm::vec3(100.0f * scale * scale)));
        s.settings.directional_lights.push_back(
            {glm::vec3(-std::cos(elevation), -std::sin(elevation), 0.3f), glm::vec3(1.0f), true});
        const Linear off = render_linear(s);
        s.settings.shadows = true;
        RenderStats st;
        const Linear on = render_linear(s, &st);
        EXPECT_GT(st.shadow_rays, 0u);
        int darker = 0, lit = 0;
        for (size_t i = 0; i < on.size(); ++i) {
            lit += off[i].r > 0.0f;
            darker += on[i].r < off[i].r * (1.0f - 1e-5f) || on[i].g < off[i].g * (1.0f - 1e-5f);
        }
        EXPECT_GT(lit, static_cast<int>(on.size()) / 2);
        EXPECT_EQ(darker, 0) << "pixels in shadow acne";
    }
}

TEST(TracedShadows, NoLightLeaksAtContact) {
    // Floor: ambient in blue, light in red; box: ambient in green, no Kd.
    Scene s = base_scene(96, 96);
    look(s, {3, 1.5, 0}, {0.5, 0, 0}, {0, 1, 0}, 45);
    s.settings.ambient = glm::vec3(0.25f);
    add_quad(s.mesh, {-3, 0, 3}, {6, 0, 0}, {0, 0, -6}, material({1, 0, 0}, glm::vec3(0), 1, {0, 0, 1}), 8);
    add_box(s.mesh, {-0.5f, 0, -0.5f}, {0.5f, 1, 0.5f}, material({0, 0, 0}, glm::vec3(0), 1, {0, 1, 0}));
    s.settings.point_lights.push_back(point_light({-4, 2, 0}, glm::vec3(20.0f)));
    s.settings.shadows = true;
    const Linear lin = render_linear(s);
    const int W = s.settings.width, H = s.settings.height;
    int checked = 0, lit_floor = 0;
    for (int x = W / 2 - 10; x <= W / 2 + 10; ++x) {
        int lowest_box = -1;
        for (int y = 0; y < H; ++y)
            if (at(lin, s, x, y).g > 0.0f) lowest_box = y;
        ASSERT_GE(lowest_box, 0) << "column " << x << " shows no box";
        // The floor right in front of the box's base lies in its shadow.
        for (int y = lowest_box + 1; y <= std::min(H - 1, lowest_box + 4); ++y) {
            const glm::vec3 c = at(lin, s, x, y);
            ASSERT_GT(c.b, 0.0f) << x << "," << y << " is not floor";
            EXPECT_EQ(c.r, 0.0f) << "light leaks at " << x << "," << y;
            ++checked;
        }
    }
    for (const glm::vec3& c : lin) lit_floor += c.b > 0.0f && c.r > 0.0f;
    EXPECT_GT(checked, 60);
    EXPECT_GT(lit_floor, 100);  // the light does reach the floor outside the shadow
}

// 3. Area lights ------------------------------------------------------

namespace {
// A diffuse floor z = 0 (Kd = 1) seen straight on from z = 3; the centre
// pixel of the odd-sized image shows the origin.
Scene diffuse_floor(int side = 65) {
    Scene s = base_scene(side, side);
    look(s, {0, 0, 3}, {0, 0, 0}, {0, 1, 0}, 45);
    add_quad(s.mesh, {-2, -2, 0}, {4, 0, 0}, {0, 4, 0}, material(glm::vec3(1.0f)), 2);
    return s;
}
}  // namespace

TEST(TracedArea, RectLightMatchesClosedFormIrradiance) {
    Scene s = diffuse_floor();
    // Facing down (edge1 × edge2 = -Z), 1 above the floor.
    s.settings.area_lights.push_back(rect_light({-0.5f, -0.5f, 1}, {0, 1, 0}, {1, 0, 0}, {2.0f, 1.0f, 0.5f}, 256));
    const Linear lin = render_linear(s);
    const glm::vec3 e = irradiance_closed_form(s.settings.area_lights[0], {0, 0, 0}, {0, 0, 1});
    const glm::vec3 c = at(lin, s, 32, 32);
    ASSERT_GT(e.r, 0.5f);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], e[k], 0.01f * e[k]) << k;
}

TEST(TracedArea, ErrorFallsWithSamples) {
    Scene s = diffuse_floor(48);
    s.settings.area_lights.push_back(rect_light({-0.5f, -0.5f, 1}, {0, 1, 0}, {1, 0, 0}, glm::vec3(1.0f), 16));
    // A small blocker between light and floor: soft shadows, so the
    // visibility of the samples varies too.
    add_box(s.mesh, {-0.2f, -0.2f, 0.3f}, {0.2f, 0.2f, 0.4f}, material(glm::vec3(0.5f)));
    s.settings.shadows = true;
    s.settings.light_samples = 1024;
    const Linear reference = render_linear(s);
    double previous = 1e30, first = 0;
    for (int n : {1, 4, 16, 64}) {
        s.settings.light_samples = n;
        const Linear lin = render_linear(s);
        double sum = 0;
        for (size_t i = 0; i < lin.size(); ++i) sum += double(lin[i].r - reference[i].r) * (lin[i].r - reference[i].r);
        const double rmse = std::sqrt(sum / lin.size());
        if (n == 1) first = rmse;
        EXPECT_LT(rmse, previous) << n << " samples";
        previous = rmse;
    }
    // Measured RMSE 0.2026, 0.0544, 0.0169, 0.0051 at 1, 4, 16, 64: about
    // N^-0.89. 1/√N would give first/8 at 64; assert at least N^-2/3.
    EXPECT_LT(previous, first / 16.0);
}

TEST(TracedArea, LightSurfaceIsSeenGlowingFromItsFrontOnly) {
    for (bool two_sided : {false, true}) {
        SCOPED_TRACE(two_sided);
        Scene s = base_scene(33, 33);
        add_quad(s.mesh, {-2, 0, 2}, {4, 0, 0}, {0, 0, -4}, material(glm::vec3(0.8f)));
        AreaLight l = rect_light({-0.5f, 2, -0.5f}, {1, 0, 0}, {0, 0, 1}, {3, 2, 1}, 16);  // faces down
        l.two_sided = two_sided;
        s.settings.area_lights.push_back(l);
        add_light_geometry(s, 1);
        look(s, {0, 0.5, 0}, {0, 2, 0}, {0, 0, -1}, 40);  // from below: its front
        EXPECT_EQ(at(render_linear(s), s, 16, 16), glm::vec3(3, 2, 1));
        look(s, {0, 4, 0}, {0, 2, 0}, {0, 0, -1}, 40);  // from above: its back
        EXPECT_EQ(at(render_linear(s), s, 16, 16), two_sided ? glm::vec3(3, 2, 1) : glm::vec3(0.0f));
    }
}

TEST(TracedArea, OneSidedLightDoesNotLightBehindItTwoSidedDoes) {
    for (AreaShape shape : {AreaShape::rect, AreaShape::disk}) {
        SCOPED_TRACE(static_cast<int>(shape));
        Scene s = diffuse_floor();
        // Facing up, away from the floor.
        AreaLight up = shape == AreaShape::rect
                           ? rect_light({-0.5f, -0.5f, 1}, {1, 0, 0}, {0, 1, 0}, glm::vec3(1.5f), 256)
                           : disk_light({0, 0, 1}, {0, 0, 1}, 0.5f, glm::vec3(1.5f), 256);
        s.settings.area_lights.push_back(up);
        const Linear dark = render_linear(s);
        for (const glm::vec3& c : dark) ASSERT_EQ(c, glm::vec3(0.0f));
        s.settings.area_lights[0].two_sided = true;
        const Linear lit = render_linear(s);
        // The same light facing down, by the closed form.
        AreaLight down = up;
        if (shape == AreaShape::rect) std::swap(down.edge1, down.edge2);
        else down.normal = -down.normal;
        down.two_sided = false;
        const float e = irradiance_closed_form(down, {0, 0, 0}, {0, 0, 1}).r;
        ASSERT_GT(e, 0.3f);
        EXPECT_NEAR(at(lit, s, 32, 32).r, e, 0.01f * e);
    }
}

TEST(TracedArea, DiskLightMatchesClosedFormIrradiance) {
    Scene s = diffuse_floor();
    s.settings.area_lights.push_back(disk_light({0.2f, 0, 0.8f}, {0, 0, -1}, 0.6f, glm::vec3(1.0f), 256));
    const Linear lin = render_linear(s);
    const float e = irradiance_closed_form(s.settings.area_lights[0], {0, 0, 0}, {0, 0, 1}).r;
    ASSERT_GT(e, 0.5f);
    EXPECT_NEAR(at(lin, s, 32, 32).r, e, 0.01f * e);
}

TEST(TracedArea, KeTrianglesInMtlBecomeMeshLights) {
    TempDir dir("mesh_light");
    dir.write("room.mtl",
              "newmtl floor\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nillum 1\n"
              "newmtl lamp\nKa 0 0 0\nKd 0 0 0\nKs 0 0 0\nKe 4 4 4\nillum 1\n");
    // Floor y = 0; a 1×1 lamp at y = 1 wound to face down.
    dir.write("room.obj",
              "mtllib room.mtl\n"
              "v -2 0 2\nv 2 0 2\nv 2 0 -2\nv -2 0 -2\n"
              "v -0.5 1 -0.5\nv 0.5 1 -0.5\nv 0.5 1 0.5\nv -0.5 1 0.5\n"
              "usemtl floor\nf 1 2 3\nf 1 3 4\n"
              "usemtl lamp\nf 5 6 7\nf 5 7 8\n");
    const std::string scn = dir.write("room.scn",
                                      "size 65 65\nbackground 0 0 0\nambient 0 0 0\n"
                                      "camera eye 0 0.5 3 target 0 0 0 up 0 1 0 fov 45 near 0.05 far 20\n"
                                      "model room.obj\n"
                                      "light point position 0 10 0 intensity 0 0 0\n"  // lights given: no default rig
                                      "light-samples 256\nshading phong\n");
    std::vector<std::string> warnings;
    const Scene s = load_scene(parse_scene_file(scn), &warnings);
    ASSERT_EQ(s.settings.area_lights.size(), 2u);
    glm::vec3 e(0.0f);
    for (const AreaLight& l : s.settings.area_lights) {
        EXPECT_EQ(l.shape, AreaShape::triangle);
        EXPECT_EQ(l.radiance, glm::vec3(4.0f));
        EXPECT_EQ(light_normal(l).y, -1.0f);
        e += irradiance_closed_form(l, {0, 0, 0}, {0, 1, 0});
    }
    const EffectPlan plan = make_plan(s);
    EXPECT_EQ(plan.active_area_lights.size(), 2u);
    EXPECT_TRUE(plan.traced);
    EXPECT_TRUE(plan.extended);  // the lamp's Ke
    RenderStats st;
    const Linear lin = render_linear(s, &st);
    EXPECT_EQ(st.light_rays.size(), 2u);
    ASSERT_GT(e.r, 1.0f);
    EXPECT_NEAR(at(lin, s, 32, 32).r, e.r, 0.01f * e.r);  // the floor below the lamp
    // The lamp's own face is seen glowing: some pixel shows exactly Ke.
    EXPECT_TRUE(std::any_of(lin.begin(), lin.end(), [](glm::vec3 c) { return c == glm::vec3(4.0f); }));
}

TEST(TracedArea, PenumbraWidthMatchesGeometry) {
    // A light of width a along x (long along z) at height 2, a thin slab
    // covering x < 0 at heights 0.99..1, a floor at 0 seen from a camera at
    // 0.8 (under the slab). Similar triangles: penumbra width on the floor
    // w = a · (occluder→receiver 1) / (light→occluder 1) = a.
    // Measured as the gap between the last pixel that gets nothing and the
    // first that gets all it gets without the slab (same samples, so equal
    // exactly). Tolerance: 2 pixels (0.005 each), plus the stratification:
    // 1024 samples are a 32×32 grid, and the outermost sample column lies
    // anywhere in its stratum, which moves each end by up to a/32 inwards;
    // plus the slab's 0.01 thickness moving the dark end by a·0.01.
    for (float a : {0.5f, 0.25f}) {
        SCOPED_TRACE(a);
        const int W = 241, H = 5;
        const double half_width = 0.6;  // of the floor in view
        Scene s = base_scene(W, H);
        const double fov = 2.0 * std::atan(half_width * H / W / 0.8) * 180.0 / std::numbers::pi;
        look(s, {0, 0.8, 0}, {0, 0, 0}, {0, 0, -1}, fov, 0.01, 10);
        add_quad(s.mesh, {-3, 0, 3}, {6, 0, 0}, {0, 0, -6}, material(glm::vec3(1.0f)), 4);
        s.settings.area_lights.push_back(rect_light({-a / 2, 2, -1}, {a, 0, 0}, {0, 0, 2}, glm::vec3(1.0f), 1024));
        s.settings.shadows = true;
        const Linear free = render_linear(s);
        add_box(s.mesh, {-5, 0.99f, -5}, {0, 1, 5}, material(glm::vec3(0.5f)));
        const Linear occluded = render_linear(s);
        const auto X = [&](int px) { return ((px + 0.5) / W * 2.0 - 1.0) * half_width; };
        const int row = H / 2;
        int last_dark = -1, first_lit = W;
        for (int x = 0; x < W; ++x) {
            const float o = at(occluded, s, x, row).r, f = at(free, s, x, row).r;
            ASSERT_GT(f, 0.0f);
            if (o == 0.0f) last_dark = x;
        }
        for (int x = W - 1; x >= 0; --x)
            if (at(occluded, s, x, row).r == at(free, s, x, row).r) first_lit = x;
            else break;
        ASSERT_GE(last_dark, 0);
        ASSERT_LT(first_lit, W);
        const double measured = X(first_lit) - X(last_dark);
        const double pixel = 2.0 * half_width / W;
        const double tolerance = 2 * pixel + 2 * a / 32 + 0.01 * a;
        // Measured: 0.5029 for a = 0.5, 0.2539 for a = 0.25; half lit at x = 0 to 1e-4.
        EXPECT_NEAR(measured, a, tolerance) << "dark to " << X(last_dark) << ", lit from " << X(first_lit);
        // The penumbra is centred on the slab's edge (x = 0): half lit there.
        const int mid = W / 2;
        EXPECT_NEAR(at(occluded, s, mid, row).r / at(free, s, mid, row).r, 0.5, 0.02);
    }
}

// 4. Mirrors, glass, dissolve -----------------------------------------

namespace {
const char* sphere_obj = "models/sphere-320.obj";

Mesh placed_sphere(glm::dmat4 transform) {
    ModelPlacement p;
    p.transform = transform;
    std::vector<std::string> warnings;
    Mesh m = load_obj(sphere_obj, p, &warnings);
    for (Material& mat : m.materials) mat = material({0.8f, 0.3f, 0.2f}, glm::vec3(0.5f), 20, glm::vec3(0.3f, 0.1f, 0.1f));
    return m;
}

// The camera at y = 1 looks straight down. mirrored = false: a mirror in
// y = 0, the objects above the camera (y 1.6..2.6), the light under the
// mirror; mirrored = true: no mirror, objects and light reflected in y.
Scene mirror_scene(bool mirrored) {
    Scene s = base_scene(96, 96);
    look(s, {0, 1, 0}, {0, 0, 0}, {0, 0, -1}, 60, 0.05, 20);
    s.settings.background = {0.1f, 0.1f, 0.2f};
    s.settings.ambient = glm::vec3(0.2f);
    const glm::dmat4 flip = mirrored ? glm::scale(glm::dmat4(1.0), glm::dvec3(1, -1, 1)) : glm::dmat4(1.0);
    append_mesh(s.mesh, placed_sphere(flip * glm::translate(glm::dmat4(1.0), {0.25, 2.2, 0.15}) *
                                      glm::scale(glm::dmat4(1.0), glm::dvec3(0.5))));
    const float sy = mirrored ? -1.0f : 1.0f;
    const glm::vec3 lo(-0.8f, 1.6f, -0.7f), hi(-0.2f, 2.0f, -0.1f);
    add_box(s.mesh, {lo.x, mirrored ? -hi.y : lo.y, lo.z}, {hi.x, mirrored ? -lo.y : hi.y, hi.z},
            material({0.2f, 0.7f, 0.3f}, glm::vec3(0.4f), 40, glm::vec3(0.05f, 0.2f, 0.1f)));
    if (!mirrored) {
        Material m = material(glm::vec3(0.0f), glm::vec3(1.0f), 50, glm::vec3(0.0f));
        m.illum = 3;
        add_quad(s.mesh, {-5, 0, 5}, {10, 0, 0}, {0, 0, -10}, m);  // faces up
    }
    s.settings.point_lights.push_back(point_light({0.5f, -3.0f * sy, 0.4f}, glm::vec3(20.0f)));
    return s;
}
}  // namespace

TEST(TracedMirror, MirrorPlaneShowsTheMirroredScene) {
    const Scene with_mirror = mirror_scene(false), direct = mirror_scene(true);
    RenderStats st;
    const Linear a = render_linear(with_mirror, &st), b = render_linear(direct);
    EXPECT_TRUE(make_plan(with_mirror).secondary);
    EXPECT_FALSE(make_plan(direct).traced);
    EXPECT_GT(st.secondary_rays, 0u);
    int close = 0, object = 0;
    double sum = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        const glm::vec3 d = glm::abs(a[i] - b[i]);
        const float m = std::max(d.x, std::max(d.y, d.z));
        close += m <= 2.0f / 255.0f;
        sum += m;
        object += b[i] != direct.settings.background;
    }
    EXPECT_GT(object, static_cast<int>(a.size()) / 15);  // the objects fill a tenth of the view (916 pixels)
    EXPECT_GE(close, static_cast<int>(0.99 * a.size()));
    EXPECT_LT(sum / a.size(), 1e-3);
}

namespace {
// A glass cube turned so the camera sees three faces: rays entering one face
// meet the faces perpendicular to it beyond the critical angle (for n = 1.5
// the refracted ray makes at least 90° − 41.8° = 48.2° > 41.8° with them).
Scene glass_cube_in_white() {
    Scene s = base_scene(64, 64);
    look(s, {0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 40);
    s.settings.background = glm::vec3(1.0f);
    Material glass = material(glm::vec3(0.0f), glm::vec3(0.0f), 1, glm::vec3(0.0f));
    glass.illum = 7, glass.ni = 1.5f, glass.tf = glm::vec3(1.0f);
    add_box(s.mesh, glm::vec3(-0.6f), glm::vec3(0.6f), glass);
    const glm::mat4 r = glm::rotate(glm::mat4(1.0f), 0.6f, glm::vec3(1, 1, 0.3f));
    for (glm::vec3& p : s.mesh.positions) p = glm::vec3(r * glm::vec4(p, 1));
    for (glm::vec3& n : s.mesh.normals) n = glm::normalize(glm::vec3(r * glm::vec4(n, 0)));
    s.settings.max_depth = max_depth_limit;
    return s;
}
}  // namespace

TEST(TracedGlass, TotalInternalReflectionKeepsTheEnergy) {
    // In a uniform white surround with no lights, a lossless dielectric
    // (Tf = 1, no Ka/Kd/Ks) sends every ray's energy back out: each pixel
    // is 1 less what max-depth and the 1e-3 ray cutoff drop. TIR that lost
    // energy (or made NaN) would darken the pixels whose rays meet the side
    // faces inside.
    const Scene s = glass_cube_in_white();
    RenderStats st;
    const Linear lin = render_linear(s, &st);
    EXPECT_EQ(st.nonfinite_pixels, 0u);
    EXPECT_GT(st.pixels_covered, 800u);
    ASSERT_EQ(st.rays_by_depth.size(), static_cast<size_t>(max_depth_limit));
    double sum = 0, lowest = 1e9, highest = 0;
    for (const glm::vec3& c : lin) sum += c.r, lowest = std::min<double>(lowest, c.r), highest = std::max<double>(highest, c.r);
    // Measured: mean 0.99991, lowest 0.99860, highest 1.00000.
    EXPECT_LE(highest, 1.0 + 1e-4);  // no energy made
    EXPECT_GT(lowest, 0.99);
    EXPECT_GT(sum / lin.size(), 0.999);
}

namespace {
// A glass sphere before a wall of ambient-only tiles (radiance 1 and 0.1,
// the same from every direction), black background.
Scene glass_sphere_scene() {
    Scene s = base_scene(64, 64);
    look(s, {0, 0, 3}, {0, 0, 0}, {0, 1, 0}, 40);
    s.settings.ambient = glm::vec3(1.0f);
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
            const float ka = (i + j) % 2 ? 1.0f : 0.1f;
            add_quad(s.mesh, {-2.0f + 0.5f * i, -2.0f + 0.5f * j, -1.0f}, {0.5f, 0, 0}, {0, 0.5f, 0},
                     material(glm::vec3(0.0f), glm::vec3(0.0f), 1, glm::vec3(ka)));
        }
    Material glass = material(glm::vec3(0.0f), glm::vec3(0.0f), 1, glm::vec3(0.0f));
    glass.illum = 7, glass.ni = 1.5f, glass.tf = glm::vec3(1.0f);
    add_sphere(s.mesh, {0, 0, 0}, 0.7f, glass, 48);
    return s;
}

// max |Schlick − exact| over incidence, into and out of glass (n = 1.5).
double schlick_error_bound() {
    double e = 0;
    for (int i = 0; i <= 10000; ++i) {
        const double c = i / 10000.0;
        for (auto [ni, nt] : {std::pair{1.0, 1.5}, std::pair{1.5, 1.0}})
            e = std::max(e, std::fabs(fresnel_schlick(c, ni, nt) - fresnel_exact(c, ni, nt).r));
    }
    return e;
}
}  // namespace

TEST(TracedGlass, FresnelModelsDifferWithinSchlicksErrorBound) {
    Scene s = glass_sphere_scene();
    Linear img[3];
    const FresnelModel models[] = {FresnelModel::none, FresnelModel::schlick, FresnelModel::exact};
    for (int k = 0; k < 3; ++k) {
        s.settings.fresnel = models[k];
        RenderStats st;
        img[k] = render_linear(s, &st);
        EXPECT_EQ(st.nonfinite_pixels, 0u);
    }
    EXPECT_GT(max_abs_diff(img[0], img[1]), 0.01f);
    EXPECT_GT(max_abs_diff(img[0], img[2]), 0.01f);
    const float schlick_vs_exact = max_abs_diff(img[1], img[2]);
    EXPECT_GT(schlick_vs_exact, 0.0f);
    // Bound: L = F·L_r + (1−F)·L_t with L_r, L_t in [0, L_max] (L_max = 1,
    // the brightest tile; glass only redistributes), so changing F by at
    // most e at each of the max-depth interfaces a path meets changes L by
    // at most depth·e·L_max. The 1e-3 ray cutoff may drop a ray in one model
    // and not the other: 2e-3 of slack.
    const double e = schlick_error_bound();
    // Measured: e = 0.03569, image difference 0.03572 (one interface's worth).
    EXPECT_LE(schlick_vs_exact, s.settings.max_depth * e * 1.0 + 2e-3);
}

// Without extended materials the secondary hits' tangent and extended
// material slots are not put (secondary.cpp's put_hit): the kernel that
// lights them reads none of those slots. So a frame rendered after a frame
// of extended materials, in the same context (whose hit block still holds
// that frame's tangents, Kt, Ke and Ward alphas), has the bits of the same
// frame rendered in a fresh context. Lit tiles, so the lights' kernels run
// on the glass's hits.
TEST(TracedGlass, HitsWithoutExtendedMaterialsReadNoExtendedSlot) {
    Scene plain = glass_sphere_scene();
    plain.settings.threads = 1;
    plain.settings.point_lights.push_back(point_light({1, 2, 3}, glm::vec3(4.0f), false));
    for (Material& m : plain.mesh.materials)
        if (m.illum != 7) m.kd = glm::vec3(0.4f), m.ks = glm::vec3(0.3f), m.ns = 20;
    Scene extended = plain;
    for (Material& m : extended.mesh.materials)
        if (m.illum != 7) m.kt = glm::vec3(0.3f), m.ke = glm::vec3(0.2f), m.aniso = 0.7f;
    extended.mesh.tangents = vertex_tangents(extended.mesh);
    const EffectPlan plain_plan = make_plan(plain), extended_plan = make_plan(extended);
    ASSERT_TRUE(plain_plan.secondary && !plain_plan.extended);
    ASSERT_TRUE(extended_plan.secondary && extended_plan.extended);
    const Linear fresh = render_linear(plain);
    RenderContextPtr ctx = make_render_context();
    Linear after_extended, extended_lin;
    render_frame(extended, extended_plan, *ctx, nullptr, &extended_lin);
    render_frame(plain, plain_plan, *ctx, nullptr, &after_extended);
    EXPECT_GT(max_abs_diff(extended_lin, fresh), 0.05f);  // the extended terms did light that frame
    ASSERT_EQ(after_extended.size(), fresh.size());
    for (size_t i = 0; i < fresh.size(); ++i)
        for (int c = 0; c < 3; ++c)
            ASSERT_EQ(std::bit_cast<uint32_t>(after_extended[i][c]), std::bit_cast<uint32_t>(fresh[i][c])) << "pixel " << i;
}

TEST(TracedGlass, MaxDepthZeroAndFourDiffer) {
    Scene s = glass_sphere_scene();
    s.settings.max_depth = 4;
    RenderStats st4;
    const Linear four = render_linear(s, &st4);
    s.settings.max_depth = 0;
    RenderStats st0;
    const Linear zero = render_linear(s, &st0);
    EXPECT_GT(max_abs_diff(four, zero), 0.1f);
    EXPECT_EQ(st0.secondary_rays, 0u);
    EXPECT_TRUE(st0.rays_by_depth.empty());
    ASSERT_EQ(st4.rays_by_depth.size(), 4u);
    uint64_t total = 0;
    for (uint64_t r : st4.rays_by_depth) total += r;
    EXPECT_EQ(total, st4.secondary_rays);
    // Measured 2792 2792 2792 1708: every glass hit splits in two, but the
    // reflections off the front escape to the background, so here the
    // counts stay or fall (with glass they could grow in general).
    for (size_t d = 1; d < 4; ++d) EXPECT_LE(st4.rays_by_depth[d], st4.rays_by_depth[d - 1]);
    EXPECT_GT(st4.rays_by_depth[3], 0u);
}

TEST(TracedMirror, RaysByDepthHasMaxDepthEntriesNonIncreasing) {
    // Two facing mirrors: each ray spawns at most one more.
    Scene s = base_scene(48, 48);
    look(s, {0, 0, 0.5}, {0.3, 0, -1}, {0, 1, 0}, 40);
    Material m = material(glm::vec3(0.1f), glm::vec3(0.9f), 30, glm::vec3(0.1f));
    m.illum = 3;
    add_quad(s.mesh, {-3, -3, -1}, {6, 0, 0}, {0, 6, 0}, m);  // z = -1, faces +z
    add_quad(s.mesh, {-3, -3, 1}, {0, 6, 0}, {6, 0, 0}, m);   // z = +1, faces -z
    s.settings.ambient = glm::vec3(0.3f);
    s.settings.point_lights.push_back(point_light({0, 0.5f, 0}, glm::vec3(2.0f)));
    for (int depth : {1, 3, 6}) {
        SCOPED_TRACE(depth);
        s.settings.max_depth = depth;
        RenderStats st;
        render(s, &st);
        ASSERT_EQ(st.rays_by_depth.size(), static_cast<size_t>(depth));
        EXPECT_GT(st.rays_by_depth.back(), 0u);
        for (int d = 1; d < depth; ++d) EXPECT_LE(st.rays_by_depth[d], st.rays_by_depth[d - 1]);
    }
}

TEST(TracedDissolve, HalfDissolvedSurfaceBlendsHalfway) {
    Scene s = base_scene(65, 65);
    look(s, {0, 0, 3}, {0, 0, 0}, {0, 1, 0}, 45);
    s.settings.ambient = glm::vec3(1.0f);
    s.settings.background = {0, 1, 0};
    Material front = material(glm::vec3(0), glm::vec3(0), 1, {1, 0, 0});
    front.d = 0.5f;
    add_quad(s.mesh, {-1, -1, 0}, {2, 0, 0}, {0, 2, 0}, front);
    add_quad(s.mesh, {-0.5f, -0.5f, -1}, {1, 0, 0}, {0, 1, 0}, material(glm::vec3(0), glm::vec3(0), 1, {0, 0, 1}));
    const Linear lin = render_linear(s);
    const glm::vec3 centre = at(lin, s, 32, 32);  // red half over blue
    EXPECT_NEAR(centre.r, 0.5f, 1e-6f);
    EXPECT_NEAR(centre.g, 0.0f, 1e-6f);
    EXPECT_NEAR(centre.b, 0.5f, 1e-6f);
    // (0.8, 0, 0) on the front quad: the ray through it misses the back quad.
    const double t = std::tan(22.5 * std::numbers::pi / 180.0) * 3.0;
    const int px = static_cast<int>((0.8 / t + 1.0) / 2.0 * 65);
    const glm::vec3 edge = at(lin, s, px, 32);  // red half over the background
    EXPECT_NEAR(edge.r, 0.5f, 1e-6f);
    EXPECT_NEAR(edge.g, 0.5f, 1e-6f);
    EXPECT_NEAR(edge.b, 0.0f, 1e-6f);
}

// 5. Determinism and the bundled scenes ---------------------------------

TEST(TracedDeterminism, SameBytesForAnyThreadCountAndRun) {
    Scene s = base_scene(80, 60);
    look(s, {0, 1.2, 3}, {0, 0.4, 0}, {0, 1, 0}, 45);
    s.settings.ambient = glm::vec3(0.05f);
    add_quad(s.mesh, {-3, 0, 3}, {6, 0, 0}, {0, 0, -6}, material({0.7f, 0.7f, 0.7f}, glm::vec3(0.2f), 10, glm::vec3(1)), 4);
    Material glass = material(glm::vec3(0.0f), glm::vec3(0.2f), 100, glm::vec3(0.0f));
    glass.illum = 7, glass.ni = 1.5f, glass.tf = glm::vec3(0.9f, 1.0f, 0.95f);
    add_sphere(s.mesh, {-0.5f, 0.45f, 0.3f}, 0.45f, glass);
    Material mirror = material(glm::vec3(0.0f), glm::vec3(0.9f), 50, glm::vec3(0.0f));
    mirror.illum = 3;
    add_quad(s.mesh, {-1.5f, 0, -1}, {3, 0, 0}, {0, 1.5f, 0}, mirror);
    add_box(s.mesh, {0.3f, 0, -0.3f}, {0.8f, 0.6f, 0.2f}, material({0.8f, 0.3f, 0.2f}, glm::vec3(0.3f), 20));
    s.settings.area_lights.push_back(rect_light({-0.5f, 2.5f, -0.5f}, {1, 0, 0}, {0, 0, 1}, glm::vec3(4.0f), 8));
    add_light_geometry(s, 1);
    s.settings.point_lights.push_back(point_light({2, 3, 2}, glm::vec3(6.0f)));
    s.settings.shadows = true;
    const EffectPlan plan0 = make_plan(s);
    ASSERT_TRUE(plan0.shadows && plan0.secondary && !plan0.active_area_lights.empty());
    s.settings.threads = 1;
    Image reference;
    const Linear ref_lin = render_linear(s, nullptr, &reference);
    for (int threads : {1, 2, 3, 2}) {
        SCOPED_TRACE(threads);
        s.settings.threads = threads;
        Image img;
        RenderStats st;
        const Linear lin = render_linear(s, &st, &img);
        EXPECT_EQ(st.nonfinite_pixels, 0u);
        EXPECT_EQ(img.rgb, reference.rgb);
        EXPECT_TRUE(lin == ref_lin);
    }
}

TEST(TracedModels, BundledTracedScenesHaveNoNonFinitePixels) {
    for (const char* path : {"models/optics.scn", "models/cornell-area.scn", "models/hard-shadows.scn"}) {
        SCOPED_TRACE(path);
        SceneDescription d = parse_scene_file(path);
        // Small, same aspect: the test checks numbers, not looks.
        d.settings.height = d.settings.height * 160 / d.settings.width;
        d.settings.width = 160;
        std::vector<std::string> warnings;
        const Scene s = load_scene(d, &warnings);
        const EffectPlan plan = make_plan(s);
        EXPECT_TRUE(plan.traced);
        RenderStats st;
        render(s, &st);
        EXPECT_EQ(st.nonfinite_pixels, 0u);
        EXPECT_GT(st.pixels_covered, 1000u);
        EXPECT_GT(st.shadow_rays, 0u);
    }
}

// 6. Anisotropic Ward --------------------------------------------------

namespace {
// A brushed plane y = 0 (u along +x) seen from straight above, the point
// light at the eye: the highlight is centred in the image; image x is world
// x (the brushing direction), image y is world z.
Scene brushed_plane(float aniso, float anisor) {
    Scene s = base_scene(101, 101);
    look(s, {0, 3, 0}, {0, 0, 0}, {0, 0, -1}, 60);
    Material m = material(glm::vec3(0.0f), glm::vec3(1.0f), 200, glm::vec3(0.0f));
    m.aniso = aniso, m.anisor = anisor;
    add_quad(s.mesh, {-3, 0, 3}, {6, 0, 0}, {0, 0, -6}, m);  // u along +x, faces +y
    s.mesh.tangents = vertex_tangents(s.mesh);
    s.settings.point_lights.push_back(point_light({0, 3, 0}, glm::vec3(9.0f)));
    return s;
}

// Pixels above half the peak along the centre row (x) and column (y).
std::pair<int, int> highlight_extent(const Scene& s, const Linear& lin) {
    const int c = s.settings.width / 2;
    float peak = 0;
    for (const glm::vec3& v : lin) peak = std::max(peak, v.r);
    int along_x = 0, along_y = 0;
    for (int i = 0; i < s.settings.width; ++i) {
        along_x += at(lin, s, i, c).r > peak / 2;
        along_y += at(lin, s, c, i).r > peak / 2;
    }
    return {along_x, along_y};
}
}  // namespace

TEST(TracedAniso, HighlightStretchesAcrossTheBrushing) {
    const Scene s = brushed_plane(0.8f, 0.0f);
    ASSERT_TRUE(make_plan(s).extended);
    const auto [x, z] = highlight_extent(s, render_linear(s));
    EXPECT_GT(x, 2);
    EXPECT_GT(z, 2 * x) << "along the brushing " << x << ", across " << z;
}

TEST(TracedAniso, QuarterTurnSwapsTheExtents) {
    const auto [x0, z0] = highlight_extent(brushed_plane(0.8f, 0.0f), render_linear(brushed_plane(0.8f, 0.0f)));
    const Scene turned = brushed_plane(0.8f, 0.25f);
    const auto [x1, z1] = highlight_extent(turned, render_linear(turned));
    EXPECT_GT(x1, 2 * z1);
    EXPECT_NEAR(x1, z0, 2);
    EXPECT_NEAR(z1, x0, 2);
}

TEST(TracedAniso, ZeroAnisotropyIsTheBlinnPhongImage) {
    // aniso 0 on the traced (extended) kernel: forced on by an anisotropic
    // quad behind the camera; the plane must shade exactly as the plain path.
    Scene plain = brushed_plane(0.0f, 0.0f);
    plain.mesh.materials[0].kd = glm::vec3(0.3f);
    plain.mesh.materials[0].ns = 50;
    ASSERT_FALSE(make_plan(plain).traced);
    const Linear reference = render_linear(plain);
    Scene traced = plain;
    Material hidden = material(glm::vec3(0.5f), glm::vec3(0.5f), 20);
    hidden.aniso = 0.8f;
    add_quad(traced.mesh, {-0.1f, 5, -0.1f}, {0.2f, 0, 0}, {0, 0, 0.2f}, hidden);  // above the eye, out of view
    traced.mesh.tangents = vertex_tangents(traced.mesh);
    ASSERT_TRUE(make_plan(traced).extended);
    EXPECT_LE(max_abs_diff(render_linear(traced), reference), 1e-6f);
}

TEST(TracedAniso, WardAlphasAndLobeNarrowAlongTheBrushing) {
    for (float ns : {10.0f, 100.0f}) {
        const WardAlphas iso = ward_alphas(ns, 0.0f), an = ward_alphas(ns, 0.8f);
        EXPECT_EQ(iso.along, iso.across);
        EXPECT_NEAR(iso.along, std::sqrt(2.0f / (ns + 2.0f)), 1e-6f);
        EXPECT_LT(an.along, iso.along);
        EXPECT_GT(an.across, iso.across);
        // h tilted by 5° towards t (along the brushing) or b (across).
        const float c = std::cos(0.0873f), sn = std::sin(0.0873f);
        const float along = ward_specular(1.0f, c, sn, 0.0f, 1.0f, an.along, an.across);
        const float across = ward_specular(1.0f, c, 0.0f, sn, 1.0f, an.along, an.across);
        EXPECT_LT(along, across);
        EXPECT_EQ(ward_specular(1.0f, c, sn, 0.0f, 1.0f, iso.along, iso.across),
                  ward_specular(1.0f, c, 0.0f, sn, 1.0f, iso.along, iso.across));
    }
}

// 7. Translucent ------------------------------------------------------

TEST(TracedTranslucent, ThinSurfaceWithTranslucencyGlowsWhenLitFromBehind) {
    TempDir dir("translucent");
    dir.write("leaf.mtl",
              "newmtl leaf\nKa 0.5 0.5 0.5\nKd 0.5 0.5 0.5\nKs 0 0 0\ntranslucency 0.6 0.8 0.3\nillum 2\n"
              "newmtl opaque\nKa 0.5 0.5 0.5\nKd 0.5 0.5 0.5\nKs 0 0 0\nillum 2\n");
    for (bool tf : {true, false}) {
        SCOPED_TRACE(tf);
        dir.write("leaf.obj", std::string("mtllib leaf.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nusemtl ") +
                                  (tf ? "leaf" : "opaque") + "\nf 1 2 3\nf 1 3 4\n");
        const std::string scn = dir.write("leaf.scn",
                                          "size 65 65\nbackground 0 0 0\nambient 0.2 0.2 0.2\n"
                                          "camera eye 0 0 3 target 0 0 0 up 0 1 0 fov 45 near 0.05 far 20\n"
                                          "model leaf.obj\nlight point position 0 0 -2 intensity 4 4 4\n");
        std::vector<std::string> warnings;
        const Scene s = load_scene(parse_scene_file(scn), &warnings);
        EXPECT_EQ(make_plan(s).extended, tf);
        const glm::vec3 c = at(render_linear(s), s, 32, 32);
        // Ka·La = 0.1; from behind: Kt·max(0, −N·L)·I/r² = Kt·1·4/2².
        const glm::vec3 expected = tf ? glm::vec3(0.1f) + glm::vec3(0.6f, 0.8f, 0.3f) : glm::vec3(0.1f);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], expected[k], 1e-5f) << k;
    }
}

// The plain kernel and the traced one must agree on every lobe: a glossy
// floor under an unoccluded light renders the same with shadows off (plain
// path) and on (traced path), for both reflection models, plain and
// energy-normalised. (The plain path once dropped --normalized's cosθ.)
TEST(TracedConsistency, PlainAndTracedKernelsAgreeOnEveryLobe) {
    for (Reflection r : {Reflection::phong, Reflection::blinn})
        for (bool normalized : {false, true}) {
            SCOPED_TRACE(std::string(label(r)) + (normalized ? " normalized" : " plain"));
            Scene s = base_scene(48, 36);
            look(s, {0, 2, 3}, {0, 0, 0}, {0, 1, 0}, 50);
            add_quad(s.mesh, {-2, 0, 2}, {4, 0, 0}, {0, 0, -4}, material({0.3f, 0.3f, 0.3f}, {0.6f, 0.6f, 0.6f}, 20.0f), 4);
            s.settings.point_lights = {point_light({0.5f, 1.5f, 0.5f}, {3, 3, 3})};
            s.settings.reflection = r;
            s.settings.normalized = normalized;
            RenderStats plain_stats, traced_stats;
            const Linear plain = render_linear(s, &plain_stats);
            s.settings.shadows = true;
            const Linear traced = render_linear(s, &traced_stats);
            EXPECT_EQ(plain_stats.shadow_rays, 0u);
            EXPECT_GT(traced_stats.shadow_rays, 0u);
            EXPECT_LT(max_abs_diff(plain, traced), 1e-5f);
        }
    // And --normalized changes the plain image (the factor and the cosθ both apply).
    Scene s = base_scene(48, 36);
    look(s, {0, 2, 3}, {0, 0, 0}, {0, 1, 0}, 50);
    add_quad(s.mesh, {-2, 0, 2}, {4, 0, 0}, {0, 0, -4}, material({0.3f, 0.3f, 0.3f}, {0.6f, 0.6f, 0.6f}, 20.0f), 4);
    s.settings.point_lights = {point_light({0.5f, 1.5f, 0.5f}, {3, 3, 3})};
    const Linear a = render_linear(s);
    s.settings.normalized = true;
    EXPECT_GT(max_abs_diff(a, render_linear(s)), 0.05f);
}

// Without culling the silhouette's back faces tie in depth with the front
// faces at their shared edges; they lose the tie (zbuffer.cpp), so no pixel
// shows a point the eye cannot see, and shadows from a light at the eye
// change nothing.
TEST(TracedShadows, SilhouetteBackFacesLoseDepthTiesSoShadowsMatchWithoutCulling) {
    Scene s = light_at_eye_scene();
    s.settings.cull = false;
    float worst = 1;
    EXPECT_EQ(shadow_differences(s, &worst), 0);
    EXPECT_LE(worst, 1e-5f);
}

// secondary.cpp traces each chunk of glass rays sorted by direction octant
// and puts the hits back in ray order; the image keeps its bits only if the
// batched query's answer for a ray does not depend on the rays around it.
// Glass rays as the renderer makes them (a reflected and a refracted ray per
// point, pushed one after the other, inside and outside a sphere), traced in
// that order, sorted by octant, and one by one: the same hits bit for bit.
TEST(TracedGlass, OctantSortedBatchGivesEachRayTheSameHit) {
    const Mesh sphere = make_uv_sphere(48, 24);
    const Bvh bvh = build_bvh(sphere.positions, sphere.triangles);
    std::vector<Ray> rays;
    const glm::vec3 eye(0.3f, 0.2f, 4.0f);
    for (int j = 0; j < 24; ++j)
        for (int i = 0; i < 40; ++i) {
            const glm::vec3 target((i - 19.5f) / 20.0f, (j - 11.5f) / 12.0f, 0.0f);
            Ray primary;
            primary.origin = eye, primary.dir = glm::normalize(target - eye);
            RayHit h;
            if (!intersect_closest(bvh, primary, h)) continue;
            const glm::vec3 p = primary.origin + h.t * primary.dir;
            const glm::vec3 g = face_normal(bvh, h.triangle);
            glm::vec3 out, in, t;
            offset_ray_origin_pair(p, g, out, in);
            rays.push_back({out, reflect_dir(primary.dir, g), INFINITY, h.triangle});
            if (refract_dir(primary.dir, g, 1.0f, 1.5f, t)) rays.push_back({in, t, INFINITY, h.triangle});
        }
    ASSERT_GT(rays.size(), 600u);
    std::vector<size_t> order(rays.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    const auto oct = [&](size_t i) {
        const glm::vec3 d = rays[i].dir;
        return std::signbit(d.x) | std::signbit(d.y) << 1 | std::signbit(d.z) << 2;
    };
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return oct(a) < oct(b); });
    std::vector<Ray> sorted;
    for (size_t i : order) sorted.push_back(rays[i]);
    std::vector<RayHit> as_pushed(rays.size()), as_sorted(rays.size());
    intersect_closest(bvh, rays, as_pushed);
    intersect_closest(bvh, sorted, as_sorted);
    int hits = 0;
    for (size_t k = 0; k < order.size(); ++k) {
        const size_t i = order[k];
        RayHit one;
        hits += intersect_closest(bvh, rays[i], one);
        for (const RayHit* got : {&as_pushed[i], &as_sorted[k]}) {
            EXPECT_EQ(got->triangle, one.triangle) << "ray " << i;
            EXPECT_EQ(std::bit_cast<uint32_t>(got->t), std::bit_cast<uint32_t>(one.t)) << "ray " << i;
            EXPECT_EQ(std::bit_cast<uint32_t>(got->b1), std::bit_cast<uint32_t>(one.b1)) << "ray " << i;
            EXPECT_EQ(std::bit_cast<uint32_t>(got->b2), std::bit_cast<uint32_t>(one.b2)) << "ray " << i;
        }
    }
    EXPECT_GT(hits, 300);  // the refracted rays meet the sphere's far side
}

// The array path of the glass rays (bend_rays, the loop g++ vectorises)
// against the scalar formulas of optics.hpp, lane by lane, bit for bit: unit
// and unnormalised directions, normals on either side, interpolated normals
// past the face, grazing and normal incidence, total internal reflection,
// zero, huge and non-finite vectors, every Fresnel model; m odd, so the
// vector loop's remainder runs too.
TEST(TracedGlass, BendRaysMatchesTheScalarFormulasBitForBit) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const int m = 4001;
    std::vector<float> soa(static_cast<size_t>(BEND_SLOTS) * m);
    float* s[BEND_SLOTS];
    for (int k = 0; k < BEND_SLOTS; ++k) s[k] = soa.data() + static_cast<size_t>(k) * m;
    const float odd[] = {0.0f, -0.0f, 1e30f, -1e-30f, INFINITY, NAN, 1e-40f};
    std::vector<glm::vec3> ds(m), ns(m), gs(m);
    std::vector<float> nis(m);
    for (int k = 0; k < m; ++k) {
        glm::vec3 d(u(rng), u(rng), u(rng)), n(u(rng), u(rng), u(rng)), g = n + 0.3f * glm::vec3(u(rng), u(rng), u(rng));
        if (k % 3 == 0) d = glm::normalize(d);
        if (k % 17 == 0) d = -g;  // normal incidence
        if (k % 19 == 0) d = glm::cross(g, n);  // grazing the face
        if (k % 23 == 0) n[k % 3] = odd[(k / 23) % 7];
        if (k % 29 == 0) d[k % 3] = odd[(k / 29) % 7];
        if (k % 31 == 0) g = glm::vec3(0.0f);
        const float ni = k % 13 == 0 ? 1.0f : (k % 37 == 0 ? NAN : 1.0f + 1.5f * (u(rng) + 1.0f));
        ds[k] = d, ns[k] = n, gs[k] = g, nis[k] = ni;
    }
    for (FresnelModel model : {FresnelModel::exact, FresnelModel::schlick, FresnelModel::none}) {
        for (int k = 0; k < m; ++k) {
            s[BEND_DX][k] = ds[k].x, s[BEND_DY][k] = ds[k].y, s[BEND_DZ][k] = ds[k].z;
            s[BEND_NX][k] = ns[k].x, s[BEND_NY][k] = ns[k].y, s[BEND_NZ][k] = ns[k].z;
            s[BEND_GX][k] = gs[k].x, s[BEND_GY][k] = gs[k].y, s[BEND_GZ][k] = gs[k].z;
            s[BEND_NI][k] = nis[k];
        }
        bend_rays(model, m, s);
        int refracted = 0, redone = 0;
        const auto same = [](float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b); };
        for (int k = 0; k < m; ++k) {
            // The scalar reference: the renderer's steps, one surface at a time.
            const glm::vec3 d = ds[k], n = ns[k], g = gs[k];
            const bool entering = glm::dot(d, g) < 0.0f;
            const glm::vec3 gf = entering ? g : -g;
            glm::vec3 nf = glm::dot(d, n) < 0.0f ? n : -n;
            if (glm::dot(nf, gf) <= 0.0f) nf = gf;
            const float cos_i = std::clamp(-glm::dot(d, nf), 0.0f, 1.0f);
            const glm::vec3 r = reflect_dir(d, nf);
            const float n_i = entering ? 1.0f : nis[k], n_t = entering ? nis[k] : 1.0f;
            glm::vec3 t(0.0f);
            const bool refracts = refract_dir(d, nf, n_i, n_t, t) && glm::dot(t, gf) < 0.0f;
            const float f = !refracts                          ? 1.0f
                            : model == FresnelModel::exact   ? fresnel_exact_r(cos_i, n_i, n_t)
                            : model == FresnelModel::schlick ? fresnel_schlick(cos_i, n_i, n_t)
                                                             : fresnel_exact_r(1.0f, n_i, n_t);
            SCOPED_TRACE(k);
            for (int c = 0; c < 3; ++c) {
                EXPECT_TRUE(same(s[BEND_GFX + c][k], gf[c]));
                EXPECT_TRUE(same(s[BEND_BACK_X + c][k], -gf[c]));
                EXPECT_TRUE(same(s[BEND_RX + c][k], r[c]));
                EXPECT_TRUE(same(s[BEND_TX + c][k], t[c]));
            }
            EXPECT_TRUE(same(s[BEND_COS][k], cos_i));
            EXPECT_EQ(s[BEND_REDO][k], glm::dot(r, gf) <= 0.0f ? 1.0f : 0.0f);
            EXPECT_EQ(s[BEND_REFRACTS][k], refracts ? 1.0f : 0.0f);
            EXPECT_TRUE(same(s[BEND_F][k], f));
            refracted += refracts, redone += glm::dot(r, gf) <= 0.0f;
        }
        EXPECT_GT(refracted, m / 4);  // the cases are all there
        EXPECT_GT(redone, 0);
    }
}

// The secondary hits' material slots, put one slot group at a time
// (put_base_materials, then put_extended_materials), are put_material's and
// put_extended's, point by point:
// every slot of every point the same bits, and nothing past the n points
// (or in the slots neither writes) touched.
TEST(SecondaryHits, MaterialColumnsArePutMaterialsPointByPoint) {
    std::mt19937 rng(911);
    std::uniform_real_distribution<float> u(-2.0f, 2.0f);
    std::vector<PackedMaterial> mats(5);
    for (PackedMaterial& m : mats)
        m = {{u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}, u(rng),
             {u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}, u(rng), u(rng), u(rng), u(rng), u(rng)};
    const auto bits = [](float v) { return std::bit_cast<uint32_t>(v); };
    for (int n : {0, 1, 7, 8, 37}) {
        constexpr int stride = 40;
        const float sentinel = std::bit_cast<float>(0x7fc01234u);
        std::vector<float> one(SLOTS * stride, sentinel), cols(SLOTS * stride, sentinel);
        std::vector<uint32_t> one_ids(ID_SLOTS * stride, 7u), col_ids(ID_SLOTS * stride, 7u);
        float *a[SLOTS], *b[SLOTS];
        uint32_t *ia[ID_SLOTS], *ib[ID_SLOTS];
        for (int s = 0; s < SLOTS; ++s) a[s] = one.data() + s * stride, b[s] = cols.data() + s * stride;
        for (int s = 0; s < ID_SLOTS; ++s) ia[s] = one_ids.data() + s * stride, ib[s] = col_ids.data() + s * stride;
        for (int k = 0; k < n; ++k) {
            const uint32_t material = static_cast<uint32_t>(rng() % mats.size());
            const uint32_t triangle = static_cast<uint32_t>(rng()), seed = static_cast<uint32_t>(rng());
            put_material(a, k, mats[material]);
            put_extended(a, ia, k, mats[material], material, triangle, seed);
            put_ids(ib, k, material, triangle, seed);
        }
        put_base_materials(b, ib[MAT], n, mats.data());
        put_extended_materials(b, ib[MAT], n, mats.data());
        for (size_t i = 0; i < one.size(); ++i) ASSERT_EQ(bits(one[i]), bits(cols[i])) << "n " << n << " float " << i;
        EXPECT_EQ(one_ids, col_ids) << "n " << n;
        if (n > 0) {
            EXPECT_NE(bits(cols[KDG * stride]), bits(sentinel));  // it did write
        }
    }
}
