// test_bvh_area.cpp — occluded_to_samples (bvh_area.cpp, on bvh_lanes.hpp),
// the batched occlusion of soft-shadow rays that each end at a point of
// their own, against the single occluded query ray for ray, bit for bit:
// floor points to jittered samples on a small light (the soft-shadow case,
// the last blocker blocking all, some or none of a packet), random origins
// and ends (packets whose rays pick different axes or direction signs), rays
// through mesh vertices and edges, bad lanes at every position, both
// sources (in place with a selection, gathered with slots).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "trace/bvh.hpp"
#include "trace/bvh_area.hpp"
#include "trace/bvh_simd.hpp"
#include "shadelab/geometry.hpp"

namespace shadelab {
namespace {

constexpr float shadow_tmax = 1.0f - 1e-4f;  // direct_light.cpp's shadow_ray_end

// A floor quad at y = -1 (triangles 0 and 1) under a UV sphere of radius 1.
struct Scene {
    std::vector<glm::vec3> positions;
    std::vector<glm::uvec3> triangles;
    Bvh bvh;
};

Scene make_scene() {
    Scene s;
    s.positions = {{-4, -1, -4}, {4, -1, -4}, {4, -1, 4}, {-4, -1, 4}};
    s.triangles = {{0, 2, 1}, {0, 3, 2}};
    const Mesh sphere = make_uv_sphere(32, 16);
    const auto base = static_cast<uint32_t>(s.positions.size());
    s.positions.insert(s.positions.end(), sphere.positions.begin(), sphere.positions.end());
    for (const glm::uvec3& t : sphere.triangles) s.triangles.push_back(t + base);
    s.bvh = build_bvh(s.positions, s.triangles);
    return s;
}

// Ray k from origin k to end k, as arrays (the shade stage's block arrays).
struct Rays {
    std::vector<float> ox, oy, oz, ex, ey, ez;
    std::vector<uint32_t> ignore;
    void add(glm::vec3 o, glm::vec3 e, uint32_t ign) {
        ox.push_back(o.x), oy.push_back(o.y), oz.push_back(o.z);
        ex.push_back(e.x), ey.push_back(e.y), ez.push_back(e.z);
        ignore.push_back(ign);
    }
    size_t size() const { return ox.size(); }
    // Ray i exactly as direct_light.cpp builds a sample's shadow ray.
    Ray ray(size_t i, size_t end, float tmax) const {
        Ray r;
        r.origin = glm::vec3(ox[i], oy[i], oz[i]);
        r.dir = glm::vec3(ex[end], ey[end], ez[end]) - r.origin;
        r.tmax = tmax;
        r.ignore = ignore[i];
        return r;
    }
};

// Both sources against the single query: in place (want null, then the
// given selection) and gathered with slots (a permutation with repeats).
// Returns how many rays the single query finds blocked.
size_t expect_matches_single(const Bvh& bvh, const Rays& r, float tmax, const std::vector<int32_t>& want = {}) {
    const int n = static_cast<int>(r.size());
    std::vector<uint8_t> all(r.size(), 7), chosen(r.size(), 7), slotted(r.size(), 7);
    occluded_to_samples(bvh, r.ox.data(), r.oy.data(), r.oz.data(), r.ex.data(), r.ey.data(), r.ez.data(), tmax,
                        r.ignore.data(), nullptr, n, all.data());
    if (!want.empty())
        occluded_to_samples(bvh, r.ox.data(), r.oy.data(), r.oz.data(), r.ex.data(), r.ey.data(), r.ez.data(), tmax,
                            r.ignore.data(), want.data(), n, chosen.data());
    std::vector<int> slot(r.size());
    for (size_t i = 0; i < r.size(); ++i) slot[i] = static_cast<int>(i % 3 == 1 ? (i * 7919) % r.size() : i);
    occluded_to_samples(bvh, r.ox.data(), r.oy.data(), r.oz.data(), slot.data(), r.ex.data(), r.ey.data(),
                        r.ez.data(), tmax, r.ignore.data(), n, slotted.data());
    size_t blocked = 0;
    for (size_t i = 0; i < r.size(); ++i) {
        const uint8_t single = occluded(bvh, r.ray(i, i, tmax)) ? 1 : 0;
        EXPECT_EQ(all[i], single) << "ray " << i;
        if (!want.empty()) {
            EXPECT_EQ(chosen[i], want[i] > 0 ? single : 0) << "selected ray " << i;
        }
        EXPECT_EQ(slotted[i], occluded(bvh, r.ray(i, static_cast<size_t>(slot[i]), tmax)) ? 1 : 0) << "slot ray " << i;
        if (::testing::Test::HasFailure()) return blocked;
        blocked += single;
    }
    return blocked;
}

// The soft-shadow case: a grid of floor points, offset off the floor as the
// renderer does and ignoring their own floor triangle, each to its own
// jittered sample on a small square light above the sphere (16 strata, one
// stratum per pass, as a block's sample pass). Across the penumbra the
// last blocker blocks all, some or none of a packet. The selection patterns
// are the shade stage's kinds (-1, 0, 1) and values above 1.
TEST(BvhArea, FloorToLightSamplesMatchTheSingleQuery) {
    const Scene s = make_scene();
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    size_t blocked = 0, total = 0;
    for (int stratum = 0; stratum < 16; stratum += 5) {
        Rays r;
        for (int k = 0; k < 400; ++k) {
            const glm::vec3 p(-3.0f + 0.015f * k, -1.0f, -0.6f + 0.003f * (k % 37));
            const glm::vec3 e(-0.25f + 0.125f * (stratum % 4 + u(rng)), 3.0f, -0.25f + 0.125f * (stratum / 4 + u(rng)));
            r.add(offset_ray_origin(p, {0, 1, 0}), e, static_cast<uint32_t>(k % 2));
        }
        std::vector<int32_t> want(r.size());
        for (size_t i = 0; i < r.size(); ++i) want[i] = int32_t(i % 3) - 1 + (i % 10 == 0 ? 5 : 0) - (i / 8 % 4 == 3 ? 9 : 0);
        blocked += expect_matches_single(s.bvh, r, shadow_tmax, want);
        total += r.size();
    }
    EXPECT_GT(blocked, 100u);
    EXPECT_LT(blocked, total - 100);
}

// The ignored triangle: floor points under a card (two triangles at
// y = 1) to samples above it, each ray ignoring the card triangle it
// crosses, the other one, or nothing; a ray that ignores its only blocker
// is free, so the answers depend on each lane's own ignore.
TEST(BvhArea, EachRaysIgnoredTriangleIsItsOwn) {
    const std::vector<glm::vec3> positions = {{-1, 1, -1}, {1, 1, -1}, {1, 1, 1}, {-1, 1, 1}};
    const std::vector<glm::uvec3> triangles = {{0, 2, 1}, {0, 3, 2}};
    const Bvh bvh = build_bvh(positions, triangles);
    Rays r;
    for (int k = 0; k < 203; ++k) {
        const glm::vec3 p(-0.9f + 0.009f * k, 0.0f, 0.8f - 0.008f * k);
        const uint32_t ign = k % 3 == 0 ? no_triangle : static_cast<uint32_t>(k % 3 - 1);
        r.add(p, p + glm::vec3(0.01f * (k % 5), 2.0f, -0.01f * (k % 7)), ign);
    }
    const size_t blocked = expect_matches_single(bvh, r, shadow_tmax);
    EXPECT_GT(blocked, 100u);
    EXPECT_LT(blocked, r.size() - 40);
}

// Random origins and ends in a box around the sphere: packets whose rays
// go every way (mixed signs, mixed shear axes), long and short rays, ends
// inside the sphere, at every batch length 1..19.
TEST(BvhArea, RandomRaysAndEveryBatchLengthMatchTheSingleQuery) {
    const Scene s = make_scene();
    std::mt19937 rng(13);
    std::uniform_real_distribution<float> u(-2.5f, 2.5f);
    Rays r;
    for (int k = 0; k < 2000; ++k) {
        const glm::vec3 o(u(rng), u(rng), u(rng));
        const glm::vec3 e = k % 4 == 0 ? o + 0.01f * glm::vec3(u(rng), u(rng), u(rng)) : glm::vec3(u(rng), u(rng), u(rng));
        r.add(o, e, k % 5 == 0 ? static_cast<uint32_t>(rng() % s.triangles.size()) : no_triangle);
    }
    const size_t blocked = expect_matches_single(s.bvh, r, shadow_tmax);
    EXPECT_GT(blocked, 200u);
    EXPECT_LT(blocked, r.size() - 200);
    expect_matches_single(s.bvh, r, 0.37f);
    expect_matches_single(s.bvh, r, 1.0f);  // to the end point and beyond: no segment-box cull
    expect_matches_single(s.bvh, r, 2.5f);
    for (int n = 1; n < 20; ++n) {
        Rays part;
        for (int i = 0; i < n; ++i) {
            const auto at = static_cast<size_t>(11 * n + 3 * i);
            part.add({r.ox[at], r.oy[at], r.oz[at]}, {r.ex[at], r.ey[at], r.ez[at]}, r.ignore[at]);
        }
        expect_matches_single(s.bvh, part, shadow_tmax);
    }
}

// Packets go down the tree two at a time (bvh_lanes.hpp's trace_pair), so
// here neighbouring packets take different paths: packet q of the batch
// holds, by q % 4, floor points in the sphere's shadow (the last blocker
// blocks them all, so the next packet is paired with a later one), points
// on the sphere's upper half to the light (rays that leave a surface,
// unblocked, through the leaves around their origins), random rays, and
// floor points off to the side; the batch ends on a lone packet. A lane
// given another packet's mask bits, box test or leaf test would answer
// what that packet's ray does.
TEST(BvhArea, PairedPacketsOnDifferentPathsMatchTheSingleQuery) {
    const Scene s = make_scene();
    std::mt19937 rng(29);
    std::uniform_real_distribution<float> u(0.0f, 1.0f), v(-2.5f, 2.5f);
    Rays r;
    for (int k = 0; k < 8 * 37 + 5; ++k) {
        const int q = k / 8, lane = k % 8;
        const glm::vec3 sample(-1.0f + 2.0f * u(rng), 3.0f, -1.0f + 2.0f * u(rng));
        if (q % 4 == 0) {
            r.add(offset_ray_origin({-0.3f + 0.02f * lane, -1.0f, 0.1f * float(q % 7)}, {0, 1, 0}),
                  {0.05f * u(rng), 3.0f, 0.05f * u(rng)}, 0);
        } else if (q % 4 == 1) {
            const float a = 0.3f * float(q % 9) + 0.05f * float(lane), b = 0.2f + 0.5f * u(rng);
            const glm::vec3 n(std::cos(a) * std::sin(b), std::cos(b), std::sin(a) * std::sin(b));
            r.add(offset_ray_origin(n, n), sample, no_triangle);
        } else if (q % 4 == 2) {
            r.add({v(rng), v(rng), v(rng)}, {v(rng), v(rng), v(rng)}, no_triangle);
        } else {
            r.add(offset_ray_origin({2.5f + 0.1f * float(lane), -1.0f, -1.0f + 0.2f * float(q % 5)}, {0, 1, 0}), sample,
                  1);
        }
    }
    std::vector<int32_t> want(r.size());
    for (size_t i = 0; i < r.size(); ++i) want[i] = (i / 8) % 3 == 2 ? 0 : 1 - int32_t(i % 5 == 3);
    const size_t blocked = expect_matches_single(s.bvh, r, shadow_tmax, want);
    EXPECT_GT(blocked, 8u * 9u);  // the shadowed floor packets at least
    EXPECT_LT(blocked, r.size() - 100);
}

// Rays at the edges of the triangle test: from floor points to the
// sphere's vertices and to its edge midpoints (rays through shared edges
// and vertices of the mesh beyond), from a vertex to another (origin on the
// mesh, its own triangle not ignored), and ending just short of or just
// past a surface (t next to tmax).
TEST(BvhArea, RaysThroughVerticesAndEdgesMatchTheSingleQuery) {
    const Scene s = make_scene();
    Rays r;
    const auto vertex = [&](size_t i) { return s.positions[4 + i % (s.positions.size() - 4)]; };
    for (size_t k = 0; k < 600; ++k) {
        const glm::vec3 v = vertex(k * 37), w = vertex(k * 37 + 1);
        const glm::vec3 floor = offset_ray_origin({-2.0f + 0.007f * float(k), -1.0f, 0.5f}, {0, 1, 0});
        const glm::vec3 beyond_v = floor + (v - floor) * (1.0f / shadow_tmax);
        switch (k % 4) {
            case 0: r.add(floor, 2.0f * v - floor, 0); break;          // through a vertex
            case 1: r.add(floor, 3.0f * (0.5f * (v + w)) - 2.0f * floor, 1); break;  // through an edge
            case 2: r.add(v, vertex(k * 53 + 7), no_triangle); break;  // vertex to vertex
            default: r.add(floor, k % 8 == 3 ? beyond_v : v, 0); break;  // the hit at t next to tmax
        }
    }
    EXPECT_GT(expect_matches_single(s.bvh, r, shadow_tmax), 50u);
    // Origins on the planes of the tree's boxes (the coordinates of the
    // floor's and the sphere's extreme vertices), in packets whose rays go
    // both ways along those axes: the partial interval cull's P - o = 0.
    Rays planes;
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const float at[4] = {-4.0f, -1.0f, 1.0f, 4.0f};
    for (int k = 0; k < 800; ++k) {
        const float c = at[k / 8 % 4];
        const glm::vec3 o = k % 16 < 8 ? glm::vec3(c, 0.9f * u(rng), u(rng)) : glm::vec3(u(rng), u(rng), c);
        planes.add(o, glm::vec3(3.0f * u(rng), 3.0f * u(rng), 3.0f * u(rng)), no_triangle);
    }
    EXPECT_GT(expect_matches_single(s.bvh, planes, shadow_tmax), 50u);
}

// The leaf test's shear is made at a packet's first leaf (bvh_lanes.hpp's
// shear_packet), in the last-blocker test or down the tree, and never
// carried over from the packet before: packets of rays up through the
// sphere (shear axis y), across it (axis x), along z, with mixed axes (ray
// by ray TriRays) and ones that miss everything (no leaf, no shear), in
// every order, so that a stale shear or a stale TriRay would answer another
// packet's rays.
TEST(BvhArea, EachPacketsShearIsItsOwn) {
    const Scene s = make_scene();
    std::mt19937 rng(29);
    std::uniform_real_distribution<float> u(-0.6f, 0.6f);
    const auto packet = [&](Rays& r, int kind) {
        for (int lane = 0; lane < 8; ++lane) {
            const float a = u(rng), b = u(rng);
            switch (kind) {
                case 0: r.add(offset_ray_origin({a, -1.0f, b}, {0, 1, 0}), {a + 0.1f * b, 3.0f, b}, 0); break;  // up
                case 1: r.add({-3.0f, a, b}, {3.0f, a + 0.2f * b, b}, no_triangle); break;  // across, along x
                case 2: r.add({a, b, -3.0f}, {b, a, 3.0f}, no_triangle); break;  // along z
                case 3: {  // each lane its own axis
                    const glm::vec3 c(a, b, 0.5f * a);
                    const glm::vec3 d = lane % 3 == 0 ? glm::vec3(3, 0.1f, 0) : lane % 3 == 1 ? glm::vec3(0, 3, 0.1f) : glm::vec3(0.1f, 0, 3);
                    r.add(c - d, c + d, no_triangle);
                    break;
                }
                default: r.add({3.0f + a, 2.0f, b}, {3.5f + a, 3.0f, b}, no_triangle); break;  // misses the tree
            }
        }
    };
    Rays r;
    for (int first = 0; first < 5; ++first)
        for (int second = 0; second < 5; ++second)
            for (int third : {0, 1, 3, 4}) packet(r, first), packet(r, second), packet(r, third);
    const size_t blocked = expect_matches_single(s.bvh, r, shadow_tmax);
    EXPECT_GT(blocked, r.size() / 4);
    EXPECT_LT(blocked, r.size() - r.size() / 8);  // the missing packets, 1/5 of them
}

// Rays that can hit nothing (NaN or infinite origin or end, zero length)
// at every lane of packets of every length, a whole bad packet, tmax 0,
// negative or NaN (nothing blocked), an empty batch and an empty tree.
TEST(BvhArea, BadLanesBadTmaxEmptyBatchAndEmptyTree) {
    const Scene s = make_scene();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    Rays good;
    for (int k = 0; k < 40; ++k)
        good.add(offset_ray_origin({-1.2f + 0.06f * k, -1.0f, 0.1f}, {0, 1, 0}), {0.1f, 3.0f, 0.05f * k}, 0);
    for (int n = 1; n < 20; ++n)
        for (int bad = 0; bad < n; ++bad) {
            Rays r;
            for (int i = 0; i < n; ++i)
                r.add({good.ox[size_t(i)], good.oy[size_t(i)], good.oz[size_t(i)]},
                      {good.ex[size_t(i)], good.ey[size_t(i)], good.ez[size_t(i)]}, 0);
            const auto b = static_cast<size_t>(bad);
            switch (bad % 4) {
                case 0: r.ox[b] = nan; break;
                case 1: r.ey[b] = INFINITY; break;
                case 2: r.ex[b] = r.ox[b], r.ey[b] = r.oy[b], r.ez[b] = r.oz[b]; break;
                default: r.oz[b] = -INFINITY; break;
            }
            if (n > 8 && bad < 8)
                for (size_t i = 0; i < 8; ++i) r.oy[i] = nan;
            expect_matches_single(s.bvh, r, shadow_tmax);
        }
    for (float tmax : {0.0f, -1.0f, nan}) {
        std::vector<uint8_t> got(good.size(), 7);
        occluded_to_samples(s.bvh, good.ox.data(), good.oy.data(), good.oz.data(), good.ex.data(), good.ey.data(),
                            good.ez.data(), tmax, good.ignore.data(), nullptr, int(good.size()), got.data());
        for (uint8_t g : got) EXPECT_EQ(g, 0);
    }
    EXPECT_GT(expect_matches_single(s.bvh, good, shadow_tmax), 5u);
    std::vector<uint8_t> none(1, 7);
    occluded_to_samples(s.bvh, good.ox.data(), good.oy.data(), good.oz.data(), good.ex.data(), good.ey.data(),
                        good.ez.data(), shadow_tmax, good.ignore.data(), nullptr, 0, none.data());
    EXPECT_EQ(none[0], 7);
    const Bvh empty = build_bvh({}, {});
    occluded_to_samples(empty, good.ox.data(), good.oy.data(), good.oz.data(), good.ex.data(), good.ey.data(),
                        good.ez.data(), shadow_tmax, good.ignore.data(), nullptr, 1, none.data());
    EXPECT_EQ(none[0], 0);
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// The sign of x2 y1 - y2 x1 as lane_edges has it: both products are exact
// in double and the difference is rounded once, which keeps its sign (an
// infinite corner gives an infinite or NaN value there; NaN has no sign).
int exact_edge_sign(float x2, float y1, float y2, float x1) {
    const double e = std::fma(static_cast<double>(x2), static_cast<double>(y1),
                              -(static_cast<double>(y2) * static_cast<double>(x1)));
    return e > 0.0 ? 1 : e < 0.0 ? -1 : 0;
}

// simd::certainly_outside_lanes, the float filter in front of the 8-ray leaf
// test's double part, against the exact signs of lane_edges' U, V, W: a lane
// it calls outside must have one edge value > 0 and one < 0 exactly, so that
// the double part would have missed too (infinities: the double part's signs). The corners include nearly
// collinear ones (an edge through the origin nudged by an ulp, whose float
// value has the wrong sign without the filter's margin), products that are
// subnormal or overflow, zeros, infinities and NaN, at scales 2^-140 to 2^120.
TEST(BvhArea, FloatEdgeFilterCallsOutsideOnlyWhatIsOutsideExactly) {
    std::mt19937 rng(13);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::uniform_int_distribution<int> scale_exp(-140, 120), pick(0, 9);
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    size_t outside = 0, wrong_float_sign = 0, lanes = 0;
    for (int round = 0; round < 40000; ++round) {
        alignas(32) float x[3][8], y[3][8];
        for (int lane = 0; lane < 8; ++lane) {
            const float s = std::ldexp(1.0f, scale_exp(rng));
            for (int k = 0; k < 3; ++k) x[k][lane] = s * u(rng), y[k][lane] = s * u(rng);
            const int kind = pick(rng);
            if (kind < 4) {  // corner c on the line through the origin and corner b, nudged by an ulp or two
                const int b = kind % 3, c = (b + 1) % 3;
                const float m = 2.0f * u(rng);  // m < 0: the origin between b and c, on the edge
                x[c][lane] = x[b][lane] * m;
                y[c][lane] = std::nextafter(y[b][lane] * m, (kind & 1) ? inf : -inf);
            } else if (kind == 4) {
                x[pick(rng) % 3][lane] = 0.0f;
            } else if (kind == 5) {
                const float bad[4] = {inf, -inf, nan, std::numeric_limits<float>::max()};
                (pick(rng) % 2 ? x : y)[pick(rng) % 3][lane] = bad[pick(rng) % 4];
            }
        }
        __m256 vx[3], vy[3];
        for (int k = 0; k < 3; ++k) vx[k] = _mm256_load_ps(x[k]), vy[k] = _mm256_load_ps(y[k]);
        const int out = simd::certainly_outside_lanes(vx, vy);
        constexpr int edge[3][2] = {{2, 1}, {0, 2}, {1, 0}};
        for (int lane = 0; lane < 8; ++lane) {
            bool pos = false, neg = false;
            for (const auto& e : edge) {
                const float a = x[e[0]][lane], b = y[e[1]][lane], c = y[e[0]][lane], d = x[e[1]][lane];
                const int sign = exact_edge_sign(a, b, c, d);
                pos = pos || sign > 0, neg = neg || sign < 0;
                const float f = std::fma(a, b, -(c * d));
                wrong_float_sign += (f > 0.0f && sign < 0) || (f < 0.0f && sign > 0);
            }
            ++lanes;
            if (!(out >> lane & 1)) continue;
            ++outside;
            ASSERT_TRUE(pos && neg) << "round " << round << " lane " << lane;
        }
    }
    EXPECT_GT(outside, lanes / 4);       // it decides most random corners
    EXPECT_GT(wrong_float_sign, 1000u);  // and the set has edges a margin-free float sign gets wrong
}

}  // namespace
}  // namespace shadelab
