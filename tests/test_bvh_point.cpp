// test_bvh_point.cpp — occluded_to_point (bvh_point.cpp), the batched
// occlusion of shadow rays to one point light given as origin arrays,
// against the single occluded query ray for ray, bit for bit: coherent
// floor-to-light rays (the hard-shadow case), random origins and lights, and
// the rays that can hit nothing or sit on the edge of the packet's culls.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "trace/bvh.hpp"
#include "trace/bvh_point.hpp"
#include "shadelab/geometry.hpp"

namespace shadelab {
namespace {

constexpr float shadow_tmax = 1.0f - 1e-4f;  // direct_light.cpp's shadow_ray_end

// A UV sphere of radius 1 at the origin, a floor quad at y = -1 (2 by
// 2 * half, triangles 0 and 1) and a small box-ish tetrahedron above it
// (another blocker, at x = 2).
struct Scene {
    std::vector<glm::vec3> positions;
    std::vector<glm::uvec3> triangles;
    Bvh bvh;
};

Scene make_scene(float half) {
    Scene s;
    s.positions = {{-half, -1, -half}, {half, -1, -half}, {half, -1, half}, {-half, -1, half}};
    s.triangles = {{0, 2, 1}, {0, 3, 2}};
    const Mesh sphere = make_uv_sphere(32, 16);
    auto base = static_cast<uint32_t>(s.positions.size());
    s.positions.insert(s.positions.end(), sphere.positions.begin(), sphere.positions.end());
    for (const glm::uvec3& t : sphere.triangles) s.triangles.push_back(t + base);
    base = static_cast<uint32_t>(s.positions.size());
    s.positions.insert(s.positions.end(), {{2, 0, 0}, {2.5f, 0, 0}, {2, 0.5f, 0}, {2, 0, 0.5f}});
    s.triangles.insert(s.triangles.end(), {{base, base + 1, base + 2}, {base, base + 1, base + 3},
                                           {base, base + 2, base + 3}, {base + 1, base + 2, base + 3}});
    s.bvh = build_bvh(s.positions, s.triangles);
    return s;
}

// Origins as arrays, as the shade stage has them.
struct Origins {
    std::vector<float> x, y, z;
    std::vector<uint32_t> ignore;
    void add(glm::vec3 o, uint32_t ign) { x.push_back(o.x), y.push_back(o.y), z.push_back(o.z), ignore.push_back(ign); }
    size_t size() const { return x.size(); }
};

// Ray i exactly as direct_light.cpp's shadow_ray builds it for a point light.
Ray ray_to(const Origins& o, size_t i, glm::vec3 light, float tmax) {
    Ray r;
    r.origin = glm::vec3(o.x[i], o.y[i], o.z[i]);
    r.dir = light - r.origin;
    r.tmax = tmax;
    r.ignore = o.ignore[i];
    return r;
}

// blocked[] of occluded_to_point equals the single query ray for ray, and
// the Ray-span batch too. Returns how many rays are blocked.
size_t expect_matches_single(const Bvh& bvh, const Origins& o, glm::vec3 light, float tmax) {
    const int n = static_cast<int>(o.size());
    std::vector<uint8_t> got(o.size(), 7), batch(o.size(), 7);
    occluded_to_point(bvh, o.x.data(), o.y.data(), o.z.data(), light, tmax, o.ignore.data(), n, got.data());
    std::vector<Ray> rays;
    for (size_t i = 0; i < o.size(); ++i) rays.push_back(ray_to(o, i, light, tmax));
    occluded(bvh, rays, batch);
    size_t blocked = 0;
    for (size_t i = 0; i < o.size(); ++i) {
        const uint8_t want = occluded(bvh, rays[i]) ? 1 : 0;
        EXPECT_EQ(got[i], want) << "ray " << i << " light " << light.x << " " << light.y << " " << light.z;
        EXPECT_EQ(batch[i], want) << "ray " << i;
        if (got[i] != want) return blocked;
        blocked += want;
    }
    return blocked;
}

// The hard-shadow case: a grid of floor points (offset off the floor as the
// renderer does, ignoring their own floor triangle) to lights above, beside,
// level with the floor (directions of both signs and zero on an axis inside
// one packet) and inside the sphere.
TEST(BvhPoint, FloorToLightMatchesTheSingleQuery) {
    const Scene s = make_scene(6.0f);
    const glm::vec3 lights[] = {{2, 3, 1}, {-4, 5, -2}, {0, 10, 0}, {0.3f, 1.5f, 0.1f},
                                {5, -0.5f, 0}, {0, 0, 0}, {0.25f, 4, -3.0f}};
    for (const glm::vec3& light : lights) {
        Origins o;
        const int nx = 160, nz = 90;
        for (int j = 0; j < nz; ++j)
            for (int i = 0; i < nx; ++i) {
                // x = 0.25 and z = -3 lie on the grid, so some packets share
                // the light's coordinate (a zero direction component).
                const glm::vec3 p(-5.0f + 10.0f * i / 160.0f, -1.0f, -4.5f + 9.0f * j / 90.0f);
                const uint32_t tri = p.x > p.z ? 0u : 1u;
                o.add(offset_ray_origin(p, {0, 1, 0}), tri);
            }
        const size_t blocked = expect_matches_single(s.bvh, o, light, shadow_tmax);
        if (light.y > 1.0f && light.y < 6.0f) {
            EXPECT_GT(blocked, o.size() / 50) << "the sphere's shadow is on the floor";
            EXPECT_LT(blocked, o.size() / 2);
        }
    }
}

// Shadow rays from the sphere's own surface (each ignoring its triangle),
// random points in space and random lights, several tmax, in an order that
// switches the last-blocker test on and off.
TEST(BvhPoint, RandomOriginsAndLightsMatchTheSingleQuery) {
    const Scene s = make_scene(3.0f);
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-3.0f, 3.0f);
    std::uniform_int_distribution<uint32_t> any(0, static_cast<uint32_t>(s.triangles.size() - 1));
    const float tmaxes[] = {shadow_tmax, 1.0f, 0.5f, 3.0f, INFINITY};
    for (int round = 0; round < 12; ++round) {
        const glm::vec3 light(u(rng), u(rng) + 2.0f, u(rng));
        Origins o;
        for (uint32_t t = 2; t < s.triangles.size(); t += 2) {
            const glm::uvec3 tri = s.triangles[t];
            const glm::vec3 c = (s.positions[tri.x] + s.positions[tri.y] + s.positions[tri.z]) / 3.0f;
            o.add(c, t);
            if (t % 7 == 0) o.add({u(rng), u(rng), u(rng)}, any(rng) % 3 == 0 ? any(rng) : no_triangle);
        }
        expect_matches_single(s.bvh, o, light, tmaxes[round % 5]);
    }
}

// Rays that can hit nothing (origin at the light: zero direction; NaN or
// infinite origins; tmax 0, negative or NaN), huge coordinates, and an
// origin a hair off the light, mixed with ordinary ones; n <= 0 and an
// empty tree.
TEST(BvhPoint, BadRaysEmptyBatchesAndEmptyTree) {
    const Scene s = make_scene(4.0f);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const glm::vec3 light(1, 3, 0.5f);
    Origins o;
    const glm::vec3 odd[] = {light,          {nan, 0, 0},           {0, INFINITY, 0}, {1e30f, -1e30f, 1e30f},
                             {0, -3, 0},     {std::nextafter(1.0f, 2.0f), 3, 0.5f}, {-1e-30f, -2, 1e-38f},
                             {1, -2, 0.5f},  {1, 3, -2}};
    for (int k = 0; k < 400; ++k) {
        o.add({0.01f * k - 2.0f, -0.999f, 0.3f}, no_triangle);
        if (k % 3 == 0) o.add(odd[k / 3 % std::size(odd)], no_triangle);
    }
    expect_matches_single(s.bvh, o, light, shadow_tmax);
    for (float tmax : {0.0f, -1.0f, nan}) {
        std::vector<uint8_t> b(o.size(), 7);
        occluded_to_point(s.bvh, o.x.data(), o.y.data(), o.z.data(), light, tmax, o.ignore.data(),
                          static_cast<int>(o.size()), b.data());
        for (uint8_t x : b) ASSERT_EQ(x, 0);
    }
    // A light at infinity or NaN: every direction is non-finite.
    expect_matches_single(s.bvh, o, {INFINITY, 0, 0}, shadow_tmax);
    expect_matches_single(s.bvh, o, {nan, 1, 1}, shadow_tmax);
    // n <= 0 touches nothing; the empty tree blocks nothing.
    uint8_t untouched[2] = {7, 7};
    occluded_to_point(s.bvh, o.x.data(), o.y.data(), o.z.data(), light, shadow_tmax, o.ignore.data(), 0, untouched);
    occluded_to_point(s.bvh, o.x.data(), o.y.data(), o.z.data(), light, shadow_tmax, o.ignore.data(), -3, untouched);
    EXPECT_EQ(untouched[0], 7);
    const Bvh empty = build_bvh({}, {});
    std::vector<uint8_t> b(o.size(), 7);
    occluded_to_point(empty, o.x.data(), o.y.data(), o.z.data(), light, shadow_tmax, o.ignore.data(),
                      static_cast<int>(o.size()), b.data());
    for (uint8_t x : b) ASSERT_EQ(x, 0);
}


// The packets of occluded_to_point: 8 consecutive rays. Batches of every
// length 1 to 19 (a short last packet), a ray that can hit nothing at each
// lane of a packet (the other lanes copy the first good one), a whole packet
// of such rays, origins on a shell around the light (the lanes' axes differ:
// the ray-by-ray leaf test) and close together (one axis triple: the 8-ray
// test), and a shadowed run where the last-blocker test blocks whole
// packets, some lanes of one, and none.
TEST(BvhPoint, PacketsOfEveryLengthBadLanesAndMixedAxesMatchTheSingleQuery) {
    const Scene s = make_scene(4.0f);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const glm::vec3 light(0.2f, 3.0f, 0.1f);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    Origins shell, floor;
    for (int k = 0; k < 600; ++k) {
        const glm::vec3 d = glm::normalize(glm::vec3(u(rng), u(rng), u(rng)) + glm::vec3(0, 0, 1e-3f));
        shell.add(light + 3.5f * d, no_triangle);
        // A strip across the sphere's shadow: in, partly in, out, in again.
        floor.add(offset_ray_origin({-2.0f + 0.0067f * k, -1.0f, 0.05f * u(rng)}, {0, 1, 0}), k % 2);
    }
    size_t blocked = expect_matches_single(s.bvh, shell, light, shadow_tmax);
    blocked += expect_matches_single(s.bvh, floor, light, shadow_tmax);
    EXPECT_GT(blocked, 100u);
    for (int n = 1; n < 20; ++n)
        for (int bad = -1; bad < n; ++bad) {
            Origins o;
            for (int i = 0; i < n; ++i) {
                const size_t at = static_cast<size_t>(3 * n + i) * 7 % floor.size();
                o.add(glm::vec3(floor.x[at], floor.y[at], floor.z[at]), floor.ignore[at]);
            }
            if (bad >= 0) o.x[static_cast<size_t>(bad)] = bad % 2 ? nan : INFINITY;
            if (bad >= 0 && n > 8 && bad < 8) o.y[0] = o.y[1] = o.y[2] = o.y[3] = o.y[4] = o.y[5] = o.y[6] = o.y[7] = nan;
            expect_matches_single(s.bvh, o, light, shadow_tmax);
            expect_matches_single(s.bvh, o, light, 0.3f);
        }
}

// Packets go down the tree two at a time (bvh_lanes.hpp's trace_pair with
// descend_to_leaves_pair). Two packets that walk apart: eight floor points in
// the sphere's shadow, then eight beyond the tetrahedron (under it, or in
// the open), in turn, so each pair's packets part at the root; shifted by
// 0-15 points, so a pair may also be a packet the last blocker settles and
// one it leaves, or a packet waiting for its partner at the batch's end.
TEST(BvhPoint, PairedPacketsThatWalkApartMatchTheSingleQuery) {
    const Scene s = make_scene(4.0f);
    const glm::vec3 light(0.5f, 3.0f, 0.05f);
    size_t blocked = 0;
    for (int shift = 0; shift < 16; ++shift) {
        Origins o;
        for (int k = 0; k < 16 * 12 + shift; ++k) {
            const int i = k + 16 - shift;
            const bool sphere_side = i / 8 % 2 == 0;
            const float x = sphere_side ? -0.8f + 0.02f * (i % 8) : 2.0f + 0.04f * (i % 8) + 0.3f * (i / 16 % 3);
            o.add(offset_ray_origin({x, -1.0f, 0.01f * static_cast<float>(i / 16)}, {0, 1, 0}), i % 2);
        }
        blocked += expect_matches_single(s.bvh, o, light, shadow_tmax);
    }
    EXPECT_GT(blocked, 16u * 16 * 6 / 2) << "the sphere's shadow";
}


// The selection (bvh_point.hpp): only rays with want > 0 are traced, the
// others get 0 whatever their ray would answer; the traced ones answer as
// the single query. Selections that leave whole packets out, single lanes,
// every other ray, and the shade stage's -1 (rays it traces elsewhere).
TEST(BvhPoint, SelectedRaysOnlyAndTheirAnswersAreTheSingleQuerys) {
    const Scene s = make_scene(4.0f);
    const glm::vec3 light(0.3f, 2.5f, -0.2f);
    Origins o;
    for (int k = 0; k < 301; ++k)
        o.add(offset_ray_origin({-2.5f + 0.0166f * k, -1.0f, 0.01f * (k % 13)}, {0, 1, 0}), k % 2);
    const int n = static_cast<int>(o.size());
    std::vector<uint8_t> all(o.size(), 7);
    occluded_to_point(s.bvh, o.x.data(), o.y.data(), o.z.data(), light, shadow_tmax, o.ignore.data(), n, all.data());
    size_t blocked = 0;
    for (int pattern = 0; pattern < 5; ++pattern) {
        std::vector<int32_t> want(o.size());
        for (size_t i = 0; i < o.size(); ++i) {
            const int sel[5] = {1, int(i % 2), int(i / 8 % 2), i % 9 == 4 ? 1 : 0, int(i % 3) - 1};
            want[i] = pattern == 4 ? sel[4] : sel[pattern] * (i % 5 == 0 ? 7 : 1);
        }
        std::vector<uint8_t> got(o.size(), 7);
        occluded_to_point(s.bvh, o.x.data(), o.y.data(), o.z.data(), light, shadow_tmax, o.ignore.data(), want.data(), n,
                          got.data());
        for (size_t i = 0; i < o.size(); ++i) {
            const uint8_t expect = want[i] > 0 ? (occluded(s.bvh, ray_to(o, i, light, shadow_tmax)) ? 1 : 0) : 0;
            ASSERT_EQ(got[i], expect) << "pattern " << pattern << " ray " << i;
            if (want[i] > 0) {
                ASSERT_EQ(got[i], all[i]);
            }
            blocked += got[i];
        }
    }
    EXPECT_GT(blocked, 50u);
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// Packets whose directions have both signs on an axis (origins on both
// sides of the light), which bvh_lanes.hpp culls by the box of the segments
// on that axis: lights at mesh vertices and on the planes of the leaves'
// boxes (x = 2, y = -1, the sphere's poles), at the float next to them,
// origins around them at scales from 1e-3 to 3 (rays that stop just short of
// a triangle at the light, or cross one), origins level with the light on an
// axis (dir 0, 1/dir inf: that axis is left out), and tmax on both sides of
// the cull's guard 1 - 2^-19. Among them, rays that stop 2^-19 short of
// the tetrahedron's face x = 2 at the light, whose triangle test finds t <
// tmax but whose leaf box the single query culls: the last-blocker test
// must not block them (bvh_lanes.hpp's occluded_lanes, and the Ray-span
// batch's occluded_batch in bvh_packet.hpp, which both check the leaf's box
// first).
TEST(BvhPoint, MixedSignPacketsAroundTheLightMatchTheSingleQuery) {
    const Scene s = make_scene(4.0f);
    std::vector<glm::vec3> lights = {{2, 0, 0}, {2.5f, 0, 0}, {2, 0.5f, 0}, {0, 1, 0}, {0, -1, 0}, {1, 0, 0},
                                     {2, 0.1f, 0.1f}, {0.3f, -1, 0.2f}, {-4, -1, -4}};
    const size_t base = lights.size();
    for (size_t k = 0; k < base; ++k) {
        lights.push_back({std::nextafter(lights[k].x, 9.0f), lights[k].y, lights[k].z});
        lights.push_back({lights[k].x, std::nextafter(lights[k].y, -9.0f), lights[k].z});
    }
    const float tmaxes[] = {shadow_tmax, std::nextafter(1.0f - 0x1p-19f, 0.0f), 1.0f - 0x1p-19f, 0.3f, 1.0f};
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    size_t blocked = 0, rays = 0;
    for (size_t k = 0; k < lights.size(); ++k) {
        const glm::vec3 light = lights[k];
        for (float scale : {1e-3f, 0.1f, 1.0f, 3.0f}) {
            Origins o;
            for (int i = 0; i < 64; ++i) {
                glm::vec3 d(u(rng), u(rng), u(rng));
                if (i % 8 == 3) d[i / 8 % 3] = 0;  // level with the light on one axis
                if (i % 8 == 5) d = glm::vec3(i % 16 < 8 ? 1 : -1) * glm::abs(d);  // one octant
                o.add(light + scale * d, i % 3 == 0 ? no_triangle : static_cast<uint32_t>(i) % 6);
            }
            for (float tmax : tmaxes) blocked += expect_matches_single(s.bvh, o, light, tmax);
            rays += 5 * o.size();
        }
    }
    EXPECT_GT(blocked, rays / 20);
    EXPECT_LT(blocked, rays - rays / 20);
}

// descend_to_leaves (bvh_packet.hpp): a packet goes into every interior
// child its intervals keep with all its lanes, and each lane is tested
// exactly only on a leaf's box. A soup of small triangles makes a tree
// several wide levels deep, with clusters that a coherent packet grazes:
// some lanes miss an interior box that others enter, and reach (or not)
// leaves below it. Rays from a floor grid to lights over and inside the
// soup, and rays that end on a soup triangle (tmax 1 and just below it),
// each ray's answer the single query's.
TEST(BvhPoint, PacketsThroughADeepTreeMatchTheSingleQuery) {
    std::mt19937 rng(23);
    std::uniform_real_distribution<float> u(-3.0f, 3.0f), small(-0.15f, 0.15f);
    std::vector<glm::vec3> positions = {{-6, -1, -6}, {6, -1, -6}, {6, -1, 6}, {-6, -1, 6}};
    std::vector<glm::uvec3> triangles = {{0, 2, 1}, {0, 3, 2}};
    for (int t = 0; t < 3000; ++t) {
        const glm::vec3 c(u(rng), 0.5f * u(rng) + 1.0f, u(rng));
        const auto b = static_cast<uint32_t>(positions.size());
        for (int k = 0; k < 3; ++k) positions.push_back(c + glm::vec3(small(rng), small(rng), small(rng)));
        triangles.push_back({b, b + 1, b + 2});
    }
    const Bvh bvh = build_bvh(positions, triangles);
    ASSERT_GT(bvh.wide.size(), 9u) << "a tree more than two levels deep";
    const glm::vec3 lights[] = {{0.5f, 6, 0.25f}, {-4, 3, 2}, {1, 1, -1}, {0, 0.2f, 0}};
    for (const glm::vec3& light : lights) {
        Origins o;
        for (int j = 0; j < 60; ++j)
            for (int i = 0; i < 96; ++i) {
                const glm::vec3 p(-4.8f + 9.6f * i / 96.0f, -1.0f, -4.8f + 9.6f * j / 60.0f);
                o.add(offset_ray_origin(p, {0, 1, 0}), p.x > p.z ? 0u : 1u);
            }
        const size_t blocked = expect_matches_single(bvh, o, light, shadow_tmax);
        EXPECT_GT(blocked, 0u);
        EXPECT_LT(blocked, o.size());
    }
    // Rays that end on a soup triangle's centroid, through the soup's
    // interior boxes, with tmax at, just below and well below that end.
    for (const float tmax : {1.0f, shadow_tmax, 1.0f - 0x1p-19f}) {
        for (uint32_t t = 2; t < triangles.size(); t += 97) {
            const glm::uvec3 tri = triangles[t];
            const glm::vec3 end = (positions[tri.x] + positions[tri.y] + positions[tri.z]) / 3.0f;
            Origins o;
            for (int i = 0; i < 16; ++i)
                o.add(offset_ray_origin(glm::vec3(end.x + 0.3f * (i - 8), -1.0f, end.z - 0.2f * i), {0, 1, 0}), 0u);
            expect_matches_single(bvh, o, end, tmax);
        }
    }
}

}  // namespace
}  // namespace shadelab
