// test_shadowed_lanes.cpp — the shadowed lights on lanes (add_shadowed_lanes,
// src/shade/shadowed_lanes.hpp) against the passes they replace in the
// traced path, one add_light<R, LightKind::weighted_*, ...> pass per light,
// bit for bit: random points and visibilities, groups of eight where a light
// is dark on all points (which the lanes skip where that is exact), and
// every few points an edge case, inside dark groups too.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "float_bits.hpp"
#include "light_fixture.hpp"
#include "shade/shadowed_lanes.hpp"

using namespace shadelab;

namespace {

constexpr float nan_f = std::numeric_limits<float>::quiet_NaN();
constexpr float inf_f = std::numeric_limits<float>::infinity();

using fixture::same_bits;

// One block of points, each light's visibility at them, and the sums
// (ambient and earlier lights) the lights are added to.
struct Block {
    enum { PX, PY, PZ, NX, NY, NZ, KDR, KDG, KDB, KSR, KSG, KSB, NS, EX, EY, EZ, SLOTS };
    std::vector<float> a[SLOTS];
    std::vector<float> vis;  // light l's at l * n
    std::vector<float> out[3];
    Block(int n, int lights) : vis(static_cast<size_t>(n) * static_cast<size_t>(lights), 1.0f) {
        for (auto& v : a) v.assign(static_cast<size_t>(n), 0.0f);
        // One float past the end: the kernel must not write it.
        for (auto& v : out) v.assign(static_cast<size_t>(n) + 1, 0.0f);
    }
    ShadePoints points() const {
        static_assert(PX == 0 && NS == 12);  // fixture::points_of's layout
        ShadePoints s = fixture::points_of(a);
        s.ex = a[EX].data(), s.ey = a[EY].data(), s.ez = a[EZ].data();
        return s;
    }
    void set3(int slot, int k, glm::vec3 v) {
        for (int c = 0; c < 3; ++c) a[slot + c][static_cast<size_t>(k)] = v[c];
    }
};

using fixture::random_unit;

// Each group of eight gets, per light, all points dark (the skip), all lit,
// or a mix; the edge cases (one per group) fall into groups of every kind:
// NaN, ∞ and huge inputs (where the skip must not be taken: add_light adds
// NaN there), Ns < 0, −0 and NaN sums, the point on the light or the eye.
Block edge_and_random_block(int n, int lights, glm::vec3 light0, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f), pos(-4.0f, 4.0f);
    Block b(n, lights);
    for (int k = 0; k < n; ++k) {
        glm::vec3 p(pos(rng), pos(rng), pos(rng)), nrm = random_unit(rng), eye(0.0f, 1.0f, 6.0f);
        glm::vec3 kd(u(rng), u(rng), u(rng)), ks(u(rng), u(rng), u(rng)), sum(u(rng), u(rng), 0.0f);
        float ns = 200.0f * u(rng) * u(rng);
        // One edge case per group of eight, so that the skip meets each alone.
        const int group = k / 8, edge = k % 8 == group % 8 ? 1 + group % 20 : 0;
        switch (edge) {
            case 1: p.x = nan_f; break;
            case 2: nrm.y = nan_f; break;
            case 3: ns = nan_f; break;
            case 4: ns = -3.0f; break;
            case 5: ns = -0.0f; break;
            case 6: ns = inf_f; break;
            case 7: kd.g = inf_f; break;
            case 8: ks.b = nan_f; break;
            case 9: p *= 1e19f; break;  // r² overflows: L is NaN
            case 10: nrm *= 1e30f; break;
            case 11: sum.r = -0.0f; break;
            case 12: sum.g = nan_f; break;
            case 13: sum.b = -2.0f; break;
            case 14: p = light0; break;  // r = 0
            case 20: sum = glm::vec3(-0.0f); break;
            case 15: p = eye; break;     // V = 0
            case 16: nrm = glm::vec3(0.0f); break;
            case 17: eye.z = nan_f; break;
            case 18: p *= 1e17f, eye *= 1e17f; break;  // large, within the bounds
            case 19: kd = ks = glm::vec3(max_kernel_reflectance), ns = 1e6f; break;
            default: break;
        }
        b.set3(Block::PX, k, p), b.set3(Block::NX, k, nrm), b.set3(Block::EX, k, eye);
        b.set3(Block::KDR, k, kd), b.set3(Block::KSR, k, ks);
        b.a[Block::NS][static_cast<size_t>(k)] = ns;
        for (int c = 0; c < 3; ++c) b.out[c][static_cast<size_t>(k)] = sum[c];
    }
    for (int l = 0; l < lights; ++l)
        for (int g = 0; g * 8 < n; ++g) {
            const int kind = static_cast<int>(rng() % 5);  // 0, 1: dark; 2: lit; 3, 4: mixed
            for (int k = g * 8; k < std::min(n, g * 8 + 8); ++k)
                b.vis[static_cast<size_t>(l * n + k)] = kind < 2 ? 0.0f : kind == 2 ? 1.0f : float(rng() % 2);
        }
    return b;
}

// The passes the lanes replace: add_light per light, in order.
template <Reflection R, bool Normalized>
void reference_passes(Block& b, int n, const LightArrays& sh) {
    for (int l = 0; l < sh.point_count + sh.directional_count; ++l) {
        LightSource src = shadowed_source(sh, l);
        src.weight = b.vis.data() + static_cast<size_t>(l) * static_cast<size_t>(n);
        if (l < sh.point_count)
            add_light<R, LightKind::weighted_point, true, true, Normalized, false, true>(
                b.points(), n, src, sh, b.out[0].data(), b.out[1].data(), b.out[2].data());
        else
            add_light<R, LightKind::weighted_directional, true, true, Normalized, false, true>(
                b.points(), n, src, sh, b.out[0].data(), b.out[1].data(), b.out[2].data());
    }
}

// The sums (and the float past each one's end) whose bits differ.
template <Reflection R, bool Normalized>
int mismatches(const fixture::Lights& set, int n, uint32_t seed) {
    const LightArrays sh = set.arrays(glm::vec3(0.0f), glm::vec3(0.0f));
    const int lights = sh.point_count + sh.directional_count;
    const glm::vec3 light0 = sh.point_count > 0 ? glm::vec3(sh.pos_x[0], sh.pos_y[0], sh.pos_z[0]) : glm::vec3(1.0f);
    Block want = edge_and_random_block(n, lights, light0, seed), got = want;
    reference_passes<R, Normalized>(want, n, sh);
    add_shadowed_lanes<R, Normalized>(got.points(), n, sh, got.vis.data(), sh, got.out[0].data(), got.out[1].data(),
                                      got.out[2].data());
    int bad = 0;
    for (int c = 0; c < 3; ++c)
        for (size_t i = 0; i < want.out[c].size(); ++i) {
            bad += !fixture::sums_agree(got.out[c][i], want.out[c][i]);
        }
    return bad;
}

// The bench rig's two lights; one; three point lights and a directional
// one; a directional one alone; lights at the bounds (E at max_light, one
// beyond the skip's position bound: never skipped).
std::vector<fixture::Lights> light_sets() {
    std::vector<fixture::Lights> sets(7);
    sets[0].point({3, 3, 3}, {14, 13, 12}), sets[0].point({-4, 1, 2}, {3, 4, 6});
    sets[1].point({0, 4, 1}, {5, 5, 5});
    sets[2] = sets[0], sets[2].point({0, 5, -2}, {1, 2, 3}), sets[2].towards({0.2f, 1.0f, 0.3f}, {0.5f, 0.4f, 0.3f});
    sets[3].towards({-0.4f, 0.8f, 0.1f}, {2, 1, 1});
    sets[4].point({0, 0, 0.5f}, glm::vec3(max_light)), sets[4].point({1e19f, 0, 0}, {1, 1, 1});
    sets[5] = sets[2], sets[5].towards({0.0f, 0.0f, 1.0f}, glm::vec3(max_light));
    // More lights than the skip's 64-bit mask holds: lights 64 and on are
    // never skipped (and the mask is never shifted by 64 or more: UBSan).
    for (int l = 0; l < 70; ++l) sets[6].point({0.1f * float(l) - 3.0f, 4.0f, 1.0f}, {0.2f, 0.3f, 0.1f});
    return sets;
}

}  // namespace

// Every block size from 1 to 40 (tails of 1-7 points after 0-4 groups of
// eight) and the traced path's larger blocks, both lobes, plain and
// normalised, every light set: the same bits as the passes.
TEST(ShadowedLanes, AreThePassesBitForBit) {
    std::vector<int> sizes;
    for (int n = 1; n <= 40; ++n) sizes.push_back(n);
    for (int n : {255, 256, 257, 1021}) sizes.push_back(n);
    int bad = 0, set = 0;
    for (const fixture::Lights& lights : light_sets()) {
        for (int n : sizes) {
            const auto seed = static_cast<uint32_t>(1000 * set + n);
            bad += mismatches<Reflection::phong, false>(lights, n, seed) +
                   mismatches<Reflection::phong, true>(lights, n, seed) +
                   mismatches<Reflection::blinn, false>(lights, n, seed) +
                   mismatches<Reflection::blinn, true>(lights, n, seed);
        }
        ++set;
    }
    EXPECT_EQ(bad, 0);
}

// A NaN input in a group where the light is dark on all eight points: the
// passes add NaN·0 = NaN there, and so must the lanes (the skip may not be
// taken); the other points of the group keep their sums.
TEST(ShadowedLanes, ADarkGroupWithANaNInputStillGetsNaN) {
    fixture::Lights set;
    set.point({3, 3, 3}, {14, 13, 12});
    const LightArrays sh = set.arrays(glm::vec3(0.0f), glm::vec3(0.0f));
    const int n = 16;
    Block b = edge_and_random_block(n, 1, glm::vec3(3.0f), 5);
    for (int k = 0; k < n; ++k) {
        b.set3(Block::PX, k, glm::vec3(0.1f * float(k), 0.0f, 0.0f)), b.set3(Block::NX, k, glm::vec3(0, 1, 0));
        b.set3(Block::EX, k, glm::vec3(0, 1, 6)), b.a[Block::NS][static_cast<size_t>(k)] = 20.0f;
        b.set3(Block::KDR, k, glm::vec3(0.5f)), b.set3(Block::KSR, k, glm::vec3(0.5f));
        for (int c = 0; c < 3; ++c) b.out[c][static_cast<size_t>(k)] = 0.25f;
        b.vis[static_cast<size_t>(k)] = 0.0f;
    }
    b.a[Block::NY][3] = nan_f;  // group 0
    add_shadowed_lanes<Reflection::blinn, false>(b.points(), n, sh, b.vis.data(), sh, b.out[0].data(),
                                                 b.out[1].data(), b.out[2].data());
    for (int k = 0; k < n; ++k)
        for (int c = 0; c < 3; ++c) {
            const float v = b.out[c][static_cast<size_t>(k)];
            if (k == 3) EXPECT_TRUE(std::isnan(v)) << c;
            else EXPECT_TRUE(same_bits(v, 0.25f)) << k << " " << c;
        }
}
