// test_sampled_lanes.cpp — the area-light sample kernel on lanes
// (add_sample_lanes, src/shade/sampled_light.hpp) against the loop it
// replaces in the traced path, add_light<R, LightKind::sampled, ...,
// ViewGiven>, bit for bit: random points and samples, and every few points
// an edge case, on block sizes with and without a tail.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include "float_bits.hpp"
#include "light_fixture.hpp"
#include "shade/sampled_light.hpp"

using namespace shadelab;

namespace {

constexpr float nan_f = std::numeric_limits<float>::quiet_NaN();

using fixture::same_bits;

// One block of points with their view vectors, one sample per point, and
// the sums the sample is added to.
struct Block {
    enum { PX, PY, PZ, NX, NY, NZ, KDR, KDG, KDB, KSR, KSG, KSB, NS, VX, VY, VZ, EX, EY, EZ, SX, SY, SZ, W, SLOTS };
    std::vector<float> a[SLOTS];
    std::vector<float> out[3];
    explicit Block(int n) {
        for (auto& v : a) v.assign(static_cast<size_t>(n), 0.0f);
        // One float past the end: the kernel must not write it.
        for (auto& v : out) v.assign(static_cast<size_t>(n) + 1, 0.0f);
    }
    ShadePoints points() const {
        static_assert(PX == 0 && NS == 12);  // fixture::points_of's layout
        ShadePoints s = fixture::points_of(a);
        s.vx = a[VX].data(), s.vy = a[VY].data(), s.vz = a[VZ].data();
        // The traced path's per-point eyes (add_light<..., PointEye> reads
        // them even where the view vectors are given): all at the origin.
        s.ex = a[EX].data(), s.ey = a[EY].data(), s.ez = a[EZ].data();
        return s;
    }
    LightSource sample() const {
        LightSource src;
        src.sx = a[SX].data(), src.sy = a[SY].data(), src.sz = a[SZ].data(), src.weight = a[W].data();
        src.er = 3.5f, src.eg = 2.0f, src.eb = 0.75f;
        return src;
    }
    void set3(int slot, int k, glm::vec3 v) {
        for (int c = 0; c < 3; ++c) a[slot + c][static_cast<size_t>(k)] = v[c];
    }
};

// The sums of `got` that are not those of `want`, bit for bit (the
// sanitizer build fuses multiply-adds differently in the two forms: there,
// within 1e-5 relative).
int output_mismatches(const Block& got, const Block& want) {
    int bad = 0;
    for (int c = 0; c < 3; ++c)
        for (size_t i = 0; i < want.out[c].size(); ++i) {
            bad += !fixture::sums_agree(got.out[c][i], want.out[c][i]);
        }
    return bad;
}

using fixture::random_unit;

// Points on and around a floor under a rect light, as the traced path sees
// them, and every few points an edge case: the sample on the point (r = 0)
// or 1e-20 from it, a zero normal, a zero view vector, L = -V (zero half
// vector), grazing light, weight 0 and 2π, Ns 0 and huge, reflectances at
// the kernel's bound, huge coordinates, NaN in a position or a normal.
Block edge_and_random_block(int n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f), pos(-4.0f, 4.0f);
    Block b(n);
    for (int k = 0; k < n; ++k) {
        glm::vec3 p(pos(rng), pos(rng), pos(rng)), nrm = random_unit(rng), v = random_unit(rng);
        glm::vec3 y(pos(rng), 4.0f + u(rng), pos(rng)), kd(u(rng), u(rng), u(rng)), ks(u(rng), u(rng), u(rng));
        float ns = 200.0f * u(rng) * u(rng), w = (k % 2 ? 6.2831855f : 0.05f) * u(rng);
        switch (k % 17) {
            case 1: y = p; break;
            case 2: y = p + glm::vec3(1e-20f, 0.0f, 0.0f); break;
            case 3: nrm = glm::vec3(0.0f); break;
            case 4: v = glm::vec3(0.0f); break;
            case 5: v = -glm::normalize(y - p); break;
            case 6: nrm = glm::normalize(glm::cross(y - p, random_unit(rng))); break;
            case 7: w = 0.0f; break;
            case 8: w = 6.2831855f, ns = 0.0f; break;
            case 9: ns = 1e6f; break;
            case 10: kd = ks = glm::vec3(max_kernel_reflectance); break;
            case 11: p *= 1e18f; break;
            case 12: p.y = nan_f; break;
            case 13: nrm.x = nan_f; break;
            case 14: v = nrm; y = p + 2.0f * nrm; break;  // head-on: N·L = N·H = 1
            default: break;
        }
        b.set3(Block::PX, k, p), b.set3(Block::NX, k, nrm), b.set3(Block::VX, k, v), b.set3(Block::SX, k, y);
        b.set3(Block::KDR, k, kd), b.set3(Block::KSR, k, ks);
        b.a[Block::NS][static_cast<size_t>(k)] = ns, b.a[Block::W][static_cast<size_t>(k)] = w;
        for (int c = 0; c < 3; ++c) b.out[c][static_cast<size_t>(k)] = (k % 3 ? 0.5f : 1e-3f) * u(rng);  // earlier samples' sums
    }
    return b;
}

// Outputs (sums, and the float past each one's end) where the lanes and
// add_light differ, after two samples added one after the other.
template <Reflection R, bool Normalized>
int mismatches(int n, uint32_t seed) {
    Block want = edge_and_random_block(n, seed), got = want;
    const LightArrays lights{};
    for (int pass = 0; pass < 2; ++pass) {
        add_light<R, LightKind::sampled, true, true, Normalized, false, true, true>(
            want.points(), n, want.sample(), lights, want.out[0].data(), want.out[1].data(), want.out[2].data());
        add_sample_lanes<R, Normalized>(got.points(), n, got.sample(), lights, got.out[0].data(), got.out[1].data(),
                                        got.out[2].data());
    }
    return output_mismatches(got, want);
}

}  // namespace

// Every block size from 1 to 40 (tails of 1-7 points after 0-4 groups of
// eight) and the traced path's larger blocks, both lobes, plain and
// normalised: the same bits as add_light.
TEST(SampledLanes, AreAddLightBitForBit) {
    std::vector<int> sizes;
    for (int n = 1; n <= 40; ++n) sizes.push_back(n);
    for (int n : {255, 256, 257, 1021}) sizes.push_back(n);
    int bad = 0;
    for (int n : sizes) {
        const auto seed = static_cast<uint32_t>(n);
        bad += mismatches<Reflection::phong, false>(n, seed) + mismatches<Reflection::phong, true>(n, seed) +
               mismatches<Reflection::blinn, false>(n, seed) + mismatches<Reflection::blinn, true>(n, seed);
    }
    EXPECT_EQ(bad, 0);
}

// The edge cases give finite sums, never NaN, except where an input itself
// is NaN (a NaN position or normal): the lanes add no NaN of their own.
TEST(SampledLanes, EdgeCasesStayFinite) {
    const int n = 17 * 8;
    Block b = edge_and_random_block(n, 99);
    add_sample_lanes<Reflection::blinn, false>(b.points(), n, b.sample(), LightArrays{}, b.out[0].data(),
                                                 b.out[1].data(), b.out[2].data());
    for (int k = 0; k < n; ++k) {
        if (k % 17 == 12 || k % 17 == 13) continue;  // NaN in, NaN out is add_light's answer too
        for (int c = 0; c < 3; ++c) EXPECT_TRUE(std::isfinite(b.out[c][static_cast<size_t>(k)])) << k << " " << c;
    }
}

namespace {

// The fused kernel (weights made on lanes, add_weighed_sample_lanes) against
// the path it replaces: sample_light_span with its weights, then add_light,
// for every sample of `light` (`area` prepared, unless given) at the
// block's points. Returns the outputs whose bits differ.
template <Reflection R, bool Normalized>
int fused_mismatches(const AreaLight& area, int n, int samples, uint32_t seed,
                     const std::optional<PreparedLight>& prepared = std::nullopt) {
    Block want = edge_and_random_block(n, seed);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const PreparedLight light = prepared ? *prepared : prepare_light(area);
    for (int k = 0; k < n; ++k) {  // receivers in the light's plane, on it, far away, and around it
        glm::vec3 p(2.0f * u(rng), 2.0f * u(rng), 2.0f * u(rng));
        if (k % 11 == 1) p.z = area.corner.z;
        if (k % 11 == 2) p = area.corner + 0.5f * area.edge1;
        if (k % 11 == 3) p *= 1e13f;
        if (k % 11 == 4) p.x = nan_f;
        want.set3(Block::PX, k, p);
    }
    Block got = want;
    std::vector<uint32_t> sequences(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) sequences[static_cast<size_t>(k)] = span_sequence(seed * 7919u + static_cast<uint32_t>(k));
    const StrataLayout strata = strata_layout(samples);
    const LightArrays lights{};
    for (int smp = 0; smp < samples; ++smp) {
        for (Block* b : {&want, &got}) {
            float* w = b == &want ? b->a[Block::W].data() : nullptr;
            sample_light_span(light, strata, smp, n, sequences.data(), b->a[Block::PX].data(), b->a[Block::PY].data(),
                              b->a[Block::PZ].data(), b->a[Block::SX].data(), b->a[Block::SY].data(),
                              b->a[Block::SZ].data(), w);
        }
        add_light<R, LightKind::sampled, true, true, Normalized, false, true, true>(
            want.points(), n, want.sample(), lights, want.out[0].data(), want.out[1].data(), want.out[2].data());
        std::vector<float> scratch(static_cast<size_t>(n), -1.0f);
        add_weighed_sample_lanes<R, Normalized>(got.points(), n, got.sample(), light, samples, scratch.data(), lights,
                                                got.out[0].data(), got.out[1].data(), got.out[2].data());
    }
    return output_mismatches(got, want);
}

}  // namespace

// One- and two-sided rect lights and a triangle light, 16 and 7 samples, on
// block sizes with and without a tail, with and without a pair or a lone
// group of 8 after the kernel's threes of groups (16, 24, 27, 31, 35, 40,
// 64): the fused weights and sums are the span loop's and add_light's, bit
// for bit.
TEST(SampledLanes, FusedWeightsAreTheSpanLoopsBitForBit) {
    AreaLight rect;
    rect.corner = {-0.5f, -0.5f, 1.5f}, rect.edge1 = {1.0f, 0.0f, 0.0f}, rect.edge2 = {0.0f, 1.0f, 0.0f};
    AreaLight down = rect;  // facing -z, towards most receivers
    down.edge1 = {0.0f, 1.0f, 0.0f}, down.edge2 = {1.0f, 0.0f, 0.0f};
    AreaLight both = rect;
    both.two_sided = true;
    AreaLight tri = down;
    tri.shape = AreaShape::triangle;
    int bad = 0;
    for (const AreaLight& light : {rect, down, both, tri})
        for (int n : {1, 7, 8, 13, 16, 24, 27, 31, 35, 40, 64, 259})
            for (int samples : {16, 7}) {
                const auto seed = static_cast<uint32_t>(n * 31 + samples);
                bad += fused_mismatches<Reflection::blinn, false>(light, n, samples, seed) +
                       fused_mismatches<Reflection::phong, false>(light, n, samples, seed) +
                       fused_mismatches<Reflection::blinn, true>(light, n, samples, seed) +
                       fused_mismatches<Reflection::phong, true>(light, n, samples, seed);
            }
    EXPECT_EQ(bad, 0);
}

// A light whose pdf fails weight_sizes_ok (0, above FLT_MAX, NaN) weighs +0
// at every point in the span loop; the fused kernel's weights are +0 there
// too (sample_weight_of's sizes mask): the same bits.
TEST(SampledLanes, FusedWeightsOfBadSizesAreTheSpanLoops) {
    AreaLight down;
    down.corner = {-0.5f, -0.5f, 1.5f}, down.edge1 = {0.0f, 1.0f, 0.0f}, down.edge2 = {1.0f, 0.0f, 0.0f};
    int bad = 0;
    for (float pdf : {0.0f, std::numeric_limits<float>::infinity(), nan_f}) {
        PreparedLight light = prepare_light(down);
        light.pdf_area = pdf;
        for (int n : {7, 27, 64}) {
            const auto seed = static_cast<uint32_t>(n * 37);
            bad += fused_mismatches<Reflection::blinn, false>(down, n, 16, seed, light) +
                   fused_mismatches<Reflection::phong, true>(down, n, 16, seed, light);
        }
    }
    EXPECT_EQ(bad, 0);
}

// The fused kernel's weights on lanes are sample_weight's float ones, lane by
// lane, on the edge cases of the formula: r = 0, r² overflowing, receivers
// behind and in the plane, NaN, both sidednesses, and bad sizes.
TEST(SampledLanes, LaneWeightIsTheFloatWeight) {
    const std::vector<float> coords = {0.0f, -0.0f, 1e-20f, -1e-20f, 0.5f, -0.5f, 3.0f, 1e13f, -1e13f, 3e38f, nan_f};
    std::vector<glm::vec3> ds;
    for (float x : coords)
        for (float y : coords)
            for (float z : coords) ds.push_back({x, y, z});
    const glm::vec3 normal = glm::normalize(glm::vec3(0.2f, -0.3f, 1.0f));
    int bad = 0;
    for (float pdf : {0.25f, 0.0f, 1e-38f, 3e38f})
        for (int count : {16, 1, 0}) {
            const bool ok = lane::weight_sizes_ok(pdf, count);
            for (size_t i = 0; i + lane_count <= ds.size(); i += lane_count) {
                Lanes dx, dy, dz;
                for (int k = 0; k < lane_count; ++k) dx[k] = ds[i + k].x, dy[k] = ds[i + k].y, dz[k] = ds[i + k].z;
                const auto s = [](float v) { return splat<Lanes>(v); };
                const Lanes one = lane::sample_weight_of<false>(dx, dy, dz, s(normal.x), s(normal.y), s(normal.z),
                                                                s(pdf), s(float(count)), ok);
                const Lanes two = lane::sample_weight_of<true>(dx, dy, dz, s(normal.x), s(normal.y), s(normal.z),
                                                               s(pdf), s(float(count)), ok);
                for (int k = 0; k < lane_count; ++k) {
                    const glm::vec3 p = ds[i + k];  // y = 0: d = p
                    bad += !same_bits(one[k], lane::sample_weight<false, float>(pdf, count, normal, glm::vec3(0), p));
                    bad += !same_bits(two[k], lane::sample_weight<true, float>(pdf, count, normal, glm::vec3(0), p));
                    bad += !(one[k] >= 0.0f && one[k] <= 6.2831855f);  // never NaN, never past 2π
                }
            }
        }
    EXPECT_EQ(bad, 0);
}
