// test_subsurface_knob.cpp — knob 11 of the accuracy report (the subsurface
// models against the random walk) and the report's machinery for a knob
// that cannot run (a model absent) or that caps its frames.
// Run from the repository root (models/ and ../shared/models).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "report/subsurface_knob.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/report.hpp"

namespace {

using namespace shadelab;

bool shared_models_present() {
    return std::filesystem::is_regular_file(subsurface_knob_bunny) &&
           std::filesystem::is_regular_file(subsurface_knob_suzanne);
}

const SettingResult& row_named(const KnobResult& r, const std::string& label) {
    for (const SettingResult& row : r.rows)
        if (row.label == label) return row;
    ADD_FAILURE() << "no row " << label;
    return r.rows.front();
}

// One run of the knob, shared by the tests below (a few seconds).
const KnobResult& small_run() {
    static const KnobResult r = [] {
        ReportOptions o;
        o.min_frames = 3, o.max_frames = 5, o.budget_ms = 0;  // the knob caps them at 3
        return run_knob(subsurface_knob(24), o);
    }();
    return r;
}

TEST(SubsurfaceKnob, IsInTheReportWithItsSettings) {
    const std::vector<Knob> knobs = accuracy_knobs(64);
    const Knob& k = knobs.back();
    ASSERT_EQ(k.name.rfind("11. Subsurface model", 0), 0u) << k.name;
    ASSERT_EQ(k.settings.size(), 14u);
    for (int v = 0; v < 2; ++v)
        for (const char* model : {"diffuse", "dipole, 8", "dipole, 32", "burley, 8", "burley, 32", "walk, 1 ", "walk, 4 "}) {
            int found = 0;
            for (const KnobSetting& s : k.settings) found += s.scene == v && s.label.find(model) != std::string::npos;
            EXPECT_EQ(found, 1) << model << " in variant " << v;
        }
    EXPECT_EQ(k.reference_statements, "subsurface walk; subsurface-samples " + std::to_string(subsurface_reference_walks));
    EXPECT_EQ(k.reference_scene, -1);
    EXPECT_GT(k.max_frames, 0);
    EXPECT_EQ(k.unavailable.empty(), shared_models_present());
    EXPECT_NE(k.name.find("16×16"), std::string::npos) << "a quarter of the report's size: " << k.name;
}

TEST(SubsurfaceKnob, BothModelsCarryAMedium) {
    if (!shared_models_present()) GTEST_SKIP() << "../shared/models absent";
    const Knob k = subsurface_knob(16);
    for (int v = 0; v < 2; ++v) {
        const Scene s = k.scene(v);
        EXPECT_GT(s.mesh.triangles.size(), 900u);
        ASSERT_FALSE(s.mesh.materials.empty());
        for (const Material& m : s.mesh.materials) EXPECT_TRUE(m.subsurface.present) << "variant " << v;
        EXPECT_EQ(s.mesh.materials[0].subsurface.medium, v == 0 ? "marble" : "skin1");
        EXPECT_EQ(s.settings.point_lights.size(), 2u);
        EXPECT_TRUE(s.settings.shadows);
        EXPECT_EQ(s.settings.width, 16);
    }
}

TEST(SubsurfaceKnob, WalkErrorFallsWithWalksAndDiffuseIsCheapest) {
    if (!shared_models_present()) GTEST_SKIP() << "../shared/models absent";
    const KnobResult& r = small_run();
    ASSERT_EQ(r.rows.size(), 14u);
    for (const char* model : {"marble bunny", "skin Suzanne"}) {
        const std::string m = model;
        const SettingResult &diffuse = row_named(r, m + ": diffuse"), &walk1 = row_named(r, m + ": walk, 1 walk"),
                            &walk4 = row_named(r, m + ": walk, 4 walks"),
                            &dipole32 = row_named(r, m + ": dipole, 32 probes");
        for (const SettingResult& row : r.rows) {
            EXPECT_GT(row.ms.median, 0.0) << row.label;
            EXPECT_TRUE(std::isfinite(row.error.rmse)) << row.label;
            EXPECT_GT(row.error.rmse, 0.0) << row.label;  // nothing equals the 64-walk reference
            EXPECT_LT(row.error.max_abs, 1.0) << row.label << ": NaN counts as 1";
        }
        // Monte Carlo noise falls with the walks (not to half: the
        // 64-walk reference's own noise is in both errors).
        EXPECT_LT(walk4.error.rmse, walk1.error.rmse) << m;
        // No rays against 32 probe segments or 4 walks per point: diffuse is
        // the cheapest (several times over; the fastest of 3 frames each, as
        // the machine may be busy).
        EXPECT_EQ(row_named(r, m + ": diffuse").frames, 3);
        EXPECT_LT(diffuse.ms.min, dipole32.ms.min) << m;
        EXPECT_LT(diffuse.ms.min, walk4.ms.min) << m;
    }
    std::printf("%s", knob_markdown(r).c_str());
}

TEST(ReportKnob, AnUnavailableKnobRendersNothingAndSaysWhy) {
    Knob k;
    k.name = "absent";
    k.reference = "itself";
    k.scene = [](int) -> Scene { throw std::logic_error("an unavailable knob must not build its scene"); };
    k.settings = {{"a", 0, ""}, {"b", 0, ""}};
    k.reference_statements = "aa 2";
    k.unavailable = "../shared/models/x.obj absent";
    const KnobResult r = run_knob(k, ReportOptions{});
    EXPECT_TRUE(r.rows.empty());
    const std::string md = knob_markdown(r);
    EXPECT_NE(md.find("### absent"), std::string::npos);
    EXPECT_NE(md.find("Not measured on this machine: ../shared/models/x.obj absent."), std::string::npos) << md;
    EXPECT_EQ(md.find("| setting |"), std::string::npos) << md;
}

TEST(ReportKnob, MaxFramesCapsTheTimedFrames) {
    Knob k;
    k.name = "capped";
    k.reference = "aa 2";
    k.scene = [](int) {
        Scene s;
        s.settings.width = s.settings.height = 8;
        s.settings.camera_given = s.settings.lights_given = true;
        s.mesh = make_uv_sphere_with_about(80);
        s.mesh.materials = {Material{}};
        s.mesh.material_of.assign(s.mesh.triangles.size(), 0);
        return s;
    };
    k.settings = {{"one", 0, ""}};
    k.reference_statements = "aa 2";
    ReportOptions o;
    o.min_frames = 7, o.max_frames = 31, o.budget_ms = 0;
    EXPECT_EQ(run_knob(k, o).rows[0].frames, 7);
    k.max_frames = 2;
    EXPECT_EQ(run_knob(k, o).rows[0].frames, 2);
}

}  // namespace
