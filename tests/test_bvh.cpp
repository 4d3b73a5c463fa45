// test_bvh.cpp — the BVH against brute force, watertightness of the
// triangle test, robust ray origins, determinism and degenerate inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <tuple>
#include <utility>

#include "trace/bvh.hpp"
#include "trace/bvh_packet.hpp"
#include "trace/bvh_simd.hpp"
#include "trace/watertight.hpp"
#include "shadelab/vector_math.hpp"
#include "shadelab/geometry.hpp"

namespace shadelab {
namespace {

struct Soup {
    std::vector<glm::vec3> positions;
    std::vector<glm::uvec3> triangles;
};

// Merges vertices that agree to within `grid` (make_uv_sphere has seam and
// pole duplicates that differ by ~1e-16: sin(2 pi) and sin(pi) are not 0),
// so the mesh is closed exactly and watertightness can be demanded.
Soup weld(const std::vector<glm::vec3>& positions, const std::vector<glm::uvec3>& triangles, double grid) {
    Soup out;
    std::map<std::tuple<long long, long long, long long>, uint32_t> index;
    std::vector<uint32_t> remap(positions.size());
    for (size_t i = 0; i < positions.size(); ++i) {
        const glm::dvec3 p(positions[i]);
        const auto key = std::make_tuple(std::llround(p.x / grid), std::llround(p.y / grid), std::llround(p.z / grid));
        const auto [it, fresh] = index.emplace(key, static_cast<uint32_t>(out.positions.size()));
        if (fresh) out.positions.push_back(positions[i]);
        remap[i] = it->second;
    }
    for (const glm::uvec3& t : triangles) out.triangles.push_back({remap[t.x], remap[t.y], remap[t.z]});
    return out;
}

Soup welded_sphere(int segments, int rings, float radius, glm::vec3 centre) {
    Mesh m = make_uv_sphere(segments, rings);
    for (glm::vec3& p : m.positions) p = centre + radius * p;
    return weld(m.positions, m.triangles, 1e-6 * radius);
}

// The surface of the cube [lo, lo + size]^3, each face an n x n grid of
// quads (two triangles each), vertices shared between faces.
Soup grid_cube(int n, glm::vec3 lo, float size) {
    std::vector<glm::vec3> pos;
    std::vector<glm::uvec3> tri;
    for (int axis = 0; axis < 3; ++axis) {
        for (int side = 0; side < 2; ++side) {
            const auto base = static_cast<uint32_t>(pos.size());
            for (int i = 0; i <= n; ++i) {
                for (int j = 0; j <= n; ++j) {
                    glm::vec3 p;
                    p[axis] = lo[axis] + size * side;
                    p[(axis + 1) % 3] = lo[(axis + 1) % 3] + size * static_cast<float>(i) / n;
                    p[(axis + 2) % 3] = lo[(axis + 2) % 3] + size * static_cast<float>(j) / n;
                    pos.push_back(p);
                }
            }
            auto at = [&](int i, int j) { return base + static_cast<uint32_t>(i * (n + 1) + j); };
            for (int i = 0; i < n; ++i) {
                for (int j = 0; j < n; ++j) {
                    tri.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
                    tri.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
                }
            }
        }
    }
    return weld(pos, tri, 1e-9 * size);
}

// The reference: every triangle, lowest index first, so ties in t go to the
// lower index as intersect_closest promises.
bool brute_closest(const Soup& s, const Ray& ray, RayHit& hit) {
    bool found = false;
    for (size_t i = 0; i < s.triangles.size(); ++i) {
        if (i == ray.ignore) continue;
        const glm::uvec3 t = s.triangles[i];
        float tt, b1, b2;
        if (!intersect_triangle(ray, s.positions[t.x], s.positions[t.y], s.positions[t.z], tt, b1, b2)) continue;
        if (found && !(tt < hit.t)) continue;
        hit = {tt, static_cast<uint32_t>(i), b1, b2};
        found = true;
    }
    return found;
}

bool finite3(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

glm::vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<float> g;
    for (;;) {
        const glm::vec3 v(g(rng), g(rng), g(rng));
        if (glm::dot(v, v) > 1e-6f) return glm::normalize(v);
    }
}

// The hit point from barycentrics (the accurate way: error relative to the
// vertices, not to the ray's travel).
glm::vec3 hit_point(const Soup& s, const RayHit& h) {
    const glm::uvec3 t = s.triangles[h.triangle];
    const glm::dvec3 a(s.positions[t.x]), b(s.positions[t.y]), c(s.positions[t.z]);
    return glm::vec3((1.0 - h.b1 - h.b2) * a + double(h.b1) * b + double(h.b2) * c);
}

glm::vec3 face_normal(const Soup& s, uint32_t triangle) {
    const glm::uvec3 t = s.triangles[triangle];
    return unit_face_normal(s.positions[t.x], s.positions[t.y], s.positions[t.z]);
}

// Checks the tree's invariants: every valid triangle in exactly one leaf,
// node bounds enclose their children and triangles, depth within the stack.
void check_structure(const Bvh& bvh, size_t expected_triangles) {
    ASSERT_EQ(bvh.triangles.size(), expected_triangles);
    ASSERT_EQ(bvh.triangle_ids.size(), expected_triangles);
    if (expected_triangles == 0) {
        EXPECT_EQ(bvh.node_count(), 0u);
        return;
    }
    std::vector<int> seen(bvh.triangles.size(), 0);
    struct Item { uint32_t node; int depth; };
    std::vector<Item> todo{{0, 0}};
    int max_depth = 0;
    auto inside = [](const BvhNode& n, glm::vec3 p) {
        return glm::all(glm::lessThanEqual(n.lo, p)) && glm::all(glm::lessThanEqual(p, n.hi));
    };
    while (!todo.empty()) {
        const Item it = todo.back();
        todo.pop_back();
        ASSERT_LT(it.node, bvh.node_count());
        const BvhNode& n = bvh.nodes[it.node];
        max_depth = std::max(max_depth, it.depth);
        if (n.count > 0) {
            ASSERT_LE(n.count, bvh_max_leaf);
            for (uint32_t i = n.first; i < n.first + n.count; ++i) {
                ASSERT_LT(i, bvh.triangles.size());
                ++seen[i];
                EXPECT_TRUE(inside(n, bvh.triangles[i].v0) && inside(n, bvh.triangles[i].v1) &&
                            inside(n, bvh.triangles[i].v2));
            }
            continue;
        }
        ASSERT_LT(n.axis, 3);
        for (uint32_t c = n.first; c < n.first + 2; ++c) {
            ASSERT_LT(c, bvh.node_count());
            EXPECT_TRUE(inside(n, bvh.nodes[c].lo) && inside(n, bvh.nodes[c].hi));
            todo.push_back({c, it.depth + 1});
        }
    }
    EXPECT_LT(max_depth, bvh_max_depth);
    for (int k : seen) EXPECT_EQ(k, 1);
    // A full binary tree: 2 leaves - 1 nodes, at most 2 n - 1.
    size_t leaves = 0;
    for (const BvhNode& n : bvh.nodes) leaves += n.count > 0;
    EXPECT_EQ(bvh.node_count(), 2 * leaves - 1);
}

// Rays in random directions from random points in [lo, hi], and rays aimed
// exactly at vertices and at points on edges (the cases a non-watertight
// test loses).
std::vector<Ray> probe_rays(const Soup& s, std::mt19937& rng, glm::vec3 lo, glm::vec3 hi, int count) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::uniform_int_distribution<size_t> pick(0, s.triangles.size() - 1);
    std::vector<Ray> rays;
    for (int i = 0; i < count; ++i) {
        Ray r;
        r.origin = lo + glm::vec3(u(rng), u(rng), u(rng)) * (hi - lo);
        const glm::uvec3 t = s.triangles[pick(rng)];
        const glm::vec3 a = s.positions[t.x], b = s.positions[t.y];
        switch (i % 4) {
            case 0: r.dir = random_unit(rng); break;
            case 1: r.dir = a - r.origin; break;                     // through a vertex
            case 2: r.dir = 0.5f * a + 0.5f * b - r.origin; break;   // through an edge's midpoint
            default: {
                const float w = u(rng);
                r.dir = (1.0f - w) * a + w * b - r.origin;            // through a random edge point
            }
        }
        rays.push_back(r);
    }
    return rays;
}

// ---------------------------------------------------------------------------

TEST(BvhLayout, NodeIs32BytesWithoutPadding) {
    static_assert(sizeof(BvhNode) == 32);
    static_assert(std::is_trivially_copyable_v<BvhNode>);
    EXPECT_EQ(offsetof(BvhNode, first), 12u);
    EXPECT_EQ(offsetof(BvhNode, hi), 16u);
    EXPECT_EQ(offsetof(BvhNode, count) + sizeof(uint16_t) + sizeof(uint16_t), 32u);
}

TEST(BvhTriangle, HitGivesTAndBarycentrics) {
    const glm::vec3 a(0, 0, 0), b(4, 0, 0), c(0, 2, 0);
    Ray r{{1, 0.5f, 3}, {0, 0, -2}};
    float t = -1, b1 = -1, b2 = -1;
    ASSERT_TRUE(intersect_triangle(r, a, b, c, t, b1, b2));
    EXPECT_FLOAT_EQ(t, 1.5f);      // t in units of dir: 3 / 2
    EXPECT_FLOAT_EQ(b1, 0.25f);    // x = 4 b1
    EXPECT_FLOAT_EQ(b2, 0.25f);    // y = 2 b2
    // Both faces; the range is exclusive at both ends.
    r = {{1, 0.5f, -3}, {0, 0, 1}};
    EXPECT_TRUE(intersect_triangle(r, a, b, c, t, b1, b2));
    EXPECT_FLOAT_EQ(t, 3.0f);
    r.tmax = 3.0f;
    EXPECT_FALSE(intersect_triangle(r, a, b, c, t, b1, b2));
    r = {{1, 0.5f, 0}, {0, 0, 1}};  // starts on the triangle: t = 0 is no hit
    EXPECT_FALSE(intersect_triangle(r, a, b, c, t, b1, b2));
    r = {{3, 1.5f, 1}, {0, 0, -1}};  // beside the hypotenuse
    EXPECT_FALSE(intersect_triangle(r, a, b, c, t, b1, b2));
}

TEST(BvhTriangle, SharedEdgeAndVertexNeverSlipThrough) {
    // A fan of six triangles around a shared centre vertex, in random tilted
    // planes at random scales and places; rays from random origins aimed at
    // the centre or at points of the shared spokes (as float arithmetic gives
    // them: on or beside the edge) must hit at least one triangle.
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    int tested = 0;
    for (int k = 0; k < 6000; ++k) {
        const glm::vec3 ex = random_unit(rng), ey = glm::normalize(glm::cross(ex, random_unit(rng)));
        const float scale = std::pow(10.0f, u(rng) * 6);
        // Off the origin by up to 10 times the size (further, and float
        // rounding of the vertices would fold the fan visibly).
        const glm::vec3 o = scale * glm::vec3(u(rng) * 10, u(rng) * 10, u(rng) * 10);
        auto P = [&](float x, float y) { return o + scale * (x * ex + y * ey); };
        const glm::vec3 m = P(0.1f * u(rng), 0.1f * u(rng));
        std::array<glm::vec3, 6> ring;
        for (int i = 0; i < 6; ++i) {
            const float a = 1.047f * i + 0.3f * u(rng);
            ring[i] = P(std::cos(a), std::sin(a));
        }
        const float w = (u(rng) + 1) / 2;
        const glm::vec3 target = k % 3 == 0 ? m : (1 - w) * m + w * ring[k % 6];
        Ray r;
        r.origin = target + scale * 3.0f * random_unit(rng);
        r.dir = target - r.origin;
        const glm::vec3 d = glm::normalize(r.dir);
        int hits = 0;
        bool grazing = false;
        for (int i = 0; i < 6; ++i) {
            const glm::vec3 &b = ring[i], &c = ring[(i + 1) % 6];
            // A ray (nearly) in the plane may miss them all; no other may.
            grazing |= std::abs(glm::dot(d, unit_face_normal(m, b, c))) < 1e-3f;
            float t, b1, b2;
            hits += intersect_triangle(r, m, b, c, t, b1, b2);
        }
        if (grazing) continue;
        ++tested;
        EXPECT_GE(hits, 1) << "ray slipped through the fan, k=" << k;
    }
    EXPECT_GT(tested, 5000);
}

TEST(BvhTriangle, ExactlyOnEdgeHitsBothAndZeroAreaNever) {
    const glm::vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0), d(1, 1, 0);
    float t, b1, b2;
    Ray r{{0.5f, 0.5f, 1}, {0, 0, -1}};  // exactly on the diagonal b-c
    EXPECT_TRUE(intersect_triangle(r, a, b, c, t, b1, b2));
    EXPECT_TRUE(intersect_triangle(r, b, d, c, t, b1, b2));
    r = {{1, 0, 1}, {0, 0, -1}};  // exactly on the vertex b
    EXPECT_TRUE(intersect_triangle(r, a, b, c, t, b1, b2));
    EXPECT_TRUE(intersect_triangle(r, b, d, c, t, b1, b2));
    EXPECT_FLOAT_EQ(b1, 0.0f);
    // Zero area: repeated vertex, collinear vertices — from any direction.
    std::mt19937 rng(3);
    for (int k = 0; k < 200; ++k) {
        r = {{0.5f, 0.25f, 0}, random_unit(rng)};
        r.origin -= r.dir;
        EXPECT_FALSE(intersect_triangle(r, a, b, b, t, b1, b2));
        EXPECT_FALSE(intersect_triangle(r, a, glm::vec3(1, 0.5f, 0), glm::vec3(3, 1.5f, 0), t, b1, b2));
    }
}

TEST(BvhTriangle, BadRaysHitNothing) {
    const glm::vec3 a(-1, -1, 0), b(1, -1, 0), c(0, 1, 0);
    float t = 7, b1 = 7, b2 = 7;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (const Ray& r : {Ray{{0, 0, 1}, {0, 0, 0}}, Ray{{0, 0, 1}, {0, 0, -0.0f}}, Ray{{0, 0, 1}, {nan, 0, -1}},
                         Ray{{nan, 0, 1}, {0, 0, -1}}, Ray{{0, 0, 1}, {0, 0, -INFINITY}},
                         Ray{{0, 0, 1}, {0, 0, -1}, nan}, Ray{{0, 0, 1}, {0, 0, -1}, -1.0f}}) {
        EXPECT_FALSE(intersect_triangle(r, a, b, c, t, b1, b2));
    }
    EXPECT_EQ(t, 7.0f);  // untouched on a miss
    // A subnormal direction still hits, at a huge but finite t.
    Ray r{{0, 0, 1e-30f}, {0, 0, -1e-44f}};
    ASSERT_TRUE(intersect_triangle(r, a, b, c, t, b1, b2));
    EXPECT_TRUE(std::isfinite(t) && t > 1e13f);
}

TEST(BvhBruteForce, ClosestAndOccludedMatchOnManyRays) {
    // A sphere, a cube inside it and a soup of random triangles crossing both.
    Soup s = welded_sphere(24, 12, 2.0f, {0, 0, 0});
    const Soup cube = grid_cube(3, {-0.7f, -0.5f, -0.6f}, 1.1f);
    for (const glm::uvec3& t : cube.triangles) {
        const auto base = static_cast<uint32_t>(s.positions.size());
        s.triangles.push_back({base + t.x, base + t.y, base + t.z});
    }
    s.positions.insert(s.positions.end(), cube.positions.begin(), cube.positions.end());
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-2.5f, 2.5f);
    for (int i = 0; i < 300; ++i) {
        const auto base = static_cast<uint32_t>(s.positions.size());
        const glm::vec3 c(u(rng), u(rng), u(rng));
        for (int k = 0; k < 3; ++k) s.positions.push_back(c + 0.3f * random_unit(rng));
        s.triangles.push_back({base, base + 1, base + 2});
    }
    const Bvh bvh = build_bvh(s.positions, s.triangles);
    check_structure(bvh, s.triangles.size());
    std::uniform_real_distribution<float> tm(0.1f, 6.0f);
    std::uniform_int_distribution<uint32_t> any(0, static_cast<uint32_t>(s.triangles.size() - 1));
    int hits = 0;
    for (Ray r : probe_rays(s, rng, glm::vec3(-3), glm::vec3(3), 6000)) {
        if (any(rng) % 3 == 0) r.tmax = tm(rng) * glm::length(r.dir);
        if (any(rng) % 4 == 0) r.ignore = any(rng);
        RayHit got{}, want{};
        const bool g = intersect_closest(bvh, r, got);
        const bool w = brute_closest(s, r, want);
        ASSERT_EQ(g, w);
        ASSERT_EQ(occluded(bvh, r), w);
        if (!g) continue;
        ++hits;
        ASSERT_EQ(got.triangle, want.triangle);
        ASSERT_EQ(got.t, want.t);
        ASSERT_EQ(got.b1, want.b1);
        ASSERT_EQ(got.b2, want.b2);
        ASSERT_NE(got.triangle, r.ignore);
    }
    EXPECT_GT(hits, 3000);
}

TEST(BvhWatertight, RaysFromInsideClosedMeshesNeverEscape) {
    struct Case { const char* name; Soup mesh; glm::vec3 lo, hi; };
    const glm::vec3 far(1e6f, -1e6f, 1e6f);
    std::vector<Case> cases;
    cases.push_back({"sphere", welded_sphere(64, 32, 1.0f, {0, 0, 0}), glm::vec3(-0.55f), glm::vec3(0.55f)});
    cases.push_back({"cube", grid_cube(1, glm::vec3(-1), 2.0f), glm::vec3(-0.999f), glm::vec3(0.999f)});
    cases.push_back({"fine cube", grid_cube(16, {-0.3f, 0.1f, -2.0f}, 3.0f), {-0.29f, 0.11f, -1.99f},
                     {2.69f, 3.09f, 0.99f}});
    cases.push_back({"cube at 1e6", grid_cube(8, far, 64.0f), far + 0.1f, far + 63.9f});
    cases.push_back({"sphere at 1e6", welded_sphere(48, 24, 100.0f, far), far - 50.0f, far + 50.0f});
    std::mt19937 rng(5);
    for (const Case& c : cases) {
        const Bvh bvh = build_bvh(c.mesh.positions, c.mesh.triangles);
        int escaped = 0, total = 0;
        for (const Ray& r : probe_rays(c.mesh, rng, c.lo, c.hi, 20000)) {
            RayHit h;
            const bool hit = intersect_closest(bvh, r, h);
            escaped += !hit || !occluded(bvh, r);
            ++total;
            if (hit) {
                ASSERT_TRUE(std::isfinite(h.t) && h.t > 0);
            }
        }
        EXPECT_EQ(escaped, 0) << c.name << ": " << escaped << " of " << total << " rays escaped";
    }
}

TEST(BvhOffset, GrazingRaysLeavingASurfaceReHitNothing) {
    // Convex meshes at three scales: a ray leaving a face outwards lies
    // strictly outside that face's plane, so it cannot hit the mesh again —
    // unless its origin is not really above the surface (acne).
    std::mt19937 rng(9);
    for (const float scale : {1e-6f, 1.0f, 1e6f}) {
        for (const glm::vec3 centre : {glm::vec3(0), glm::vec3(3, -2, 1) * scale}) {
            const Soup s = welded_sphere(32, 16, scale, centre);
            const Bvh bvh = build_bvh(s.positions, s.triangles);
            int rehit = 0, rehit_ignoring = 0, hits = 0;
            for (int i = 0; i < 3000; ++i) {
                // Hit the sphere from outside.
                Ray in;
                in.origin = centre + 3.0f * scale * random_unit(rng);
                in.dir = centre + 0.5f * scale * random_unit(rng) - in.origin;
                RayHit h;
                if (!intersect_closest(bvh, in, h)) continue;
                ++hits;
                const glm::vec3 n = face_normal(s, h.triangle);
                const glm::vec3 p = hit_point(s, h);
                // Leave at a grazing angle: a tangent plus a tiny outward part.
                const glm::vec3 tangent = glm::normalize(glm::cross(n, random_unit(rng)));
                const float lift = std::pow(10.0f, -1.0f - 4.0f * std::uniform_real_distribution<float>(0, 1)(rng));
                Ray out;
                out.origin = offset_ray_origin(p, n);
                out.dir = tangent + lift * n;
                ASSERT_TRUE(finite3(out.origin));
                rehit += occluded(bvh, out);
                out.ignore = h.triangle;
                rehit_ignoring += occluded(bvh, out);
                // And straight back out along the normal.
                out.dir = n;
                out.ignore = no_triangle;
                rehit += occluded(bvh, out);
            }
            EXPECT_GT(hits, 2000);
            EXPECT_EQ(rehit, 0) << "scale " << scale;
            EXPECT_EQ(rehit_ignoring, 0) << "scale " << scale;
        }
    }
}

TEST(BvhOffset, WithoutTheOffsetRaysDoReHit) {
    // The test above can fail: from the raw hit point, grazing rays re-hit
    // the surface they start on.
    std::mt19937 rng(10);
    const Soup s = welded_sphere(32, 16, 1e6f, {2e6f, 0, 0});
    const Bvh bvh = build_bvh(s.positions, s.triangles);
    int rehit = 0;
    for (int i = 0; i < 2000; ++i) {
        Ray in{{2e6f, 0, 0}, random_unit(rng)};
        in.origin += 3e6f * in.dir;
        in.dir = -in.dir;
        RayHit h;
        if (!intersect_closest(bvh, in, h)) continue;
        const glm::vec3 n = face_normal(s, h.triangle);
        Ray out{hit_point(s, h), glm::normalize(glm::cross(n, random_unit(rng))) + 1e-4f * n};
        rehit += occluded(bvh, out);
    }
    EXPECT_GT(rehit, 20);
}

TEST(BvhOffset, ContactShadowIsNotLost) {
    // A wall standing on a floor. A point on the floor right next to the
    // wall, the light behind the wall just above the floor: the offset origin
    // must stay below the wall's top and in front of it.
    for (const float scale : {1.0f, 1e6f}) {
        for (const glm::vec3 at : {glm::vec3(0), glm::vec3(1, 2, 1) * scale}) {
            Soup s;
            const float L = 10 * scale, H = scale;
            s.positions = {at + glm::vec3(-L, -L, 0), at + glm::vec3(L, -L, 0), at + glm::vec3(L, L, 0),
                           at + glm::vec3(-L, L, 0),  // floor z = at.z
                           at + glm::vec3(0, -L, 0), at + glm::vec3(0, L, 0), at + glm::vec3(0, L, H),
                           at + glm::vec3(0, -L, H)};  // wall x = at.x, touching the floor
            s.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}};
            const Bvh bvh = build_bvh(s.positions, s.triangles);
            std::mt19937 rng(2);
            std::uniform_real_distribution<float> u(0.0f, 1.0f);
            int lit = 0;
            for (int i = 0; i < 500; ++i) {
                // Hit the floor from above at x in (0, 0.01) scale.
                const glm::vec3 target = at + glm::vec3(0.01f * scale * (0.05f + u(rng)), (u(rng) - 0.5f) * L, 0);
                Ray down{target + glm::vec3(0.3f, 0.1f, 1.0f) * scale, glm::vec3(-0.3f, -0.1f, -1.0f) * scale};
                RayHit h;
                ASSERT_TRUE(intersect_closest(bvh, down, h));
                ASSERT_LT(h.triangle, 2u);
                const glm::vec3 p = hit_point(s, h);
                const glm::vec3 light = at + glm::vec3(-0.5f * scale, p.y - at.y, 0.2f * H);
                Ray shadow{offset_ray_origin(p, {0, 0, 1}), {}, 1.0f, h.triangle};
                shadow.dir = light - shadow.origin;
                lit += !occluded(bvh, shadow);
            }
            EXPECT_EQ(lit, 0) << "scale " << scale;
        }
    }
}

TEST(BvhOffset, MovesAlongTheNormalAndIsSafe) {
    const glm::vec3 p(1.5f, -2.0f, 0.01f);
    const glm::vec3 q = offset_ray_origin(p, {0, 0, 1});
    EXPECT_EQ(q.x, p.x);
    EXPECT_EQ(q.y, p.y);
    EXPECT_GT(q.z, p.z);
    const glm::vec3 r = offset_ray_origin(p, {-3, 4, 0});  // not unit: normalised
    EXPECT_LT(r.x, p.x);
    EXPECT_GT(r.y, p.y);  // -2 moves towards 0
    EXPECT_EQ(r.z, p.z);
    EXPECT_EQ(offset_ray_origin(p, glm::vec3(0)), p);
    EXPECT_EQ(offset_ray_origin(p, glm::vec3(NAN, 0, 1)), p);
    // A subnormal normal is normalised like any other.
    EXPECT_EQ(offset_ray_origin(p, glm::vec3(1e-40f, 0, 0)), offset_ray_origin(p, {1, 0, 0}));
    const glm::vec3 big = offset_ray_origin(glm::vec3(FLT_MAX), {1, 1, 1});
    EXPECT_TRUE(finite3(big));
}

// The offset written with branches, as it was before the one-lane form
// (ray_offset.hpp): unit_vector in double, then per axis an int64 step of
// the bits or the absolute offset near 0.
glm::vec3 branchy_offset(glm::vec3 p, glm::vec3 g) {
    glm::dvec3 unit;
    if (!unit_vector(glm::dvec3(g), unit) || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        return p;
    const glm::vec3 n(unit);
    glm::vec3 out;
    for (int i = 0; i < 3; ++i) {
        const auto ulps = static_cast<int32_t>(256.0f * n[i]);
        uint32_t bits = std::bit_cast<uint32_t>(p[i]);
        const int64_t magnitude = static_cast<int64_t>(bits & 0x7fffffffu) + (p[i] < 0.0f ? -ulps : ulps);
        bits = (bits & 0x80000000u) | static_cast<uint32_t>(std::clamp<int64_t>(magnitude, 0, 0x7f7fffff));
        out[i] = std::abs(p[i]) < 1.0f / 32.0f ? p[i] + (1.0f / 65536.0f) * n[i] : std::bit_cast<float>(bits);
    }
    return out;
}

// offset_ray_origins (the block's span) and offset_ray_origin give the bits
// of the branchy form, on random points and normals of every scale and on
// the edge cases: zero, subnormal, huge and NaN normals, NaN/Inf points,
// points near 0 and at FLT_MAX.
TEST(BvhOffset, SpanAndScalarMatchTheBranchyForm) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f), e(-30.0f, 30.0f);
    std::vector<glm::vec3> ps, gs;
    for (int k = 0; k < 997; ++k) {
        ps.push_back(glm::vec3(u(rng), u(rng), u(rng)) * std::pow(10.0f, e(rng)));
        gs.push_back(glm::vec3(u(rng), u(rng), u(rng)) * std::pow(10.0f, e(rng)));
    }
    const float inf = INFINITY, nan = NAN;
    const glm::vec3 odd_p[] = {{0, 0, 0}, {1e-3f, -1e-3f, 0.03125f}, {FLT_MAX, -FLT_MAX, 1}, {nan, 0, 0}, {0, inf, 0}};
    const glm::vec3 odd_g[] = {{0, 0, 0}, {1e-40f, 0, 0}, {FLT_MAX, FLT_MAX, FLT_MAX}, {nan, 0, 1}, {0, -inf, 0},
                               {0, 0, -1}, {1, 1, 1}};
    for (glm::vec3 p : odd_p)
        for (glm::vec3 g : odd_g) ps.push_back(p), gs.push_back(g);
    const int n = static_cast<int>(ps.size());
    std::vector<float> px(n), py(n), pz(n), gx(n), gy(n), gz(n), ox(n), oy(n), oz(n);
    for (int k = 0; k < n; ++k) px[k] = ps[k].x, py[k] = ps[k].y, pz[k] = ps[k].z, gx[k] = gs[k].x, gy[k] = gs[k].y, gz[k] = gs[k].z;
    offset_ray_origins(n, px.data(), py.data(), pz.data(), gx.data(), gy.data(), gz.data(), ox.data(), oy.data(), oz.data());
    const auto bits = [](glm::vec3 v) { return std::array<uint32_t, 3>{std::bit_cast<uint32_t>(v.x), std::bit_cast<uint32_t>(v.y), std::bit_cast<uint32_t>(v.z)}; };
    for (int k = 0; k < n; ++k) {
        const glm::vec3 want = branchy_offset(ps[k], gs[k]);
        ASSERT_EQ(bits(offset_ray_origin(ps[k], gs[k])), bits(want)) << k;
        ASSERT_EQ(bits({ox[k], oy[k], oz[k]}), bits(want)) << k;
        glm::vec3 with_g, against_g;
        offset_ray_origin_pair(ps[k], gs[k], with_g, against_g);
        ASSERT_EQ(bits(with_g), bits(want)) << k;
        ASSERT_EQ(bits(against_g), bits(branchy_offset(ps[k], -gs[k]))) << k;
    }
}

TEST(BvhDeterminism, TwoBuildsAreBitIdentical) {
    const Mesh m = make_uv_sphere_with_about(20000);
    std::vector<glm::vec3> pos = m.positions;
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(-1e-3f, 1e-3f);
    for (glm::vec3& p : pos) p += glm::vec3(u(rng), u(rng), u(rng));  // no symmetric ties to hide behind
    const Bvh a = build_bvh(pos, m.triangles), b = build_bvh(pos, m.triangles);
    ASSERT_EQ(a.node_count(), b.node_count());
    ASSERT_EQ(a.triangle_count(), b.triangle_count());
    EXPECT_EQ(std::memcmp(a.nodes.data(), b.nodes.data(), a.node_count() * sizeof(BvhNode)), 0);
    EXPECT_EQ(std::memcmp(a.triangles.data(), b.triangles.data(), a.triangle_count() * sizeof(BvhTriangle)), 0);
    EXPECT_EQ(a.triangle_ids, b.triangle_ids);
    check_structure(a, m.triangles.size());
}

TEST(BvhDegenerate, EmptyOneCollinearNanHuge) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    Ray down{{0.2f, 0.2f, 5}, {0, 0, -1}};
    RayHit h;
    // Empty.
    Bvh e = build_bvh({}, {});
    EXPECT_TRUE(e.empty());
    EXPECT_FALSE(intersect_closest(e, down, h));
    EXPECT_FALSE(occluded(e, down));
    // One triangle.
    std::vector<glm::vec3> pos{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    Bvh one = build_bvh(pos, {{0, 1, 2}});
    check_structure(one, 1);
    ASSERT_TRUE(intersect_closest(one, down, h));
    EXPECT_EQ(h.triangle, 0u);
    EXPECT_FLOAT_EQ(h.t, 5.0f);
    down.ignore = 0;
    EXPECT_FALSE(intersect_closest(one, down, h));
    EXPECT_FALSE(occluded(one, down));
    down.ignore = no_triangle;
    // All collinear or repeated: nothing in the tree, nothing hit.
    std::vector<glm::vec3> line;
    std::vector<glm::uvec3> tris;
    for (int i = 0; i < 50; ++i) line.push_back({float(i), 2.0f * i, 3.0f * i});
    for (uint32_t i = 0; i + 2 < 50; ++i) tris.push_back({i, i + 1, i + 2}), tris.push_back({i, i, i + 1});
    Bvh col = build_bvh(line, tris);
    EXPECT_TRUE(col.empty());
    std::mt19937 rng(4);
    for (int i = 0; i < 100; ++i) EXPECT_FALSE(occluded(col, {glm::vec3(10, 20, 30) - random_unit(rng) * 5.0f, random_unit(rng)}));
    // A NaN vertex, an infinite one, an index out of range: those triangles
    // are left out, the rest work.
    pos = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {nan, 0, 0}, {0, INFINITY, 0}};
    Bvh bad = build_bvh(pos, {{3, 1, 2}, {0, 4, 2}, {0, 1, 9}, {0, 1, 2}});
    check_structure(bad, 1);
    ASSERT_TRUE(intersect_closest(bad, down, h));
    EXPECT_EQ(h.triangle, 3u);
    for (const BvhNode& n : bad.nodes) EXPECT_TRUE(finite3(n.lo) && finite3(n.hi));
    // Coordinates of 1e30 (products overflow float; edge functions do not).
    pos = {{-1e30f, -1e30f, 1e30f}, {3e30f, -1e30f, 1e30f}, {-1e30f, 3e30f, 1e30f}, {-3e38f, -3e38f, -3e38f},
           {3e38f, -3e38f, -3e38f}, {0, 3e38f, -3e38f}};
    Bvh huge = build_bvh(pos, {{0, 1, 2}, {3, 4, 5}});
    check_structure(huge, 2);
    ASSERT_TRUE(intersect_closest(huge, {{0, 0, 0}, {0, 0, 1}}, h));
    EXPECT_EQ(h.triangle, 0u);
    EXPECT_FLOAT_EQ(h.t, 1e30f);
    EXPECT_FLOAT_EQ(h.b1, 0.25f);
    EXPECT_FLOAT_EQ(h.b2, 0.25f);
    ASSERT_TRUE(intersect_closest(huge, {{0, 0, 0}, {0, 0, -1}}, h));
    EXPECT_EQ(h.triangle, 1u);
    EXPECT_FLOAT_EQ(h.t, 3e38f);
    // Many identical triangles (coincident centroids: the median fallback).
    std::vector<glm::uvec3> same(1000, glm::uvec3(0, 1, 2));
    pos = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    Bvh stack = build_bvh(pos, same);
    check_structure(stack, 1000);
    ASSERT_TRUE(intersect_closest(stack, down, h));
    EXPECT_EQ(h.triangle, 0u);
}

TEST(BvhTies, EqualTGoesToTheLowerIndexWhateverTheOrder) {
    // Copies of one triangle among others: the lowest copy index wins, for
    // every ray and whatever the mesh order (which changes the tree).
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    Soup s;
    for (int i = 0; i < 400; ++i) {
        const auto base = static_cast<uint32_t>(s.positions.size());
        const glm::vec3 c(u(rng) * 3, u(rng) * 3, u(rng) * 3);
        for (int k = 0; k < 3; ++k) s.positions.push_back(c + 0.4f * random_unit(rng));
        s.triangles.push_back({base, base + 1, base + 2});
    }
    const glm::uvec3 copy = s.triangles[17];
    for (int k = 0; k < 5; ++k) s.triangles.push_back(copy);
    s.triangles.push_back({copy.y, copy.z, copy.x});  // the same triangle, rotated
    const Bvh bvh = build_bvh(s.positions, s.triangles);
    const glm::vec3 a = s.positions[copy.x], b = s.positions[copy.y], c = s.positions[copy.z];
    int ties = 0;
    for (int i = 0; i < 500; ++i) {
        const float w1 = (u(rng) + 1) / 3, w2 = (u(rng) + 1) / 3;
        const glm::vec3 target = a + w1 * (b - a) + w2 * (c - a);
        Ray r{target + 5.0f * random_unit(rng), {}};
        r.dir = target - r.origin;
        RayHit got, want;
        const bool g = intersect_closest(bvh, r, got);
        ASSERT_EQ(g, brute_closest(s, r, want));
        if (!g) continue;
        EXPECT_EQ(got.triangle, want.triangle);
        if (got.triangle == 17) ++ties;
        EXPECT_NE(got.triangle, 400u);
    }
    EXPECT_GT(ties, 100);
}

// ---------------------------------------------------------------------------
// The 8-wide tree and the batched queries.

// Every valid triangle in some packet lane, every lane a triangle of its leaf,
// each wide child's box inside its parent's and around its packet.
void check_wide(const Bvh& bvh) {
    ASSERT_EQ(bvh.wide.empty(), bvh.nodes.empty());
    size_t leaves = 0;
    for (const BvhNode& n : bvh.nodes) leaves += n.count > 0;
    ASSERT_EQ(bvh.packets.size(), leaves);
    std::vector<int> seen(bvh.triangle_ids.size() + 1, 0);
    std::map<uint32_t, size_t> slot_of;
    for (size_t i = 0; i < bvh.triangle_ids.size(); ++i) slot_of[bvh.triangle_ids[i]] = i;
    for (const BvhWideNode& w : bvh.wide) {
        ASSERT_GE(w.count, 1u);
        ASSERT_LE(w.count, static_cast<uint32_t>(bvh_width));
        for (int c = 0; c < bvh_width; ++c) {
            // Slots from count on are empty (+inf lo, -inf hi), the others hold a box.
            ASSERT_EQ(c >= static_cast<int>(w.count), w.bounds[0][0][c] > w.bounds[1][0][c]) << c;
            if (c >= static_cast<int>(w.count)) {
                for (int a = 0; a < 3; ++a) {
                    ASSERT_EQ(w.bounds[0][a][c], INFINITY);
                    ASSERT_EQ(w.bounds[1][a][c], -INFINITY);
                }
                continue;
            }
            const uint32_t ref = w.child[c];
            if (!(ref & bvh_leaf_bit)) {
                ASSERT_LT(ref, bvh.wide.size());
                continue;
            }
            const BvhPacket& p = bvh.packets.at(ref & ~bvh_leaf_bit);
            uint32_t last = no_triangle;
            for (int lane = 0; lane < 4; ++lane) {
                ASSERT_TRUE(slot_of.count(p.id[lane]));
                if (p.id[lane] != last) ++seen[slot_of[p.id[lane]]];
                last = p.id[lane];
                for (int k = 0; k < 3; ++k)
                    for (int a = 0; a < 3; ++a) {
                        EXPECT_LE(w.bounds[0][a][c], p.v[k][a][lane]);
                        EXPECT_GE(w.bounds[1][a][c], p.v[k][a][lane]);
                    }
            }
        }
    }
    for (size_t i = 0; i < bvh.triangle_ids.size(); ++i) EXPECT_EQ(seen[i], 1) << i;
}

// The batch against the single queries, bit for bit (hits as raw bytes).
void expect_batch_matches_single(const Bvh& bvh, const std::vector<Ray>& rays) {
    std::vector<RayHit> hits(rays.size());
    std::vector<uint8_t> blocked(rays.size(), 7);
    intersect_closest(bvh, rays, hits);
    occluded(bvh, rays, blocked);
    for (size_t i = 0; i < rays.size(); ++i) {
        RayHit want{};
        const bool w = intersect_closest(bvh, rays[i], want);
        ASSERT_EQ(std::memcmp(&hits[i], &want, sizeof want), 0) << "ray " << i;
        ASSERT_EQ(hits[i].triangle != no_triangle, w) << "ray " << i;
        ASSERT_EQ(blocked[i], occluded(bvh, rays[i]) ? 1 : 0) << "ray " << i;
    }
}

// Shadow rays from a grid of floor points to one point light: the coherent
// case the batch is made for.
std::vector<Ray> floor_to_light(float floor_y, glm::vec3 light, int nx, int nz, float half) {
    std::vector<Ray> rays;
    for (int j = 0; j < nz; ++j)
        for (int i = 0; i < nx; ++i) {
            Ray r;
            r.origin = {-half + 2 * half * (i + 0.5f) / nx, floor_y, -half + 2 * half * (j + 0.5f) / nz};
            r.dir = light - r.origin;
            r.tmax = 1.0f - 1e-4f;
            rays.push_back(r);
        }
    return rays;
}

TEST(BvhWide, CollapsedTreeHoldsEveryTriangleOnce) {
    for (int64_t n : {1, 3, 5, 2000, 30000}) {
        const Mesh m = make_uv_sphere_with_about(n);
        const Bvh bvh = build_bvh(m.positions, m.triangles);
        check_wide(bvh);
    }
    const Bvh one = build_bvh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
    check_wide(one);
    EXPECT_EQ(one.wide.size(), 1u);
    EXPECT_TRUE(build_bvh({}, {}).wide.empty());
}

// Small soups of 1..40 random triangles: leaves of 1 to 4 triangles (a
// partial leaf repeats its last lane), wide nodes of every child count 1..8
// with their empty slots; closest hit and occlusion against brute force and
// the batches against the single queries.
TEST(BvhWide, EveryNodeFillAgreesWithBruteForce) {
    std::mt19937 rng(31);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::array<int, bvh_width + 1> fills{};
    for (int n = 1; n <= 40; ++n) {
        Soup s;
        for (int i = 0; i < n; ++i) {
            const auto base = static_cast<uint32_t>(s.positions.size());
            const glm::vec3 c(u(rng) * 2, u(rng) * 2, u(rng) * 2);
            for (int k = 0; k < 3; ++k) s.positions.push_back(c + 0.5f * random_unit(rng));
            s.triangles.push_back({base, base + 1, base + 2});
        }
        const Bvh bvh = build_bvh(s.positions, s.triangles);
        check_wide(bvh);
        for (const BvhWideNode& w : bvh.wide) ++fills[w.count];
        std::vector<Ray> rays = probe_rays(s, rng, glm::vec3(-3), glm::vec3(3), 200);
        for (const Ray& r : rays) {
            RayHit got, want;
            ASSERT_EQ(intersect_closest(bvh, r, got), brute_closest(s, r, want)) << n;
            if (want.triangle == no_triangle) continue;
            EXPECT_EQ(got.triangle, want.triangle) << n;
            EXPECT_EQ(got.t, want.t) << n;
            EXPECT_TRUE(occluded(bvh, r)) << n;
        }
        expect_batch_matches_single(bvh, rays);
    }
    for (int c = 1; c <= bvh_width; ++c) EXPECT_GT(fills[c], 0) << "no node with " << c << " children";
}

// Copies of one triangle, 41 apart in index, each after a cluster of
// triangles at one corner of a cube: rays through it tie in t across
// leaves (children of a wide node), and the lowest index wins in the single
// and the batched query alike.
// What the single closest hit prefetches at each node goes by the tree's
// size (child_prefetch): nothing on a 1k sphere, the leaf children on a 30k
// one (its nodes fit in the L2, not the whole tree), every child on a 100k
// one. Each path gives the brute-force answers, ignored triangle and tmax
// included.
void expect_brute_force_answers(const Mesh& m, const Bvh& bvh, int rays) {
    const Soup s{m.positions, m.triangles};
    std::mt19937 rng(5);
    std::uniform_int_distribution<uint32_t> any(0, static_cast<uint32_t>(m.triangles.size() - 1));
    int hits = 0;
    for (int i = 0; i < rays; ++i) {
        Ray r;
        r.origin = (i % 2 ? 0.9f : 3.0f) * random_unit(rng);
        r.dir = random_unit(rng);
        if (i % 3 == 0) r.tmax = 0.5f;
        if (i % 4 == 0) r.ignore = any(rng);
        RayHit got{}, want{};
        const bool g = intersect_closest(bvh, r, got);
        ASSERT_EQ(g, brute_closest(s, r, want)) << i;
        ASSERT_EQ(occluded(bvh, r), g) << i;
        if (!g) continue;
        ++hits;
        ASSERT_EQ(got.triangle, want.triangle) << i;
        ASSERT_EQ(got.t, want.t) << i;
        ASSERT_EQ(got.b1, want.b1) << i;
        ASSERT_EQ(got.b2, want.b2) << i;
    }
    EXPECT_GT(hits, rays * 3 / 8);  // the inside rays hit unless tmax or ignore cuts them
}

TEST(BvhWide, EachChildPrefetchPathAgreesWithBruteForce) {
    const std::tuple<int64_t, simd::ChildPrefetch, int> cases[] = {
        {1000, simd::ChildPrefetch::none, 400}, {30000, simd::ChildPrefetch::leaves, 400}, {100000, simd::ChildPrefetch::all, 150}};
    for (const auto& [triangles, mode, rays] : cases) {
        const Mesh m = make_uv_sphere_with_about(triangles);
        const Bvh bvh = build_bvh(m.positions, m.triangles);
        ASSERT_EQ(simd::child_prefetch(bvh), mode) << triangles;
        expect_brute_force_answers(m, bvh, rays);
    }
}

TEST(BvhWide, TiesAcrossChildrenGoToTheLowerIndex) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    Soup s;
    s.positions = {{-0.5f, -0.5f, 0.0f}, {0.5f, -0.5f, 0.0f}, {0.0f, 0.5f, 0.0f}};
    for (int corner = 0; corner < 8; ++corner) {
        const glm::vec3 c(corner & 1 ? 3.0f : -3.0f, corner & 2 ? 3.0f : -3.0f, corner & 4 ? 3.0f : -3.0f);
        for (int i = 0; i < 40; ++i) {
            const auto base = static_cast<uint32_t>(s.positions.size());
            for (int k = 0; k < 3; ++k) s.positions.push_back(c + 0.3f * glm::vec3(u(rng), u(rng), u(rng)));
            s.triangles.push_back({base, base + 1, base + 2});
        }
        s.triangles.push_back({0, 1, 2});  // the shared triangle, once per corner cluster
    }
    const Bvh bvh = build_bvh(s.positions, s.triangles);
    check_wide(bvh);
    size_t leaves_with_a_copy = 0;
    for (const BvhPacket& p : bvh.packets) {
        bool has = false;
        for (int lane = 0; lane < 4; ++lane) has |= s.triangles[p.id[lane]] == glm::uvec3(0, 1, 2);
        leaves_with_a_copy += has;
    }
    // The 8 copies share one centroid, so the build keeps them together:
    // two full leaves, two children of one node. The tie is decided across
    // them, not inside one packet.
    EXPECT_GE(leaves_with_a_copy, 2u);
    std::vector<Ray> rays;
    for (int i = 0; i < 300; ++i) {
        const glm::vec3 target(0.15f * u(rng), 0.2f * u(rng) - 0.1f, 0.0f);  // inside the triangle
        Ray r;
        r.origin = target + glm::vec3(0.2f * u(rng), 0.2f * u(rng), i % 2 ? 2.0f : -2.0f);
        r.dir = target - r.origin;
        rays.push_back(r);
    }
    for (const Ray& r : rays) {
        RayHit got, want;
        ASSERT_TRUE(intersect_closest(bvh, r, got));
        ASSERT_TRUE(brute_closest(s, r, want));
        EXPECT_EQ(got.triangle, 40u);  // the first copy
        EXPECT_EQ(std::memcmp(&got, &want, sizeof got), 0);
    }
    expect_batch_matches_single(bvh, rays);
}

// The closest-hit limit's next float up (a bit increment) is
// std::nextafter(t, +inf) for every positive finite t.
TEST(BvhWide, NextFloatUpIsNextafter) {
    std::vector<float> ts{FLT_TRUE_MIN, 2 * FLT_TRUE_MIN, FLT_MIN, 1e-30f, 0.5f, 1.0f, 3.0f, 1e30f, FLT_MAX};
    std::mt19937 rng(2);
    std::uniform_int_distribution<uint32_t> bits(1u, 0x7f7fffffu);
    for (int i = 0; i < 100000; ++i) ts.push_back(std::bit_cast<float>(bits(rng)));
    for (const float t : ts)
        ASSERT_EQ(std::bit_cast<uint32_t>(simd::next_float_up(t)), std::bit_cast<uint32_t>(std::nextafter(t, INFINITY)))
            << t;
}

// The segment-box cull's next float above and below (bit steps, zero to the
// least subnormal) are std::nextafter(x, +inf) and (x, -inf) for every
// finite x of either sign, zeros and subnormals included.
TEST(BvhWide, NextFloatAboveAndBelowAreNextafter) {
    std::vector<float> xs{0.0f, -0.0f, FLT_TRUE_MIN, -FLT_TRUE_MIN, FLT_MIN, -FLT_MIN, 1.0f, -1.0f, FLT_MAX, -FLT_MAX};
    std::mt19937 rng(3);
    std::uniform_int_distribution<uint32_t> bits(0u, 0x7f7fffffu);
    for (int i = 0; i < 100000; ++i) xs.push_back(std::bit_cast<float>(bits(rng) | (i % 2 ? 0x80000000u : 0u)));
    for (const float x : xs) {
        ASSERT_EQ(std::bit_cast<uint32_t>(simd::next_float_above(x)), std::bit_cast<uint32_t>(std::nextafter(x, INFINITY)))
            << x;
        ASSERT_EQ(std::bit_cast<uint32_t>(simd::next_float_below(x)),
                  std::bit_cast<uint32_t>(std::nextafter(x, -INFINITY)))
            << x;
    }
}

// The sheared space's axes (make_shear, now without branches) follow the
// rule as it was written with branches: kz the largest |dir| component
// (ties to the lower axis), kx, ky the next two cyclically, swapped where
// dir_kz < 0. Every sign and tie pattern of components in {0, ±1, ±2}.
TEST(BvhWide, ShearAxesFollowTheBranchyRule) {
    const float values[] = {-2.0f, -1.0f, -0.0f, 0.0f, 1.0f, 2.0f};
    int checked = 0;
    for (float x : values)
        for (float y : values)
            for (float z : values) {
                Ray r;
                r.dir = {x, y, z};
                watertight::RayShear sh;
                const bool ok = watertight::make_shear(r, sh);
                ASSERT_EQ(ok, x != 0.0f || y != 0.0f || z != 0.0f);
                if (!ok) continue;
                const glm::vec3 ad = glm::abs(r.dir);
                const int kz = ad.x >= ad.y ? (ad.x >= ad.z ? 0 : 2) : (ad.y >= ad.z ? 1 : 2);
                int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
                if (r.dir[kz] < 0.0f) std::swap(kx, ky);
                EXPECT_EQ(sh.kz, kz) << x << " " << y << " " << z;
                EXPECT_EQ(sh.kx, kx) << x << " " << y << " " << z;
                EXPECT_EQ(sh.ky, ky) << x << " " << y << " " << z;
                ++checked;
            }
    EXPECT_EQ(checked, 6 * 6 * 6 - 8);
}

TEST(BvhBatch, MatchesSingleRaysOnRandomCoherentAndEdgeCases) {
    Soup s = welded_sphere(40, 20, 1.0f, {0, 0, 0});
    const Soup cube = grid_cube(4, {1.5f, -1.0f, -0.5f}, 1.0f);
    for (const glm::uvec3& t : cube.triangles) {
        const auto base = static_cast<uint32_t>(s.positions.size());
        s.triangles.push_back({base + t.x, base + t.y, base + t.z});
    }
    s.positions.insert(s.positions.end(), cube.positions.begin(), cube.positions.end());
    const Bvh bvh = build_bvh(s.positions, s.triangles);
    check_wide(bvh);
    std::mt19937 rng(21);
    std::uniform_int_distribution<uint32_t> any(0, static_cast<uint32_t>(s.triangles.size() - 1));
    std::uniform_real_distribution<float> tm(0.0f, 4.0f);
    // Random, through vertices and along edges (shared by two triangles).
    std::vector<Ray> rays = probe_rays(s, rng, glm::vec3(-3), glm::vec3(3), 8000);
    for (Ray& r : rays) {
        if (any(rng) % 3 == 0) r.tmax = tm(rng) * glm::length(r.dir);
        if (any(rng) % 4 == 0) r.ignore = any(rng);
    }
    // Coherent shadow rays, from the floor and from the sphere's own surface.
    for (const Ray& r : floor_to_light(-1.0f, {2, 3, 1}, 120, 90, 4.0f)) rays.push_back(r);
    for (uint32_t t = 0; t < s.triangles.size(); t += 3) {
        const glm::uvec3 tri = s.triangles[t];
        Ray r;
        r.origin = (s.positions[tri.x] + s.positions[tri.y] + s.positions[tri.z]) / 3.0f;
        r.dir = glm::vec3(2, 3, 1) - r.origin;
        r.tmax = 1.0f - 1e-4f;
        r.ignore = t;
        rays.push_back(r);
    }
    // Bad rays: zero, NaN and infinite directions and origins, tmax 0,
    // negative or NaN, and huge coordinates.
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const Ray bad[] = {{{0, 0, 5}, {0, 0, 0}},          {{0, 0, 5}, {nan, 0, -1}},
                       {{nan, 0, 5}, {0, 0, -1}},       {{0, 0, INFINITY}, {0, 0, -1}},
                       {{0, 0, 5}, {0, 0, -INFINITY}},  {{0, 0, 5}, {0, 0, -1}, 0.0f},
                       {{0, 0, 5}, {0, 0, -1}, -1.0f},  {{0, 0, 5}, {0, 0, -1}, nan},
                       {{0, 0, 5}, {0, 0, -1}, 4.0f},   {{0, 0, 1e30f}, {0, 0, -1}},
                       {{1e30f, 1e30f, 1e30f}, {-1, -1, -1}}, {{0, 0, 0}, {1e-30f, 1e-38f, 1e-40f}},
                       {{0, 0, 5}, {0, 0, -1e30f}},     {{0.5f, 0, 0}, {0, 0, 1}}};
    for (const Ray& r : bad) rays.push_back(r);
    expect_batch_matches_single(bvh, rays);
    // And the single queries against brute force on the coherent rays (not
    // on the bad ones: a direction component so small that 1/d overflows
    // float, {1e-30, 1e-38, 1e-40} here, makes the slab test cull a box the
    // ray does cross; the binary traversal did the same).
    const size_t coherent_end = rays.size() - std::size(bad);
    for (size_t i = coherent_end - 2000; i < coherent_end; ++i) {
        RayHit got{}, want{};
        ASSERT_EQ(intersect_closest(bvh, rays[i], got), brute_closest(s, rays[i], want)) << i;
        ASSERT_EQ(std::memcmp(&got, &want, sizeof got), 0) << i;
    }
}

// Packets whose 8 rays share the sign of each direction component, so the
// batch culls children with the packet as intervals (bvh_packet.cpp): widely
// spread origins and directions (loose intervals), grazing rays along box
// faces, tiny direction components (1/dir near FLT_MAX, still finite),
// origins far out. Every ray's answer is the single query's, bit for bit.
TEST(BvhBatch, IntervalCullOfSameSignPacketsChangesNoAnswer) {
    Soup s = welded_sphere(30, 15, 1.0f, {0, 0, 0});
    const Soup cube = grid_cube(3, {-0.5f, -0.5f, 1.5f}, 1.0f);
    for (const glm::uvec3& t : cube.triangles) {
        const auto base = static_cast<uint32_t>(s.positions.size());
        s.triangles.push_back({base + t.x, base + t.y, base + t.z});
    }
    s.positions.insert(s.positions.end(), cube.positions.begin(), cube.positions.end());
    const Bvh bvh = build_bvh(s.positions, s.triangles);
    std::mt19937 rng(77);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<Ray> rays;
    for (int packet = 0; packet < 3000; ++packet) {
        const glm::vec3 sign(packet & 1 ? 1.0f : -1.0f, packet & 2 ? 1.0f : -1.0f, packet & 4 ? 1.0f : -1.0f);
        const float spread = packet % 3 == 0 ? 4.0f : 0.3f;
        const glm::vec3 base = -2.5f * sign + glm::vec3(u(rng), u(rng), u(rng)) - 0.5f;
        for (int k = 0; k < 8; ++k) {
            Ray r;
            r.origin = base + spread * (glm::vec3(u(rng), u(rng), u(rng)) - 0.5f);
            r.dir = sign * (glm::vec3(u(rng), u(rng), u(rng)) + 0.05f);
            if (packet % 5 == 0) r.dir[k % 3] = sign[k % 3] * 1e-38f;  // 1/dir ~ 1e38, finite
            if (packet % 7 == 0) r.origin.z = 1.5f;                      // on the cube's face plane
            if (packet % 11 == 0) r.origin *= 1e6f;                     // far out
            if (packet % 13 == 0) r.tmax = 2.0f * u(rng);
            rays.push_back(r);
        }
    }
    expect_batch_matches_single(bvh, rays);
    int hits = 0;
    for (const Ray& r : rays) {
        RayHit h;
        hits += intersect_closest(bvh, r, h);
    }
    EXPECT_GT(hits, 2000);  // the packets do reach the mesh
}

TEST(BvhBatch, EmptySpansEmptyTreeAndHugeScene) {
    const Bvh empty = build_bvh({}, {});
    std::vector<Ray> rays(3);
    std::vector<RayHit> hits(3, RayHit{1.0f, 5, 0.5f, 0.5f});
    std::vector<uint8_t> blocked(3, 1);
    intersect_closest(empty, rays, hits);
    occluded(empty, rays, blocked);
    for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(hits[i].triangle, no_triangle);
        EXPECT_EQ(blocked[i], 0);
    }
    const Mesh m = make_uv_sphere_with_about(500);
    const Bvh bvh = build_bvh(m.positions, m.triangles);
    intersect_closest(bvh, std::span<const Ray>(), std::span<RayHit>());
    occluded(bvh, std::span<const Ray>(), std::span<uint8_t>());
    // A closed sphere far from the origin: from inside, nothing escapes, in
    // batches as singly.
    const Soup far = welded_sphere(64, 32, 10.0f, {1e6f, -1e6f, 5e5f});
    const Bvh fb = build_bvh(far.positions, far.triangles);
    std::mt19937 rng(5);
    std::vector<Ray> inside;
    for (int i = 0; i < 4000; ++i) inside.push_back({glm::vec3(1e6f, -1e6f, 5e5f) + 5.0f * random_unit(rng), random_unit(rng)});
    expect_batch_matches_single(fb, inside);
    std::vector<uint8_t> b(inside.size());
    occluded(fb, inside, b);
    for (uint8_t x : b) EXPECT_EQ(x, 1);
}

// Batched occlusion checks watertight::can_hit up front and shears a ray
// only when it reaches a leaf: the two rules must agree on every ray (or a
// lane would be traced with a shear never made), and the answers must stay
// those of the single query when blocked and free rays, and rays that can
// hit nothing, alternate from one ray to the next (the last-blocker test
// is switched on and off all the time).
TEST(BvhBatch, LazyShearAgreesWithTheValidityRule) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const Ray bad[] = {{{0, 0, 5}, {0, 0, 0}},         {{0, 0, 5}, {nan, 0, -1}},     {{nan, 0, 5}, {0, 0, -1}},
                       {{0, 0, INFINITY}, {0, 0, -1}}, {{0, 0, 5}, {0, 0, -1}, 0.0f}, {{0, 0, 5}, {0, 0, -1}, nan},
                       {{0, 0, 5}, {0, 0, -1}, -1.0f}, {{0, 0, 5}, {-0.0f, 0.0f, -0.0f}},
                       {{0, 0, 0}, {1e-30f, 1e-38f, 1e-40f}}, {{0, 0, 5}, {0, 0, -1e30f}}};
    for (const Ray& r : bad) {
        watertight::RayShear sh;
        EXPECT_EQ(watertight::can_hit(r), watertight::make_shear(r, sh));
    }
    const Soup s = welded_sphere(24, 12, 1.0f, {0, 0, 0});
    const Bvh bvh = build_bvh(s.positions, s.triangles);
    std::vector<Ray> rays;
    const std::vector<Ray> floor = floor_to_light(-1.0f, {2, 3, 1}, 64, 48, 4.0f);
    for (size_t i = 0; i < floor.size(); ++i) {
        rays.push_back(floor[i]);
        if (i % 5 == 0) rays.push_back(bad[i / 5 % std::size(bad)]);
        if (i % 7 == 0) rays.push_back(floor[floor.size() - 1 - i]);  // far away on the floor: other blockers
    }
    size_t blocked = 0;
    for (const Ray& r : rays) {
        watertight::RayShear sh;
        EXPECT_EQ(watertight::can_hit(r), watertight::make_shear(r, sh));
        blocked += occluded(bvh, r);
    }
    EXPECT_GT(blocked, rays.size() / 20);  // the sphere's shadow is on the floor
    EXPECT_LT(blocked, rays.size() / 2);
    expect_batch_matches_single(bvh, rays);
}

// Batched closest hit takes 8 rays in a row that can all hit as one packet,
// set up in lanes from the transposed Ray structs, and the rays one by one
// after a ray that cannot hit. Coherent rays at a sphere with a wall behind
// it (near hits that cull the far boxes of the packet on pop), each lane
// with its own origin, tmax and ignored triangle (a lane mixed up in the
// transpose gets another ray's answer), with a bad ray at every position of
// an 8-ray run and batches of every length 1 to 20: every answer is the
// single query's, bit for bit.
TEST(BvhBatch, EightRaysInARowAndRaysOneByOneAgree) {
    const Soup sphere = welded_sphere(32, 16, 1.0f, {0, 0, 0}), wall = grid_cube(6, {-3.0f, -3.0f, -4.0f}, 6.0f);
    Soup s = sphere;
    s.positions.insert(s.positions.end(), wall.positions.begin(), wall.positions.end());
    for (const glm::uvec3& t : wall.triangles) s.triangles.push_back(t + static_cast<uint32_t>(sphere.positions.size()));
    const Bvh bvh = build_bvh(s.positions, s.triangles);
    std::mt19937 rng(12);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::uniform_int_distribution<uint32_t> any(0, static_cast<uint32_t>(s.triangles.size() - 1));
    std::vector<Ray> coherent;
    for (int j = 0; j < 40; ++j)
        for (int i = 0; i < 40; ++i) {
            Ray r;
            r.origin = {-1.5f + 3.0f * (i + u(rng)) / 40.0f, -1.5f + 3.0f * (j + u(rng)) / 40.0f, 2.5f};
            r.dir = glm::vec3(0.05f * (u(rng) - 0.5f), 0.05f * (u(rng) - 0.5f), -1.0f);
            if (i % 3 == 1) r.tmax = 2.0f + 3.0f * u(rng);
            if (i % 5 == 2) r.ignore = any(rng);
            coherent.push_back(r);
        }
    // From inside the sphere (the glass row's refracted rays): the near wall
    // of the sphere hides the far one.
    for (int k = 0; k < 800; ++k) coherent.push_back({0.3f * glm::vec3(u(rng), u(rng), u(rng)), glm::vec3(1.0f, 0.5f + u(rng), 0.3f)});
    expect_batch_matches_single(bvh, coherent);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const Ray bad[] = {{{0, 0, 5}, {0, 0, 0}}, {{nan, 0, 5}, {0, 0, -1}}, {{0, 0, 5}, {0, 0, -1}, 0.0f},
                       {{0, 0, 5}, {0, INFINITY, -1}}, {{0, 0, 5}, {0, 0, -1}, nan}};
    for (size_t at = 0; at < 9; ++at) {
        std::vector<Ray> rays(coherent.begin(), coherent.begin() + 200);
        for (size_t i = at; i < rays.size(); i += 17) rays.insert(rays.begin() + static_cast<std::ptrdiff_t>(i), bad[i % std::size(bad)]);
        expect_batch_matches_single(bvh, rays);
    }
    for (size_t n = 1; n <= 20; ++n) {
        const std::vector<Ray> rays(coherent.begin() + 300, coherent.begin() + 300 + static_cast<std::ptrdiff_t>(n));
        expect_batch_matches_single(bvh, rays);
    }
    int hits = 0;
    for (const Ray& r : coherent) {
        RayHit h;
        hits += intersect_closest(bvh, r, h);
    }
    EXPECT_GT(hits, 1500);  // the rays do reach the sphere and the wall
}

// The face-normal table made with the tree holds unit_face_normal's bits for
// every triangle (zero for indices out of range), degenerate ones included.
TEST(BvhFaceNormals, TableIsUnitFaceNormalBitForBit) {
    Soup s = welded_sphere(30, 15, 2.0f, {1e3f, -5.0f, 0.25f});
    const auto nv = static_cast<uint32_t>(s.positions.size());
    s.positions.push_back({1e-30f, 0, 0});
    s.positions.push_back({0, 1e-30f, 0});
    s.positions.push_back({1e30f, 1e30f, 0});
    s.triangles.push_back({0, 0, 1});            // repeated vertex: zero area
    s.triangles.push_back({nv, nv + 1, 0});      // tiny and huge coordinates
    s.triangles.push_back({nv + 2, 1, nv});
    s.triangles.push_back({0, 1, nv + 7});       // out of range
    const Bvh bvh = build_bvh(s.positions, s.triangles);
    ASSERT_EQ(bvh.face_normals.size(), s.triangles.size());
    for (uint32_t t = 0; t + 1 < s.triangles.size(); ++t) {
        const glm::uvec3 tri = s.triangles[t];
        const glm::vec3 want = unit_face_normal(s.positions[tri.x], s.positions[tri.y], s.positions[tri.z]);
        ASSERT_EQ(std::memcmp(&face_normal(bvh, t), &want, sizeof want), 0) << t;
    }
    EXPECT_EQ(bvh.face_normals.back(), glm::vec3(0.0f));
    const Bvh empty = build_bvh({}, {});
    EXPECT_TRUE(empty.face_normals.empty());
}

TEST(BvhPerf, BuildAndTraceBigSpheres) {
    // Measures (printed) and checks the trees; the 1M build only runs
    // optimised (it takes long under the sanitizers).
#if defined(__SANITIZE_ADDRESS__)
    const std::vector<int64_t> sizes{100000};
#else
    const std::vector<int64_t> sizes{100000, 1000000};
#endif
    for (const int64_t n : sizes) {
        const Mesh m = make_uv_sphere_with_about(n);
        const Bvh bvh = build_bvh(m.positions, m.triangles);
        check_structure(bvh, m.triangles.size());
        std::printf("[ BvhPerf  ] %zu triangles: build %.1f ms, %zu nodes\n", m.triangles.size(), bvh.build_ms,
                    bvh.node_count());
        if (n != 100000) continue;
        std::mt19937 rng(12);
        std::vector<Ray> rays;
        for (int i = 0; i < 200000; ++i) {
            Ray r;
            r.origin = (i % 2 ? 0.9f : 3.0f) * random_unit(rng);  // half inside, half outside
            r.dir = random_unit(rng);
            rays.push_back(r);
        }
        const auto t0 = std::chrono::steady_clock::now();
        int inside_hits = 0, hits = 0;
        for (size_t i = 0; i < rays.size(); ++i) {
            RayHit h;
            const bool hit = intersect_closest(bvh, rays[i], h);
            hits += hit;
            inside_hits += hit && i % 2;
        }
        const auto t1 = std::chrono::steady_clock::now();
        int blocked = 0;
        for (const Ray& r : rays) blocked += occluded(bvh, r);
        const auto t2 = std::chrono::steady_clock::now();
        const double sc = std::chrono::duration<double>(t1 - t0).count(), so = std::chrono::duration<double>(t2 - t1).count();
        std::printf("[ BvhPerf  ] closest %.2f Mrays/s, occluded %.2f Mrays/s (1 thread)\n", rays.size() / sc * 1e-6,
                    rays.size() / so * 1e-6);
        EXPECT_EQ(blocked, hits);
        EXPECT_EQ(inside_hits, static_cast<int>(rays.size() / 2));  // every ray from inside hits
        std::vector<RayHit> batch(rays.size());
        const auto t3 = std::chrono::steady_clock::now();
        intersect_closest(bvh, rays, batch);
        const auto t4 = std::chrono::steady_clock::now();
        std::printf("[ BvhPerf  ] batched closest %.2f Mrays/s (1 thread)\n",
                    rays.size() / std::chrono::duration<double>(t4 - t3).count() * 1e-6);
        const Soup s{m.positions, m.triangles};
        for (size_t i = 0; i < 300; ++i) {
            RayHit got, want;
            ASSERT_EQ(intersect_closest(bvh, rays[i], got), brute_closest(s, rays[i], want));
        }
    }
}

// The single query's sorting network orders any eight int32 keys largest
// first: every permutation of eight distinct keys, and random keys with
// repeats and the extremes (INT32_MIN marks a missed child).
TEST(BvhSortedPush, SortingNetworkSortsEveryPermutationAndRepeats) {
    std::array<int32_t, 8> keys{};
    for (int i = 0; i < 8; ++i) keys[static_cast<size_t>(i)] = i * 3 - 5;
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> pick(0, 9);
    const int32_t pool[10] = {INT32_MIN, INT32_MAX, -1, 0, 1, 2, 7, 0x7f800000, 1 << 20, -(1 << 20)};
    for (int round = 0; round < 40320 + 20000; ++round) {
        if (round < 40320) std::next_permutation(keys.begin(), keys.end());
        else
            for (int32_t& k : keys) k = pool[pick(rng)];
        alignas(32) int32_t out[8];
        _mm256_store_si256(reinterpret_cast<__m256i*>(out),
                           simd::sort_keys_descending(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(keys.data()))));
        std::array<int32_t, 8> want = keys;
        std::sort(want.begin(), want.end(), std::greater<>());
        for (int i = 0; i < 8; ++i) ASSERT_EQ(out[i], want[static_cast<size_t>(i)]) << "round " << round << " slot " << i;
    }
}

// push_sorted_children against push_hit_children on every hit mask and
// random entry distances (ties, 0, huge, +inf): the same children visited
// (the nearest returned, the rest pushed), far to near, each pushed entry t
// at most 7 ulps below its child's (a conservative cull), never above.
TEST(BvhSortedPush, PushesTheHitChildrenFarToNearLikeTheBranchyPush) {
    BvhWideNode n{};
    for (int c = 0; c < bvh_width; ++c) n.child[c] = (c % 2 ? bvh_leaf_bit : 0u) | static_cast<uint32_t>(100 + c);
    std::mt19937 rng(5);
    const float pool[6] = {0.0f, 1.0f, 1.0f, 2.5f, 1e30f, INFINITY};
    std::uniform_int_distribution<int> pick(0, 5);
    std::uniform_real_distribution<float> any(0.0f, 10.0f);
    for (int round = 0; round < 20; ++round)
        for (int mask = 1; mask < (1 << bvh_width); ++mask) {
            alignas(32) float t[bvh_width];
            for (float& x : t) x = round % 2 ? any(rng) : pool[pick(rng)];
            const __m256 tnear = _mm256_load_ps(t);
            simd::StackEntry a[simd::sorted_stack_size], b[simd::sorted_stack_size];
            int top_a = 3, top_b = 3;
            const uint32_t ra = simd::push_sorted_children(n, mask, tnear, a, top_a);
            const uint32_t rb = simd::push_hit_children(n, mask, tnear, b, top_b);
            ASSERT_EQ(top_a, top_b);
            std::vector<uint32_t> got{ra}, want{rb};
            const auto t_of = [&](uint32_t ref) { return t[(ref & ~bvh_leaf_bit) - 100]; };
            for (int i = 3; i < top_a; ++i) {
                got.push_back(a[i].ref), want.push_back(b[i].ref);
                const float exact = t_of(a[i].ref);
                ASSERT_LE(a[i].tnear, exact);
                ASSERT_LE(std::bit_cast<uint32_t>(exact) - std::bit_cast<uint32_t>(a[i].tnear), 7u);
                if (i > 3) {
                    ASSERT_GE(t_of(a[i - 1].ref), exact) << "not far to near";
                }
            }
            if (top_a > 3) {
                ASSERT_GE(t_of(a[top_a - 1].ref), t_of(ra)) << "the returned child is not the nearest";
            }
            std::sort(got.begin(), got.end()), std::sort(want.begin(), want.end());
            ASSERT_EQ(got, want) << "mask " << mask;
        }
}

// The packet node step's children with the nearest kept in registers
// (packet::HitChildren: add_child, take_nearest) are pushed and popped in
// the order of insert_by_key over all of them, the nearest (last) popped:
// every sequence of up to 8 children with keys from a small pool (ties,
// +0 and -0, +inf), the stack top anywhere, bit for bit.
TEST(BvhPacketPush, NearestInRegistersKeepsTheInsertionOrder) {
    std::mt19937 rng(12);
    const float pool[6] = {0.0f, -0.0f, 1.0f, 2.5f, 1e30f, INFINITY};
    std::uniform_int_distribution<int> pick(0, 5), length(0, bvh_width), start(0, 5);
    for (int round = 0; round < 20000; ++round) {
        const int count = length(rng), top0 = start(rng);
        packet::PacketEntry all[bvh_width];
        for (int i = 0; i < count; ++i)
            all[i] = {static_cast<uint32_t>(100 + i), 1 + i, pool[round % 7 == 0 ? 0 : pick(rng)]};
        packet::PacketEntry sorted[bvh_width];
        int n = 0;
        for (int i = 0; i < count; ++i) packet::insert_by_key(sorted, n, all[i]);
        packet::PacketEntry stack[simd::sorted_stack_size];
        packet::HitChildren h{stack + top0};
        for (int i = 0; i < count; ++i) packet::add_child(h, all[i]);
        int top = top0;
        uint32_t ref = 7;
        int mask = -3;
        ASSERT_EQ(packet::take_nearest(h, top, ref, mask), count > 0);
        if (count == 0) {
            ASSERT_EQ(top, top0);
            continue;
        }
        ASSERT_EQ(top, top0 + count - 1);
        ASSERT_EQ(ref, sorted[count - 1].ref) << "round " << round;
        ASSERT_EQ(mask, sorted[count - 1].mask);
        for (int i = 0; i < count - 1; ++i) {
            ASSERT_EQ(stack[top0 + i].ref, sorted[i].ref) << "round " << round << " entry " << i;
            ASSERT_EQ(stack[top0 + i].mask, sorted[i].mask);
            ASSERT_EQ(std::bit_cast<uint32_t>(stack[top0 + i].key), std::bit_cast<uint32_t>(sorted[i].key));
        }
    }
}

namespace {
// The lane-by-lane fold that closest_in_packet replaced: the reference.
void lane_by_lane_closest(const BvhPacket& p, const simd::TriRay& r, float tmax, simd::Closest& c) {
    const float limit = c.found ? simd::next_float_up(c.best.t) : tmax;
    const simd::PacketHits h = simd::hit_packet(p, r, limit);
    if (h.mask == 0) return;
    alignas(16) float t[4];
    alignas(32) double v[4], w[4], inv[4];
    _mm_store_ps(t, h.t);
    _mm256_store_pd(v, h.v), _mm256_store_pd(w, h.w), _mm256_store_pd(inv, h.inv_det);
    for (int mask = h.mask; mask; mask &= mask - 1) {
        const int lane = __builtin_ctz(static_cast<unsigned>(mask));
        const uint32_t id = p.id[lane];
        if (c.found && !(t[lane] < c.best.t || (t[lane] == c.best.t && id < c.best.triangle))) continue;
        c.best = {t[lane], id, static_cast<float>(v[lane] * inv[lane]), static_cast<float>(w[lane] * inv[lane])};
        c.found = true;
    }
}
}  // namespace

// closest_in_packet (winning lane chosen in registers) folds a packet into
// the best hit exactly as the
// lane-by-lane fold it replaced: packets of one triangle repeated under
// other indices (ties inside the packet), spare lanes repeating the last
// triangle, shared edges, misses, and a best hit so far at, above and below
// the packet's t with lower and higher indices. Bit for bit.
TEST(BvhSortedPush, LaneSelectInRegistersIsTheLaneByLaneFold) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::uniform_int_distribution<int> shape(0, 3), id(0, 20);
    int hits = 0, ties = 0;
    for (int round = 0; round < 20000; ++round) {
        const glm::vec3 base[3] = {{u(rng), u(rng), 2.0f + u(rng)}, {u(rng), u(rng), 2.0f + u(rng)}, {u(rng), u(rng), 2.0f + u(rng)}};
        alignas(32) BvhPacket p{};
        for (int lane = 0; lane < 4; ++lane) {
            const int s = shape(rng);  // 0: the base triangle, 1: its edge neighbour, 2: the previous lane again, 3: random
            glm::vec3 v[3] = {base[0], base[1], base[2]};
            if (s == 1) v[2] = base[0] + base[1] - base[2];
            if (s == 3)
                for (glm::vec3& x : v) x = {u(rng), u(rng), 2.0f + u(rng)};
            const int from = s == 2 && lane > 0 ? lane - 1 : -1;
            for (int k = 0; k < 3; ++k)
                for (int a = 0; a < 3; ++a) p.v[k][a][lane] = from >= 0 ? p.v[k][a][from] : v[k][a];
            p.id[lane] = from >= 0 ? p.id[from] : static_cast<uint32_t>(id(rng));
        }
        Ray ray;
        ray.origin = {0.3f * u(rng), 0.3f * u(rng), 0.0f};
        ray.dir = {0.2f * u(rng), 0.2f * u(rng), 1.0f};
        ray.tmax = round % 7 ? INFINITY : 2.0f;
        ray.ignore = round % 11 ? ~0u : p.id[0];
        simd::TriRay r;
        ASSERT_TRUE(simd::make_tri_ray(ray, r));
        simd::Closest a, b;
        a.best.t = b.best.t = ray.tmax;
        const simd::PacketHits h = simd::hit_packet(p, r, ray.tmax);
        if (round % 3 && h.mask) {  // a best hit so far near this packet's
            alignas(16) float t[4];
            _mm_store_ps(t, h.t);
            const int lane = __builtin_ctz(static_cast<unsigned>(h.mask));
            const int nudge = round % 3 == 1 ? 0 : (round % 2 ? 1 : -1);
            a.found = b.found = true;
            a.best = b.best = {std::bit_cast<float>(std::bit_cast<uint32_t>(t[lane]) + nudge), static_cast<uint32_t>(id(rng)), 0.25f, 0.5f};
        }
        simd::closest_in_packet(p, r, ray.tmax, a);
        lane_by_lane_closest(p, r, ray.tmax, b);
        ASSERT_EQ(a.found, b.found) << round;
        ASSERT_EQ(std::bit_cast<uint32_t>(a.best.t), std::bit_cast<uint32_t>(b.best.t)) << round;
        ASSERT_EQ(a.best.triangle, b.best.triangle) << round;
        ASSERT_EQ(std::bit_cast<uint32_t>(a.best.b1), std::bit_cast<uint32_t>(b.best.b1)) << round;
        ASSERT_EQ(std::bit_cast<uint32_t>(a.best.b2), std::bit_cast<uint32_t>(b.best.b2)) << round;
        hits += std::popcount(static_cast<unsigned>(h.mask)) > 0;
        ties += std::popcount(static_cast<unsigned>(h.mask)) > 1;
    }
    EXPECT_GT(hits, 5000);
    EXPECT_GT(ties, 1000);
}


// The 8-ray leaf test of occluded_to_point (bvh_simd.hpp: make_shear_lanes,
// lanes_hit_triangle, lanes_blocked) against the one-ray test it turns
// around (make_tri_ray, hit_packet), lane by lane and triangle by triangle:
// leaves of 1 to 4 triangles (spare lanes repeat the last, as add_packet
// makes them) with shared edges, rays aimed at vertices and edge midpoints
// (the tie cases), ignored triangles, a tmax at or next to a hit's t, and
// every choice of make_shear's axes and sign (the scene permuted and
// mirrored). Lanes whose axes differ must be refused, not tested.
glm::vec3 permuted(glm::vec3 v, int perm, float mirror) {
    static constexpr int axes[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
    glm::vec3 out;
    for (int a = 0; a < 3; ++a) out[axes[perm][a]] = v[a];
    out[axes[perm][2]] *= mirror;
    return out;
}

TEST(BvhLanes, EightRayLeafTestIsTheOneRayTestLaneByLane) {
    std::mt19937 rng(21);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::uniform_int_distribution<int> pick(0, 7), id(0, 30);
    int shared = 0, refused = 0, hits = 0, blocked_lanes = 0;
    for (int round = 0; round < 20000; ++round) {
        const int perm = round % 6;
        const float mirror = round / 6 % 2 ? -1.0f : 1.0f;
        const int count = 1 + round % 4;
        glm::vec3 tri[4][3];
        alignas(32) BvhPacket p{};
        for (int lane = 0; lane < 4; ++lane) {
            const int j = std::min(lane, count - 1);
            if (lane == j) {
                for (glm::vec3& v : tri[j]) v = {u(rng), u(rng), 2.0f + u(rng)};
                if (j > 0 && round % 3) tri[j][0] = tri[j - 1][1], tri[j][1] = tri[j - 1][0];  // a shared edge
            }
            for (int k = 0; k < 3; ++k) {
                const glm::vec3 v = permuted(tri[j][k], perm, mirror);
                for (int a = 0; a < 3; ++a) p.v[k][a][lane] = v[a];
            }
            p.id[lane] = lane == j ? static_cast<uint32_t>(10 * lane + id(rng) % 10) : p.id[j];
        }
        const float spread = round % 5 == 0 ? 3.0f : 0.3f;  // wide: the axes differ between lanes
        Ray rays[8];
        alignas(32) float o[3][8], d[3][8];
        alignas(32) uint32_t ignore[8];
        for (int lane = 0; lane < 8; ++lane) {
            const glm::vec3 origin(spread * u(rng), spread * u(rng), 0.1f * u(rng));
            const glm::vec3* t = tri[pick(rng) % count];
            const int aim = pick(rng);  // 0-2 a vertex, 3-5 an edge midpoint, else anywhere near
            const glm::vec3 target = aim < 3 ? t[aim] : aim < 6 ? 0.5f * (t[aim - 3] + t[(aim - 2) % 3])
                                                                  : glm::vec3(u(rng), u(rng), 2.0f + u(rng));
            rays[lane].origin = permuted(origin, perm, mirror);
            rays[lane].dir = permuted(target - origin, perm, mirror);
            rays[lane].ignore = ignore[lane] = pick(rng) == 0 ? p.id[pick(rng) % 4] : ~0u;
            for (int a = 0; a < 3; ++a) o[a][lane] = rays[lane].origin[a], d[a][lane] = rays[lane].dir[a];
        }
        simd::TriRay one[8];
        bool same_axes = true;
        for (int lane = 0; lane < 8; ++lane) {
            rays[lane].tmax = INFINITY;
            ASSERT_TRUE(simd::make_tri_ray(rays[lane], one[lane]));
            same_axes = same_axes && one[lane].kx == one[0].kx && one[lane].ky == one[0].ky &&
                        one[lane].kz == one[0].kz;
        }
        float tmax = INFINITY;
        const simd::PacketHits h0 = simd::hit_packet(p, one[0], INFINITY);
        if (round % 4 == 1 && h0.mask) {  // at or one float off lane 0's nearest hit
            alignas(16) float t[4];
            _mm_store_ps(t, h0.t);
            tmax = std::bit_cast<float>(std::bit_cast<uint32_t>(t[__builtin_ctz(static_cast<unsigned>(h0.mask))]) + round % 3 - 1);
        }
        const __m256 lo[3] = {_mm256_load_ps(o[0]), _mm256_load_ps(o[1]), _mm256_load_ps(o[2])};
        const __m256 ld[3] = {_mm256_load_ps(d[0]), _mm256_load_ps(d[1]), _mm256_load_ps(d[2])};
        simd::ShearLanes s;
        const bool made = simd::make_shear_lanes(lo, ld, _mm256_load_si256(reinterpret_cast<const __m256i*>(ignore)), s);
        ASSERT_EQ(made, same_axes) << round;
        if (!made) {
            ++refused;
            continue;
        }
        ++shared;
        EXPECT_EQ(s.kx, one[0].kx);
        EXPECT_EQ(s.ky, one[0].ky);
        EXPECT_EQ(s.kz, one[0].kz);
        int any = 0;
        for (int j = 0; j < 4; ++j) {
            int want = 0;
            for (int lane = 0; lane < 8; ++lane) want |= (simd::hit_packet(p, one[lane], tmax).mask >> j & 1) << lane;
            ASSERT_EQ(simd::lanes_hit_triangle(p, j, s, tmax, 0xff), want) << round << " triangle " << j;
            any |= want;
            hits += std::popcount(static_cast<unsigned>(want));
        }
        const int subset = round % 2 ? 0xff : pick(rng) * 37 % 256;
        ASSERT_EQ(simd::lanes_blocked(p, s, tmax, subset), any & subset) << round;
        blocked_lanes += std::popcount(static_cast<unsigned>(any));
    }
    EXPECT_GT(shared, 10000);
    EXPECT_GT(refused, 1000);
    EXPECT_GT(hits, 20000);
    EXPECT_GT(blocked_lanes, 20000);
}


// --- rays8: the ray setup by table and shuffle, and the box test's one slack product ---

// Values that make every tie and sign of make_shear's axis rule: equal
// magnitudes of both signs, ±0, subnormals, huge and non-finite values.
std::vector<float> setup_values() {
    const float inf = INFINITY, nan = std::numeric_limits<float>::quiet_NaN();
    std::vector<float> v = {0.0f, -0.0f, 1.0f, -1.0f, 2.0f, -2.0f, 0.5f, 1e-40f, -1e-40f, FLT_MAX, -FLT_MAX,
                            std::nextafter(1.0f, 2.0f), 3e38f, inf, -inf, nan};
    return v;
}

// The scalar definitions the lane setup replaces: make_shear for the triangle
// part, 1 / dir and std::signbit for the box part.
void expect_setup_is_scalar(const Ray& ray, const char* what) {
    watertight::RayShear s;
    const bool want = watertight::make_shear(ray, s);
    simd::TriRay t;
    simd::WideRay w;
    ASSERT_EQ(simd::make_tri_ray(ray, t), want) << what;
    ASSERT_EQ(simd::make_wide_ray(ray, w), want) << what;
    if (!want) return;
    const auto bits = [](float f) { return std::bit_cast<uint32_t>(f); };
    for (const simd::TriRay* r : {&t, &w.tri}) {
        ASSERT_EQ(r->kx, s.kx) << what;
        ASSERT_EQ(r->ky, s.ky) << what;
        ASSERT_EQ(r->kz, s.kz) << what;
        alignas(16) float lanes[4];
        const float org[3] = {ray.origin[s.kx], ray.origin[s.ky], ray.origin[s.kz]};
        for (int k = 0; k < 3; ++k) {
            _mm_store_ps(lanes, r->tri_org[k]);
            for (float f : lanes) ASSERT_EQ(bits(f), bits(org[k])) << what;
        }
        _mm_store_ps(lanes, r->neg_sx);
        for (float f : lanes) ASSERT_EQ(bits(f), bits(-s.sx)) << what;
        _mm_store_ps(lanes, r->neg_sy);
        for (float f : lanes) ASSERT_EQ(bits(f), bits(-s.sy)) << what;
        alignas(32) double sz[4];
        _mm256_store_pd(sz, r->sz);
        for (double z : sz) ASSERT_EQ(std::bit_cast<uint64_t>(z), std::bit_cast<uint64_t>(s.sz)) << what;
        alignas(16) uint32_t ignore[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(ignore), r->ignore);
        for (uint32_t i : ignore) ASSERT_EQ(i, ray.ignore) << what;
    }
    for (int a = 0; a < 3; ++a) {
        alignas(32) float lanes[8];
        _mm256_store_ps(lanes, w.org[a]);
        for (float f : lanes) ASSERT_EQ(bits(f), bits(ray.origin[a])) << what;
        _mm256_store_ps(lanes, w.inv_dir[a]);
        for (float f : lanes) ASSERT_EQ(bits(f), bits(1.0f / ray.dir[a])) << what;
        const int hi_first = std::signbit(ray.dir[a]) ? 1 : 0;
        ASSERT_EQ(w.near_plane[a], offsetof(BvhWideNode, bounds[0][0]) + sizeof(float) * bvh_width * (3 * hi_first + a));
        ASSERT_EQ(w.far_plane[a], offsetof(BvhWideNode, bounds[0][0]) + sizeof(float) * bvh_width * (3 * (1 - hi_first) + a));
    }
}

TEST(BvhRaySetup, LaneSetupIsMakeShearOnEveryTieAndSign) {
    const std::vector<float> v = setup_values();
    int made = 0;
    // Every direction over the crafted values (ties of equal magnitude, every
    // sign pattern, zero, subnormal, huge, inf and NaN components).
    for (float x : v)
        for (float y : v)
            for (float z : v) {
                Ray ray{{0.25f, -3.0f, 1e6f}, {x, y, z}, 7.0f, 5u};
                expect_setup_is_scalar(ray, "crafted dir");
                if (HasFatalFailure()) return;
                made += watertight::can_hit(ray);
            }
    EXPECT_GT(made, 1000);
    // The other rules of can_hit: the origin and tmax.
    for (float o : v)
        for (float tmax : {1.0f, 0.0f, -0.0f, -1.0f, INFINITY, std::numeric_limits<float>::quiet_NaN(), 1e-45f}) {
            expect_setup_is_scalar(Ray{{1.0f, o, 2.0f}, {0.0f, -1.0f, 1.0f}, tmax, no_triangle}, "origin, tmax");
            expect_setup_is_scalar(Ray{{o, 0.0f, -o}, {1.0f, 1.0f, -1.0f}, tmax, 0u}, "origin, tmax");
            if (HasFatalFailure()) return;
        }
    // Random rays, with magnitudes over many binades.
    std::mt19937 rng(811);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::uniform_int_distribution<int> e(-60, 60);
    for (int i = 0; i < 100000; ++i) {
        Ray ray{{std::ldexp(u(rng), e(rng)), std::ldexp(u(rng), e(rng)), std::ldexp(u(rng), e(rng))},
                {std::ldexp(u(rng), e(rng) / 4), std::ldexp(u(rng), e(rng) / 4), std::ldexp(u(rng), e(rng) / 4)},
                std::ldexp(std::abs(u(rng)), e(rng)), static_cast<uint32_t>(i)};
        if (i % 3 == 0) ray.dir.y = (i % 2 ? -1.0f : 1.0f) * std::abs(ray.dir.x);  // a tie between x and y
        if (i % 5 == 0) ray.dir.z = (i % 2 ? 1.0f : -1.0f) * std::abs(ray.dir.y);  // and between y and z
        expect_setup_is_scalar(ray, "random");
        if (HasFatalFailure()) return;
    }
}

// hit_boxes' mask and entry t, against the slab test with the slack applied
// to each axis' far distance (the form before the one product after the
// minimum), on nodes whose planes go through the ray origins and rays
// parallel to an axis (NaN slab distances), empty slots, huge and tiny
// boxes, and limits from 0 up to infinity.
TEST(BvhRaySetup, OneSlackProductIsTheSlackOnEveryAxis) {
    std::mt19937 rng(812);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::uniform_int_distribution<int> pick(0, 15);
    const float values[] = {0.0f, -0.0f, 1.0f, -1.0f, 1e-38f, 1e30f, -1e30f, INFINITY, -INFINITY};
    int hits = 0, nan_lanes = 0;
    for (int round = 0; round < 50000; ++round) {
        Ray ray{{u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}, INFINITY, no_triangle};
        for (int a = 0; a < 3; ++a)
            if (pick(rng) < 3) ray.dir[a] = pick(rng) < 8 ? 0.0f : -0.0f;
        if (!watertight::can_hit(ray)) continue;
        alignas(64) BvhWideNode n{};
        for (int c = 0; c < bvh_width; ++c)
            for (int a = 0; a < 3; ++a) {
                // Mostly boxes near the origin, so that both answers occur often.
                float lo = ray.origin[a] - 1.5f * std::abs(u(rng)), hi = lo + 2.0f * std::abs(u(rng));
                if (pick(rng) == 0) lo = ray.origin[a];  // a plane through the origin
                if (pick(rng) == 0) hi = ray.origin[a];
                if (pick(rng) == 0) lo = values[pick(rng) % 9], hi = std::max(lo, hi);
                if (pick(rng) == 0) lo = INFINITY, hi = -INFINITY;  // an empty slot
                n.bounds[0][a][c] = lo, n.bounds[1][a][c] = hi;
            }
        const float limits[] = {INFINITY, 0.0f, 1e-30f, std::abs(u(rng)), 4.0f * std::abs(u(rng)), FLT_MAX};
        const float limit = limits[round % 6];
        simd::WideRay r;
        ASSERT_TRUE(simd::make_wide_ray(ray, r));
        __m256 tnear;
        const int mask = simd::hit_boxes(n, r, _mm256_set1_ps(limit), tnear);
        alignas(32) float t[8];
        _mm256_store_ps(t, tnear);
        for (int c = 0; c < bvh_width; ++c) {
            float t0 = 0.0f, t1 = limit * simd::box_slack;
            for (int a = 0; a < 3; ++a) {
                const float inv = 1.0f / ray.dir[a];
                const int hi_first = std::signbit(ray.dir[a]);
                const float tn = (n.bounds[hi_first][a][c] - ray.origin[a]) * inv;
                const float tf = (n.bounds[1 - hi_first][a][c] - ray.origin[a]) * inv * simd::box_slack;
                nan_lanes += std::isnan(tn) || std::isnan(tf);
                t0 = tn > t0 ? tn : t0;  // maxps(tn, t0), minps(tf, t1)
                t1 = tf < t1 ? tf : t1;
            }
            const int want = t0 <= t1;
            ASSERT_EQ(mask >> c & 1, want) << round << " child " << c;
            if (want) {
                ASSERT_EQ(std::bit_cast<uint32_t>(t[c]), std::bit_cast<uint32_t>(t0)) << round;
            }
            hits += want;
        }
    }
    EXPECT_GT(hits, 50000);
    EXPECT_GT(nan_lanes, 1000);
}

// The slot push_sorted_children reports for the child it returns (the one
// the single query then leaves out of its prefetches): that very child, on
// every hit mask, with ties and infinities among the entry distances.
TEST(BvhSortedPush, NearestSlotIsTheReturnedChild) {
    BvhWideNode n{};
    for (int c = 0; c < bvh_width; ++c) n.child[c] = (c % 2 ? bvh_leaf_bit : 0u) | static_cast<uint32_t>(200 + c);
    std::mt19937 rng(813);
    const float pool[5] = {0.0f, 1.0f, 1.0f, 1e30f, INFINITY};
    std::uniform_int_distribution<int> pick(0, 4);
    for (int round = 0; round < 10; ++round)
        for (int mask = 1; mask < (1 << bvh_width); ++mask) {
            alignas(32) float t[bvh_width];
            for (float& x : t) x = pool[pick(rng)];
            simd::StackEntry a[simd::sorted_stack_size];
            int top = 0, nearest = -1;
            const uint32_t ref = simd::push_sorted_children(n, mask, _mm256_load_ps(t), a, top, nearest);
            ASSERT_TRUE(nearest >= 0 && nearest < bvh_width && (mask >> nearest & 1)) << mask;
            ASSERT_EQ(n.child[nearest], ref) << mask;
        }
}

// The batch's 8-ray box test (packet::hit_child) with its one slack product,
// lane by lane against the per-axis form, on rays parallel to axes (NaN
// distances), planes through the origins, empty slots and lane limits from
// 0 to infinity.
TEST(BvhRaySetup, PacketBoxTestKeepsThePerAxisSlack) {
    std::mt19937 rng(814);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::uniform_int_distribution<int> pick(0, 15);
    int hits = 0, misses = 0, slack_decides = 0;
    for (int round = 0; round < 5000; ++round) {
        packet::RayPacket p;
        alignas(32) float org[3][8], inv[3][8], neg[3][8], limit[8];
        for (int lane = 0; lane < 8; ++lane) {
            for (int a = 0; a < 3; ++a) {
                const float d = pick(rng) < 3 ? (pick(rng) < 8 ? 0.0f : -0.0f) : u(rng);
                org[a][lane] = u(rng), inv[a][lane] = 1.0f / d;
                neg[a][lane] = std::bit_cast<float>(std::signbit(d) ? ~0u : 0u);
            }
            const float limits[] = {INFINITY, 0.0f, std::abs(u(rng)), 3.0f * std::abs(u(rng))};
            limit[lane] = limits[pick(rng) % 4] * simd::box_slack;
        }
        for (int a = 0; a < 3; ++a)
            p.org[a] = _mm256_load_ps(org[a]), p.inv_dir[a] = _mm256_load_ps(inv[a]), p.neg[a] = _mm256_load_ps(neg[a]);
        p.limit = _mm256_load_ps(limit);
        alignas(64) BvhWideNode n{};
        for (int c = 0; c < bvh_width; ++c)
            for (int a = 0; a < 3; ++a) {
                float lo = org[a][c] - 1.5f * std::abs(u(rng)), hi = lo + 2.0f * std::abs(u(rng));
                if (pick(rng) == 0) lo = org[a][pick(rng) % 8];  // a plane through some lane's origin
                if (pick(rng) == 0) hi = std::max(lo, org[a][pick(rng) % 8]);
                if (pick(rng) == 0) lo = INFINITY, hi = -INFINITY;
                n.bounds[0][a][c] = lo, n.bounds[1][a][c] = hi;
            }
        // Boxes that lane c grazes: its far y side a hair (2^-22, inside the
        // slack) before its near x side, so that the slack decides the answer.
        for (int c = 0; c < bvh_width; ++c) {
            if (pick(rng) < 8 || !(std::abs(inv[0][c]) < INFINITY) || !(std::abs(inv[1][c]) < INFINITY)) continue;
            const float dx = 1.0f / inv[0][c], dy = 1.0f / inv[1][c];
            const float tx = 0.5f + std::abs(u(rng));
            const float near_x = org[0][c] + tx * dx, far_y = org[1][c] + tx * (1.0f - 0x1p-22f) * dy;
            n.bounds[0][0][c] = std::min(near_x, near_x + 4.0f * dx), n.bounds[1][0][c] = std::max(near_x, near_x + 4.0f * dx);
            n.bounds[0][1][c] = std::min(far_y, far_y - 4.0f * dy), n.bounds[1][1][c] = std::max(far_y, far_y - 4.0f * dy);
            n.bounds[0][2][c] = -INFINITY, n.bounds[1][2][c] = INFINITY;
        }
        for (int c = 0; c < bvh_width; ++c) {
            __m256 tnear;
            const int mask = packet::hit_child(n, c, p, tnear);
            alignas(32) float t[8];
            _mm256_store_ps(t, tnear);
            for (int lane = 0; lane < 8; ++lane) {
                float t0 = 0.0f, t1 = limit[lane], t1_exact = INFINITY;
                for (int a = 0; a < 3; ++a) {
                    const bool hi_first = std::bit_cast<uint32_t>(neg[a][lane]) != 0;
                    const float tlo = (n.bounds[0][a][c] - org[a][lane]) * inv[a][lane];
                    const float thi = (n.bounds[1][a][c] - org[a][lane]) * inv[a][lane];
                    const float tn = hi_first ? thi : tlo, tf = (hi_first ? tlo : thi) * simd::box_slack;
                    t0 = tn > t0 ? tn : t0;
                    t1 = tf < t1 ? tf : t1;
                    t1_exact = tf / simd::box_slack < t1_exact ? tf / simd::box_slack : t1_exact;
                }
                const int want = t0 <= t1;
                ASSERT_EQ(mask >> lane & 1, want) << round << " child " << c << " lane " << lane;
                ASSERT_EQ(std::bit_cast<uint32_t>(t[lane]), std::bit_cast<uint32_t>(t0)) << round;
                hits += want, misses += !want;
                slack_decides += want && !(t0 <= t1_exact);
            }
        }
    }
    EXPECT_GT(hits, 20000);
    EXPECT_GT(misses, 20000);
    EXPECT_GT(slack_decides, 500);
}

// The batched closest hit's 8-ray leaf fold (bvh_simd.hpp: closest_in_lanes,
// the rays as lanes, the leaf's triangles one after another) against the
// one-ray fold it replaces for packets that share make_shear's axes
// (closest_in_packet with each lane's TriRay), bit for bit in t, triangle,
// b1, b2 and "found", and the lanes it reports changed: leaves of 1 to 4
// triangles with shared edges and one triangle repeated under another index
// (ties inside the leaf), rays aimed at vertices and edge midpoints, ignored
// triangles, per-lane tmax at, below and above a hit's t, and a best hit so
// far at, above and below the leaf's with lower and higher indices; every
// choice of axes and sign (the scene permuted and mirrored).
TEST(BvhLanesClosest, EightRayLeafFoldIsTheOneRayFoldLaneByLane) {
    std::mt19937 rng(31);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::uniform_int_distribution<int> pick(0, 7), id(0, 30);
    int shared = 0, hits = 0, ties = 0, kept = 0;
    for (int round = 0; round < 20000; ++round) {
        const int perm = round % 6;
        const float mirror = round / 6 % 2 ? -1.0f : 1.0f;
        const int count = 1 + round % 4;
        glm::vec3 tri[4][3];
        alignas(32) BvhPacket p{};
        for (int lane = 0; lane < 4; ++lane) {
            const int j = std::min(lane, count - 1);
            if (lane == j) {
                for (glm::vec3& v : tri[j]) v = {u(rng), u(rng), 2.0f + u(rng)};
                if (j > 0 && round % 3 == 1) tri[j][0] = tri[j - 1][1], tri[j][1] = tri[j - 1][0];  // a shared edge
                if (j > 0 && round % 3 == 2) std::copy(tri[j - 1], tri[j - 1] + 3, tri[j]);        // the same triangle again
            }
            for (int k = 0; k < 3; ++k) {
                const glm::vec3 v = permuted(tri[j][k], perm, mirror);
                for (int a = 0; a < 3; ++a) p.v[k][a][lane] = v[a];
            }
            p.id[lane] = lane == j ? static_cast<uint32_t>(30 - 10 * lane + id(rng) % 10) : p.id[j];
        }
        Ray rays[8];
        alignas(32) float o[3][8], d[3][8];
        alignas(32) uint32_t ignore[8];
        for (int lane = 0; lane < 8; ++lane) {
            const glm::vec3 origin(0.3f * u(rng), 0.3f * u(rng), 0.1f * u(rng));
            const glm::vec3* t = tri[pick(rng) % count];
            const int aim = pick(rng);  // 0-2 a vertex, 3-5 an edge midpoint, else anywhere near
            const glm::vec3 target = aim < 3 ? t[aim] : aim < 6 ? 0.5f * (t[aim - 3] + t[(aim - 2) % 3])
                                                                  : glm::vec3(u(rng), u(rng), 2.0f + u(rng));
            rays[lane].origin = permuted(origin, perm, mirror);
            rays[lane].dir = permuted(target - origin, perm, mirror);
            rays[lane].ignore = ignore[lane] = pick(rng) == 0 ? p.id[pick(rng) % 4] : ~0u;
            for (int a = 0; a < 3; ++a) o[a][lane] = rays[lane].origin[a], d[a][lane] = rays[lane].dir[a];
        }
        simd::TriRay one[8];
        simd::Closest want[8];
        for (int lane = 0; lane < 8; ++lane) {
            rays[lane].tmax = INFINITY;
            ASSERT_TRUE(simd::make_tri_ray(rays[lane], one[lane]));
            // A tmax at, just above or just below the leaf's nearest t for this ray, or none.
            const simd::PacketHits h = simd::hit_packet(p, one[lane], INFINITY);
            if (h.mask && pick(rng) < 3) {
                alignas(16) float t[4];
                _mm_store_ps(t, h.t);
                const int nudge = pick(rng) % 3 - 1;
                rays[lane].tmax = std::bit_cast<float>(std::bit_cast<uint32_t>(t[__builtin_ctz(static_cast<unsigned>(h.mask))]) + nudge);
            }
            want[lane].best.t = rays[lane].tmax;
            if (h.mask && pick(rng) < 4) {  // a best hit so far near this leaf's
                alignas(16) float t[4];
                _mm_store_ps(t, h.t);
                const int nudge = pick(rng) % 3 - 1;
                const float bt = std::bit_cast<float>(std::bit_cast<uint32_t>(t[__builtin_ctz(static_cast<unsigned>(h.mask))]) + nudge);
                if (bt < rays[lane].tmax) {
                    want[lane].found = true;
                    want[lane].best = {bt, static_cast<uint32_t>(id(rng)), 0.25f, 0.5f};
                }
            }
        }
        __m256 lo[3], dir[3];
        for (int a = 0; a < 3; ++a) lo[a] = _mm256_load_ps(o[a]), dir[a] = _mm256_load_ps(d[a]);
        simd::ShearLanes lanes;
        if (!simd::make_shear_lanes(lo, dir, _mm256_load_si256(reinterpret_cast<const __m256i*>(ignore)), lanes)) continue;
        ++shared;
        alignas(32) float t0[8], b1[8], b2[8];
        alignas(32) uint32_t id0[8], found0[8];
        for (int lane = 0; lane < 8; ++lane) {
            t0[lane] = want[lane].best.t, b1[lane] = want[lane].best.b1, b2[lane] = want[lane].best.b2;
            id0[lane] = want[lane].found ? want[lane].best.triangle : no_triangle;
            found0[lane] = want[lane].found ? ~0u : 0u;
        }
        simd::LaneClosest c{_mm256_load_ps(t0), _mm256_load_ps(b1), _mm256_load_ps(b2),
                            _mm256_load_si256(reinterpret_cast<const __m256i*>(id0)),
                            _mm256_load_si256(reinterpret_cast<const __m256i*>(found0))};
        const int mask = round % 5 ? 0xff : pick(rng) * 31 % 256;
        const int changed = simd::closest_in_lanes(p, lanes, mask, c);
        alignas(32) float t[8], g1[8], g2[8];
        alignas(32) uint32_t got_id[8], found[8];
        _mm256_store_ps(t, c.t), _mm256_store_ps(g1, c.b1), _mm256_store_ps(g2, c.b2);
        _mm256_store_si256(reinterpret_cast<__m256i*>(got_id), c.id);
        _mm256_store_si256(reinterpret_cast<__m256i*>(found), c.found);
        for (int lane = 0; lane < 8; ++lane) {
            const RayHit before = want[lane].best;
            const bool had = want[lane].found;
            if (mask >> lane & 1) simd::closest_in_packet(p, one[lane], rays[lane].tmax, want[lane]);
            const bool moved = want[lane].found && (!had || before.t != want[lane].best.t || before.triangle != want[lane].best.triangle);
            ASSERT_EQ(changed >> lane & 1, moved ? 1 : 0) << round << " lane " << lane;
            ASSERT_EQ(found[lane] != 0, want[lane].found) << round << " lane " << lane;
            ASSERT_EQ(std::bit_cast<uint32_t>(t[lane]), std::bit_cast<uint32_t>(want[lane].best.t)) << round << " lane " << lane;
            if (!want[lane].found) continue;
            ASSERT_EQ(got_id[lane], want[lane].best.triangle) << round << " lane " << lane;
            ASSERT_EQ(std::bit_cast<uint32_t>(g1[lane]), std::bit_cast<uint32_t>(want[lane].best.b1)) << round << " lane " << lane;
            ASSERT_EQ(std::bit_cast<uint32_t>(g2[lane]), std::bit_cast<uint32_t>(want[lane].best.b2)) << round << " lane " << lane;
            hits += moved;
            kept += had && !moved && (mask >> lane & 1);
            ties += moved && std::popcount(static_cast<unsigned>(simd::hit_packet(p, one[lane], INFINITY).mask)) > 1;
        }
    }
    EXPECT_GT(shared, 15000);
    EXPECT_GT(hits, 20000);
    EXPECT_GT(ties, 10000);
    EXPECT_GT(kept, 8000);
}

// certainly_outside_lanes, the float pre-test of the leaf tests (here as the
// closest-hit leaf fold uses it; BvhArea.FloatEdgeFilterCallsOutsideOnly-
// WhatIsOutsideExactly tests it on the occlusion side), claims "edge
// functions of both signs" only where the exact ones (two floats'
// products in double, as lane_edges makes them) have both signs, so that it
// never drops a lane the double test would keep. The corners are made to
// defeat a float sign: nearly on a line through the origin (U, V, W are
// cancellations of a few ulps), exactly on an edge or a vertex (a 0), at
// magnitudes whose products are subnormal or overflow, and with ±0, ±inf
// and NaN among them. With the bound at 0, or at 2^-25 |q| instead of
// 2^-21 |q| + 2^-140, this test fails.
float split_edges_corner(std::mt19937& rng, int kind, int k, float x, float y) {
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::uniform_int_distribution<int> ulps(-3, 3);
    const auto nudge = [&](float f) { return std::bit_cast<float>(std::bit_cast<int32_t>(f) + ulps(rng)); };
    const float specials[] = {0.0f, -0.0f, INFINITY, -INFINITY, std::numeric_limits<float>::quiet_NaN(), 1e-45f, -1e-40f, FLT_MAX};
    switch (kind) {
        case 0: return u(rng);
        case 1: return nudge((k == 1 ? -0.5f : 1.0f + k) * x);                    // along a line through the origin
        case 2: return k == 2 ? u(rng) : (k == 0 ? x : -x);                      // the origin on edge 0-1 (or a corner at 0)
        case 3: return std::ldexp(nudge((k == 1 ? -0.5f : 1.0f + k) * x), -70);  // subnormal products
        case 4: return std::ldexp(u(rng), ulps(rng) + 63);                      // products near and past FLT_MAX
        case 5: return std::uniform_int_distribution<int>(0, 3)(rng) ? nudge(y) : specials[std::uniform_int_distribution<int>(0, 7)(rng)];
        case 6: return std::ldexp(nudge((k == 1 ? -0.5f : 1.0f + k) * x), -66);  // products around 2^-126..2^-149
        default: return std::ldexp(k == 2 ? u(rng) : (k == 0 ? x : -x), -70);   // on an edge, subnormal products
    }
}

TEST(BvhLanesClosest, FloatEdgePreTestDropsOnlyLanesTheDoubleTestMisses) {
    std::mt19937 rng(13);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    long claimed = 0, near_claimed = 0, lanes = 0;
    for (int round = 0; round < 200000; ++round) {
        alignas(32) float x[3][8], y[3][8];
        int kinds[8];
        for (int lane = 0; lane < 8; ++lane) {
            const int kind = kinds[lane] = (round + lane) % 8;
            const float px = u(rng), py = u(rng);
            for (int k = 0; k < 3; ++k) {
                x[k][lane] = split_edges_corner(rng, kind, k, px, py);
                y[k][lane] = split_edges_corner(rng, kind, k, py, px);
            }
        }
        __m256 sx[3], sy[3];
        for (int k = 0; k < 3; ++k) sx[k] = _mm256_load_ps(x[k]), sy[k] = _mm256_load_ps(y[k]);
        const int split = simd::certainly_outside_lanes(sx, sy);
        for (int lane = 0; lane < 8; ++lane) {
            ++lanes;
            if (!(split >> lane & 1)) continue;
            ++claimed;
            near_claimed += kinds[lane] == 1 || kinds[lane] >= 6;
            // lane_edges' U, V, W and its sign tests, in double.
            const auto edge = [&](int a, int b) {
                return static_cast<double>(x[a][lane]) * y[b][lane] - static_cast<double>(y[a][lane]) * x[b][lane];
            };
            const double e[3] = {edge(2, 1), edge(0, 2), edge(1, 0)};
            const bool neg = e[0] < 0.0 || e[1] < 0.0 || e[2] < 0.0, pos = e[0] > 0.0 || e[1] > 0.0 || e[2] > 0.0;
            ASSERT_TRUE(neg && pos) << "round " << round << " lane " << lane << " kind " << kinds[lane] << ": "
                                    << e[0] << " " << e[1] << " " << e[2];
        }
    }
    EXPECT_GT(claimed, lanes / 5);  // it does drop lanes: most random corners miss
    EXPECT_GT(near_claimed, 5000);
}

// The batch's packets that share make_shear's axes take the 8-ray leaf fold
// (bvh_packet.cpp): coherent bundles of 8 rays through a tie-heavy mesh
// (welded sphere and a grid cube: shared edges and vertices), aimed at
// vertices and edges, with per-ray tmax and ignored triangles, in every
// octant. The answers are the single query's, bit for bit, and most packets
// do take that path.
TEST(BvhLanesClosest, SharedAxisPacketsMatchSingleRays) {
    Soup s = welded_sphere(40, 20, 1.0f, {0, 0, 0});
    const Soup cube = grid_cube(4, {-0.5f, -0.5f, 1.2f}, 1.0f);
    for (const glm::uvec3& t : cube.triangles) {
        const auto base = static_cast<uint32_t>(s.positions.size());
        s.triangles.push_back({base + t.x, base + t.y, base + t.z});
    }
    s.positions.insert(s.positions.end(), cube.positions.begin(), cube.positions.end());
    const Bvh bvh = build_bvh(s.positions, s.triangles);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::uniform_int_distribution<size_t> pick(0, s.triangles.size() - 1);
    std::vector<Ray> rays;
    int shared = 0;
    for (int packet = 0; packet < 2000; ++packet) {
        const glm::vec3 from = 3.0f * glm::normalize(glm::vec3(u(rng), u(rng), u(rng)) - 0.5f);
        const glm::uvec3 t = s.triangles[pick(rng)];
        alignas(32) float o[3][8], d[3][8];
        for (int k = 0; k < 8; ++k) {
            Ray r;
            r.origin = from + 0.05f * (glm::vec3(u(rng), u(rng), u(rng)) - 0.5f);
            const glm::vec3 a = s.positions[t[k % 3]], b = s.positions[t[(k + 1) % 3]];
            r.dir = (k % 4 == 0 ? a : k % 4 == 1 ? 0.5f * (a + b) : a + u(rng) * (b - a)) - r.origin;
            if (k == 7) r.dir += 0.02f * (glm::vec3(u(rng), u(rng), u(rng)) - 0.5f);
            if (packet % 3 == 0) r.tmax = (0.5f + u(rng)) * glm::length(r.dir) / glm::length(r.dir);
            if (packet % 5 == 0 && k % 2) r.ignore = static_cast<uint32_t>(pick(rng) % 2 ? t.x : pick(rng));
            for (int a2 = 0; a2 < 3; ++a2) o[a2][k] = r.origin[a2], d[a2][k] = r.dir[a2];
            rays.push_back(r);
        }
        __m256 lo[3], dir[3];
        for (int a2 = 0; a2 < 3; ++a2) lo[a2] = _mm256_load_ps(o[a2]), dir[a2] = _mm256_load_ps(d[a2]);
        simd::ShearLanes lanes;
        shared += simd::make_shear_lanes(lo, dir, _mm256_setzero_si256(), lanes);
    }
    expect_batch_matches_single(bvh, rays);
    EXPECT_GT(shared, 1500);
    int hits = 0;
    for (const Ray& r : rays) {
        RayHit h;
        hits += intersect_closest(bvh, r, h);
    }
    EXPECT_GT(hits, 8000);
}
}  // namespace
}  // namespace shadelab
