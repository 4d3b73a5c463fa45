// test_probes.cpp — the batches subsurface.cpp traces probe rays in: a
// point whose probes span several batches, shadow rays batched whole, hit
// by hit, or one at a time (many lights), and the same image for any
// thread count on the milk demo. The goldens (test_golden.cpp) hold the
// bundled subsurface scenes to the bits of the one-ray-at-a-time code.
#include <gtest/gtest.h>

#include "mtl_fixture.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "shade/bssrdf.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene_file.hpp"
#include "temp_dir.hpp"

using namespace shadelab;

namespace {

using fixture::write_file;

// σa = (0.05, 0.1, 0.3), σs' = 1 per unit, index 1 (no Fresnel).
const std::string medium = "subsurface_sigma_a 0.05 0.1 0.3\nsubsurface_sigma_s 1\nNi 1\n";

// A thick slab (top face y = 0, 100 x 100, 30 deep) of the medium seen from
// straight above (a 3.5-unit window at the middle of its top), and a black
// bar at y = 4 over x < -4, out of view, whose shadow under light from
// direction (1, -1, 0) covers the window's x < 0 half. `extra`: lights and
// statements.
Scene probe_slab(const TempDir& dir, const std::string& extra) {
    write_file(dir.path(), "slab.mtl",
               "newmtl slab\nKa 0 0 0\nKd 0.3 0.3 0.3\nKs 0 0 0\n" + medium + "newmtl bar\nKa 0 0 0\nKd 0 0 0\nKs 0 0 0\n");
    write_file(dir.path(), "slab.obj",
               "mtllib slab.mtl\ns off\n"
               "v -50 -30 -50\nv 50 -30 -50\nv 50 0 -50\nv -50 0 -50\nv -50 -30 50\nv 50 -30 50\nv 50 0 50\nv -50 0 50\n"
               "v -40 4 -50\nv -4 4 -50\nv -4 4 50\nv -40 4 50\n"
               "usemtl slab\n"
               "f 1 4 3 2\nf 5 6 7 8\nf 1 5 8 4\nf 2 3 7 6\nf 1 2 6 5\nf 4 8 7 3\n"
               "usemtl bar\nf 9 10 11 12\n");
    const std::string scn = write_file(dir.path(), "slab.scn",
                                       "size 16 16\nbackground 0 0 0\nambient 0 0 0\n"
                                       "camera eye 0 20 0 target 0 0 0 up 0 0 -1 fov 10 near 1 far 100\n"
                                       "model slab.obj\nsubsurface dipole\n" + extra);
    std::vector<std::string> warnings;
    Scene s = load_scene(parse_scene_file(scn), &warnings);
    EXPECT_TRUE(warnings.empty()) << testing::PrintToString(warnings);
    return s;
}

// `count` shadowed directional lights from (1, -1, 0), of radiance 2 together.
std::string lights(int count) {
    std::string text = "shadows on\n";
    const std::string r = std::to_string(2.0 / count);  // exact in 6 decimals for the counts used
    for (int i = 0; i < count; ++i) text += "light directional direction 1 -1 0 radiance " + r + " " + r + " " + r + "\n";
    return text;
}

glm::dvec3 mean_of(const std::vector<glm::vec3>& image) {
    glm::dvec3 sum(0.0);
    for (const glm::vec3& c : image) sum += glm::dvec3(c);
    return sum / double(image.size());
}

}  // namespace

// 300 probes per point: every batch (256 probes) ends inside a point, whose
// sum is carried into the next one. The slab, lit straight down, shows 2 ×
// its total diffuse reflectance (as test_subsurface's 8-probe check); a
// carried point that lost its probes of one batch would be far below.
TEST(ProbeBatch, APointsProbesSpanBatches) {
    const TempDir dir("shadelab_probes_");
    const Scene s = probe_slab(dir, "light directional direction 0 -1 0 radiance 2 2 2\nsubsurface-samples 300\n");
    std::vector<glm::vec3> linear;
    RenderStats st;
    render(s, &st, &linear);
    EXPECT_GE(st.probe_rays, 256u * 300u);
    const glm::dvec3 got = mean_of(linear);
    for (int ch = 0; ch < 3; ++ch) {
        const double want = 2.0 * dipole_total_reflectance(1.0 / (1.0 + (ch == 0 ? 0.05 : ch == 1 ? 0.1 : 0.3)), 1.0);
        EXPECT_NEAR(got[ch], want, 0.02 * want) << ch;
    }
}

// The same light split into 1, 4, 800 (one hit's shadow rays per batched
// query) and 1250 (more than a batch holds: one ray at a time) identical
// lights: every pixel the same to rounding, half the window in the bar's
// shadow (so a shadow answer handed to the wrong hit would show).
TEST(ProbeBatch, ShadowRaysAnswerTheirOwnHits) {
    const TempDir dir("shadelab_probes_");
    std::vector<glm::vec3> one;
    render(probe_slab(dir, lights(1) + "subsurface-samples 4\n"), nullptr, &one);
    const glm::dvec3 mean = mean_of(one);
    ASSERT_GT(mean.r, 0.0);
    double lit = 0.0, dark = 1e30;  // the brightest and darkest pixel: the shadow shows
    for (const glm::vec3& c : one) lit = std::max(lit, double(c.g)), dark = std::min(dark, double(c.g));
    EXPECT_LT(dark, 0.5 * lit);
    for (int count : {4, 800, 1250}) {
        SCOPED_TRACE(count);
        std::vector<glm::vec3> split;
        RenderStats st;
        render(probe_slab(dir, lights(count) + "subsurface-samples 4\n"), &st, &split);
        ASSERT_EQ(split.size(), one.size());
        for (size_t p = 0; p < one.size(); ++p)
            for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(split[p][ch], one[p][ch], 1e-4 * mean[ch] + 1e-6) << p;
    }
}

// The milk demo (two shadowed point lights, 16 probes) at a small size:
// the same bytes and the same probe rays on 1 and 2 threads.
TEST(ProbeBatch, MilkIsTheSameForAnyThreadCount) {
    SceneDescription desc = parse_scene_file("models/subsurface-milk.scn");
    apply_statement(desc, "size 96 72", "test", 1, "models");
    std::vector<std::string> warnings;
    Scene s = load_scene(desc, &warnings);
    s.settings.threads = 1;
    RenderStats st1, st2;
    const Image one = render(s, &st1);
    s.settings.threads = 2;
    const Image two = render(s, &st2);
    EXPECT_GT(st1.probe_rays, 0u);
    EXPECT_EQ(st1.probe_rays, st2.probe_rays);
    EXPECT_EQ(one.rgb, two.rgb);
}
