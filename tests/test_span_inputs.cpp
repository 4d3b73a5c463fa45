// test_span_inputs.cpp — the span inputs of the plain Phong path and the
// untextured traced path (shade_rows.cpp, one_material_inputs): a span of
// one material is lit from per-worker arrays (uniform_slots) instead of
// per-pixel broadcasts; a span of two materials
// falls back to the per-pixel inputs from its second material on. Both
// must give the kernel the same numbers, so the same bits: compared here on
// spans of every length 1..40 and on soups of small triangles (runs of one
// or two pixels, gaps), for every kernel kind the plain path selects.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "shade/tag_runs.hpp"
#include "shadelab/render.hpp"

using namespace shadelab;

namespace {

constexpr int W = 64, H = 48;
// The camera's default view at z = 0: 3 · tan(22.5°) up and down.
const float pixel_size = static_cast<float>(2.0 * 3.0 * 0.41421356237309503 / H);

glm::vec3 at_pixel(float px, float py, float z) { return {(px - W / 2.0f) * pixel_size, (H / 2.0f - py) * pixel_size, z}; }

void add_triangle(Mesh& mesh, glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 na, glm::vec3 nb, glm::vec3 nc) {
    const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(), {a, b, c});
    mesh.normals.insert(mesh.normals.end(), {na, nb, nc});
    mesh.triangles.push_back({base, base + 1, base + 2});
    mesh.material_of.push_back(0);
}

// A staircase: row y of the triangle covers pixels [0, y + 1), so spans of
// every length 1..40 (rows 0..39), in one run each; then a strip over
// column 0 of every row in front of everything, material 1 in the mixed
// variant (so a span turns mixed after its first pixel); then a soup of
// small random triangles at random depths with random normals (some that
// cancel, some zero: the face normal stands in), rows 40..47 and
// overlapping the staircase.
Mesh span_mesh(uint32_t seed) {
    Mesh mesh;
    const glm::vec3 up(0, 0, 1);
    add_triangle(mesh, at_pixel(0.0f, 0.0f, 0), at_pixel(0.0f, 40.0f, 0), at_pixel(40.0f, 40.0f, 0),
                 glm::normalize(glm::vec3(0.3f, 0.1f, 1)), glm::normalize(glm::vec3(-0.2f, 0.4f, 1)), up);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    auto normal = [&] { return glm::normalize(glm::vec3(u(rng) - 0.5f, u(rng) - 0.5f, 0.6f + u(rng))); };
    for (int t = 0; t < 160; ++t) {
        const float cx = u(rng) * W, cy = u(rng) * H, size = 0.5f + 8.0f * u(rng) * u(rng), z = -0.3f * u(rng);
        auto corner = [&] { return at_pixel(cx + size * (u(rng) - 0.5f), cy + size * (u(rng) - 0.5f), z); };
        const glm::vec3 a = corner(), b = corner(), c = corner();
        if (t % 23 == 0) add_triangle(mesh, a, b, c, up, -up, up);  // normals that cancel along a line
        else if (t % 23 == 11) add_triangle(mesh, a, b, c, glm::vec3(0), glm::vec3(0), glm::vec3(0));  // everywhere: face normal
        else add_triangle(mesh, a, b, c, normal(), normal(), normal());
    }
    // The strip: pixel column 0 (centres at x = 0.5), every row.
    const uint32_t strip = static_cast<uint32_t>(mesh.triangles.size());
    // Nearer the eye, so x = 1.4 at z = 0.05 lands at about pixel 0.97.
    add_triangle(mesh, at_pixel(-1.0f, -1.0f, 0.05f), at_pixel(-1.0f, H + 1.0f, 0.05f), at_pixel(1.4f, H + 1.0f, 0.05f),
                 up, up, up);
    add_triangle(mesh, at_pixel(-1.0f, -1.0f, 0.05f), at_pixel(1.4f, H + 1.0f, 0.05f), at_pixel(1.4f, -1.0f, 0.05f),
                 up, up, up);
    mesh.material_of[strip] = mesh.material_of[strip + 1] = 1;
    return mesh;
}

Material shiny() {
    Material m;
    m.ka = {0.2f, 0.15f, 0.1f};
    m.kd = {0.6f, 0.5f, 0.3f};
    m.ks = {0.5f, 0.6f, 0.7f};
    m.ns = 37.0f;
    return m;
}

Scene span_scene(uint32_t seed, bool mixed) {
    Scene s;
    s.settings.width = W;
    s.settings.height = H;
    s.settings.camera_given = true;
    s.settings.lights_given = true;
    s.settings.ambient = glm::vec3(0.1f, 0.2f, 0.3f);
    s.settings.background = glm::vec3(0.05f);
    s.settings.threads = 1;
    s.mesh = span_mesh(seed);
    // Two materials with the same values: material 1 only makes spans mixed.
    s.mesh.materials = {shiny(), shiny()};
    if (!mixed)
        for (uint32_t& m : s.mesh.material_of) m = 0;
    return s;
}

// The light sets the plain kernel meets: lanes for 1-4 point lights, the
// passes for more or for directional lights.
void set_lights(Scene& s, int set) {
    const std::vector<PointLight> points = {{{1, 1, 2}, {2, 1.5f, 1}}, {{-1.5f, 0.5f, 1}, {1, 1, 2}},
                                            {{0, -1, 0.5f}, {0.5f, 0.5f, 0.5f}}, {{0.3f, 0.2f, 0.2f}, {0.2f, 0.1f, 0.3f}},
                                            {{2, -2, 3}, {3, 3, 3}}};
    s.settings.point_lights.assign(points.begin(), points.begin() + (set == 0 ? 1 : set == 1 ? 2 : set == 2 ? 5 : 2));
    s.settings.directional_lights.clear();
    if (set == 3) s.settings.directional_lights = {{{0.2f, -0.3f, -1}, {0.4f, 0.3f, 0.2f}}};
}

bool same_bits(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::vec3)) == 0;
}

}  // namespace

TEST(SpanInputs, OneMaterialSpansGiveTheBitsOfPerPixelMaterials) {
    int compared = 0;
    for (uint32_t seed : {1u, 2u, 3u})
        for (Reflection r : {Reflection::blinn, Reflection::phong})
            for (bool normalized : {false, true})
                for (bool two_sided : {false, true})
                    for (Interpolation interp : {Interpolation::perspective, Interpolation::affine})
                        for (int lights = 0; lights < 4; ++lights) {
                            Scene uniform = span_scene(seed, false), mixed = span_scene(seed, true);
                            for (Scene* s : {&uniform, &mixed}) {
                                s->settings.reflection = r, s->settings.normalized = normalized;
                                s->settings.two_sided = two_sided, s->settings.interp = interp;
                                set_lights(*s, lights);
                            }
                            std::vector<glm::vec3> a, b;
                            const Image ia = render(uniform, nullptr, &a), ib = render(mixed, nullptr, &b);
                            ASSERT_TRUE(same_bits(a, b)) << "seed " << seed << " reflection " << static_cast<int>(r)
                                                         << " normalized " << normalized << " two-sided " << two_sided
                                                         << " affine " << (interp == Interpolation::affine)
                                                         << " light set " << lights;
                            ASSERT_EQ(ia.rgb, ib.rgb);
                            // Without the strip the staircase's rows 16..39 start with a
                            // long run (renormalised run by run, not at the end of the
                            // span): the same bits again, but for column 0. Only on the
                            // lanes (1-4 point lights): the passes' auto-vectorised loops
                            // round a span's last n % 8 points differently (shade.hpp), so
                            // there a pixel's bits depend on where its span starts.
                            if (lights > 1) {
                                ++compared;
                                continue;
                            }
                            Scene bare = uniform;
                            bare.mesh.triangles.resize(bare.mesh.triangles.size() - 2);
                            bare.mesh.material_of.resize(bare.mesh.triangles.size());
                            std::vector<glm::vec3> c;
                            render(bare, nullptr, &c);
                            for (int y = 0; y < H; ++y)
                                ASSERT_EQ(std::memcmp(&a[y * W + 1], &c[y * W + 1], (W - 1) * sizeof(glm::vec3)), 0)
                                    << "row " << y << " light set " << lights;
                            ++compared;
                        }
    EXPECT_EQ(compared, 3 * 2 * 2 * 2 * 2 * 4);
}

TEST(SpanInputs, SpansCoverEveryLengthAndBothKindsOfSpan) {
    // What the test above needs to mean anything: the staircase alone makes
    // spans of 1..40 pixels (row y: about y + 1, in one run from pixel 0),
    // the soup leaves gaps, and the strip makes every span mixed.
    Scene s = span_scene(1, false);
    s.mesh.triangles.resize(1), s.mesh.material_of.resize(1);  // the staircase alone
    set_lights(s, 1);
    s.settings.background = glm::vec3(0.0f);
    s.settings.ambient = glm::vec3(0.5f);
    const Image img = render(s);
    for (int y = 0; y < 40; ++y) {
        int covered = 0, last = -1;
        for (int x = 0; x < W; ++x)
            if (img.at(x, y)[0] != 0) ++covered, last = x;
        EXPECT_EQ(covered, last + 1) << "row " << y;  // one run from pixel 0
        EXPECT_NEAR(covered, y + 1, 1) << "row " << y;
    }
    RenderStats st;
    render(span_scene(1, true), &st);
    EXPECT_GT(st.pixels_covered, static_cast<uint64_t>(H));
    EXPECT_LT(st.pixels_covered, static_cast<uint64_t>(W * H));
    // The strip covers column 0 of every row, so every span of the mixed
    // scene turns mixed after its first pixel: with a strip of another
    // colour, column 0 alone differs from the one-material image, and
    // every other pixel keeps its own material.
    Scene one = span_scene(1, false), two = span_scene(1, true);
    two.mesh.materials[1].ka = {0.9f, 0.0f, 0.9f};
    for (Scene* sc : {&one, &two}) set_lights(*sc, 1);
    const Image a = render(one), b = render(two);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const bool same = std::memcmp(a.at(x, y), b.at(x, y), 3) == 0;
            ASSERT_EQ(same, x != 0) << "pixel " << x << "," << y;
        }
}

TEST(SpanInputs, MaterialArraysFollowTheMaterialFromFrameToFrame) {
    // A worker's material arrays outlive the frame: a second frame through
    // the same context with other material values (same index) must not
    // see the first frame's.
    Scene red = span_scene(4, false), blue = span_scene(4, false);
    red.mesh.materials[0].kd = {0.9f, 0.1f, 0.1f};
    blue.mesh.materials[0].kd = {0.1f, 0.1f, 0.9f};
    blue.mesh.materials[0].ns = 5.0f;
    for (Scene* s : {&red, &blue}) set_lights(*s, 1);
    std::vector<glm::vec3> fresh, after_red;
    render(blue, nullptr, &fresh);
    const EffectPlan plan_red = make_plan(red), plan_blue = make_plan(blue);
    RenderContextPtr ctx = make_render_context();
    render_frame(red, plan_red, *ctx);
    render_frame(blue, plan_blue, *ctx, nullptr, &after_red);
    EXPECT_TRUE(same_bits(fresh, after_red));
    // A wider frame after a narrower one: the arrays must grow too.
    Scene wide = span_scene(4, false);
    wide.settings.width = 1500;  // wider than the 1024 floats a worker's arrays start with
    set_lights(wide, 1);
    std::vector<glm::vec3> wide_fresh, wide_after;
    render(wide, nullptr, &wide_fresh);
    render_frame(wide, make_plan(wide), *ctx, nullptr, &wide_after);
    EXPECT_TRUE(same_bits(wide_fresh, wide_after));
}

TEST(SpanInputs, RunBeginIsWhereTheTagStartsAtEveryOffset) {
    // tag_run_begin finds a row's trailing background: runs of every length
    // 0..40 ending at every place of the 16-wide blocks, with and without a
    // floor inside the run, against a pixel-by-pixel search.
    constexpr uint32_t bg = 0xffffffffu;
    for (int len = 0; len <= 40; ++len)
        for (int end = len; end < 60; end += 3)
            for (int floor : {0, end - len / 2, end - len, std::max(0, end - len - 2)}) {
                std::vector<uint32_t> tags(64, 5u);
                for (int k = end - len; k < end; ++k) tags[k] = bg;
                int want = end;
                while (want > floor && tags[want - 1] == bg) --want;
                ASSERT_EQ(tag_run_begin(tags.data(), floor, end, bg), want) << len << " " << end << " " << floor;
            }
    std::vector<uint32_t> none(33, bg);
    EXPECT_EQ(tag_run_begin(none.data(), 0, 33, bg), 0);  // a row of background only
    EXPECT_EQ(tag_run_begin(none.data(), 0, 0, bg), 0);
}

TEST(SpanInputs, TracedSpansOfOneMaterialGiveTheBitsOfPerPixelInputs) {
    // The traced path (shadow rays, and the extended kernel for a
    // translucent, emissive or anisotropic material) reads a one-material
    // span's constant terms from the worker's arrays too; the strip's
    // second material (same values) sends every span per pixel after its
    // first pixel. Same bits, and the same shadow rays: a gap must not send
    // rays as a translucent point would.
    int compared = 0;
    for (uint32_t seed : {1u, 2u})
        for (int kind = 0; kind < 4; ++kind)  // plain material, translucent, emissive, anisotropic
            for (bool two_sided : {false, true}) {
                Scene uniform = span_scene(seed, false), mixed = span_scene(seed, true);
                for (Scene* s : {&uniform, &mixed}) {
                    s->settings.shadows = true, s->settings.two_sided = two_sided;
                    set_lights(*s, 1);
                    for (Material& m : s->mesh.materials) {
                        if (kind == 1) m.kt = {0.3f, 0.2f, 0.1f};
                        if (kind == 2) m.ke = {0.1f, 0.05f, 0.2f};
                        if (kind == 3) m.aniso = 0.6f, m.anisor = 0.2f;
                    }
                }
                std::vector<glm::vec3> a, b;
                RenderStats sa, sb;
                const Image ia = render(uniform, &sa, &a), ib = render(mixed, &sb, &b);
                ASSERT_GT(sa.shadow_rays, 0u);
                ASSERT_TRUE(same_bits(a, b)) << "seed " << seed << " kind " << kind << " two-sided " << two_sided;
                ASSERT_EQ(ia.rgb, ib.rgb);
                EXPECT_EQ(sa.shadow_rays, sb.shadow_rays) << "seed " << seed << " kind " << kind;
                ++compared;
            }
    EXPECT_EQ(compared, 2 * 4 * 2);
}

namespace {

// Side-by-side bands of one row of pixels, each band two triangles of its
// own (a rectangle whose edges lie on pixel boundaries), `gap` pixels
// apart or touching: every span of the image is runs of every length
// 1..23 followed by another band's run or a gap. Band b's corner normals
// vary with b; every seventh band's normals cancel along a line (the face
// normal stands in there).
constexpr int band_width = 400, band_height = 4;

Mesh band_mesh(int only) {
    const float size = static_cast<float>(2.0 * 3.0 * 0.41421356237309503 / band_height);
    const auto at = [&](float px, float py) {
        return glm::vec3((px - band_width / 2.0f) * size, (band_height / 2.0f - py) * size, 0.0f);
    };
    Mesh mesh;
    int x = 0;
    for (int b = 0; x < band_width; ++b) {
        const int w = 1 + (b * 7) % 23, gap = b % 3 == 0 ? 0 : b % 4;
        if (only < 0 || only == b) {
            const float t = 0.1f * static_cast<float>(b % 9);
            const glm::vec3 n0 = glm::normalize(glm::vec3(t - 0.4f, 0.2f, 1.0f)), n1 = glm::normalize(glm::vec3(0.3f, t, 1.0f));
            const glm::vec3 n2 = b % 7 == 3 ? -n0 : glm::normalize(glm::vec3(-t, -0.3f, 1.0f));
            const glm::vec3 c0 = at(static_cast<float>(x), -1.0f), c1 = at(static_cast<float>(x + w), -1.0f);
            const glm::vec3 c2 = at(static_cast<float>(x + w), band_height + 1.0f), c3 = at(static_cast<float>(x), band_height + 1.0f);
            add_triangle(mesh, c0, c2, c1, n0, n2, n1);
            add_triangle(mesh, c0, c3, c2, n0, n1, n2);
        }
        x += w + gap;
    }
    mesh.materials = {shiny()};
    return mesh;
}

}  // namespace

TEST(SpanInputs, EveryRunGivesTheBitsOfItsTriangleAlone) {
    // phong_run lights a run eight points per step, its last step a whole
    // one that runs past the run's end into the next run's (or gap's)
    // points, which that one writes again. So each pixel must show the same
    // bits as when its band is drawn alone (its run then the span's only
    // one, renormalised by phong_run instead of at the span's end, and its
    // last points one by one): nothing of a neighbour leaks in, and a
    // point's inputs do not depend on where it falls in a step. Point
    // lights on the lanes, whose bits do not depend on the place either.
    Scene all;
    all.settings.width = band_width, all.settings.height = band_height;
    all.settings.camera_given = all.settings.lights_given = true;
    all.settings.ambient = glm::vec3(0.1f, 0.2f, 0.3f);
    all.settings.background = glm::vec3(0.05f);
    all.settings.threads = 1;
    all.mesh = band_mesh(-1);
    set_lights(all, 1);
    std::vector<glm::vec3> every, alone;
    render(all, nullptr, &every);
    const int bands = static_cast<int>(all.mesh.triangles.size()) / 2;
    int compared = 0;
    for (int b = 0; b < bands; ++b) {
        Scene one = all;
        one.mesh = band_mesh(b);
        render(one, nullptr, &alone);
        for (size_t p = 0; p < alone.size(); ++p) {
            if (std::memcmp(&alone[p], &all.settings.background, sizeof(glm::vec3)) == 0) continue;
            ASSERT_EQ(std::memcmp(&alone[p], &every[p], sizeof(glm::vec3)), 0) << "band " << b << " pixel " << p;
            ++compared;
        }
    }
    EXPECT_GT(bands, 30);
    EXPECT_GT(compared, band_width * band_height / 2);
}
