// test_subsurface.cpp — subsurface scattering: the MTL keys, the diffusion
// profiles (Bssrdf.*) and the models end to end on a lit slab (Subsurface.*).
#include <gtest/gtest.h>

#include "mtl_fixture.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "shade/bssrdf.hpp"
#include "shade/medium.hpp"
#include "shadelab/error.hpp"
#include "shadelab/obj_load.hpp"
#include "shadelab/plan.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene_file.hpp"
#include "temp_dir.hpp"

using namespace shadelab;

namespace {

constexpr double pi = std::numbers::pi;

using fixture::load_material;
using fixture::write_file;

// 2π ∫ f(r) r dr over [lo, hi] by Simpson's rule in x = ln r (the
// profiles span many decades): ∫ f(eˣ) e^{2x} dx.
template <class F>
double integrate_plane(F f, double lo, double hi, int steps = 40000) {
    const double a = std::log(lo), b = std::log(hi), h = (b - a) / steps;
    double sum = 0.0;
    for (int i = 0; i <= steps; ++i) {
        const double x = a + i * h, r = std::exp(x);
        const double w = i == 0 || i == steps ? 1.0 : i % 2 ? 4.0 : 2.0;
        sum += w * f(r) * r * r;
    }
    return 2.0 * pi * sum * h / 3.0;
}

struct Coeffs {
    double sigma_a, sigma_s_prime, eta;
};
// Jensen et al. 2001's marble, skin1, ketchup (R channel) and spectralon, per
// mm; index 1; no absorption; a huge σt; strong absorption.
const Coeffs cases[] = {{0.0021, 2.19, 1.5}, {0.032, 0.74, 1.3}, {0.061, 0.18, 1.3}, {0.0, 11.6, 1.3},
                        {0.1, 1.0, 1.0},     {0.0, 1.0, 1.0},    {1e28, 1e30, 1.3}, {5.0, 0.5, 1.4}};

}  // namespace

// ---------------------------------------------------------------- profiles

TEST(Bssrdf, TheDipoleIntegratesToItsClosedForm) {
    for (const Coeffs& k : cases) {
        SCOPED_TRACE(testing::Message() << k.sigma_a << " " << k.sigma_s_prime << " " << k.eta);
        const DipoleChannel c = make_dipole(k.sigma_a, k.sigma_s_prime, k.eta);
        const double alpha = k.sigma_s_prime / (k.sigma_a + k.sigma_s_prime);
        EXPECT_DOUBLE_EQ(c.total, dipole_total_reflectance(alpha, k.eta));
        // From far inside the poles' depth to where the tail is below 1e-9
        // (σa = 0: a 1/r² radial tail, z_v/r beyond the end).
        const double hi = k.sigma_a > 0 ? 60.0 / c.sigma_tr + 1e3 * c.z_v : 1e10 * c.z_v;
        const double integral = integrate_plane([&](double r) { return dipole_profile(c, r); }, 1e-7 * c.z_r, hi);
        EXPECT_NEAR(integral, c.total, 2e-6 * c.total + 1e-12);
    }
}

TEST(Bssrdf, BurleysProfileIntegratesToItsAlbedo) {
    for (const Coeffs& k : cases) {
        SCOPED_TRACE(testing::Message() << k.sigma_a << " " << k.sigma_s_prime << " " << k.eta);
        const BurleyChannel c = make_burley(k.sigma_a, k.sigma_s_prime, k.eta);
        const double alpha = k.sigma_s_prime / (k.sigma_a + k.sigma_s_prime);
        EXPECT_DOUBLE_EQ(c.albedo, dipole_total_reflectance(alpha, k.eta));  // the same total as the dipole
        // Below 1e-9/s the clamp at 1e-6/s is exact enough: R·r is finite there.
        const double integral = integrate_plane([&](double r) { return burley_profile(c, r); }, 1e-9 / c.s, 200.0 / c.s);
        EXPECT_NEAR(integral, c.albedo, 1e-5 * c.albedo);
    }
}

TEST(Bssrdf, NoProfileReflectsMoreThanItsAlbedo) {
    for (double eta : {1.0, 1.1, 1.3, 1.5, 2.0, 3.0}) {
        EXPECT_GE(diffuse_fresnel_reflectance(eta), 0.0) << eta;
        EXPECT_LT(diffuse_fresnel_reflectance(eta), 1.0) << eta;
        for (int i = 0; i <= 100; ++i) {
            const double alpha = i / 100.0;
            const double rd = dipole_total_reflectance(alpha, eta);
            EXPECT_GE(rd, 0.0);
            EXPECT_LE(rd, alpha) << alpha << " " << eta;
        }
    }
    EXPECT_DOUBLE_EQ(dipole_total_reflectance(1.0, 1.3), 1.0);  // nothing absorbs: everything comes back
    EXPECT_EQ(dipole_total_reflectance(0.0, 1.3), 0.0);
}

TEST(Bssrdf, NeverNaNAtTheEdges) {
    const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
    const Coeffs edges[] = {{0, 0, 1.3}, {1, 0, 1.3}, {0, 1, 1.3}, {0, 1, 1.0}, {3e38, 3e38, 1.3}, {0, 3e38, 1.3},
                            {1, 1, 0.0}, {1, 1, nan}, {nan, 1, 1.3}, {1, inf, 1.3}, {-1, 1, 1.3}};
    for (const Coeffs& k : edges) {
        SCOPED_TRACE(testing::Message() << k.sigma_a << " " << k.sigma_s_prime << " " << k.eta);
        const DipoleChannel d = make_dipole(k.sigma_a, k.sigma_s_prime, k.eta);
        const BurleyChannel b = make_burley(k.sigma_a, k.sigma_s_prime, k.eta);
        for (double r : {0.0, 1e-300, 1e-30, 1e-6, 1.0, 1e30, inf, -1.0, nan}) {
            for (double v : {dipole_profile(d, r), burley_profile(b, r)}) {
                EXPECT_TRUE(std::isfinite(v)) << r;
                EXPECT_GE(v, 0.0) << r;
            }
        }
        for (double u : {0.0, 0.5, 0.999, 1.0 - 1e-16, 1.0})
            for (double pick : {0.0, 0.3, 0.99}) {
                EXPECT_TRUE(std::isfinite(sample_dipole_radius(d, pick, u))) << u;
                EXPECT_TRUE(std::isfinite(sample_burley_radius(b, pick, u))) << u;
            }
        EXPECT_TRUE(std::isfinite(d.total) && std::isfinite(b.albedo));
    }
    EXPECT_EQ(make_dipole(1, 0, 1.3).total, 0.0);  // σs' = 0: nothing scatters back
}

TEST(Bssrdf, TheSamplersFollowTheProfiles) {
    // The fraction of a stratified grid of samples below R equals the
    // profile's share of its reflectance inside R.
    for (const Coeffs& k : {cases[0], cases[3], cases[5], cases[7]}) {
        const DipoleChannel d = make_dipole(k.sigma_a, k.sigma_s_prime, k.eta);
        const BurleyChannel b = make_burley(k.sigma_a, k.sigma_s_prime, k.eta);
        for (const double radius : {0.5 * d.z_r, 2.0 * d.z_r, 10.0 * d.z_r}) {
            int below_d = 0, below_b = 0;
            const int n = 300;
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    const double pick = (i + 0.5) / n, u = (j + 0.5) / n;
                    below_d += sample_dipole_radius(d, pick, u) < radius;
                    below_b += sample_burley_radius(b, pick, u) < radius;
                }
            const double share_d = integrate_plane([&](double r) { return dipole_profile(d, r); }, 1e-7 * d.z_r, radius) / d.total;
            const double share_b = integrate_plane([&](double r) { return burley_profile(b, r); }, 1e-9 / b.s, radius) / b.albedo;
            EXPECT_NEAR(below_d / double(n * n), share_d, 0.005) << radius;
            EXPECT_NEAR(below_b / double(n * n), share_b, 0.005) << radius;
        }
    }
}

// ---------------------------------------------------------------- MTL keys

TEST(Subsurface, ANamedMediumIsJensensTable2) {
    const TempDir dir("shadelab_sss_");
    std::vector<std::string> w;
    const Material m = load_material(dir.path(), "Kd 0.5\nsubsurface marble\n", &w);
    EXPECT_TRUE(w.empty()) << testing::PrintToString(w);
    ASSERT_TRUE(m.subsurface.present);
    EXPECT_EQ(m.subsurface.medium, "marble");
    EXPECT_EQ(m.subsurface.sigma_s_prime, glm::vec3(2.19f, 2.62f, 3.00f));
    EXPECT_EQ(m.subsurface.sigma_a, glm::vec3(0.0021f, 0.0041f, 0.0071f));
    EXPECT_EQ(m.subsurface.eta, 1.5f);
    // 0.1 scene units per mm: ten times the coefficients per unit; Ni wins over the table's η.
    const Material scaled = load_material(dir.path(), "subsurface Skin1\nsubsurface_scale 0.1\nNi 1.4\n", &w);
    EXPECT_TRUE(w.empty()) << testing::PrintToString(w);
    EXPECT_EQ(scaled.subsurface.medium, "skin1");
    EXPECT_NEAR(scaled.subsurface.sigma_a.g, 1.7f, 1e-5f);
    EXPECT_NEAR(scaled.subsurface.sigma_s_prime.r, 7.4f, 1e-5f);
    EXPECT_EQ(scaled.subsurface.eta, 1.4f);
    for (const char* name : {"apple", "chicken1", "chicken2", "cream", "ketchup", "marble", "potato", "skimmilk",
                             "skin1", "skin2", "spectralon", "wholemilk"}) {
        const Material n = load_material(dir.path(), std::string("subsurface ") + name + "\n", &w);
        EXPECT_TRUE(n.subsurface.present) << name;
    }
    EXPECT_TRUE(w.empty()) << testing::PrintToString(w);
    const Material plain = load_material(dir.path(), "Kd 0.5\n", &w);
    EXPECT_FALSE(plain.subsurface.present);
}

TEST(Subsurface, ExplicitCoefficientsUseTheSimilarityRelation) {
    const TempDir dir("shadelab_sss_");
    std::vector<std::string> w;
    const Material m = load_material(
        dir.path(), "subsurface_sigma_a 0.1 0.2 0.3\nsubsurface_sigma_s 4\nsubsurface_g 0.75\n", &w);
    EXPECT_TRUE(w.empty()) << testing::PrintToString(w);
    ASSERT_TRUE(m.subsurface.present);
    EXPECT_EQ(m.subsurface.sigma_a, glm::vec3(0.1f, 0.2f, 0.3f));
    EXPECT_EQ(m.subsurface.sigma_s_prime, glm::vec3(1.0f));  // σs(1 − g)
    EXPECT_EQ(m.subsurface.eta, 1.0f);                       // no Ni: index 1
    EXPECT_TRUE(m.subsurface.medium.empty());
    // An explicit coefficient overrides the named medium's.
    const Material mixed = load_material(dir.path(), "subsurface marble\nsubsurface_sigma_a 0.5\n", &w);
    EXPECT_EQ(mixed.subsurface.sigma_a, glm::vec3(0.5f));
    EXPECT_EQ(mixed.subsurface.sigma_s_prime, glm::vec3(2.19f, 2.62f, 3.00f));
}

TEST(Subsurface, BadKeysWarnWithTheLine) {
    const TempDir dir("shadelab_sss_");
    const std::string& d = dir.path();
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"subsurface jade", "subsurface medium 'jade' is unknown (known: apple, chicken1, chicken2, cream, ketchup, "
                            "marble, potato, skimmilk, skin1, skin2, spectralon, wholemilk); no medium"},
        {"subsurface", "subsurface needs one medium name"},
        {"subsurface_sigma_a -1 0 0", "subsurface_sigma_a value '-1' is negative"},
        {"subsurface_sigma_s 1 nan 1", "subsurface_sigma_s value 'nan' is not finite"},
        {"subsurface_g 1", "subsurface_g value '1' is outside (-1, 1)"},
        {"subsurface_scale 0", "subsurface_scale value '0' is not positive"},
    };
    for (const auto& [line, why] : cases) {
        SCOPED_TRACE(line);
        std::vector<std::string> w;
        const Material m = load_material(d, "Kd 0.5\n" + line + "\n", &w);
        EXPECT_FALSE(m.subsurface.present);
        ASSERT_EQ(w.size(), 1u) << testing::PrintToString(w);
        EXPECT_TRUE(w[0].starts_with(d + "/a.mtl:3: material 'm': " + why)) << w[0];
    }
}

// ---------------------------------------------------------------- end to end

namespace {

// A thick slab (top face y = 0, 100 x 100, 30 deep; face normals) of one
// material, lit straight down by a directional light of radiance E = 2, seen
// from straight above (a 3.5-unit window at the middle of the top face).
Scene lit_slab(const TempDir& dir, const std::string& medium, const std::string& extra) {
    write_file(dir.path(), "slab.mtl", "newmtl slab\nKa 0 0 0\nKd 0.3 0.3 0.3\nKs 0 0 0\n" + medium);
    write_file(dir.path(), "slab.obj",
               "mtllib slab.mtl\ns off\n"
               "v -50 -30 -50\nv 50 -30 -50\nv 50 0 -50\nv -50 0 -50\nv -50 -30 50\nv 50 -30 50\nv 50 0 50\nv -50 0 50\n"
               "usemtl slab\n"
               "f 1 4 3 2\nf 5 6 7 8\nf 1 5 8 4\nf 2 3 7 6\nf 1 2 6 5\nf 4 8 7 3\n");
    const std::string scn = write_file(dir.path(), "slab.scn",
                                       "size 16 16\nbackground 0 0 0\nambient 0 0 0\n"
                                       "camera eye 0 20 0 target 0 0 0 up 0 0 -1 fov 10 near 1 far 100\n"
                                       "model slab.obj\nlight directional direction 0 -1 0 radiance 2 2 2\n" + extra);
    std::vector<std::string> warnings;
    Scene s = load_scene(parse_scene_file(scn), &warnings);
    EXPECT_TRUE(warnings.empty()) << testing::PrintToString(warnings);
    return s;
}

glm::dvec3 mean_of(const std::vector<glm::vec3>& image) {
    glm::dvec3 sum(0.0);
    for (const glm::vec3& c : image) sum += glm::dvec3(c);
    return sum / double(image.size());
}

bool all_finite(const std::vector<glm::vec3>& image) {
    for (const glm::vec3& c : image)
        if (!std::isfinite(c.r) || !std::isfinite(c.g) || !std::isfinite(c.b)) return false;
    return true;
}

// σa = (0.05, 0.1, 0.3), σs' = 1 per unit, index 1 (Ni 1: no Fresnel).
const std::string coloured = "subsurface_sigma_a 0.05 0.1 0.3\nsubsurface_sigma_s 1\nNi 1\n";
glm::dvec3 coloured_albedo() {
    glm::dvec3 rd;
    const double sa[3] = {0.05, 0.1, 0.3};
    for (int c = 0; c < 3; ++c) rd[c] = dipole_total_reflectance(1.0 / (1.0 + sa[c]), 1.0);
    return rd;
}

}  // namespace

TEST(Subsurface, DiffuseShowsTheTotalDiffuseReflectance) {
    const TempDir dir("shadelab_sss_");
    const Scene s = lit_slab(dir, coloured, "subsurface diffuse\n");
    const EffectPlan plan = make_plan(s);
    EXPECT_TRUE(plan.media);
    EXPECT_FALSE(plan.probes);
    EXPECT_FALSE(plan.needs_bvh);
    EXPECT_NE(describe_plan(plan, s).find("subsurface   diffuse"), std::string::npos);
    std::vector<glm::vec3> linear;
    render(s, nullptr, &linear);
    const glm::dvec3 want = 2.0 * coloured_albedo();
    for (const glm::vec3& c : linear)
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(c[ch], want[ch], 1e-5 * want[ch]);
}

TEST(Subsurface, DipoleAndBurleyShowTheSameTotalOnTheSlab) {
    const TempDir dir("shadelab_sss_");
    for (const char* model : {"dipole", "burley"}) {
        SCOPED_TRACE(model);
        const Scene s = lit_slab(dir, coloured, std::string("subsurface ") + model + "\nsubsurface-samples 8\n");
        const EffectPlan plan = make_plan(s);
        EXPECT_TRUE(plan.probes && plan.traced && plan.needs_bvh);
        EXPECT_NE(describe_plan(plan, s).find(std::string("subsurface   ") + model), std::string::npos);
        std::vector<glm::vec3> linear;
        RenderStats st;
        render(s, &st, &linear);
        EXPECT_GT(st.probe_rays, 0u);
        ASSERT_TRUE(all_finite(linear));
        const glm::dvec3 want = 2.0 * coloured_albedo(), got = mean_of(linear);
        // 256 pixels x 8 probes; the sphere misses 1 - probe_quantile of each profile.
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(got[ch], want[ch], 0.02 * want[ch]) << ch;
    }
}

TEST(Subsurface, TheImageIsTheSameForAnyThreadCount) {
    const TempDir dir("shadelab_sss_");
    Scene s = lit_slab(dir, coloured, "subsurface dipole\nsubsurface-samples 5\n");
    s.settings.threads = 1;
    const Image one = render(s);
    s.settings.threads = 2;
    const Image two = render(s);
    EXPECT_EQ(one.rgb, two.rgb);
}

TEST(Subsurface, EdgeMediaStayFinite) {
    const TempDir dir("shadelab_sss_");
    struct Case {
        std::string medium;
        double expect, tolerance;  // expect -1: as `diffuse`; -2: at most as `diffuse`
    };
    const std::vector<Case> media = {
        {"subsurface_sigma_a 1\nsubsurface_sigma_s 0\n", 0.0, 0.0},            // σs = 0: black
        // σa = 0: everything returns, but the 1/r² tail beyond the slab's
        // edge (50 units away; z_v ≈ 2.3) is lost: about 3 %.
        {"subsurface_sigma_a 0\nsubsurface_sigma_s 1\nNi 1\n", 2.0, 0.05},
        {"subsurface_sigma_a 0 0 0\nsubsurface_sigma_s 0 0 0\n", 0.0, 0.0},    // nothing at all
        {"subsurface_sigma_a 10\nsubsurface_sigma_s 1e3\nNi 1\n", -1.0, 0.02},  // large σt: probes, near the limit
        {"subsurface_sigma_a 1e5\nsubsurface_sigma_s 1e7\nNi 1\n", -1.0, 0.01}, // huge σt: the diffuse limit
        {"subsurface_sigma_a 0.05\nsubsurface_sigma_s 0.02\nNi 1.3\n", -2.0, 0.02},  // a probe sphere far beyond the slab
    };
    for (const auto& [medium, expect, tolerance] : media) {
        SCOPED_TRACE(medium);
        for (const char* model : {"dipole", "burley"}) {
            std::vector<glm::vec3> probes, diffuse;
            render(lit_slab(dir, medium, std::string("subsurface ") + model + "\n"), nullptr, &probes);
            render(lit_slab(dir, medium, "subsurface diffuse\n"), nullptr, &diffuse);
            ASSERT_TRUE(all_finite(probes)) << model;
            const glm::dvec3 p = mean_of(probes), d = mean_of(diffuse);
            if (expect >= 0.0) {
                EXPECT_NEAR(p.r, expect, tolerance * expect + 1e-6) << model;
            } else if (expect == -1.0) {
                EXPECT_NEAR(p.r, d.r, tolerance * d.r) << model;
            } else {
                // Much of the light leaves through the slab's sides: less than the semi-infinite total.
                EXPECT_LE(p.r, d.r * (1.0 + tolerance)) << model;
                EXPECT_GE(p.r, 0.0) << model;
            }
        }
    }
}

TEST(Subsurface, NothingChangesWithoutAMedium) {
    const TempDir dir("shadelab_sss_");
    const Scene s = lit_slab(dir, "", "subsurface burley\n");
    const EffectPlan plan = make_plan(s);
    EXPECT_FALSE(plan.media || plan.probes || plan.traced || plan.needs_bvh);
    EXPECT_EQ(describe_plan(plan, s).find("subsurface"), std::string::npos);
}

TEST(Subsurface, TheStatementsAndFlagsParse) {
    const TempDir dir("shadelab_sss_");
    const Scene s = lit_slab(dir, coloured, "subsurface burley\nsubsurface-samples 16\n");
    EXPECT_EQ(s.settings.subsurface, SubsurfaceModel::burley);
    EXPECT_EQ(s.settings.subsurface_samples, 16);
    EXPECT_EQ(lit_slab(dir, coloured, "").settings.subsurface, SubsurfaceModel::dipole);  // the default
    const Scene walk = lit_slab(dir, coloured, "subsurface walk\n");
    const EffectPlan plan = make_plan(walk);
    EXPECT_EQ(plan.subsurface, SubsurfaceModel::walk);
    EXPECT_TRUE(plan.probes && plan.needs_bvh);
    EXPECT_NE(describe_plan(plan, walk).find("subsurface   walk: a volumetric random walk"), std::string::npos);
    const std::string bad = write_file(dir.path(), "bad.scn", "subsurface jelly\n");
    EXPECT_THROW(parse_scene_file(bad), InputError);
    const std::string zero = write_file(dir.path(), "zero.scn", "subsurface-samples 0\n");
    EXPECT_THROW(parse_scene_file(zero), InputError);
}

TEST(Subsurface, TheWalkIsNearTheDipoleOnTheSlab) {
    // The random walk is the transport the dipole approximates: on the lit
    // slab (index 1, albedos 0.77..0.95) they agree to the diffusion
    // approximation's error, not exactly.
    const TempDir dir("shadelab_sss_");
    Scene s = lit_slab(dir, coloured, "subsurface walk\nsubsurface-samples 8\n");
    std::vector<glm::vec3> linear;
    RenderStats st;
    s.settings.threads = 1;
    const Image one = render(s, &st, &linear);
    EXPECT_GT(st.probe_rays, 0u);
    ASSERT_TRUE(all_finite(linear));
    const glm::dvec3 want = 2.0 * coloured_albedo(), got = mean_of(linear);
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(got[ch], want[ch], 0.2 * want[ch]) << ch;
    s.settings.threads = 2;
    EXPECT_EQ(render(s).rgb, one.rgb);  // the same walks on any thread count
    for (const char* medium : {"subsurface_sigma_a 1\nsubsurface_sigma_s 0\n", "subsurface_sigma_a 0 0 0\n",
                               "subsurface_sigma_a 0.1\nsubsurface_sigma_s 1e4\nNi 1.5\n"}) {
        std::vector<glm::vec3> edge;
        render(lit_slab(dir, medium, "subsurface walk\nsubsurface-samples 2\n"), nullptr, &edge);
        EXPECT_TRUE(all_finite(edge)) << medium;
    }
}
