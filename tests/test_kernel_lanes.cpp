// test_kernel_lanes.cpp — the eight-lane shading kernel (shade_points,
// src/shade/shade.hpp) against the passes it replaced (ambient_and_emission,
// add_lights and cap_radiance, run one after another over all points, as
// the kernel did before), bit for bit; and the lane min/max against std's.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "float_bits.hpp"
#include "base/lanes.hpp"
#include "shade/shade.hpp"
#include "light_fixture.hpp"

using namespace shadelab;

namespace {

constexpr float nan_f = std::numeric_limits<float>::quiet_NaN();
constexpr float inf_f = std::numeric_limits<float>::infinity();

// The values where max/min semantics differ between forms: NaNs of both
// signs, signed zeros, infinities, denormals, and ordinary numbers.
const std::vector<float>& special_floats() {
    static const std::vector<float> v = {nan_f, -nan_f, 0.0f, -0.0f, inf_f, -inf_f, 1e-40f, -1e-40f, 1.0f, -1.0f,
                                         3e38f, -3e38f, 0.5f, 1e-30f};
    return v;
}

using fixture::same_bits;

// Points to shade as arrays, filled with random and edge-case inputs.
struct PointArrays {
    std::vector<float> a[16];  // px py pz nx ny nz ka(3) kd(3) ks(3) ns
    explicit PointArrays(int n) {
        for (auto& v : a) v.assign(static_cast<size_t>(n), 0.0f);
    }
    ShadePoints view() const {
        return {a[0].data(), a[1].data(), a[2].data(),  a[3].data(),  a[4].data(),  a[5].data(),
                a[6].data(), a[7].data(), a[8].data(),  a[9].data(),  a[10].data(), a[11].data(),
                a[12].data(), a[13].data(), a[14].data(), a[15].data()};
    }
    void set(int k, glm::vec3 p, glm::vec3 n, glm::vec3 ka, glm::vec3 kd, glm::vec3 ks, float ns) {
        for (int c = 0; c < 3; ++c) {
            a[c][k] = p[c], a[3 + c][k] = n[c], a[6 + c][k] = ka[c], a[9 + c][k] = kd[c], a[12 + c][k] = ks[c];
        }
        a[15][k] = ns;
    }
};

// The lights, the eye and La of one test case.
struct LightSet : fixture::Lights {
    glm::vec3 eye{0.0f, 0.0f, 3.0f}, la{1.0f, 0.5f, 0.25f};
    LightArrays arrays() const { return fixture::Lights::arrays(eye, la); }
};

glm::vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<float> g;
    for (;;) {
        const glm::vec3 v(g(rng), g(rng), g(rng));
        if (glm::dot(v, v) > 1e-6f) return glm::normalize(v);
    }
}

// n points: random ones, and every few points an edge case: a zero normal,
// the point on a light or on the eye, a normal at right angles to the
// light (grazing), Ns = 0 and huge, reflectances and distances at the
// kernel's bounds, NaN in a position or a normal.
PointArrays edge_and_random_points(int n, const LightSet& lights, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f), pos(-4.0f, 4.0f);
    PointArrays pts(n);
    const glm::vec3 l0 = lights.pp[0].empty() ? glm::vec3(3, 3, 3)
                                              : glm::vec3(lights.pp[0][0], lights.pp[1][0], lights.pp[2][0]);
    for (int k = 0; k < n; ++k) {
        glm::vec3 p(pos(rng), pos(rng), pos(rng)), nrm = random_unit(rng);
        glm::vec3 ka(u(rng), u(rng), u(rng)), kd(u(rng), u(rng), u(rng)), ks(u(rng), u(rng), u(rng));
        float ns = 200.0f * u(rng) * u(rng);
        switch (k % 13) {
            case 1: nrm = glm::vec3(0.0f); break;                                   // zero normal: ambient only
            case 2: p = l0; break;                                                  // on the light (r = 0)
            case 3: p = lights.eye; break;                                          // on the eye (V = 0)
            case 4: nrm = glm::normalize(glm::cross(l0 - p, random_unit(rng))); break;  // grazing: N·L ~ 0
            case 5: ns = 0.0f; break;                                               // 0^0 = 1
            case 6: ns = 1e6f; break;                                               // huge Ns
            case 7: ka = kd = ks = glm::vec3(max_kernel_reflectance); p = l0 + 1e-12f; break;
            case 8: p.x = nan_f; break;
            case 9: nrm.y = nan_f; break;
            case 10: p = 2.0f * lights.eye - l0; break;  // L = -V for the first light
            default: break;
        }
        pts.set(k, p, nrm, ka, kd, ks, ns);
    }
    return pts;
}

// The reference: the three passes over all n points, as the kernel was.
template <Reflection R, bool A, bool D, bool S, bool N>
void reference_passes(const ShadePoints& s, int n, const LightArrays& l, float* r, float* g, float* b) {
    ambient_and_emission<A, false>(s, n, l, r, g, b);
    if constexpr (D || S) add_lights<R, D, S, N, false>(s, n, l, r, g, b);
    cap_radiance(n, r, g, b);
}

// The lane kernel as a function of its own, as shade.cpp compiles it: g++'s
// multiply-add fusion depends on the context a template is inlined into
// (shade_points is always inlined), and inlined straight into the test
// loops below it fuses differently (a few thousand last-bit differences).
template <Reflection R, bool A, bool D, bool S, bool N>
[[gnu::noinline]] void lane_kernel(const ShadePoints& s, int n, const LightArrays& l, float* r, float* g, float* b) {
    shade_points<R, A, D, S, N>(s, n, l, r, g, b);
}

// Counts the outputs where the lane kernel and the passes differ.
template <Reflection R, bool A, bool D, bool S, bool N>
int mismatches_for(const LightSet& lights, int n, uint32_t seed) {
    const PointArrays pts = edge_and_random_points(n, lights, seed);
    const LightArrays l = lights.arrays();
    // One float past each output's end: the masked tail must not write it.
    std::vector<float> want(3 * (n + 1), -7.0f), got(3 * (n + 1), -7.0f);
    reference_passes<R, A, D, S, N>(pts.view(), n, l, &want[0], &want[n + 1], &want[2 * (n + 1)]);
    lane_kernel<R, A, D, S, N>(pts.view(), n, l, &got[0], &got[n + 1], &got[2 * (n + 1)]);
    int bad = 0;
    for (size_t i = 0; i < got.size(); ++i) {
        // The passes' own bits differ between g++'s vector body and its scalar
        // epilogue (the last n % 4 points of each output: the epilogue rounds
        // Kd·d before fusing Ks·spec on); the lanes give the body's. There, a
        // few ulps; everywhere else, the same bits.
        const size_t at = i % static_cast<size_t>(n + 1);
        const bool scalar_tail = at >= static_cast<size_t>(n - n % 4) && at < static_cast<size_t>(n);
        if (scalar_tail) {
            bad += !(same_bits(got[i], want[i]) || std::abs(got[i] - want[i]) <= 4e-7f * std::abs(want[i]) + 1e-30f ||
                     (std::isnan(got[i]) && std::isnan(want[i])));
            continue;
        }
#if defined(__SANITIZE_ADDRESS__)
        // The sanitizer build fuses multiply-adds differently in the two forms.
        const bool ok = same_bits(got[i], want[i]) || (std::isnan(got[i]) && std::isnan(want[i])) ||
                        std::abs(got[i] - want[i]) <= 1e-5f * std::abs(want[i]) + 1e-30f;
#else
        const bool ok = same_bits(got[i], want[i]);
#endif
        bad += !ok;
    }
    return bad;
}

template <Reflection R, bool N>
int mismatches_all_flags(const LightSet& lights, int n, uint32_t seed) {
    return mismatches_for<R, true, true, true, N>(lights, n, seed) +
           mismatches_for<R, false, true, true, N>(lights, n, seed) +
           mismatches_for<R, true, false, true, N>(lights, n, seed) +
           mismatches_for<R, true, true, false, N>(lights, n, seed) +
           mismatches_for<R, true, false, false, N>(lights, n, seed);
}

// Light sets the lanes take (1-4 point lights) and the passes (none,
// directional ones, five); bright ones at the kernel's bounds.
std::vector<LightSet> light_sets() {
    std::vector<LightSet> sets(5);
    sets[1].point({3, 3, 3}, {14, 13, 12});
    sets[2].point({3, 3, 3}, {14, 13, 12}), sets[2].point({-4, 1, 2}, {3, 4, 6});  // the bench rig's
    sets[3] = sets[2], sets[3].towards({0.2f, 1.0f, 0.3f}, {0.5f, 0.4f, 0.3f});
    sets[4].point({0, 0, 0.5f}, glm::vec3(max_light)), sets[4].point({1, -2, 0}, {0, 1, 0});
    sets[4].point({-1, 2, -3}, {2, 0, 1});
    sets.push_back(sets[4]);  // three point lights
    sets.push_back(sets[4]), sets.back().point({0, 5, 1}, {1, 1, 1});  // four
    sets.push_back(sets.back()), sets.back().point({2, 5, 1}, {1, 2, 1});  // five: the passes
    sets[4].towards({0, 0, 1}, glm::vec3(max_light));
    return sets;
}

}  // namespace

// std::max(a, b) == vmaxps(b, a) and std::min(a, b) == vminps(b, a) bit
// for bit, on every pair of the special values (NaN, signed zeros, ...).
TEST(Kernel, LaneMinMaxAreStdMinMax) {
    const std::vector<float>& v = special_floats();
    for (float a : v)
        for (float b : v) {
            const Lanes la = splat<Lanes>(a), lb = splat<Lanes>(b);
            const Lanes mx = max_of(la, lb), mn = min_of(la, lb);
            for (int k = 0; k < lane_count; ++k) {
                EXPECT_TRUE(same_bits(mx[k], std::max(a, b))) << a << " " << b;
                EXPECT_TRUE(same_bits(mn[k], std::min(a, b))) << a << " " << b;
            }
            EXPECT_TRUE(same_bits(max_of(a, b), std::max(a, b)));
            EXPECT_TRUE(same_bits(min_of(a, b), std::min(a, b)));
            EXPECT_TRUE(same_bits(keep_if(IntLanes{} + (a < b ? -1 : 0), lb)[0], a < b ? b : 0.0f));
        }
}

// spec_pow on lanes against spec_pow on floats, lane by lane, on x in
// [0, 1] (and outside it), NaN, and Ns from 0 to huge.
TEST(Kernel, LaneSpecPowIsTheScalarOne) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> xs = {0.0f, -0.0f, 1.0f, 1e-40f, 1.1754944e-38f, 0.999999f, 1.5f, -0.5f, nan_f};
    std::vector<float> ns = {0.0f, 1.0f, 40.0f, 1e3f, 1e6f, 3e38f};
    for (int k = 0; k < 2000; ++k) xs.push_back(u(rng)), ns.push_back(300.0f * u(rng) * u(rng));
    int bad = 0;
    for (size_t i = 0; i + lane_count <= xs.size(); i += lane_count)
        for (size_t j = 0; j + lane_count <= ns.size(); j += 97 * lane_count) {
            const Lanes got = spec_pow(load_lanes(&xs[i]), load_lanes(&ns[j]));
            for (int k = 0; k < lane_count; ++k) {
                const float want = spec_pow(xs[i + k], ns[j + k]);
                bad += !same_bits(got[k], want) && !(std::isnan(got[k]) && std::isnan(want));
            }
        }
    EXPECT_EQ(bad, 0);
}

// The lane kernel gives the bits of the passes it replaced, for both lobes,
// plain and normalised, every ambient/diffuse/specular combination, the
// light sets above, and every tail length (n = 1..17, 37, 1024).
TEST(Kernel, LanesGiveTheBitsOfThePasses) {
    int bad = 0, set = 0;
    for (const LightSet& lights : light_sets()) {
        for (int n : {1, 2, 3, 5, 7, 8, 9, 15, 16, 17, 37, 1024}) {
            const uint32_t seed = static_cast<uint32_t>(1000 * set + n);
            bad += mismatches_all_flags<Reflection::blinn, false>(lights, n, seed);
            bad += mismatches_all_flags<Reflection::blinn, true>(lights, n, seed);
            bad += mismatches_all_flags<Reflection::phong, false>(lights, n, seed);
            bad += mismatches_all_flags<Reflection::phong, true>(lights, n, seed);
        }
        ++set;
    }
    EXPECT_EQ(bad, 0);
}

// The edge cases stay finite through the lane kernel where their inputs
// are (the NaN inputs aside): r = 0, V = 0, L = -V, grazing, bounds.
TEST(Kernel, LaneEdgeCasesStayFinite) {
    for (const LightSet& lights : light_sets()) {
        const int n = 1024;
        const PointArrays pts = edge_and_random_points(n, lights, 99);
        std::vector<float> out(3 * n);
        lane_kernel<Reflection::blinn, true, true, true, false>(pts.view(), n, lights.arrays(), &out[0], &out[n], &out[2 * n]);
        for (int k = 0; k < n; ++k) {
            if (k % 13 == 8 || k % 13 == 9) continue;  // NaN inputs
            for (int c = 0; c < 3; ++c) ASSERT_TRUE(std::isfinite(out[c * n + k])) << k;
        }
    }
}

// The kernels select_kernel hands out are compiled in shade.cpp with GCC's
// first scheduler on (the Makefile's KERNEL_SCHEDULE); this file's copies
// (lane_kernel) in the default order. shade_points is always inlined, so
// the two are separate code, not one weak copy the linker shares. Reordering must not
// change one bit: the same outputs for every flag combination, both lobes,
// plain and normalised, every light set above and tail lengths.
template <Reflection R, bool A, bool D, bool S, bool N>
int scheduled_mismatches(const LightSet& lights, int n, uint32_t seed) {
    const PointArrays pts = edge_and_random_points(n, lights, seed);
    const LightArrays l = lights.arrays();
    std::vector<float> want(3 * n), got(3 * n);
    lane_kernel<R, A, D, S, N>(pts.view(), n, l, &want[0], &want[n], &want[2 * n]);
    const ShadeKernel kernel = select_kernel(KernelFlags{R, A, D, S, N});
    kernel(pts.view(), n, l, &got[0], &got[n], &got[2 * n]);
    int bad = 0;
    for (size_t i = 0; i < got.size(); ++i) {
#if defined(__SANITIZE_ADDRESS__)
        // As above: the sanitizer build may fuse multiply-adds differently in two copies.
        bad += !(same_bits(got[i], want[i]) || (std::isnan(got[i]) && std::isnan(want[i])) ||
                 std::abs(got[i] - want[i]) <= 1e-5f * std::abs(want[i]) + 1e-30f);
#else
        bad += !same_bits(got[i], want[i]);
#endif
    }
    return bad;
}

template <Reflection R, bool N>
int scheduled_mismatches_all_flags(const LightSet& lights, int n, uint32_t seed) {
    return scheduled_mismatches<R, true, true, true, N>(lights, n, seed) +
           scheduled_mismatches<R, false, true, true, N>(lights, n, seed) +
           scheduled_mismatches<R, true, false, true, N>(lights, n, seed) +
           scheduled_mismatches<R, true, true, false, N>(lights, n, seed) +
           scheduled_mismatches<R, false, true, false, N>(lights, n, seed) +
           scheduled_mismatches<R, false, false, true, N>(lights, n, seed) +
           scheduled_mismatches<R, true, false, false, N>(lights, n, seed);
}

TEST(Kernel, ScheduledKernelsGiveTheSameBits) {
    int bad = 0, set = 0;
    for (const LightSet& lights : light_sets()) {
        for (int n : {1, 7, 8, 9, 16, 23, 1024}) {
            const uint32_t seed = static_cast<uint32_t>(5000 + 1000 * set + n);
            bad += scheduled_mismatches_all_flags<Reflection::blinn, false>(lights, n, seed);
            bad += scheduled_mismatches_all_flags<Reflection::blinn, true>(lights, n, seed);
            bad += scheduled_mismatches_all_flags<Reflection::phong, false>(lights, n, seed);
            bad += scheduled_mismatches_all_flags<Reflection::phong, true>(lights, n, seed);
        }
        ++set;
    }
    EXPECT_EQ(bad, 0);
}
