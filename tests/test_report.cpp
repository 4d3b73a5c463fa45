// test_report.cpp — the accuracy report: knobs, references (the texture knobs' too), --interp, --aa.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "shadelab/error.hpp"
#include "shadelab/geometry.hpp"
#include "report/reference.hpp"
#include "report/textured_surfaces.hpp"
#include "shadelab/render.hpp"
#include "shadelab/report.hpp"
#include "shadelab/scene_file.hpp"

namespace {

using namespace shadelab;

Scene base_scene(int w, int h) {
    Scene s;
    RenderSettings& r = s.settings;
    r.width = w, r.height = h;
    r.camera = Camera{};  // eye (0,0,3), looking at the origin, fov 45
    r.camera_given = true;
    r.lights_given = true;
    r.background = {0.05f, 0.05f, 0.1f};
    r.ambient = glm::vec3(0.1f);
    r.point_lights = {{{3, 3, 3}, {14, 13, 12}}, {{-4, 1, 2}, {3, 4, 6}}};
    r.threads = 2;
    return s;
}

Scene sphere(int size, int64_t triangles) {
    Scene s = base_scene(size, size);
    s.mesh = make_uv_sphere_with_about(triangles);
    Material m;
    m.kd = {0.8f, 0.35f, 0.2f}, m.ka = m.kd, m.ks = glm::vec3(0.6f), m.ns = 40.0f;
    s.mesh.materials = {m};
    s.mesh.material_of.assign(s.mesh.triangles.size(), 0);
    return s;
}

LinearImage rendered(const Scene& s) {
    LinearImage out;
    render(s, nullptr, &out);
    return out;
}

double max_difference(const LinearImage& a, const LinearImage& b) {
    double worst = 0;
    for (size_t i = 0; i < a.size(); ++i)
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(a[i][c]) - double(b[i][c])));
    return worst;
}

// A rectangle of the plane z = 0 (corner, edges), normal +Z, one glossy material.
Scene quad(int size, glm::vec3 corner, glm::vec3 e1, glm::vec3 e2) {
    Scene s = base_scene(size, size);
    Mesh& m = s.mesh;
    m.positions = {corner, corner + e1, corner + e1 + e2, corner + e2};
    const glm::vec3 n = glm::normalize(glm::cross(e1, e2));
    m.normals.assign(4, n);
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    Material mat;
    mat.kd = glm::vec3(0.7f), mat.ka = mat.kd, mat.ks = glm::vec3(0.5f), mat.ns = 30.0f;
    m.materials = {mat};
    m.material_of = {0, 0};
    s.settings.point_lights = {{{0.3f, 0.3f, 0.5f}, {0.5f, 0.5f, 0.5f}}};
    return s;
}

// ---------------------------------------------------------------- errors

TEST(ReportError, RmseMaxAndPsnr) {
    const LinearImage ref(4, glm::vec3(0.5f));
    LinearImage img = ref;
    EXPECT_EQ(image_error(img, ref).rmse, 0.0);
    EXPECT_TRUE(std::isinf(image_error(img, ref).psnr));
    img[0] = glm::vec3(0.6f, 0.5f, 0.5f);  // one channel of 12 off by 0.1
    const ErrorStats e = image_error(img, ref);
    EXPECT_NEAR(e.rmse, std::sqrt(0.01 / 12.0), 1e-7);
    EXPECT_NEAR(e.max_abs, 0.1, 1e-6);
    EXPECT_NEAR(e.psnr, -20.0 * std::log10(e.rmse), 1e-9);
    // Clamped to [0, 1] (what a display shows), and NaN is the worst error.
    img[0] = glm::vec3(7.0f, 0.5f, 0.5f);
    EXPECT_NEAR(image_error(img, ref).max_abs, 0.5, 1e-6);
    img[0] = glm::vec3(NAN, 0.5f, 0.5f);
    EXPECT_EQ(image_error(img, ref).max_abs, 1.0);
    EXPECT_THROW(image_error(LinearImage(3), ref), std::invalid_argument);
}

TEST(ReportError, LogLogSlope) {
    std::vector<double> x, y;
    for (double n : {1.0, 4.0, 16.0, 64.0}) x.push_back(n), y.push_back(3.0 / std::sqrt(n));
    EXPECT_NEAR(log_log_slope(x, y), -0.5, 1e-12);
    EXPECT_EQ(log_log_slope({1.0}, {1.0}), 0.0);
    EXPECT_EQ(log_log_slope({1.0, 2.0}, {0.0, 0.0}), 0.0);  // no positive pair: no slope
}

// ---------------------------------------------------------------- a knob

TEST(ReportKnob, TinyKnobRowsAreWellFormed) {
    Knob k;
    k.name = "tiny";
    k.reference = "the exact sphere";
    k.scene = [](int v) { return sphere(32, v == 0 ? 80 : 1280); };
    k.settings = {{"flat, coarse", 0, "shading flat"}, {"phong, fine", 1, "shading phong; reflection phong"}};
    k.reference_image = [](const Scene& s) { return sphere_reference(s, glm::dvec3(0.0), 1.0, 0); };
    ReportOptions o;
    o.min_frames = 2, o.max_frames = 3, o.budget_ms = 0, o.threads = 1;
    const KnobResult r = run_knob(k, o);
    ASSERT_EQ(r.rows.size(), 2u);
    EXPECT_EQ(r.name, "tiny");
    EXPECT_EQ(r.reference_images, 1);
    EXPECT_GT(r.reference_ms, 0.0);
    bool one_cheapest = false;
    for (const SettingResult& row : r.rows) {
        EXPECT_EQ(row.frames, 2);
        EXPECT_GT(row.ms.min, 0.0);
        EXPECT_LE(row.ms.min, row.ms.median);
        EXPECT_LE(row.ms.median, row.ms.max);
        EXPECT_GT(row.error.rmse, 0.0);
        EXPECT_GE(row.error.max_abs, row.error.rmse);
        EXPECT_LE(row.error.max_abs, 1.0);
        EXPECT_NEAR(row.error.psnr, -20.0 * std::log10(row.error.rmse), 1e-9);
        EXPECT_GE(row.vs_cheapest, 1.0);
        one_cheapest |= row.vs_cheapest == 1.0;
    }
    EXPECT_TRUE(one_cheapest);
    // The fine Phong sphere is closer to the exact one than the coarse flat one.
    EXPECT_LT(r.rows[1].error.rmse, r.rows[0].error.rmse);
    EXPECT_EQ(r.rows[0].label, "flat, coarse");

    const std::string md = knob_markdown(r);
    EXPECT_NE(md.find("### tiny"), std::string::npos);
    EXPECT_NE(md.find("Reference: the exact sphere"), std::string::npos);
    // A header, a rule and one row per setting, each with 7 '|'.
    int rows = 0;
    size_t pos = 0;
    while ((pos = md.find("\n|", pos)) != std::string::npos) {
        const size_t end = md.find('\n', pos + 1);
        const std::string line = md.substr(pos + 1, end - pos - 1);
        EXPECT_EQ(std::count(line.begin(), line.end(), '|'), 7) << line;
        ++rows, pos = end;
    }
    EXPECT_EQ(rows, 4);
    EXPECT_NE(md.find("| flat, coarse | "), std::string::npos);
}

TEST(ReportKnob, BadStatementNamesTheKnob) {
    Knob k;
    k.name = "broken";
    k.reference = "itself";
    k.scene = [](int) { return sphere(8, 80); };
    k.settings = {{"oops", 0, "shading sideways"}};
    try {
        run_knob(k, ReportOptions{});
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("broken: oops"), std::string::npos) << e.what();
    }
}

TEST(ReportKnob, TheReportHasElevenKnobsWithReferences) {
    const std::vector<Knob> knobs = accuracy_knobs(16);
    ASSERT_EQ(knobs.size(), 11u);
    for (const Knob& k : knobs) {
        EXPECT_FALSE(k.reference.empty()) << k.name;
        EXPECT_GE(k.settings.size(), 3u) << k.name;
        EXPECT_TRUE(k.reference_image || !k.reference_statements.empty()) << k.name;
    }
    EXPECT_TRUE(knobs[7].fit_slope);
}

TEST(ReportKnob, PlotIsDrawn) {
    KnobResult r;
    r.name = "a knob (detail)";
    for (double t : {1.0, 10.0}) {
        SettingResult s;
        s.ms = {t, t, t};
        s.error.rmse = 0.1 / t;
        r.rows.push_back(s);
    }
    const Image img = error_time_plot({r}, 500, 300);
    ASSERT_EQ(img.width, 500);
    int coloured = 0;  // the first palette colour (red) of the line and the legend
    for (size_t i = 0; i + 2 < img.rgb.size(); i += 3) coloured += img.rgb[i] > 180 && img.rgb[i + 1] < 80;
    EXPECT_GT(coloured, 50);
}

TEST(ReportSchlick, TableAndLargestError) {
    const std::string md = schlick_error_markdown(1.5);
    EXPECT_NE(md.find("| 0 | 0.0400 | 0.0400 | 0.0000 |"), std::string::npos) << md;
    EXPECT_NE(md.find("Largest error over all angles"), std::string::npos);
}

// ---------------------------------------------------------------- references

TEST(ReportReference, ExactSphereAgreesWithFinePhongMeshMoreThanWithCoarse) {
    const Scene fine = sphere(96, 20000), coarse = sphere(96, 80);
    const LinearImage ref = sphere_reference(fine, glm::dvec3(0.0), 1.0, 0);
    const ErrorStats e_fine = image_error(rendered(fine), ref), e_coarse = image_error(rendered(coarse), ref);
    EXPECT_LT(e_fine.rmse, 0.01);
    EXPECT_GT(e_coarse.rmse, 5.0 * e_fine.rmse);
    // Away from the silhouette the fine mesh matches to a few 1e-3.
    const LinearImage img = rendered(fine);
    const glm::vec3 centre_img = img[48 * 96 + 48], centre_ref = ref[48 * 96 + 48];
    EXPECT_NEAR(centre_img.r, centre_ref.r, 3e-3);
    EXPECT_NEAR(centre_img.g, centre_ref.g, 3e-3);
}

TEST(ReportReference, DoublePathMatchesTheFloatPipelineAtTheOrigin) {
    const Scene s = sphere(48, 320);
    const ErrorStats e = image_error(rendered(s), mesh_reference_double(s));
    EXPECT_LT(e.rmse, 2e-3);  // a few silhouette pixels may flip under the fill rule
}

TEST(ReportReference, PrimaryRayThroughTheCentreLooksAtTheTarget) {
    RenderSettings s = base_scene(9, 9).settings;
    const CameraRay r = primary_ray(s, 4, 4);
    EXPECT_NEAR(r.dir.x, 0.0, 1e-12);
    EXPECT_NEAR(r.dir.y, 0.0, 1e-12);
    EXPECT_NEAR(r.dir.z, -1.0, 1e-12);
    // Row 0 is the top: its ray points up.
    EXPECT_GT(primary_ray(s, 4, 0).dir.y, 0.0);
}

// ---------------------------------------------------------------- texture knobs

const Knob& knob_named(const std::vector<Knob>& knobs, const std::string& prefix) {
    for (const Knob& k : knobs)
        if (k.name.rfind(prefix, 0) == 0) return k;
    throw std::runtime_error("no knob " + prefix);
}

ReportOptions one_frame() {
    ReportOptions o;
    o.min_frames = 1, o.max_frames = 1, o.budget_ms = 0, o.threads = 2;
    return o;
}

double rmse_of(const KnobResult& r, const std::string& label) {
    for (const SettingResult& row : r.rows)
        if (row.label == label) return row.error.rmse;
    throw std::runtime_error("no row " + label);
}

TEST(ReportTexture, BoxFilteredReferenceIsTheRenderWhereTheTextureIsConstant) {
    // One texel of 0.5: every filter reads 0.5, so the renderer and the
    // reference must agree on the lighting itself (texel × Kd × E cosθ).
    Scene s = knob_named(accuracy_knobs(48), "9.").scene(0);
    s.settings.threads = 2;
    s.mesh.textures = {texture_from_texels(1, 1, {glm::vec4(0.5f, 0.5f, 0.5f, 1.0f)}, "grey")};
    const LinearImage ref = box_filtered_texture_reference(s, checker_floor, 4);
    EXPECT_LT(max_difference(rendered(s), ref), 1e-5);
    EXPECT_NEAR(ref[47 * 48 + 24].r, 0.5f, 1e-6);  // bottom row: floor, lit straight down by E = 1
    // Without the map: the plain rectangle reference, Kd·E = 1.
    s.mesh.materials[0].map_kd = TextureMap{};
    EXPECT_LT(max_difference(rendered(s), box_filtered_texture_reference(s, checker_floor, 4)), 1e-5);
}

TEST(ReportTexture, BoxFilteredReferenceConverges) {
    Scene s = knob_named(accuracy_knobs(48), "9.").scene(0);
    const LinearImage r16 = box_filtered_texture_reference(s, checker_floor, 16);
    const LinearImage r32 = box_filtered_texture_reference(s, checker_floor, 32);
    const LinearImage r4 = box_filtered_texture_reference(s, checker_floor, 4);
    const double step16 = image_error(r16, r32).rmse, step4 = image_error(r4, r32).rmse;
    EXPECT_LT(step16, 0.5 * step4);
    EXPECT_LT(step16, 0.006) << "16x16 sub-samples against 32x32";
}

TEST(ReportTexture, FilterErrorsOnTheGrazingFloorAreInASensibleOrder) {
    const KnobResult r = run_knob(knob_named(accuracy_knobs(64), "9."), one_frame());
    const double nearest = rmse_of(r, "nearest"), bilinear = rmse_of(r, "bilinear"),
                 trilinear = rmse_of(r, "trilinear"), aniso4 = rmse_of(r, "anisotropic 4"),
                 aniso16 = rmse_of(r, "anisotropic 16");
    EXPECT_GT(nearest, trilinear);
    EXPECT_GT(nearest, aniso16);
    EXPECT_GE(nearest, bilinear * 0.95);  // both read level 0 only: about the same aliasing
    EXPECT_LE(aniso16, trilinear);
    EXPECT_LE(aniso16, aniso4 * 1.05);
}

TEST(ReportBump, HeightFieldReferenceConverges) {
    const std::vector<Knob> knobs = accuracy_knobs(64);
    const Knob& k = knob_named(knobs, "10.");
    Scene ref = k.scene(k.reference_scene), half = ref;
    half.mesh = height_field_grid(waves, 256, true);
    half.mesh.materials = ref.mesh.materials;
    half.mesh.material_of.assign(half.mesh.triangles.size(), 0);
    const double halving = image_error(rendered(half), rendered(ref)).rmse;
    // Far below the smallest error of the knob's settings.
    const KnobResult r = run_knob(k, one_frame());
    double smallest = INFINITY;
    for (const SettingResult& row : r.rows) smallest = std::min(smallest, row.error.rmse);
    EXPECT_LT(halving, 0.25 * smallest) << "256 against 512 cells: " << halving;
}

TEST(ReportBump, ErrorFallsWithTheBumpMapsResolutionAndTheGridsTessellation) {
    const KnobResult r = run_knob(knob_named(accuracy_knobs(64), "10."), one_frame());
    const double b64 = r.rows[0].error.rmse, b256 = r.rows[1].error.rmse, b1024 = r.rows[2].error.rmse;
    EXPECT_GT(b64, b256);
    EXPECT_GE(b256 * 1.05, b1024);
    const double none = rmse_of(r, "no bump map, 2 triangles, phong");
    EXPECT_GT(none, 1.5 * b1024) << "the bump map must show the relief";
    EXPECT_GT(rmse_of(r, "displaced grid, 288 triangles, phong"), rmse_of(r, "displaced grid, 18k triangles, phong"));
}

// ---------------------------------------------------------------- --interp

TEST(ReportInterp, AffineDiffersFromPerspectiveOnATiltedQuad) {
    Scene s = quad(64, {-1, -1, 0}, {2, 0, 0}, {0, 2, 0});
    s.settings.camera.eye = {0, -2.2, 1.0};  // grazing: depth varies strongly over the quad
    s.settings.camera.target = {0, 0.3, 0};
    const LinearImage persp = rendered(s);
    apply_statements(s, "interp affine", "test");
    const LinearImage affine = rendered(s);
    EXPECT_GT(max_difference(persp, affine), 0.05);
    // Perspective is the one that matches the exact quad.
    const LinearImage ref = rectangle_reference(s, {-1, -1, 0}, {2, 0, 0}, {0, 2, 0}, 0);
    EXPECT_LT(image_error(persp, ref).rmse, 0.2 * image_error(affine, ref).rmse);
}

TEST(ReportInterp, AffineEqualsPerspectiveOnAScreenParallelQuad) {
    Scene s = quad(64, {-0.8f, -0.8f, 0}, {1.6f, 0, 0}, {0, 1.6f, 0});  // faces the eye at (0,0,3)
    const LinearImage persp = rendered(s);
    apply_statements(s, "interp affine", "test");
    const LinearImage affine = rendered(s);
    // Equal depth at every corner: λ = (q·b)·w and b = (q·b)/q agree up to one rounding.
    EXPECT_LT(max_difference(persp, affine), 1e-5);
    EXPECT_EQ(make_plan(s).interp, Interpolation::affine);
    EXPECT_NE(describe_plan(make_plan(s), s).find("affine"), std::string::npos);
}

// ---------------------------------------------------------------- --aa

TEST(ReportAa, Aa1IsThePlainRenderBitForBit) {
    Scene s = sphere(40, 320);
    const Image plain = render(s);
    apply_statements(s, "aa 1", "test");
    EXPECT_EQ(render(s).rgb, plain.rgb);
}

TEST(ReportAa, HalfCoveredEdgePixelGetsTheMean) {
    // A quad from x = 0 rightwards, facing the eye, lit only by ambient
    // light (Ka·La = 0.5) on a black background. On a 9-pixel-wide image
    // x = 0 falls on the centre of pixel 4: with aa 2 its left samples
    // (x + 0.25) miss and its right ones (x + 0.75) hit.
    Scene s = quad(9, {0, -5, 0}, {10, 0, 0}, {0, 10, 0});
    s.settings.point_lights.clear();
    s.settings.background = glm::vec3(0.0f);
    s.settings.ambient = glm::vec3(0.5f);
    s.mesh.materials[0].ka = glm::vec3(1.0f);
    apply_statements(s, "aa 2", "test");
    LinearImage lin;
    const Image img = render(s, nullptr, &lin);
    ASSERT_EQ(img.width, 9);
    ASSERT_EQ(lin.size(), 81u);
    for (int x = 0; x < 9; ++x) {
        const float v = lin[4 * 9 + x].r;
        if (x < 4) EXPECT_EQ(v, 0.0f) << x;
        else if (x > 4) EXPECT_EQ(v, 0.5f) << x;
        else EXPECT_EQ(v, 0.25f);
    }
    EXPECT_EQ(img.at(4, 4)[0], 64);  // 0.25 * 255 rounded
}

TEST(ReportAa, SupersampledSizeBeyondTheLimitIsRefused) {
    Scene s = sphere(8, 80);
    s.settings.width = 2000, s.settings.height = 10;
    s.settings.aa = 16;
    try {
        render(s);
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("32000x160"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("max_image_side"), std::string::npos) << e.what();
    }
}

// ---------------------------------------------------------------- scene file

InputError parse_error(const std::string& text) {
    try {
        parse_scene_text(text, "file.scn");
    } catch (const InputError& e) {
        return e;
    }
    ADD_FAILURE() << "no error for: " << text;
    return InputError("", 0, "");
}

TEST(ReportSceneFile, InterpAndAaStatements) {
    const SceneDescription d = parse_scene_text("interp affine\naa 4\n", "file.scn");
    EXPECT_EQ(d.settings.interp, Interpolation::affine);
    EXPECT_EQ(d.settings.aa, 4);
    const SceneDescription def = parse_scene_text("", "file.scn");
    EXPECT_EQ(def.settings.interp, Interpolation::perspective);
    EXPECT_EQ(def.settings.aa, 1);
    EXPECT_EQ(parse_scene_text("interp affine\ninterp perspective\n", "f.scn").settings.interp,
              Interpolation::perspective);
}

TEST(ReportSceneFile, InterpAndAaErrors) {
    const struct {
        const char* text;
        const char* needle;
    } cases[] = {
        {"size 64 48\ninterp sideways\n", "file.scn:2: interp: unknown interpolation 'sideways' (expected 'perspective' or 'affine')"},
        {"size 64 48\ninterp\n", "file.scn:2: interp: expected 'perspective' or 'affine' after 'interp', got end of line"},
        {"size 64 48\ninterp affine x\n", "unexpected extra token 'x'"},
        {"size 64 48\naa 0\n", "file.scn:2: aa: expected an integer in 1..16"},
        {"size 64 48\naa 17\n", "expected an integer in 1..16"},
        {"size 64 48\naa 2.5\n", "expected an integer in 1..16"},
        {"size 64 48\naa\n", "got end of line"},
        {"size 2000 100\naa 16\n", "file.scn:2: aa: with aa 16 the supersampled image would be 32000x1600, beyond max_image_side 16384"},
        {"aa 16\nsize 2000 100\n", "file.scn:2: size: with aa 16 the supersampled image would be 32000x1600"},
        {"size 64 48\nintrp affine\n", "did you mean 'interp'?"},
    };
    for (const auto& c : cases) {
        const InputError e = parse_error(c.text);
        EXPECT_NE(std::string(e.what()).find(c.needle), std::string::npos) << c.text << " -> " << e.what();
    }
    // 1024 x 16 still fits.
    EXPECT_EQ(parse_scene_text("size 1024 1024\naa 16\n", "f.scn").settings.aa, 16);
}

}  // namespace
