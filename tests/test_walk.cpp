// test_walk.cpp — the `walk` subsurface model against radiative transfer:
// Chandrasekhar's H-function for the semi-infinite slab, energy with and
// without a Fresnel boundary, Henyey–Greenstein scattering, area lights
// feeding the media, the hard cases, determinism and the ambient term.
#include <gtest/gtest.h>

#include "mtl_fixture.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "shade/bssrdf.hpp"
#include "shade/phase_function.hpp"
#include "shadelab/optics.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene_file.hpp"
#include "temp_dir.hpp"

using namespace shadelab;

namespace {

constexpr double pi = std::numbers::pi;
using fixture::write_file;

// Gauss–Legendre nodes and weights on [0, 1] (Newton on P_n).
struct Quadrature {
    std::vector<double> x, w;
};
Quadrature gauss_legendre(int n) {
    Quadrature q;
    for (int i = 0; i < n; ++i) {
        double z = std::cos(pi * (i + 0.75) / (n + 0.5)), dp = 1.0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0, p1 = z;
            for (int k = 2; k <= n; ++k) {
                const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
                p0 = p1, p1 = p2;
            }
            dp = n * (z * p1 - p0) / (z * z - 1.0);
            const double dz = p1 / dp;
            z -= dz;
            if (std::abs(dz) < 1e-15) break;
        }
        q.x.push_back(0.5 * (1.0 - z));
        q.w.push_back(1.0 / ((1.0 - z * z) * dp * dp) * 2.0 * 0.5);
    }
    return q;
}

// Chandrasekhar's H-function for isotropic scattering of albedo ω
// (Chandrasekhar 1960, "Radiative Transfer", ch. V):
//   H(μ) = 1 / (1 − (ω/2) μ ∫₀¹ H(μ')/(μ + μ') dμ'),
// solved by fixed-point iteration on Gauss–Legendre nodes, in the
// equivalent form 1/H(μ) = √(1 − ω) + (ω/2) ∫₀¹ μ' H(μ')/(μ + μ') dμ'
// (Chandrasekhar 1960, ch. V), damped, which converges also at ω = 1, where
// the first form crawls and loses its digits in 1 − (ω/2)μ∫; H at any μ
// from the same form on the converged nodes.
class HFunction {
public:
    explicit HFunction(double omega) : omega_(omega), q_(gauss_legendre(96)), h_(q_.x.size(), 1.0) {
        for (int it = 0; it < 20000; ++it) {
            double change = 0.0;
            std::vector<double> next(h_.size());
            for (size_t i = 0; i < h_.size(); ++i) {
                double integral = 0.0;
                for (size_t j = 0; j < h_.size(); ++j) integral += q_.w[j] * q_.x[j] * h_[j] / (q_.x[i] + q_.x[j]);
                // Damped by the geometric mean: at ω = 1 the map sends H to about 1/H's shape and
                // the plain iteration swings; the mean of the two converges.
                next[i] = std::sqrt(h_[i] / (std::sqrt(1.0 - omega_) + 0.5 * omega_ * integral));
                change = std::max(change, std::abs(next[i] - h_[i]));
            }
            h_ = next;
            if (change < 1e-13) break;
        }
    }
    double at(double mu) const {
        double integral = 0.0;
        for (size_t j = 0; j < h_.size(); ++j) integral += q_.w[j] * q_.x[j] * h_[j] / (mu + q_.x[j]);
        return 1.0 / (std::sqrt(1.0 - omega_) + 0.5 * omega_ * integral);
    }
    // ∫₀¹ H dμ on the nodes (its closed form checks the solver).
    double moment0() const {
        double s = 0.0;
        for (size_t j = 0; j < h_.size(); ++j) s += q_.w[j] * h_[j];
        return s;
    }

private:
    double omega_;
    Quadrature q_;
    std::vector<double> h_;
};

// The pixel the renderer shows for the semi-infinite slab lit at incidence
// μ0 by a directional light of "radiance" E (its irradiance on a surface
// facing it: E = πF μ0 in Chandrasekhar's terms) and seen at μ. Radiative
// transfer gives the reflected intensity L = E ω/(4π) · H(μ)H(μ0)/(μ + μ0);
// the renderer shows a Lambertian of albedo ρ as ρ·E, π times its radiance
// ρE/π, so the pixel is π L.
double chandrasekhar_pixel(const HFunction& h, double omega, double E, double mu, double mu0) {
    return pi * E * omega / (4.0 * pi) * h.at(mu) * h.at(mu0) / (mu + mu0);
}

// A slab of one material, top face y = 0, `half` wide on each side and
// `depth` deep (face normals), under a directional light straight down of
// radiance E = 2, seen by an 8 x 8 camera of 2° fov from straight above
// (μ > 0.9998 over the image), or at angle `view_deg` from the normal.
struct SlabSpec {
    std::string medium;
    std::string extra;  // scene lines
    double half = 200.0, depth = 60.0;
    double view_deg = 0.0;
    bool open_bottom = false;
    bool directional = true;
};

Scene slab(const TempDir& dir, const SlabSpec& spec) {
    write_file(dir.path(), "w.mtl", "newmtl slab\nKa 0 0 0\nKd 0.3 0.3 0.3\nKs 0 0 0\n" + spec.medium);
    const std::string h = std::to_string(spec.half), d = std::to_string(-spec.depth);
    std::string obj = "mtllib w.mtl\ns off\n";
    obj += "v -" + h + " " + d + " -" + h + "\nv " + h + " " + d + " -" + h + "\nv " + h + " 0 -" + h + "\nv -" + h +
           " 0 -" + h + "\n";
    obj += "v -" + h + " " + d + " " + h + "\nv " + h + " " + d + " " + h + "\nv " + h + " 0 " + h + "\nv -" + h +
           " 0 " + h + "\n";
    obj += "usemtl slab\nf 1 4 3 2\nf 1 5 8 4\nf 2 3 7 6\nf 4 8 7 3\nf 5 6 7 8\n";
    if (!spec.open_bottom) obj += "f 1 2 6 5\n";
    write_file(dir.path(), "w.obj", obj);
    const double a = spec.view_deg * pi / 180.0, r = 20.0;
    const std::string eye = std::to_string(r * std::sin(a)) + " " + std::to_string(r * std::cos(a)) + " 0";
    std::string scn = "size 8 8\nbackground 0 0 0\nambient 0 0 0\ncamera eye " + eye +
                      " target 0 0 0 up 0 0 -1 fov 2 near 1 far 100\nmodel w.obj\nsubsurface walk\n";
    if (spec.directional) scn += "light directional direction 0 -1 0 radiance 2 2 2\n";
    scn += spec.extra;
    const std::string path = write_file(dir.path(), "w.scn", scn);
    std::vector<std::string> warnings;
    Scene s = load_scene(parse_scene_file(path), &warnings);
    EXPECT_TRUE(warnings.empty()) << testing::PrintToString(warnings);
    return s;
}

// The image's mean and the standard error of that mean (from the spread of
// the pixels, each the mean of its own walks), per channel.
struct Measured {
    glm::dvec3 mean{0.0}, error{0.0};
    bool finite = true;
};
Measured measure(const Scene& s) {
    std::vector<glm::vec3> px;
    render(s, nullptr, &px);
    Measured m;
    for (const glm::vec3& c : px) {
        m.finite = m.finite && std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b);
        m.mean += glm::dvec3(c);
    }
    const double n = double(px.size());
    m.mean /= n;
    glm::dvec3 var(0.0);
    for (const glm::vec3& c : px) var += (glm::dvec3(c) - m.mean) * (glm::dvec3(c) - m.mean);
    m.error = glm::sqrt(var / (n - 1.0) / n);
    return m;
}

// σs = ω, σa = 1 − ω per unit (σt = 1: the slab is 60 mean free paths deep).
std::string grey(double omega, const std::string& more = "Ni 1\n") {
    return "subsurface_sigma_a " + std::to_string(1.0 - omega) + "\nsubsurface_sigma_s " + std::to_string(omega) +
           "\n" + more;
}

// The hemispherical albedo of the slab's subsurface light for the light at
// normal incidence: (2/E) ∫₀¹ P(μ) μ dμ (P the pixel, azimuth-independent),
// by Gauss–Legendre over μ with a render at each node. Returns it with its
// standard error.
std::pair<double, double> hemispherical_albedo(const TempDir& dir, SlabSpec spec, int nodes) {
    const Quadrature q = gauss_legendre(nodes);
    double albedo = 0.0, var = 0.0;
    for (size_t i = 0; i < q.x.size(); ++i) {
        spec.view_deg = std::acos(q.x[i]) * 180.0 / pi;
        const Measured m = measure(slab(dir, spec));
        EXPECT_TRUE(m.finite);
        const double k = 2.0 / 2.0 * q.w[i] * q.x[i];  // 2/E with E = 2
        albedo += k * m.mean.r;
        var += k * k * m.error.r * m.error.r;
    }
    return {albedo, std::sqrt(var)};
}

}  // namespace

// ---------------------------------------------------------------- the reference itself

TEST(WalkReference, TheHFunctionSolverMatchesItsClosedFormsAndTable) {
    for (double omega : {0.5, 0.9, 0.99, 1.0}) {
        const HFunction h(omega);
        // Chandrasekhar 1960, ch. V: the zeroth moment is (2/ω)(1 − √(1 − ω)).
        EXPECT_NEAR(h.moment0(), 2.0 / omega * (1.0 - std::sqrt(1.0 - omega)), 2e-6) << omega;
    }
    EXPECT_NEAR(HFunction(1.0).at(1.0), 2.9078, 2e-4);  // Chandrasekhar's Table XIII (conservative case)
}

// ---------------------------------------------------------------- the slab

TEST(Walk, TheSlabMatchesChandrasekharsHFunction) {
    // Index 1, isotropic scattering, normal incidence, seen from above.
    // 64 pixels x 256 walks; tolerance 4 standard errors (measured from the
    // pixels' spread) plus 0.5 % for the slab's finite size (it leaks
    // e^{-60/5.8} through its base at ω = 0.99, less below) and float rounding.
    const TempDir dir("shadelab_walk_");
    for (double omega : {0.5, 0.9, 0.99}) {
        SCOPED_TRACE(omega);
        const Measured m = measure(slab(dir, {grey(omega), "subsurface-samples 256\n"}));
        ASSERT_TRUE(m.finite);
        const double want = chandrasekhar_pixel(HFunction(omega), omega, 2.0, 1.0, 1.0);
        EXPECT_NEAR(m.mean.r, want, 4.0 * m.error.r + 0.005 * want);
        EXPECT_LT(m.error.r, 0.01 * want);  // the test has the resolution it claims
    }
}

TEST(Walk, AMeanFreePathBelowFloatResolutionIsStillTheSlab) {
    // σt = 10⁶ per unit at ω = 0.9: flights of 10⁻⁶ units do not move a
    // float position, so the walk runs in the tangent half-space in double;
    // radiative transfer is scale-free, so the pixel is still Chandrasekhar's.
    // Also with nothing absorbed and a boundary (η = 1.4), where a stuck walk
    // would run to the safety cap: finite, at most what enters.
    const TempDir dir("shadelab_walk_");
    const Measured m = measure(slab(dir, {"subsurface_sigma_a 1e5\nsubsurface_sigma_s 9e5\nNi 1\n", "subsurface-samples 64\n"}));
    const double want = chandrasekhar_pixel(HFunction(0.9), 0.9, 2.0, 1.0, 1.0);
    EXPECT_NEAR(m.mean.r, want, 4.0 * m.error.r + 0.005 * want);
    const Measured clear = measure(slab(dir, {"subsurface_sigma_a 0\nsubsurface_sigma_s 1e7\nNi 1.4\n", "subsurface-samples 4\n"}));
    ASSERT_TRUE(clear.finite);
    EXPECT_GT(clear.mean.r, 0.5);
    EXPECT_LT(clear.mean.r, 2.0 * 1.3);  // H(1)²/8 ≈ 1.06 of E at most, with margin for the noise of 4 walks
}

TEST(Walk, TheSlabMatchesChandrasekharAtAnAngle) {
    // Seen at 60° (μ = 0.5): the H-function's angular shape, not only its value at the normal.
    const TempDir dir("shadelab_walk_");
    SlabSpec spec{grey(0.9), "subsurface-samples 64\n"};
    spec.view_deg = 60.0;
    const Measured m = measure(slab(dir, spec));
    const double want = chandrasekhar_pixel(HFunction(0.9), 0.9, 2.0, 0.5, 1.0);
    EXPECT_NEAR(m.mean.r, want, 4.0 * m.error.r + 0.005 * want);
}

TEST(Walk, NoAbsorptionReturnsAllTheLight) {
    // σa = 0, η = 1: the hemispherical albedo is 1, less what leaks through
    // the base of a slab 150 mean free paths deep (diffusion: ≈ 1.7/(τ + 1.4)
    // = 1.1 %) and what the safety cap cuts (< 0.6 %). And it is never more.
    // 6 view angles x 64 pixels x 16 walks: a standard error of ~2 %.
    const TempDir dir("shadelab_walk_");
    SlabSpec spec{"subsurface_sigma_a 0\nsubsurface_sigma_s 1\nNi 1\n", "subsurface-samples 16\n", 500.0, 150.0};
    const auto [albedo, error] = hemispherical_albedo(dir, spec, 6);
    EXPECT_LE(albedo, 1.0 + 4.0 * error);
    EXPECT_GE(albedo, 1.0 - 0.02 - 4.0 * error);
    EXPECT_LT(error, 0.03);
    // Seen from above it is the conservative H-function's value (≈ 1.057 E, not E:
    // the slab is not a Lambertian).
    spec.extra = "subsurface-samples 64\n";
    const Measured top = measure(slab(dir, spec));
    const double want = chandrasekhar_pixel(HFunction(1.0), 1.0, 2.0, 1.0, 1.0);
    EXPECT_NEAR(top.mean.r, want, 4.0 * top.error.r + 0.02 * want);
}

TEST(Walk, AFresnelBoundaryKeepsTheLightThatEnters) {
    // σa = 0 behind a boundary of index 1.3 and 1.5: what enters (1 − R(0°)
    // at normal incidence) all comes back out, however often the boundary
    // reflects it inside first; a walk that ended at the boundary, or missed
    // the 1/η² of radiance leaving a denser medium, would be darker.
    const TempDir dir("shadelab_walk_");
    for (double eta : {1.3, 1.5}) {
        SCOPED_TRACE(eta);
        SlabSpec spec{"subsurface_sigma_a 0\nsubsurface_sigma_s 1\nNi " + std::to_string(eta) + "\n",
                      "subsurface-samples 16\n", 500.0, 150.0};
        const auto [albedo, error] = hemispherical_albedo(dir, spec, 6);
        const double entering = fresnel_exact(1.0, 1.0, eta).t;
        EXPECT_LE(albedo, entering * (1.0 + 0.01) + 4.0 * error);
        EXPECT_GE(albedo, entering * (1.0 - 0.02) - 4.0 * error);  // the leak and the cap, as above
    }
}

TEST(Walk, AFresnelBoundaryIsNearTheDipoleAtHighAlbedo) {
    // ω = 0.99, η = 1.3: the hemispherical albedo of the walk against the
    // dipole's R_d(α') with Jensen et al.'s A(η), times the light that enters.
    // The diffusion approximation is known to be off by some per cent here;
    // 10 % is far tighter than what a walk without internal reflection gives
    // (darker by about a third).
    const TempDir dir("shadelab_walk_");
    SlabSpec spec{grey(0.99, "Ni 1.3\n"), "subsurface-samples 32\n"};
    const auto [albedo, error] = hemispherical_albedo(dir, spec, 6);
    const double want = fresnel_exact(1.0, 1.0, 1.3).t * dipole_total_reflectance(0.99, 1.3);
    EXPECT_NEAR(albedo, want, 0.1 * want + 4.0 * error);
}

// ---------------------------------------------------------------- Henyey–Greenstein

TEST(Walk, TheHenyeyGreensteinPhaseIsNormalisedAndSampledWithMeanCosineG) {
    const Quadrature q = gauss_legendre(2000);
    for (double g : {-0.99, -0.5, 0.0, 0.0005, 0.3, 0.8, 0.99}) {
        SCOPED_TRACE(g);
        // ∫ p dω = 2π ∫_{-1}^{1} p(c) dc, split at 0 and in pieces near the
        // forward (or backward) peak, which is narrow at |g| = 0.99.
        double norm = 0.0;
        for (double lo : {-1.0, -0.9, -0.99, 0.0, 0.9, 0.99}) {
            const double hi = lo == -1.0 ? -0.99 : lo == -0.99 ? -0.9 : lo == -0.9 ? 0.0 : lo == 0.0 ? 0.9 : lo == 0.9 ? 0.99 : 1.0;
            for (size_t i = 0; i < q.x.size(); ++i)
                norm += 2.0 * pi * (hi - lo) * q.w[i] * henyey_greenstein(g, lo + (hi - lo) * q.x[i]);
        }
        EXPECT_NEAR(norm, 1.0, 1e-6);
        // The sampler on a fine grid of u: its mean cosine is g, and its
        // CDF is the phase function's.
        const int n = 200000;
        double mean = 0.0;
        int below = 0;
        for (int i = 0; i < n; ++i) {
            const double c = sample_hg_cosine(g, (i + 0.5) / n);
            EXPECT_TRUE(c >= -1.0 && c <= 1.0);
            mean += c / n;
            below += c < 0.5;
        }
        EXPECT_NEAR(mean, g, 2e-3);
        double share = 0.0;  // 2π ∫_{-1}^{0.5} p
        for (size_t i = 0; i < q.x.size(); ++i) share += 2.0 * pi * 1.5 * q.w[i] * henyey_greenstein(g, -1.0 + 1.5 * q.x[i]);
        EXPECT_NEAR(below / double(n), share, 2e-3);
        // Directions about an axis keep that mean cosine and are unit.
        const glm::dvec3 axis = glm::normalize(glm::dvec3(0.3, -0.5, 0.8));
        double along = 0.0;
        for (int i = 0; i < 4096; ++i) {
            const glm::dvec3 d = sample_hg_direction(axis, g, (i + 0.5) / 4096, std::fmod(i * 0.618034, 1.0));
            EXPECT_NEAR(glm::length(d), 1.0, 1e-12);
            along += glm::dot(d, axis) / 4096;
        }
        EXPECT_NEAR(along, g, 2e-3);
    }
}

TEST(Walk, ForwardScatteringReflectsLessAtEqualSigmaS) {
    // σs = 0.95, σa = 0.05: g = 0.8 sends the light deeper before it turns,
    // so less comes back than with g = 0; g = −0.5 sends more back.
    const TempDir dir("shadelab_walk_");
    const auto at = [&](double g) {
        return measure(slab(dir, {grey(0.95, "Ni 1\nsubsurface_g " + std::to_string(g) + "\n"), "subsurface-samples 64\n"}));
    };
    const Measured iso = at(0.0), forward = at(0.8), backward = at(-0.5);
    EXPECT_LT(forward.mean.r + 4.0 * forward.error.r, 0.8 * iso.mean.r);
    EXPECT_GT(backward.mean.r - 4.0 * backward.error.r, iso.mean.r + 4.0 * iso.error.r);
}

// ---------------------------------------------------------------- lights

TEST(Walk, AnAreaLightFeedsTheMediaAsAPointLightOfItsPower) {
    // A 1 x 1 rect light 40 units above the slab, facing down, of radiance
    // Le, against a point light of intensity Le·A at its centre: at 40 units
    // the two differ by well under 1 % (cos⁴ over the light's extent).
    // dipole and burley (probe hits) and walk (collisions); no other light.
    const TempDir dir("shadelab_walk_");
    for (const char* model : {"dipole", "burley", "walk"}) {
        SCOPED_TRACE(model);
        SlabSpec rect{grey(0.9), std::string("subsurface ") + model + "\nsubsurface-samples 32\nshadows on\n" +
                                     "light rect corner -0.5 40 -0.5 edge1 1 0 0 edge2 0 0 1 radiance 1600 1600 1600 samples 4\n"};
        rect.directional = false;
        SlabSpec point = rect;
        point.extra = std::string("subsurface ") + model + "\nsubsurface-samples 32\nshadows on\n" +
                      "light point position 0 40 0 intensity 1600 1600 1600\n";
        const Measured a = measure(slab(dir, rect)), p = measure(slab(dir, point));
        ASSERT_TRUE(a.finite && p.finite);
        EXPECT_GT(a.mean.r, 0.1);  // 1600 / 40² = 1: not black
        EXPECT_NEAR(a.mean.r, p.mean.r, 0.01 * p.mean.r + 4.0 * std::hypot(a.error.r, p.error.r));
    }
}

TEST(Walk, AnAreaLightsShadowFallsOnTheMedium) {
    // An opaque plate between the rect light and the slab: black (its shadow rays are traced).
    const TempDir dir("shadelab_walk_");
    write_file(dir.path(), "plate.obj", "v -5 30 -5\nv 5 30 -5\nv 5 30 5\nv -5 30 5\nf 1 2 3 4\n");
    for (const char* model : {"dipole", "walk"}) {
        SlabSpec spec{grey(0.9), std::string("subsurface ") + model + "\nshadows on\nmodel plate.obj\n" +
                                     "light rect corner -0.5 40 -0.5 edge1 1 0 0 edge2 0 0 1 radiance 1600 1600 1600\n"};
        spec.directional = false;
        EXPECT_EQ(measure(slab(dir, spec)).mean.r, 0.0) << model;
        spec.extra = std::string("subsurface ") + model + "\nshadows on\n" +
                     "light rect corner -0.5 40 -0.5 edge1 1 0 0 edge2 0 0 1 radiance 1600 1600 1600\n";
        EXPECT_GT(measure(slab(dir, spec)).mean.r, 0.1) << model;  // lit without the plate
    }
}

// ---------------------------------------------------------------- hard cases

TEST(Walk, HardCasesStayFiniteAndEnd) {
    const TempDir dir("shadelab_walk_");
    struct Case {
        std::string medium;
        bool open_bottom;
        double max;  // the pixel is at most this (and ≥ 0)
    };
    const std::vector<Case> cases = {
        {"subsurface_sigma_a 1\nsubsurface_sigma_s 0\n", false, 0.0},                      // σs = 0: clear, nothing scatters
        {"subsurface_sigma_a 1e5\nsubsurface_sigma_s 1e7\nNi 1.3\n", false, 2.2},           // huge σt
        {"subsurface_sigma_a 0\nsubsurface_sigma_s 1e6\nNi 1.5\n", false, 2.2},             // huge σt, nothing absorbed
        {"subsurface_sigma_a 0\nsubsurface_sigma_s 0.05\nNi 1\n", true, 2.2},               // open mesh: out through the base
        {"subsurface_sigma_a 0\nsubsurface_sigma_s 1\nNi 1.5\n", true, 2.2},                // open mesh behind a boundary
        {"subsurface_sigma_a 0.01\nsubsurface_sigma_s 1\nsubsurface_g 0.99\nNi 1.4\n", false, 2.2},
        // g = −0.99 seen and lit along the normal: the backward peak of the
        // phase function, p(−1) = 1.99/(4π·0.01³) per sr, shows in full.
        {"subsurface_sigma_a 0.01\nsubsurface_sigma_s 1\nsubsurface_g -0.99\nNi 1.4\n", false, 1e4},
        {"subsurface_sigma_a 0.1\nsubsurface_sigma_s 1\nNi 1\n", false, 2.2},              // η = 1
        {"subsurface_sigma_a 0.1\nsubsurface_sigma_s 1\nNi 0.7\n", false, 2.2},            // a rarer medium than the outside
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.medium);
        SlabSpec spec{c.medium, "subsurface-samples 4\n", 20.0, 10.0};
        spec.open_bottom = c.open_bottom;
        const Measured m = measure(slab(dir, spec));
        ASSERT_TRUE(m.finite);
        EXPECT_GE(m.mean.r, 0.0);
        EXPECT_LE(m.mean.r, c.max + 1e-9);
    }
}

TEST(Walk, TheImageIsTheSameForAnyThreadCount) {
    const TempDir dir("shadelab_walk_");
    SlabSpec spec{grey(0.9, "Ni 1.4\nsubsurface_g 0.5\n"),
                  "subsurface-samples 4\nshadows on\nlight rect corner -2 30 -2 edge1 0 0 4 edge2 4 0 0 radiance 50 50 50 samples 3\n"};
    Scene s = slab(dir, spec);
    s.settings.threads = 1;
    const Image one = render(s);
    s.settings.threads = 2;
    EXPECT_EQ(render(s).rgb, one.rgb);
}

TEST(Walk, AmbientIsKaTimesAmbientOnceForEveryModel) {
    // A medium that scatters nothing (σs = 0) under Ka 0.25 and ambient 0.4:
    // every model shows Ka·La = 0.1 and nothing more; with a medium that
    // scatters, the ambient term adds to the subsurface light exactly once.
    const TempDir dir("shadelab_walk_");
    for (const char* model : {"diffuse", "dipole", "burley", "walk"}) {
        SCOPED_TRACE(model);
        SlabSpec dark{"Ka 0.25 0.25 0.25\nsubsurface_sigma_a 1\nsubsurface_sigma_s 0\n",
                      std::string("subsurface ") + model + "\nambient 0.4 0.4 0.4\n", 20.0, 10.0};
        const Measured d = measure(slab(dir, dark));
        EXPECT_NEAR(d.mean.r, 0.1, 1e-6);
        SlabSpec lit{"Ka 0.25 0.25 0.25\n" + grey(0.9), std::string("subsurface ") + model + "\nsubsurface-samples 4\n", 20.0, 10.0};
        SlabSpec lit_ambient = lit;
        lit_ambient.extra += "ambient 0.4 0.4 0.4\n";
        const Measured without = measure(slab(dir, lit)), with = measure(slab(dir, lit_ambient));
        EXPECT_NEAR(with.mean.r - without.mean.r, 0.1, 1e-5);
    }
}
