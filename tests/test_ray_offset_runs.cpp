// test_ray_offset_runs.cpp — offset_ray_origins (ray_offset.cpp), which
// reuses the unit normal of a group of 4 points whose geometric normals all
// have the bits of the last one made unit, against the scalar
// ray_offset::offset point by point, bit for bit: runs of one normal of many
// lengths, alternating normals, NaN (several payloads), infinite, zero and
// subnormal normals, normals that differ only in the sign of a zero (the
// reuse must compare bits, not values: on a point with a -0 coordinate the
// offset keeps the normal's zero sign), all-distinct normals, and every
// block length and start, so every n % 4 tail and every group alignment.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "trace/bvh.hpp"
#include "trace/ray_offset.hpp"

namespace shadelab {
namespace {

using Bits = std::array<uint32_t, 3>;

Bits bits(glm::vec3 v) { return {std::bit_cast<uint32_t>(v.x), std::bit_cast<uint32_t>(v.y), std::bit_cast<uint32_t>(v.z)}; }

float from_bits(uint32_t b) { return std::bit_cast<float>(b); }

struct Block {
    std::vector<glm::vec3> p, g;
    void add(glm::vec3 point, glm::vec3 normal) { p.push_back(point), g.push_back(normal); }
};

// offset_ray_origins on points [start, start + n) of b, as arrays, against
// ray_offset::offset of each point. Returns the first differing point, or -1.
int first_mismatch(const Block& b, int start, int n) {
    std::vector<float> in[6], out[3];
    for (auto& v : in) v.resize(static_cast<size_t>(n));
    for (auto& v : out) v.assign(static_cast<size_t>(n), 0.0f);
    for (int k = 0; k < n; ++k)
        for (int a = 0; a < 3; ++a) in[a][k] = b.p[start + k][a], in[3 + a][k] = b.g[start + k][a];
    offset_ray_origins(n, in[0].data(), in[1].data(), in[2].data(), in[3].data(), in[4].data(), in[5].data(),
                       out[0].data(), out[1].data(), out[2].data());
    for (int k = 0; k < n; ++k) {
        const glm::vec3 want = ray_offset::offset(b.p[start + k], b.g[start + k]);
        if (bits({out[0][k], out[1][k], out[2][k]}) != bits(want)) return start + k;
    }
    return -1;
}

// Every start 0..4 and every length from there up to 41 points, then the
// whole block: every tail length and every alignment of the runs to the
// groups of 4.
void expect_scalar_bits(const Block& b, const std::string& what) {
    const int size = static_cast<int>(b.p.size());
    for (int start = 0; start <= 4 && start < size; ++start)
        for (int n = 0; start + n <= size && n <= 41; ++n)
            ASSERT_EQ(first_mismatch(b, start, n), -1) << what << ": start " << start << ", n " << n;
    ASSERT_EQ(first_mismatch(b, 0, size), -1) << what << ": the whole block of " << size;
}

const float nan_q = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();

// Normals of every kind: plain, axis-aligned, signed zeros, subnormal, huge,
// infinite and NaN (two payloads and both signs).
std::vector<glm::vec3> odd_normals() {
    const float nz = -0.0f, nan_b = from_bits(0x7fc01234u), nan_neg = from_bits(0xffc00000u);
    return {{0, 0, 1},      {nz, 0, 1},      {0, nz, 1},        {nz, nz, 1},        {0, 0, -1},    {0, 0, 0},
            {nz, nz, nz},   {nz, 0, 0},      {1e-40f, 0, 0},    {-1e-40f, nz, 0},   {FLT_MAX, FLT_MAX, FLT_MAX},
            {nan_q, 0, 1},  {nan_b, 0, 1},   {nan_neg, 0, 1},   {0, inf, 0},        {0, -inf, 0},
            {1, 1, 1},      {-1, 1, -1},     {0.6f, 0.8f, 0},   {0.6f, -0.8f, nz},  {3e-5f, 1, 2e-3f}};
}

// Points near 0 (the absolute offset's band, with -0 coordinates where the
// normal's zero sign shows), at the band's edge, huge, infinite and NaN,
// and random ones of every scale.
std::vector<glm::vec3> odd_points() {
    const float nz = -0.0f;
    return {{nz, nz, nz},     {0, 0, 0},        {nz, 0.5f, nz},  {1e-3f, -1e-3f, 0.03125f}, {-0.03125f, 2, 7},
            {FLT_MAX, -FLT_MAX, 1}, {nan_q, 0, 0}, {0, inf, 0},  {1e-40f, nz, -3}};
}

glm::vec3 random_vec(std::mt19937& rng) {
    std::uniform_real_distribution<float> u(-1.0f, 1.0f), e(-30.0f, 30.0f);
    return glm::vec3(u(rng), u(rng), u(rng)) * std::pow(10.0f, e(rng));
}

// A point from the odd ones (one in three) or a random one.
glm::vec3 some_point(std::mt19937& rng, const std::vector<glm::vec3>& odd) {
    if (rng() % 3 == 0) return odd[rng() % odd.size()];
    return random_vec(rng);
}

TEST(BvhOffsetRuns, RunsOfOneNormalGiveTheScalarBits) {
    std::mt19937 rng(12);
    const std::vector<glm::vec3> normals = odd_normals(), points = odd_points();
    const int lengths[] = {1, 2, 3, 4, 5, 7, 8, 9, 12, 16, 33};
    Block b;
    for (int r = 0; r < 120; ++r) {
        const glm::vec3 g = r % 2 == 0 ? normals[rng() % normals.size()] : random_vec(rng);
        const int length = lengths[rng() % std::size(lengths)];
        for (int k = 0; k < length; ++k) b.add(some_point(rng, points), g);
    }
    expect_scalar_bits(b, "runs");
}

TEST(BvhOffsetRuns, AlternatingNormalsGiveTheScalarBits) {
    std::mt19937 rng(7);
    const std::vector<glm::vec3> normals = odd_normals(), points = odd_points();
    Block every_other, pairs, against;
    for (int k = 0; k < 200; ++k) {
        const glm::vec3 a = normals[(k / 50) % normals.size()], c = normals[(k / 50 + 5) % normals.size()];
        every_other.add(some_point(rng, points), k % 2 == 0 ? a : c);
        pairs.add(some_point(rng, points), (k / 2) % 2 == 0 ? a : c);
        against.add(some_point(rng, points), k % 3 == 0 ? -a : a);  // g and -g, as glass offsets both sides
    }
    expect_scalar_bits(every_other, "A B A B");
    expect_scalar_bits(pairs, "A A B B");
    expect_scalar_bits(against, "g -g");
}

// Normals that are equal as values but not as bits, each filling whole
// groups of 4 (so the reuse decides on exactly that comparison), on points
// with -0 coordinates: offset keeps the zero's sign of p + (1/65536)·n, so a
// reuse by value would give +0 where the scalar form gives -0.
TEST(BvhOffsetRuns, SignedZerosAreDifferentNormals) {
    const float nz = -0.0f;
    const glm::vec3 zero_pairs[][2] = {{{0, 0, 1}, {nz, 0, 1}}, {{0, 0, 1}, {0, nz, 1}}, {{nz, nz, 1}, {0, 0, 1}},
                                       {{1, 0, 0}, {1, nz, nz}}, {{0, 0, 0}, {nz, nz, nz}}, {{nz, 0, 0}, {0, 0, 0}}};
    const glm::vec3 points[] = {{nz, nz, nz}, {nz, nz, 0.5f}, {0.5f, nz, nz}, {nz, 0.25f, nz}};
    for (const auto& pair : zero_pairs) {
        Block b;
        for (int group = 0; group < 6; ++group)
            for (int k = 0; k < 4; ++k) b.add(points[(group + k) % 4], pair[group % 2]);
        expect_scalar_bits(b, "signed zeros");
    }
    // The reuse compares bits: -0 with +0 as its normal really differs.
    ASSERT_NE(bits(ray_offset::offset({nz, nz, nz}, {0, 0, 1})), bits(ray_offset::offset({nz, nz, nz}, {nz, 0, 1})));
}

// The block starts with the reuse's first entry, g = +0 (made unit as the
// failing lane's +Z, with no offset), and with normals near it.
TEST(BvhOffsetRuns, BlocksStartingWithZeroOrNaNNormalsGiveTheScalarBits) {
    const float nz = -0.0f;
    const glm::vec3 starts[] = {{0, 0, 0}, {nz, 0, 0}, {0, 0, 1}, {nan_q, nan_q, nan_q}, {0, 0, inf}, {1e-45f, 0, 0}};
    const glm::vec3 points[] = {{1, 2, 3}, {nz, nz, nz}, {0.01f, -5, 1e6f}, {nan_q, 1, 1}};
    for (const glm::vec3& g : starts) {
        Block b;
        for (int k = 0; k < 11; ++k) b.add(points[k % 4], k < 9 ? g : glm::vec3(0, 1, 0));
        expect_scalar_bits(b, "start");
    }
}

TEST(BvhOffsetRuns, AllDistinctNormalsGiveTheScalarBits) {
    std::mt19937 rng(3);
    const std::vector<glm::vec3> points = odd_points();
    Block b;
    for (int k = 0; k < 401; ++k) b.add(some_point(rng, points), random_vec(rng));
    expect_scalar_bits(b, "all distinct");
}

}  // namespace
}  // namespace shadelab
