// test_shade.cpp — the reflection model against hand-computed radiance,
// and the numerically hard cases of shading.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <vector>
#include <random>

#include "base/fast_pow.hpp"
#include "shade/shade.hpp"
#include "shade/tag_runs.hpp"
#include "light_fixture.hpp"

using namespace shadelab;

namespace {

// One point to shade, with one material, as the SoA the kernel reads.
struct OnePoint {
    float p[3], n[3], ka[3], kd[3], ks[3], ns;
    ShadePoints view() const {
        return {&p[0], &p[1], &p[2], &n[0], &n[1], &n[2], &ka[0], &ka[1], &ka[2],
                &kd[0], &kd[1], &kd[2], &ks[0], &ks[1], &ks[2], &ns};
    }
};

using fixture::Lights;

OnePoint point_at_origin_facing_z(float ns) {
    return OnePoint{{0, 0, 0}, {0, 0, 1}, {0.1f, 0.2f, 0.3f}, {0.5f, 0.6f, 0.7f}, {0.4f, 0.4f, 0.4f}, ns};
}

glm::vec3 shade_one(const OnePoint& pt, Lights& lights, glm::vec3 eye, glm::vec3 la, Reflection r,
                    KernelFlags flags = {Reflection::blinn, true, true, true, false}) {
    flags.reflection = r;
    float out[3];
    const LightArrays l = lights.arrays(eye, la);
    select_kernel(flags)(pt.view(), 1, l, &out[0], &out[1], &out[2]);
    return {out[0], out[1], out[2]};
}

}  // namespace

TEST(SpecPow, MatchesStdPowAcrossRange) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> ux(0.0f, 1.0f), un(0.0f, 200.0f);
    for (int i = 0; i < 200000; ++i) {
        const float x = ux(rng), n = un(rng);
        const double want = std::pow(static_cast<double>(x), static_cast<double>(n));
        const float got = spec_pow(x, n);
        if (want < std::ldexp(1.0, -60)) {
            EXPECT_LE(got, std::ldexp(1.0, -59)) << x << "^" << n;
        } else {
            // Float rounding of y = n*log2(x) costs a few ulps of |y| (2^-24 each).
            const double y = std::abs(n * std::log2(static_cast<double>(x)));
            EXPECT_NEAR(got / want, 1.0, 1e-6 + 2.5e-7 * y) << x << "^" << n;
        }
    }
}

// exp2_approx against std::exp2 in double over its domain [-64, 0]: the
// degree-6 fit is within 1e-7 relative (the Taylor series it replaced was
// off by up to 7.9e-7, and fails this), and 2^-k is exact at integers.
TEST(SpecPow, Exp2AgainstDouble) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> uy(-64.0f, 0.0f), uf(0.0f, 1.0f);
    double worst = 0.0;
    for (int i = 0; i < 400000; ++i) {
        const float y = i % 2 ? uy(rng) : -uf(rng);  // half of them in the top octave, where 2^f is largest
        const double want = std::exp2(static_cast<double>(y));
        worst = std::max(worst, std::abs(static_cast<double>(exp2_approx(y)) / want - 1.0));
    }
    EXPECT_LT(worst, 1e-7);
    for (int k = 0; k <= 64; ++k) EXPECT_EQ(exp2_approx(static_cast<float>(-k)), std::ldexp(1.0f, -k)) << k;
}

TEST(SpecPow, EdgeValues) {
    EXPECT_EQ(spec_pow(1.0f, 1e6f), 1.0f);
    EXPECT_EQ(spec_pow(0.0f, 0.0f), 1.0f);  // as std::pow: 0^0 = 1
    EXPECT_EQ(spec_pow(0.0f, 40.0f), 0.0f);
    EXPECT_EQ(spec_pow(0.5f, 0.0f), 1.0f);
    EXPECT_EQ(spec_pow(0.999f, 1e6f), 0.0f);  // would be ~1e-435: flushed, never subnormal
    EXPECT_EQ(spec_pow(1e-40f, 2.0f), 0.0f);  // subnormal input
    EXPECT_NEAR(spec_pow(0.5f, 2.0f), 0.25f, 1e-7f);
    // Tiny results are exactly zero, never subnormal.
    for (float x = 0.01f; x < 1.0f; x += 0.01f) {
        const float r = spec_pow(x, 5000.0f);
        EXPECT_TRUE(r == 0.0f || std::isnormal(r));
    }
}

TEST(Reflection, LambertOnlyHandValue) {
    // Light straight above at distance 2: E = I / r^2 = 8 / 4 = 2; N.L = 1.
    Lights lights;
    lights.point({0, 0, 2}, glm::vec3(8.0f));
    OnePoint pt = point_at_origin_facing_z(10);
    const glm::vec3 c = shade_one(pt, lights, {0, 0, 5}, glm::vec3(0.0f), Reflection::blinn,
                                  {Reflection::blinn, false, true, false, false});
    EXPECT_NEAR(c.r, 2.0f * 0.5f, 1e-6f);
    EXPECT_NEAR(c.g, 2.0f * 0.6f, 1e-6f);
    EXPECT_NEAR(c.b, 2.0f * 0.7f, 1e-6f);
}

TEST(Reflection, PhongAndBlinnHandValues) {
    // Light at (1,0,1)*2, eye at (-1,0,2) direction: compute by hand in double.
    const glm::dvec3 lp(2, 0, 2), eye(-1, 0, 2), n(0, 0, 1);
    const double ns = 8;
    const glm::dvec3 L = glm::normalize(lp), V = glm::normalize(eye);
    const double r2 = glm::dot(lp, lp);
    const double ndl = glm::dot(n, L);
    const glm::dvec3 R = 2.0 * ndl * n - L;  // law of reflection
    const double spec_phong = std::pow(std::max(0.0, glm::dot(R, V)), ns);
    const glm::dvec3 H = glm::normalize(L + V);
    const double spec_blinn = std::pow(std::max(0.0, glm::dot(n, H)), ns);
    const double I = 5;
    Lights lights;
    lights.point(glm::vec3(lp), glm::vec3(static_cast<float>(I)));
    OnePoint pt = point_at_origin_facing_z(static_cast<float>(ns));
    const glm::vec3 la(0.5f);
    for (Reflection r : {Reflection::phong, Reflection::blinn}) {
        const double spec = r == Reflection::phong ? spec_phong : spec_blinn;
        const glm::vec3 c = shade_one(pt, lights, glm::vec3(eye), la, r);
        for (int k = 0; k < 3; ++k) {
            const double want = pt.ka[k] * 0.5 + I / r2 * (pt.kd[k] * ndl + pt.ks[k] * spec);
            EXPECT_NEAR(c[k], want, 2e-6 * want) << "reflection " << static_cast<int>(r) << " channel " << k;
        }
    }
    EXPECT_GT(spec_blinn, spec_phong);  // same exponent: Blinn's lobe is wider
}

TEST(Reflection, BlinnUsesNormalisedHalfVector) {
    // V = L at 60 degrees from N: H = L, so N.H = cos 60 = 0.5 exactly; the
    // unnormalised (L+V)/2 would also be L here, so use V != L too.
    Lights lights;
    const glm::vec3 L = glm::normalize(glm::vec3(1, 0, 1));
    lights.towards(L, glm::vec3(1.0f));
    OnePoint pt = point_at_origin_facing_z(1);
    pt.kd[0] = pt.kd[1] = pt.kd[2] = 0;
    pt.ka[0] = pt.ka[1] = pt.ka[2] = 0;
    const glm::vec3 eye(0, 0, 1000);  // V ~ +Z
    const glm::vec3 c = shade_one(pt, lights, eye, glm::vec3(0.0f), Reflection::blinn);
    const glm::vec3 H = glm::normalize(L + glm::vec3(0, 0, 1));
    EXPECT_NEAR(c.r, 0.4f * H.z, 1e-5f);  // ns = 1: spec = N.H
}

TEST(Reflection, InverseSquareFalloff) {
    Lights near_l, far_l;
    near_l.point({0, 0, 1}, glm::vec3(1.0f));
    far_l.point({0, 0, 3}, glm::vec3(1.0f));
    OnePoint pt = point_at_origin_facing_z(10);
    const KernelFlags diffuse_only{Reflection::blinn, false, true, false, false};
    const glm::vec3 a = shade_one(pt, near_l, {0, 0, 5}, glm::vec3(0.0f), Reflection::blinn, diffuse_only);
    const glm::vec3 b = shade_one(pt, far_l, {0, 0, 5}, glm::vec3(0.0f), Reflection::blinn, diffuse_only);
    EXPECT_NEAR(a.r / b.r, 9.0f, 1e-4f);
}

TEST(Reflection, LightBelowSurfaceGivesNoDiffuseNoSpecular) {
    Lights lights;
    lights.point({0.3f, 0, -1}, glm::vec3(10.0f));
    OnePoint pt = point_at_origin_facing_z(1);
    for (Reflection r : {Reflection::phong, Reflection::blinn}) {
        const glm::vec3 c = shade_one(pt, lights, {0, 0, -3}, glm::vec3(0.0f), r);
        EXPECT_EQ(c, glm::vec3(0.0f));
    }
}

TEST(HardCases, LightExactlyAtShadedPointIsFinite) {
    Lights lights;
    lights.point({0, 0, 0}, glm::vec3(10.0f));  // r = 0
    OnePoint pt = point_at_origin_facing_z(32);
    for (Reflection r : {Reflection::phong, Reflection::blinn}) {
        const glm::vec3 c = shade_one(pt, lights, {0, 0, 3}, glm::vec3(0.2f), r);
        EXPECT_TRUE(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b));
    }
}

TEST(HardCases, BrightestLightAtOrNearThePointStaysFinite) {
    // (render.cpp caps larger intensities at max_light before the kernel.)
    for (float offset : {0.0f, 1e-16f, 1e-12f, 1e-6f}) {
        Lights lights;
        lights.point({offset, 0, offset}, glm::vec3(max_light));  // the largest intensity the kernel sees
        OnePoint pt = point_at_origin_facing_z(32);
        for (Reflection r : {Reflection::phong, Reflection::blinn}) {
            const glm::vec3 c = shade_one(pt, lights, {0, 0, 3}, glm::vec3(0.2f), r);
            EXPECT_TRUE(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b)) << offset;
        }
    }
}

TEST(HardCases, KernelAtItsBoundsStaysFinite) {
    // The kernel's inputs are capped before it runs (max_light,
    // max_kernel_reflectance; render.cpp applies them, tests/test_render.cpp checks
    // FLT_MAX inputs end to end). At those bounds, with a light that is zero
    // in two channels (0 * Inf would be NaN) and 300 lights whose sum
    // overflows a float, every output stays finite.
    Lights lights;
    lights.towards({0, 0, 1}, {max_light, 0, 0});
    for (int i = 0; i < 300; ++i) lights.point({0, 0, 1e-11f}, glm::vec3(max_light));
    OnePoint pt = point_at_origin_facing_z(5);
    for (float* v : {pt.kd, pt.ks, pt.ka})
        for (int c = 0; c < 3; ++c) v[c] = max_kernel_reflectance;
    for (Reflection r : {Reflection::phong, Reflection::blinn}) {
        const glm::vec3 c = shade_one(pt, lights, {0, 0, 3}, glm::vec3(max_kernel_reflectance), r);
        EXPECT_TRUE(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b));
        EXPECT_EQ(c.r, max_radiance);  // the sum is capped, not Inf
    }
}

TEST(HardCases, ZeroHalfVectorLEqualsMinusV) {
    Lights lights;
    lights.towards({0.3f, 0, 1}, glm::vec3(1.0f));
    OnePoint pt = point_at_origin_facing_z(0);  // Ns = 0 would turn any NaN into trouble
    const glm::vec3 eye = -glm::normalize(glm::vec3(0.3f, 0, 1)) * 4.0f;  // V = -L
    const glm::vec3 c = shade_one(pt, lights, eye, glm::vec3(0.0f), Reflection::blinn);
    EXPECT_TRUE(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b));
}

TEST(HardCases, ZeroNormalGivesAmbientOnly) {
    Lights lights;
    lights.point({0, 0, 2}, glm::vec3(10.0f));
    OnePoint pt = point_at_origin_facing_z(32);
    pt.n[0] = pt.n[1] = pt.n[2] = 0.0f;
    for (Reflection r : {Reflection::phong, Reflection::blinn}) {
        const glm::vec3 c = shade_one(pt, lights, {0, 0, 3}, glm::vec3(1.0f), r);
        EXPECT_NEAR(c.r, 0.1f, 1e-7f);
        EXPECT_NEAR(c.b, 0.3f, 1e-7f);
    }
}

TEST(HardCases, HugeAndZeroExponent) {
    Lights lights;
    lights.point({0, 0, 2}, glm::vec3(4.0f));
    for (float ns : {0.0f, 1e6f}) {
        OnePoint pt = point_at_origin_facing_z(ns);
        for (Reflection r : {Reflection::phong, Reflection::blinn}) {
            // Eye straight above: R.V = N.H = 1, so spec = 1 for any exponent.
            const glm::vec3 c = shade_one(pt, lights, {0, 0, 3}, glm::vec3(0.0f), r);
            EXPECT_NEAR(c.r, 1.0f * (0.5f + 0.4f), 1e-5f) << ns;
            // Off the mirror direction: 0 for the huge exponent, 1 for Ns = 0.
            const glm::vec3 d = shade_one(pt, lights, {2, 0, 1}, glm::vec3(0.0f), r);
            const float spec = ns == 0.0f ? 1.0f : 0.0f;
            EXPECT_NEAR(d.r, 0.5f + 0.4f * spec, 1e-5f) << ns;
        }
    }
}

TEST(HardCases, ReflectancesAboveOneStayFinite) {
    Lights lights;
    lights.point({0, 1, 2}, glm::vec3(50.0f));
    OnePoint pt = point_at_origin_facing_z(5);
    for (float& v : pt.kd) v = 3.0f;
    for (float& v : pt.ks) v = 2.0f;
    for (float& v : pt.ka) v = 4.0f;
    const glm::vec3 c = shade_one(pt, lights, {0, 0, 3}, glm::vec3(1.0f), Reflection::phong);
    EXPECT_GT(c.r, 1.0f);  // above 1 in linear radiance: clamped only on output
    EXPECT_TRUE(std::isfinite(c.r));
}

TEST(HardCases, BackSideViewPhongStaysFinite) {
    // N.V < 0 (viewer behind the interpolated normal): no NaN, no negative light.
    Lights lights;
    lights.point({0, 0, 2}, glm::vec3(4.0f));
    OnePoint pt = point_at_origin_facing_z(20);
    for (Reflection r : {Reflection::phong, Reflection::blinn}) {
        const glm::vec3 c = shade_one(pt, lights, {0.5f, 0, -3}, glm::vec3(0.0f), r);
        EXPECT_GE(c.r, 0.0f);
        EXPECT_TRUE(std::isfinite(c.r));
    }
}

// ---- runs of tags and colour fills (shade/tag_runs.hpp) -------------------------

TEST(TagRuns, RunEndsWhereTheTagChangesAtEveryOffset) {
    // Runs of every length from 1 to 40, so that each end falls at every
    // place of the 16-wide blocks (and after the row's end).
    for (int len = 1; len <= 40; ++len)
        for (int start = 0; start < 20; ++start) {
            std::vector<uint32_t> tags(70, 7u);
            for (int k = start; k < start + len && k < 70; ++k) tags[k] = 0xffffffffu;
            const int n = std::min(70, start + len + 3);
            EXPECT_EQ(tag_run_end(tags.data(), start, n), std::min(start + len, n)) << len << " " << start;
        }
}

TEST(TagRuns, RunReachingTheSpanEndStopsAtItsEnd) {
    // Every tag of the buffer equal, the span n shorter than the buffer:
    // the run ends at n, whatever n - start (shorter than a block of 16,
    // a whole number of blocks, or not), so no tag past n is counted.
    for (int start = 0; start < 20; ++start)
        for (int n = start + 1; n <= 70; ++n) {
            const std::vector<uint32_t> tags(90, 5u);
            EXPECT_EQ(tag_run_end(tags.data(), start, n), n) << start << " " << n;
        }
}

TEST(TagRuns, RunEndIsTheFirstOtherTagInTheLastBlock) {
    // A run that ends within the last, moved-left block: one other tag at
    // every place after the start, runs at least 16 long from the start.
    for (int start = 0; start < 5; ++start)
        for (int other = start + 1; other < 60; ++other)
            for (int n = std::max(other + 1, start + 16); n <= 64; ++n) {
                std::vector<uint32_t> tags(80, 3u);
                tags[other] = 4u;
                EXPECT_EQ(tag_run_end(tags.data(), start, n), other) << start << " " << other << " " << n;
            }
}

TEST(TagRuns, ColourFillMatchesPixelByPixelAndNeverSpills) {
    for (int w = 1; w <= 50; ++w)
        for (int x0 = 0; x0 < w; x0 += 3)
            for (int x1 = x0 + 1; x1 <= w; ++x1) {
                std::vector<uint8_t> row(3 * w + 8, 0xee);
                fill_rgb_run(row.data(), x0, x1, 0x00c0ffeeu | 0x5a000000u, x1 == w);
                for (int x = 0; x < w; ++x) {
                    const bool in = x >= x0 && x < x1;
                    // Inside: the colour. Before x0: untouched. After x1: the next
                    // pixel's first byte may hold the spill of the 4-byte store.
                    if (in) {
                        EXPECT_EQ(row[3 * x], 0xee);
                        EXPECT_EQ(row[3 * x + 1], 0xff);
                        EXPECT_EQ(row[3 * x + 2], 0xc0);
                    } else if (x < x0 || x > x1) {
                        EXPECT_EQ(row[3 * x] & row[3 * x + 1] & row[3 * x + 2], 0xee);
                    }
                }
                if (x1 == w) {
                    for (size_t k = 3 * w; k < row.size(); ++k) EXPECT_EQ(row[k], 0xee) << "spilled past the row";
                }
            }
}

namespace {

// n random points as SoA, each seen from its own eye (the traced path),
// lit by one sampled light (a position and a weight per point).
struct SampledBlock {
    std::vector<float> a[16], e[3], s[3], w, v[3];
    explicit SampledBlock(int n) {
        std::mt19937 rng(11);
        std::uniform_real_distribution<float> u(-2.0f, 2.0f), pos(0.0f, 1.0f);
        for (auto& x : a) x.resize(n);
        for (auto* x : {&e[0], &e[1], &e[2], &s[0], &s[1], &s[2], &w, &v[0], &v[1], &v[2]}) x->resize(n);
        for (int i = 0; i < n; ++i) {
            const glm::vec3 nrm = glm::normalize(glm::vec3(u(rng), u(rng), u(rng)) + glm::vec3(0, 0, 4.5f));
            for (int c = 0; c < 3; ++c) {
                a[c][i] = u(rng), a[3 + c][i] = nrm[c];
                a[6 + c][i] = pos(rng), a[9 + c][i] = pos(rng), a[12 + c][i] = pos(rng);
                e[c][i] = u(rng) * 3.0f, s[c][i] = u(rng) * 2.0f;
            }
            a[15][i] = 1.0f + 200.0f * pos(rng);
            w[i] = pos(rng);
        }
        for (int c = 0; c < 3; ++c) e[c][3] = a[c][3];  // a point seen from itself: zero view vector
    }
    ShadePoints view() const {
        ShadePoints p{a[0].data(),  a[1].data(),  a[2].data(),  a[3].data(),  a[4].data(),  a[5].data(),
                      a[6].data(),  a[7].data(),  a[8].data(),  a[9].data(),  a[10].data(), a[11].data(),
                      a[12].data(), a[13].data(), a[14].data(), a[15].data()};
        p.ex = e[0].data(), p.ey = e[1].data(), p.ez = e[2].data();
        return p;
    }
};

template <Reflection R, bool Normalized>
void expect_given_view_same_bits(int n) {
    SampledBlock b(n);
    Lights none;
    const LightArrays lights = none.arrays({0, 0, 3}, {0, 0, 0});
    LightSource src;
    src.sx = b.s[0].data(), src.sy = b.s[1].data(), src.sz = b.s[2].data(), src.weight = b.w.data();
    src.er = 3.0f, src.eg = 2.0f, src.eb = 1.0f;
    ShadePoints s = b.view();
    std::vector<float> want(3 * n, 0.25f), got(3 * n, 0.25f);
    add_light<R, LightKind::sampled, true, true, Normalized, false, true>(s, n, src, lights, &want[0], &want[n],
                                                                          &want[2 * n]);
    view_vectors<true>(s, n, lights, b.v[0].data(), b.v[1].data(), b.v[2].data());
    s.vx = b.v[0].data(), s.vy = b.v[1].data(), s.vz = b.v[2].data();
    add_light<R, LightKind::sampled, true, true, Normalized, false, true, true>(s, n, src, lights, &got[0], &got[n],
                                                                                &got[2 * n]);
    for (int i = 0; i < 3 * n; ++i)
        ASSERT_EQ(std::bit_cast<uint32_t>(got[i]), std::bit_cast<uint32_t>(want[i])) << i << " " << int(R);
}

}  // namespace

// The area-light loop makes the view vectors once per block (view_vectors)
// and the kernel reads them (ViewGiven): the same bits as the kernel making
// them per sample. Both lobes, plain and normalised, 37 points so the
// scalar tail counts too, one point seen from itself.
TEST(Kernel, GivenViewVectorsGiveTheSameBits) {
    expect_given_view_same_bits<Reflection::blinn, false>(37);
    expect_given_view_same_bits<Reflection::blinn, true>(37);
    expect_given_view_same_bits<Reflection::phong, false>(37);
    expect_given_view_same_bits<Reflection::phong, true>(37);
}
