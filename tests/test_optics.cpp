// test_optics.cpp — reflection, refraction, Fresnel and Schlick (optics.hpp).
//
// Reference values are computed here in long double from different but
// equivalent forms than the implementation: Snell via angles (asin), the
// Fresnel equations in their sin/tan textbook forms (used away from their
// 0/0 points), refracted directions built from the angle θt and the plane of
// incidence.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "shadelab/optics.hpp"

namespace shadelab {
namespace {

using ld = long double;
using V = glm::dvec3;
constexpr double pi = std::numbers::pi;
constexpr ld kPiL = std::numbers::pi_v<long double>;

struct Pair {
    double n_i, n_t;
};
// Into and out of glass and water, and the extreme ratios 1:10 and 10:1.
const std::vector<Pair> kPairs = {{1.0, 1.5}, {1.5, 1.0}, {1.0, 1.333}, {1.333, 1.0}, {1.0, 10.0}, {10.0, 1.0}};

// Snell's law via angles: θt = asin(n_i sin θi / n_t); NaN-free only below
// the critical angle (callers check).
ld theta_t_ref(ld theta_i, ld n_i, ld n_t) { return std::asin(n_i * std::sin(theta_i) / n_t); }

bool tir_ref(ld theta_i, ld n_i, ld n_t) { return n_i * std::sin(theta_i) / n_t > 1.0L; }

// Fresnel sin/tan forms (singular at θi = 0 and, for R∥, at Brewster's angle).
ld r_perp_ref(ld ti, ld tt) {
    const ld a = std::sin(ti - tt), b = std::sin(ti + tt);
    return a * a / (b * b);
}
ld r_par_ref(ld ti, ld tt) {
    const ld a = std::tan(ti - tt), b = std::tan(ti + tt);
    return a * a / (b * b);
}

ld critical_angle(ld n_i, ld n_t) { return std::asin(n_t / n_i); }

double len(glm::dvec3 v) { return std::sqrt(glm::dot(v, v)); }

// ---------------------------------------------------------------- cos²θt

TEST(OpticsCos2Transmitted, MatchesSnellViaAngles) {
    for (const Pair& p : kPairs) {
        for (int k = 0; k <= 90; ++k) {
            const double c = std::cos(k * pi / 180.0);
            const ld ti = std::acos(static_cast<ld>(c));
            const double got = cos2_transmitted(c, p.n_i / p.n_t);
            if (tir_ref(ti, p.n_i, p.n_t)) {
                EXPECT_LT(got, 0.0) << k;
                continue;
            }
            const ld ct = std::cos(theta_t_ref(ti, p.n_i, p.n_t));
            EXPECT_NEAR(got, static_cast<double>(ct * ct), 1e-14) << p.n_i << "->" << p.n_t << " at " << k;
        }
    }
}

TEST(OpticsCos2Transmitted, ExactForEqualIndices) {
    const double cs[] = {0.0, 1e-300, 1e-150, 1e-9, 0.1, 1.0 / 3.0, 0.5, 0.7071067811865476, 0.9,
                         std::nextafter(1.0, 0.0), 1.0};
    for (double c : cs) {
        EXPECT_EQ(cos2_transmitted(c, 1.0), c * c) << c;
        if (c >= 1e-150) {
            EXPECT_EQ(std::sqrt(cos2_transmitted(c, 1.0)), c) << c;
        }
    }
}

TEST(OpticsCos2Transmitted, NormalIncidenceIsOneForAnyEta) {
    const double etas[] = {0.0, 1e-300, 0.1, 1.0, 1.5, 10.0, 1e300, std::numeric_limits<double>::infinity()};
    for (double eta : etas) EXPECT_EQ(cos2_transmitted(1.0, eta), 1.0) << eta;
}

TEST(OpticsCos2Transmitted, SignChangesAtTheCriticalAngle) {
    const double eta = 1.5;
    const ld tc = critical_angle(1.5L, 1.0L);
    EXPECT_GT(cos2_transmitted(static_cast<double>(std::cos(tc - 1e-9L)), eta), 0.0);
    EXPECT_LT(cos2_transmitted(static_cast<double>(std::cos(tc + 1e-9L)), eta), 0.0);
    EXPECT_LT(cos2_transmitted(0.0, eta), 0.0);  // grazing from inside
    EXPECT_LT(cos2_transmitted(0.5, std::numeric_limits<double>::infinity()), 0.0);
}

TEST(OpticsCos2Transmitted, ClampsCosineAndIgnoresBadEta) {
    EXPECT_EQ(cos2_transmitted(-0.5, 0.8), cos2_transmitted(0.0, 0.8));
    EXPECT_EQ(cos2_transmitted(2.0, 0.8), 1.0);
    EXPECT_EQ(cos2_transmitted(std::nan(""), 0.8), cos2_transmitted(0.0, 0.8));
    EXPECT_EQ(cos2_transmitted(0.3, std::nan("")), 0.3 * 0.3);
    EXPECT_EQ(cos2_transmitted(0.3, -2.0), 0.3 * 0.3);
}

// ---------------------------------------------------------------- reflection

// A set of non-unit incident directions and normals in general position.
const std::vector<glm::dvec3> kDirs = {{0.3, -0.2, -1.0}, {2.0, 0.5, -0.1}, {-1.0, 3.0, -7.0}, {0.0, 0.0, -5.0},
                                       {1.0, 0.0, 0.0}};
const std::vector<glm::dvec3> kNormals = {{0.0, 0.0, 1.0}, {0.2, -0.3, 2.0}, {-1.0, 1.0, 1.0}};

TEST(OpticsReflect, LawOfReflection) {
    for (glm::dvec3 d : kDirs) {
        for (glm::dvec3 n : kNormals) {
            const glm::dvec3 r = reflect_dir(d, n);
            const glm::dvec3 du = d / len(d), nu = n / len(n);
            EXPECT_NEAR(len(r), 1.0, 1e-15);
            // Angle of reflection = angle of incidence, on the other side.
            EXPECT_NEAR(glm::dot(r, nu), -glm::dot(du, nu), 1e-15);
            // Tangential component preserved (hence coplanar with d and n).
            const glm::dvec3 tan_d = du - glm::dot(du, nu) * nu;
            const glm::dvec3 tan_r = r - glm::dot(r, nu) * nu;
            EXPECT_NEAR(len(tan_d - tan_r), 0.0, 1e-15);
            // Either side of the surface gives the same mirror.
            const glm::dvec3 r2 = reflect_dir(d, -n);
            EXPECT_NEAR(len(r - r2), 0.0, 1e-15);
        }
    }
}

TEST(OpticsReflect, NormalIncidenceBouncesBack) {
    const glm::dvec3 r = reflect_dir(V{0.0, 0.0, -3.0}, V{0.0, 0.0, 0.5});
    EXPECT_EQ(r, glm::dvec3(0.0, 0.0, 1.0));
}

// Integer directions scaled by powers of two are exactly the same direction
// at any magnitude, down to subnormal components: the result must be
// bit-identical to the one for the unscaled vector.
TEST(OpticsReflect, AnyMagnitudeGivesTheSameUnitResult) {
    const glm::dvec3 d(3.0, -4.0, -12.0), n(1.0, 2.0, 2.0);
    const glm::dvec3 ref = reflect_dir(d, n);
    for (int e : {-1070, -1060, -1022, -1000, -500, 0, 500, 1000, 1020}) {
        const glm::dvec3 ds(std::ldexp(d.x, e), std::ldexp(d.y, e), std::ldexp(d.z, e));
        EXPECT_EQ(reflect_dir(ds, n), ref) << e;
        const glm::dvec3 ns(std::ldexp(n.x, e), std::ldexp(n.y, e), std::ldexp(n.z, e));
        EXPECT_EQ(reflect_dir(d, ns), ref) << e;
    }
    // Non-power-of-two scales: the same up to rounding.
    for (double s : {1e-300, 1e300, 1.7e-310}) {
        EXPECT_NEAR(len(reflect_dir(d * s, n * (1.0 / 3.0)) - ref), 0.0, 1e-15) << s;
    }
}

TEST(OpticsReflect, SignedZerosAndZeroVectors) {
    const glm::dvec3 a = reflect_dir(V{-0.0, 0.0, -1.0}, V{0.0, -0.0, 1.0});
    const glm::dvec3 b = reflect_dir(V{0.0, 0.0, -1.0}, V{0.0, 0.0, 1.0});
    EXPECT_EQ(a, b);
    EXPECT_EQ(reflect_dir(V{3.0, -0.0, -4.0}, V{-0.0, 0.0, 1.0}), reflect_dir(V{3.0, 0.0, -4.0}, V{0.0, 0.0, 1.0}));
    EXPECT_EQ(reflect_dir(V{0.0, -0.0, 0.0}, V{0.0, 0.0, 1.0}), glm::dvec3(0.0));
    EXPECT_EQ(reflect_dir(V{1.0, 0.0, 0.0}, V{-0.0, 0.0, 0.0}), glm::dvec3(0.0));
    const double inf = std::numeric_limits<double>::infinity();
    EXPECT_EQ(reflect_dir(V{inf, 0.0, 0.0}, V{0.0, 0.0, 1.0}), glm::dvec3(0.0));
    EXPECT_EQ(reflect_dir(V{1.0, 0.0, 0.0}, V{0.0, std::nan(""), 1.0}), glm::dvec3(0.0));
}

// ---------------------------------------------------------------- refraction

// The unit direction d at angle θ from -n (n = +z), in the xz-plane.
glm::dvec3 incident(double theta) { return {std::sin(theta), 0.0, -std::cos(theta)}; }

TEST(OpticsRefract, SnellCoplanarAndMatchesAngleConstruction) {
    for (const Pair& p : kPairs) {
        for (glm::dvec3 d : kDirs) {
            for (glm::dvec3 n : kNormals) {
                const glm::dvec3 du = d / len(d);
                glm::dvec3 nu = n / len(n);
                if (glm::dot(du, nu) > 0.0) nu = -nu;  // reference: normal on d's side
                const ld ti = std::acos(static_cast<ld>(-glm::dot(du, nu)));
                const auto t = refract_dir(d, n, p.n_i, p.n_t);
                const auto t_flip = refract_dir(d, -n, p.n_i, p.n_t);
                ASSERT_EQ(t.has_value(), t_flip.has_value());
                if (tir_ref(ti, p.n_i, p.n_t)) {
                    EXPECT_FALSE(t.has_value());
                    continue;
                }
                ASSERT_TRUE(t.has_value()) << p.n_i << "->" << p.n_t;
                // Exactly grazing (d·n = 0) has no "d's side": documented to go against n as given.
                if (glm::dot(d, n) != 0.0) {
                    EXPECT_NEAR(len(*t - *t_flip), 0.0, 1e-15);
                } else {
                    EXPECT_LT(glm::dot(*t, n), 0.0);
                    EXPECT_GT(glm::dot(*t_flip, n), 0.0);
                }
                EXPECT_NEAR(len(*t), 1.0, 1e-15);
                // Snell: n_i sin θi = n_t sin θt with sin from cross products.
                EXPECT_NEAR(p.n_i * len(glm::cross(du, nu)), p.n_t * len(glm::cross(*t, nu)), 1e-14);
                // Coplanar with d and n, and across the surface.
                EXPECT_NEAR(glm::dot(*t, glm::cross(du, nu)), 0.0, 1e-15);
                EXPECT_LE(glm::dot(*t, nu), 0.0);
                // Angle construction: t = sin θt · tangent − cos θt · n.
                const glm::dvec3 tan = du - glm::dot(du, nu) * nu;
                const double tl = len(tan);
                const ld tt = theta_t_ref(ti, p.n_i, p.n_t);
                glm::dvec3 ref = -static_cast<double>(std::cos(tt)) * nu;
                if (tl > 0.0) ref += static_cast<double>(std::sin(tt)) * (tan / tl);
                EXPECT_NEAR(len(*t - ref), 0.0, 2e-15);
            }
        }
    }
}

TEST(OpticsRefract, NormalIncidenceIsUndeviated) {
    for (const Pair& p : kPairs) {
        const auto t = refract_dir({0.0, 0.0, -2.0}, {0.0, 0.0, 7.0}, p.n_i, p.n_t);
        ASSERT_TRUE(t.has_value());
        EXPECT_EQ(*t, glm::dvec3(0.0, 0.0, -1.0));
    }
}

TEST(OpticsRefract, GrazingIncidence) {
    const glm::dvec3 d(1.0, 0.0, 0.0), n(0.0, 0.0, 1.0);
    // No interface: straight on.
    EXPECT_EQ(*refract_dir(d, n, 1.5, 1.5), d);
    // Into the denser medium: leaves at the critical angle of the way back.
    const auto t = refract_dir(d, n, 1.0, 1.5);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(t->x, 1.0 / 1.5, 1e-15);
    EXPECT_NEAR(t->z, -std::sqrt(1.0 - 1.0 / 2.25), 1e-15);
    // Out of it: total internal reflection.
    EXPECT_FALSE(refract_dir(d, n, 1.5, 1.0).has_value());
}

TEST(OpticsRefract, ContinuousAtTheCriticalAngle) {
    for (const Pair& p : kPairs) {
        if (p.n_i <= p.n_t) continue;
        const ld tc = critical_angle(p.n_i, p.n_t);
        const double below = static_cast<double>(tc - 1e-9L), above = static_cast<double>(tc + 1e-9L);
        EXPECT_FALSE(refract_dir(incident(above), {0.0, 0.0, 1.0}, p.n_i, p.n_t).has_value());
        const auto t = refract_dir(incident(below), {0.0, 0.0, 1.0}, p.n_i, p.n_t);
        ASSERT_TRUE(t.has_value());
        // Nearly grazing: θt = 90° − O(sqrt(1e-9)), compared with Snell via asin.
        const ld tt = theta_t_ref(static_cast<ld>(below), p.n_i, p.n_t);
        EXPECT_NEAR(t->x, static_cast<double>(std::sin(tt)), 1e-12);
        // cos θt ≈ 5e-5 here comes from cos²θt ≈ 2e-9, a difference of O(1)
        // terms: one rounding each makes 1e-7 of it, so relative 1e-6.
        EXPECT_NEAR(t->z, -static_cast<double>(std::cos(tt)), 1e-6 * static_cast<double>(std::cos(tt)));
        EXPECT_LT(-t->z, 1e-3);
    }
}

TEST(OpticsRefract, AnyMagnitudeGivesTheSameUnitResult) {
    const glm::dvec3 d(3.0, -4.0, -12.0), n(1.0, 2.0, 2.0);
    for (const Pair& p : kPairs) {
        const auto ref = refract_dir(d, n, p.n_i, p.n_t);
        for (int e : {-1070, -1060, -1022, -600, 0, 600, 1020}) {
            const glm::dvec3 ds(std::ldexp(d.x, e), std::ldexp(d.y, e), std::ldexp(d.z, e));
            const glm::dvec3 ns(std::ldexp(n.x, e), std::ldexp(n.y, e), std::ldexp(n.z, e));
            const auto a = refract_dir(ds, n, p.n_i, p.n_t), b = refract_dir(d, ns, p.n_i, p.n_t);
            ASSERT_EQ(a.has_value(), ref.has_value());
            ASSERT_EQ(b.has_value(), ref.has_value());
            if (ref) {
                EXPECT_EQ(*a, *ref) << e;
                EXPECT_EQ(*b, *ref) << e;
            }
        }
        for (double s : {1e-300, 1e300, 1.7e-310}) {
            const auto a = refract_dir(d * s, n * 0.3, p.n_i, p.n_t);
            ASSERT_EQ(a.has_value(), ref.has_value());
            if (ref) {
                EXPECT_NEAR(len(*a - *ref), 0.0, 1e-15) << s;
            }
        }
    }
}

TEST(OpticsRefract, SignedZerosZeroAndNonFiniteVectors) {
    const auto a = refract_dir({-0.0, 0.0, -1.0}, {0.0, -0.0, 1.0}, 1.0, 1.5);
    ASSERT_TRUE(a.has_value());
    EXPECT_EQ(*a, glm::dvec3(0.0, 0.0, -1.0));
    const auto b = refract_dir({3.0, -0.0, -4.0}, {-0.0, 0.0, 1.0}, 1.0, 1.5);
    const auto c = refract_dir({3.0, 0.0, -4.0}, {0.0, 0.0, 1.0}, 1.0, 1.5);
    ASSERT_TRUE(b && c);
    EXPECT_EQ(*b, *c);
    EXPECT_FALSE(refract_dir({0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}, 1.0, 1.5).has_value());
    EXPECT_FALSE(refract_dir({0.0, 0.0, -1.0}, {-0.0, -0.0, 0.0}, 1.0, 1.5).has_value());
    const double inf = std::numeric_limits<double>::infinity();
    EXPECT_FALSE(refract_dir({inf, 0.0, -1.0}, {0.0, 0.0, 1.0}, 1.0, 1.5).has_value());
    EXPECT_FALSE(refract_dir({0.0, 0.0, -1.0}, {0.0, std::nan(""), 1.0}, 1.0, 1.5).has_value());
}

// Documented: an index that is not finite and > 0 means no interface.
TEST(OpticsRefract, InvalidIndicesPassStraightThrough) {
    const glm::dvec3 d(1.0, 0.0, -2.0), n(0.0, 0.0, 1.0);
    const glm::dvec3 du = d / len(d);
    const double bad[] = {0.0, -0.0, -1.5, std::nan(""), std::numeric_limits<double>::infinity(),
                          -std::numeric_limits<double>::infinity()};
    for (double b : bad) {
        const auto t1 = refract_dir(d, n, b, 1.5), t2 = refract_dir(d, n, 1.5, b);
        ASSERT_TRUE(t1 && t2) << b;
        EXPECT_NEAR(len(*t1 - du), 0.0, 1e-16);
        EXPECT_NEAR(len(*t2 - du), 0.0, 1e-16);
    }
}

// A slab of thickness th and index n between z = 0 and z = -th, in air:
// the ray leaves parallel to itself, shifted sideways by th·sin(θi − θt)/cos θt.
TEST(OpticsSlab, LateralDisplacement) {
    const glm::dvec3 up(0.0, 0.0, 1.0);
    for (double idx : {1.333, 1.5, 2.4, 10.0}) {
        for (double th : {1e-3, 1.0, 250.0}) {
            for (int k = 0; k < 90; k += 5) {
                const double theta = k * pi / 180.0;
                const glm::dvec3 d = glm::dvec3(std::sin(theta), 0.3 * std::sin(theta), -std::cos(theta));
                const glm::dvec3 du = d / len(d);
                const auto in = refract_dir(d, up, 1.0, idx);
                ASSERT_TRUE(in.has_value());
                const glm::dvec3 exit_point = *in * (th / -in->z);  // entered at the origin
                const auto out = refract_dir(*in, -up, idx, 1.0);   // normal given on the far side
                // Tolerance 2e-15·n/cos θi: leaving, the tangential part (and its rounding)
                // grows by n, and the normal part's error by tan θi.
                ASSERT_TRUE(out.has_value()) << idx << " " << k;
                EXPECT_NEAR(len(*out - du), 0.0, 2e-15 * idx / std::cos(theta)) << idx << " " << k;
                const double shift = len(glm::cross(exit_point, du));  // distance to the entry line
                const ld ti = std::acos(static_cast<ld>(-du.z));
                const ld tt = theta_t_ref(ti, 1.0L, idx);
                const ld expect = th * std::sin(ti - tt) / std::cos(tt);
                EXPECT_NEAR(shift, static_cast<double>(expect), 1e-14 * th) << idx << " " << k;
            }
        }
    }
}

// ---------------------------------------------------------------- Fresnel

TEST(OpticsFresnel, MatchesSinTanFormsAwayFromTheirSingularities) {
    for (const Pair& p : kPairs) {
        const ld brewster = std::atan(static_cast<ld>(p.n_t) / p.n_i);
        for (int k = 1; k < 180; ++k) {  // half degrees, 0.5° .. 89.5°
            const double c = std::cos(k * pi / 360.0);
            const ld ti = std::acos(static_cast<ld>(c));
            const Fresnel f = fresnel_exact(c, p.n_i, p.n_t);
            if (tir_ref(ti, p.n_i, p.n_t)) {
                EXPECT_EQ(f.r, 1.0);
                continue;
            }
            const ld tt = theta_t_ref(ti, p.n_i, p.n_t);
            const ld rs = r_perp_ref(ti, tt);
            EXPECT_NEAR(f.r_perp, static_cast<double>(rs), 1e-13) << p.n_i << "->" << p.n_t << " k=" << k;
            if (std::fabs(ti - brewster) > 1e-6L) {
                const ld rp = r_par_ref(ti, tt);
                EXPECT_NEAR(f.r_par, static_cast<double>(rp), 1e-13) << p.n_i << "->" << p.n_t << " k=" << k;
                EXPECT_NEAR(f.r, static_cast<double>((rs + rp) / 2), 1e-13);
            }
        }
    }
}

TEST(OpticsFresnel, NormalIncidence) {
    for (const Pair& p : kPairs) {
        const Fresnel f = fresnel_exact(1.0, p.n_i, p.n_t);
        const ld q = (static_cast<ld>(p.n_i) - p.n_t) / (static_cast<ld>(p.n_i) + p.n_t);
        EXPECT_DOUBLE_EQ(f.r_par, static_cast<double>(q * q));  // within 4 ulp
        EXPECT_DOUBLE_EQ(f.r_perp, static_cast<double>(q * q));
        EXPECT_EQ(f.r_par, f.r_perp);
    }
    EXPECT_NEAR(fresnel_exact(1.0, 1.0, 1.5).r, 0.04, 1e-16);
}

TEST(OpticsFresnel, EnergyConservation) {
    for (const Pair& p : kPairs) {
        for (int k = 0; k <= 1000; ++k) {
            const Fresnel f = fresnel_exact(k / 1000.0, p.n_i, p.n_t);
            EXPECT_EQ(f.r + f.t, 1.0);
            EXPECT_EQ(f.r_par + f.t_par, 1.0);
            EXPECT_EQ(f.r_perp + f.t_perp, 1.0);
            for (double v : {f.r_par, f.r_perp, f.t_par, f.t_perp, f.r, f.t}) {
                EXPECT_GE(v, 0.0);
                EXPECT_LE(v, 1.0);
            }
            // s is reflected at least as strongly as p, at every angle.
            EXPECT_GE(f.r_perp, f.r_par);
        }
    }
}

TEST(OpticsFresnel, BrewsterAngleHasNoParallelReflection) {
    for (const Pair& p : kPairs) {
        const double c = p.n_i / std::hypot(p.n_i, p.n_t);  // tan θB = n_t / n_i
        const Fresnel f = fresnel_exact(c, p.n_i, p.n_t);
        // 1e-24, not ~1e-32: for 10:1 Brewster's angle (5.71°) sits 0.03° below
        // the critical angle (5.74°), where cos θt amplifies the rounding of
        // cos θi about a thousandfold (R∥ there is 8e-27).
        EXPECT_LT(f.r_par, 1e-24) << p.n_i << "->" << p.n_t;
        EXPECT_GT(f.r_perp, 1e-3);
        EXPECT_GT(fresnel_exact(c + 1e-3, p.n_i, p.n_t).r_par, f.r_par);
        EXPECT_GT(fresnel_exact(c - 1e-3, p.n_i, p.n_t).r_par, f.r_par);
    }
}

TEST(OpticsFresnel, GrazingIncidenceReflectsEverything) {
    for (const Pair& p : kPairs) {
        const Fresnel f = fresnel_exact(0.0, p.n_i, p.n_t);
        EXPECT_EQ(f.r_par, 1.0);
        EXPECT_EQ(f.r_perp, 1.0);
        EXPECT_EQ(f.t, 0.0);
        // ... and tends to it: close to grazing R is close to 1.
        EXPECT_GT(fresnel_exact(1e-9, p.n_i, p.n_t).r, 1.0 - 1e-7);
    }
}

TEST(OpticsFresnel, EqualIndicesReflectNothing) {
    const double cs[] = {0.0, 4.9e-324, 1e-300, 1e-9, 0.25, 0.5, 0.75, std::nextafter(1.0, 0.0), 1.0};
    for (double n : {1.0, 1.5, 10.0, 1e-200, 1e200}) {
        for (double c : cs) {
            const Fresnel f = fresnel_exact(c, n, n);
            EXPECT_EQ(f.r, 0.0);
            EXPECT_EQ(f.r_par, 0.0);
            EXPECT_EQ(f.r_perp, 0.0);
            EXPECT_EQ(f.t, 1.0);
            EXPECT_EQ(fresnel_schlick(c, n, n), 0.0);
        }
    }
}

// Within 1e-9 rad of the critical angle: above it everything is reflected;
// below it T is small (≈ sqrt(1e-9)) and matches the long double reference.
TEST(OpticsFresnel, ContinuousAtTheCriticalAngle) {
    for (const Pair& p : kPairs) {
        if (p.n_i <= p.n_t) continue;
        const ld tc = critical_angle(p.n_i, p.n_t);
        const Fresnel above = fresnel_exact(static_cast<double>(std::cos(tc + 1e-9L)), p.n_i, p.n_t);
        EXPECT_EQ(above.r, 1.0);
        EXPECT_EQ(above.t_par, 0.0);
        EXPECT_EQ(above.t_perp, 0.0);
        const double c = static_cast<double>(std::cos(tc - 1e-9L));
        const Fresnel below = fresnel_exact(c, p.n_i, p.n_t);
        const ld ti = std::acos(static_cast<ld>(c));
        const ld tt = theta_t_ref(ti, p.n_i, p.n_t);
        const ld ts = 1 - r_perp_ref(ti, tt), tp = 1 - r_par_ref(ti, tt);
        EXPECT_NEAR(below.t_perp, static_cast<double>(ts), 1e-6 * static_cast<double>(ts));
        EXPECT_NEAR(below.t_par, static_cast<double>(tp), 1e-6 * static_cast<double>(tp));
        EXPECT_GT(below.t, 0.0);
        EXPECT_LT(below.t, 1e-2);
        // No jump: T → 0 like sqrt(θc − θi), so 100 times closer gives 1/10 of T.
        for (ld delta : {1e-11L, 1e-13L}) {
            const double t_closer = fresnel_exact(static_cast<double>(std::cos(tc - delta)), p.n_i, p.n_t).t;
            EXPECT_NEAR(t_closer / below.t, static_cast<double>(std::sqrt(delta / 1e-9L)), 1e-2 * std::sqrt(delta / 1e-9L));
        }
        // Exactly at the (double) critical cosine the result is still finite and ~1.
        const Fresnel at = fresnel_exact(std::sqrt(1.0 - (p.n_t / p.n_i) * (p.n_t / p.n_i)), p.n_i, p.n_t);
        EXPECT_GT(at.r, 1.0 - 1e-6);
    }
}

TEST(OpticsFresnel, ClampsCosine) {
    EXPECT_EQ(fresnel_exact(-0.3, 1.0, 1.5).r, fresnel_exact(0.0, 1.0, 1.5).r);
    EXPECT_EQ(fresnel_exact(1.7, 1.0, 1.5).r, fresnel_exact(1.0, 1.0, 1.5).r);
    EXPECT_EQ(fresnel_exact(std::nan(""), 1.0, 1.5).r, 1.0);  // NaN counts as grazing
}

// Documented: an index that is not finite and > 0 means no interface.
TEST(OpticsFresnel, InvalidIndicesMeanNoInterface) {
    const double bad[] = {0.0, -0.0, -1.5, std::nan(""), std::numeric_limits<double>::infinity(),
                          -std::numeric_limits<double>::infinity()};
    for (double b : bad) {
        for (double c : {0.0, 0.5, 1.0}) {
            for (const Fresnel& f : {fresnel_exact(c, b, 1.5), fresnel_exact(c, 1.5, b)}) {
                EXPECT_EQ(f.r, 0.0);
                EXPECT_EQ(f.t, 1.0);
            }
            EXPECT_EQ(fresnel_schlick(c, b, 1.5), 0.0);
            EXPECT_EQ(fresnel_schlick(c, 1.5, b), 0.0);
        }
    }
}

// Every combination of awkward finite inputs: never NaN, always in range.
TEST(OpticsFresnel, NoNaNForAnyFiniteInput) {
    const double dmin = std::numeric_limits<double>::denorm_min(), dmax = std::numeric_limits<double>::max();
    const double ns[] = {dmin, 1e-300, 1e-10, 0.5, 1.0, 1.0 + 1e-15, 1.5, 10.0, 1e10, 1e300, dmax};
    const double cs[] = {0.0, dmin, 1e-300, 1e-9, 0.3, 0.5, 1.0 - 1e-16, std::nextafter(1.0, 0.0), 1.0};
    const glm::dvec3 dirs[] = {{0.0, 0.0, -1.0}, {1.0, 0.0, 0.0}, {1.0, 0.0, -1e-300}, {dmin, 0.0, -1.0},
                               {1e300, -1e-300, -1e300}, {3.0, -4.0, -12.0}};
    for (double a : ns) {
        for (double b : ns) {
            for (double c : cs) {
                const Fresnel f = fresnel_exact(c, a, b);
                for (double v : {f.r_par, f.r_perp, f.t_par, f.t_perp, f.r, f.t}) {
                    ASSERT_TRUE(v >= 0.0 && v <= 1.0) << a << " " << b << " " << c;
                }
                const double s = fresnel_schlick(c, a, b);
                ASSERT_TRUE(s >= 0.0 && s <= 1.0) << a << " " << b << " " << c;
                const double c2 = cos2_transmitted(c, a / b);
                ASSERT_FALSE(std::isnan(c2)) << a << " " << b << " " << c;
                ASSERT_TRUE(std::fabs(fresnel_exact_r(static_cast<float>(c), static_cast<float>(a),
                                                      static_cast<float>(b))) <= 1.0f);
            }
            for (glm::dvec3 d : dirs) {
                const auto t = refract_dir(d, {0.0, 0.0, 1.0}, a, b);
                if (t) {
                    ASSERT_NEAR(len(*t), 1.0, 1e-15) << a << " " << b;
                }
                ASSERT_NEAR(len(reflect_dir(d, {0.0, 1e-300, 1.0})), 1.0, 1e-15);
            }
        }
    }
}

// ---------------------------------------------------------------- Schlick

TEST(OpticsSchlick, MatchesItsFormula) {
    for (double c = 0.0; c <= 1.0; c += 1.0 / 64) {
        const ld r0 = (1.0L - 1.5L) * (1.0L - 1.5L) / ((1.0L + 1.5L) * (1.0L + 1.5L));
        const ld ref = r0 + (1 - r0) * std::pow(1.0L - c, 5);
        EXPECT_NEAR(fresnel_schlick(c, 1.0, 1.5), static_cast<double>(ref), 4e-16) << c;  // a few ulp
    }
    EXPECT_NEAR(fresnel_schlick(1.0, 1.0, 1.5), 0.04, 1e-16);
    EXPECT_EQ(fresnel_schlick(0.0, 1.0, 1.5), 1.0);
}

// Measured (printed below, cos θi in steps of 1e-5): max |Schlick − exact|
// is 0.03569 for air→glass 1.5 (at cos θi ≈ 0.088, i.e. near grazing), the
// same 0.03569 leaving the glass (Schlick at cos θt maps it onto the way in),
// and 0.05918 for air↔water 1.333. Bounds: 0.036 and 0.0595.
TEST(OpticsSchlick, ErrorBoundAgainstExact) {
    struct Case {
        Pair p;
        double bound;
    };
    const Case cases[] = {{{1.0, 1.5}, 0.036}, {{1.5, 1.0}, 0.036}, {{1.0, 1.333}, 0.0595}, {{1.333, 1.0}, 0.0595}};
    for (const Case& k : cases) {
        double worst = 0.0, at = 0.0;
        for (int i = 0; i <= 100000; ++i) {
            const double c = i / 100000.0;
            const double e = std::fabs(fresnel_schlick(c, k.p.n_i, k.p.n_t) - fresnel_exact(c, k.p.n_i, k.p.n_t).r);
            if (e > worst) worst = e, at = c;
        }
        std::printf("Schlick vs exact %g->%g: max error %.6f at cos %.5f\n", k.p.n_i, k.p.n_t, worst, at);
        EXPECT_LT(worst, k.bound);
        EXPECT_GT(worst, 0.0);  // it is an approximation: if this were 0 something would be off
    }
}

// Out of glass Schlick is evaluated at cos θt: the value inside at θi equals
// the value going in at θt (the matching angle), and TIR gives 1.
TEST(OpticsSchlick, LeavingTheDenserMediumUsesCosThetaT) {
    for (const Pair& p : kPairs) {
        if (p.n_i <= p.n_t) continue;
        for (int k = 0; k <= 90; ++k) {
            const double c = std::cos(k * pi / 180.0);
            const ld ti = std::acos(static_cast<ld>(c));
            const double out = fresnel_schlick(c, p.n_i, p.n_t);
            if (tir_ref(ti, p.n_i, p.n_t)) {
                EXPECT_EQ(out, 1.0);
                continue;
            }
            const double ct = static_cast<double>(std::cos(theta_t_ref(ti, p.n_i, p.n_t)));
            EXPECT_NEAR(out, fresnel_schlick(ct, p.n_t, p.n_i), 1e-13) << k;
        }
        // Continuous at the critical angle: R → 1 from below.
        const ld tc = critical_angle(p.n_i, p.n_t);
        EXPECT_GT(fresnel_schlick(static_cast<double>(std::cos(tc - 1e-9L)), p.n_i, p.n_t), 1.0 - 1e-3);
        EXPECT_EQ(fresnel_schlick(static_cast<double>(std::cos(tc + 1e-9L)), p.n_i, p.n_t), 1.0);
    }
}

// ---------------------------------------------------------------- float

// The float overloads agree with double at the same (float) inputs. Away
// from the critical angle (|cos²θt| > 1e-2, where cos θt's sensitivity to
// one float rounding stays small). Measured maxima: R 3.6e-7, Schlick 4.2e-7,
// refracted direction 8.9e-7, reflected direction 1.9e-7.
TEST(OpticsFloat, AgreesWithDouble) {
    double worst_r = 0.0, worst_s = 0.0, worst_t = 0.0, worst_refl = 0.0;
    const glm::vec3 n(0.2f, -0.1f, 1.0f);
    for (const Pair& p : kPairs) {
        const float fi = static_cast<float>(p.n_i), ft = static_cast<float>(p.n_t);
        for (int k = 0; k <= 2000; ++k) {
            const float c = static_cast<float>(k) / 2000.0f;
            const bool near_critical = std::fabs(cos2_transmitted(c, double(fi) / double(ft))) < 1e-2;
            if (!near_critical) {
                worst_r = std::max(worst_r, std::fabs(double(fresnel_exact_r(c, fi, ft)) - fresnel_exact(double(c), double(fi), double(ft)).r));
                worst_s = std::max(worst_s, std::fabs(double(fresnel_schlick(c, fi, ft)) - fresnel_schlick(double(c), double(fi), double(ft))));
            }
            const float th = std::acos(c);
            const glm::vec3 d(std::sin(th), 0.5f * std::sin(th), -std::cos(th));
            const glm::dvec3 dd(d), nd(n);
            const glm::dvec3 rd = reflect_dir(dd, nd);
            worst_refl = std::max(worst_refl, len(glm::dvec3(reflect_dir(d, n)) - rd));
            glm::vec3 tf(7.0f);
            const bool ok = refract_dir(d, n, fi, ft, tf);
            const auto td = refract_dir(dd, nd, double(fi), double(ft));
            const glm::dvec3 nu = nd / len(nd);
            const bool td_near_critical = std::fabs(cos2_transmitted(-glm::dot(dd / len(dd), nu), double(fi) / double(ft))) < 1e-2;
            if (!td_near_critical) {
                ASSERT_EQ(ok, td.has_value()) << k;
                if (ok) worst_t = std::max(worst_t, len(glm::dvec3(tf) - *td));
            }
        }
    }
    std::printf("float vs double: R %.3g, Schlick %.3g, refract %.3g, reflect %.3g\n", worst_r, worst_s, worst_t,
                worst_refl);
    EXPECT_LT(worst_r, 1e-6);
    EXPECT_LT(worst_s, 1e-6);
    EXPECT_LT(worst_t, 1.5e-6);
    EXPECT_LT(worst_refl, 1e-6);
}

TEST(OpticsFloat, AnyMagnitudeAndSignedZeros) {
    const glm::vec3 d(3.0f, -4.0f, -12.0f), n(1.0f, 2.0f, 2.0f);
    const glm::vec3 r = reflect_dir(d, n);
    glm::vec3 t;
    ASSERT_TRUE(refract_dir(d, n, 1.0f, 1.5f, t));
    for (int e : {-145, -130, -126, -60, 0, 60, 120}) {
        const glm::vec3 ds(std::ldexp(d.x, e), std::ldexp(d.y, e), std::ldexp(d.z, e));
        EXPECT_EQ(reflect_dir(ds, n), r) << e;
        glm::vec3 ts;
        ASSERT_TRUE(refract_dir(ds, n, 1.0f, 1.5f, ts));
        EXPECT_EQ(ts, t) << e;
    }
    EXPECT_EQ(reflect_dir(glm::vec3(-0.0f, 0.0f, -1.0f), glm::vec3(0.0f, -0.0f, 1.0f)), glm::vec3(0.0f, 0.0f, 1.0f));
    EXPECT_EQ(reflect_dir(glm::vec3(0.0f), n), glm::vec3(0.0f));
    glm::vec3 untouched(5.0f);
    EXPECT_FALSE(refract_dir(glm::vec3(0.0f), n, 1.0f, 1.5f, untouched));
    EXPECT_FALSE(refract_dir(glm::vec3(1.0f, 0.0f, 0.0f), glm::vec3(0.0f, 0.0f, 1.0f), 1.5f, 1.0f, untouched));
    EXPECT_EQ(untouched, glm::vec3(5.0f));
}

// reflect_units / refract_units (from unit d, n made once, as secondary.cpp
// does) agree with reflect_dir and refract_dir_select, and a false units_ok
// (a zero or non-finite d or n) reaches the result. Not bit for bit here:
// two inlined copies in one function may fuse a dot product's multiply-adds
// in another order (README, "A note on bits"); the renderer's copy is held
// to the bits by TracedGlass.BendRaysMatchesTheScalarFormulasBitForBit.
TEST(OpticsFloat, FromUnitsAgreesWithFromRawVectors) {
    const glm::vec3 ds[] = {{3.0f, -4.0f, -12.0f}, {0.3f, 0.1f, -0.9f}, {1.0f, 0.0f, -1e-3f}, {0.0f, 0.0f, -2.0f}};
    const glm::vec3 n(1.0f, 2.0f, 2.0f);
    const auto near = [](glm::vec3 a, glm::vec3 b) { return glm::length(a - b) < 1e-6f; };
    int refracted = 0;
    for (const glm::vec3 d : ds) {
        for (const float n_t : {1.0f, 1.5f, 0.6f}) {
            bool ok_d, ok_n;
            const glm::vec3 du = unit_vector_select(d, ok_d), nu = unit_vector_select(n, ok_n);
            ASSERT_TRUE(ok_d && ok_n);
            EXPECT_TRUE(near(optics_detail::reflect_units(du, nu, true), reflect_dir(d, n)));
            bool ok_raw, ok_units;
            const glm::vec3 raw = refract_dir_select(d, n, 1.0f, n_t, ok_raw);
            const auto f = optics_detail::make_interface(1.0f, n_t);
            const glm::vec3 units = optics_detail::refract_units(du, nu, true, f, ok_units);
            EXPECT_EQ(ok_units, ok_raw);
            if (ok_raw) {
                EXPECT_TRUE(near(units, raw));
                ++refracted;
            }
            EXPECT_EQ(optics_detail::reflect_units(du, nu, false), glm::vec3(0.0f));
            optics_detail::refract_units(du, nu, false, f, ok_units);
            EXPECT_FALSE(ok_units);
        }
    }
    EXPECT_GT(refracted, 4);  // and some totally reflect (n_t = 0.6)
    EXPECT_LT(refracted, 12);
}

TEST(OpticsFloat, EdgeValues) {
    EXPECT_EQ(fresnel_exact_r(0.0f, 1.0f, 1.5f), 1.0f);
    EXPECT_EQ(fresnel_exact_r(0.0f, 1.5f, 1.5f), 0.0f);
    EXPECT_EQ(fresnel_exact_r(0.3f, 1.5f, 1.0f), 1.0f);  // TIR
    EXPECT_NEAR(fresnel_exact_r(1.0f, 1.0f, 1.5f), 0.04f, 3e-8f);  // 0.04 · a few float ulps
    EXPECT_NEAR(fresnel_schlick(1.0f, 1.0f, 1.5f), 0.04f, 3e-8f);
    EXPECT_EQ(fresnel_schlick(0.3f, 1.5f, 1.0f), 1.0f);
    EXPECT_EQ(fresnel_exact_r(0.5f, std::nanf(""), 1.5f), 0.0f);
    EXPECT_EQ(fresnel_schlick(0.5f, 1.5f, -1.0f), 0.0f);
    const float cb = 1.0f / std::hypot(1.0f, 1.5f);  // Brewster: R = R⊥ / 2
    EXPECT_NEAR(fresnel_exact_r(cb, 1.0f, 1.5f), fresnel_exact(cb, 1.0, 1.5).r_perp / 2, 1e-7);
}

}  // namespace
}  // namespace shadelab
