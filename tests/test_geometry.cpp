// test_geometry.cpp — triangulation, vertex normals, generated models, mesh helpers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>

#include "shadelab/geometry.hpp"
#include "shadelab/mesh.hpp"

namespace shadelab {
namespace {

constexpr double pi = std::numbers::pi;

// Shoelace formula: signed area of a polygon in the xy-plane.
double shoelace(const std::vector<glm::dvec3>& p) {
    double a = 0.0;
    for (size_t i = 0; i < p.size(); ++i) {
        const auto& u = p[i];
        const auto& v = p[(i + 1) % p.size()];
        a += u.x * v.y - v.x * u.y;
    }
    return 0.5 * a;
}

// Even-odd ray test: is q inside the polygon (xy-plane)?
bool inside(const std::vector<glm::dvec3>& p, glm::dvec2 q) {
    bool in = false;
    for (size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
        if ((p[i].y > q.y) != (p[j].y > q.y) &&
            q.x < (p[j].x - p[i].x) * (q.y - p[i].y) / (p[j].y - p[i].y) + p[i].x)
            in = !in;
    }
    return in;
}

// A star of `points` spikes: 2*points corners, alternating radius 1 and 0.4, CCW.
std::vector<glm::dvec3> star(int points) {
    std::vector<glm::dvec3> p;
    for (int i = 0; i < 2 * points; ++i) {
        const double a = pi * i / points;
        const double r = i % 2 == 0 ? 1.0 : 0.4;
        p.push_back({r * std::cos(a), r * std::sin(a), 0.0});
    }
    return p;
}

// A comb with `teeth` teeth (4*teeth corners), CCW: a base bar with teeth pointing up.
std::vector<glm::dvec3> comb(int teeth) {
    std::vector<glm::dvec3> p{{0, 0, 0}, {2.0 * teeth - 1, 0, 0}};
    for (int i = teeth - 1; i >= 0; --i) {
        p.push_back({2.0 * i + 1, 3, 0});
        p.push_back({2.0 * i, 3, 0});
        if (i > 0) {
            p.push_back({2.0 * i, 1, 0});
            p.push_back({2.0 * i - 1, 1, 0});
        }
    }
    return p;
}

// Checks a triangulation of a planar xy polygon: n-2 triangles, all wound
// like the polygon, none of zero area, areas summing to the shoelace area,
// every triangle's centroid inside the polygon.
void expect_good_triangulation(const std::vector<glm::dvec3>& poly, const std::vector<glm::uvec3>& tris) {
    ASSERT_EQ(tris.size(), poly.size() - 2);
    double total = 0.0;
    for (const auto& t : tris) {
        ASSERT_LT(t.x, poly.size());
        ASSERT_LT(t.y, poly.size());
        ASSERT_LT(t.z, poly.size());
        const glm::dvec3 n = face_normal_raw(poly[t.x], poly[t.y], poly[t.z]);
        EXPECT_GT(n.z, 1e-9) << "triangle wound against the polygon or of zero area";
        total += 0.5 * n.z;
        const glm::dvec3 c = (poly[t.x] + poly[t.y] + poly[t.z]) / 3.0;
        EXPECT_TRUE(inside(poly, {c.x, c.y})) << "triangle outside the polygon";
    }
    EXPECT_NEAR(total, shoelace(poly), 1e-9 * std::abs(shoelace(poly)));
}

TEST(FaceNormal, RightHandRuleAndTwiceArea) {
    EXPECT_EQ(face_normal_raw({0, 0, 0}, {1, 0, 0}, {0, 1, 0}), glm::dvec3(0, 0, 1));
    EXPECT_EQ(face_normal_raw({0, 0, 0}, {0, 1, 0}, {1, 0, 0}), glm::dvec3(0, 0, -1));
    // Legs 2 and 3: area 3, so the raw normal has length 6.
    EXPECT_DOUBLE_EQ(glm::length(face_normal_raw({1, 1, 1}, {3, 1, 1}, {1, 4, 1})), 6.0);
}

TEST(Triangulate, ConvexSquareIsAFan) {
    const std::vector<glm::dvec3> sq{{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
    const auto tris = triangulate_polygon(sq);
    expect_good_triangulation(sq, tris);
    EXPECT_EQ(tris[0], glm::uvec3(0, 1, 2));
    EXPECT_EQ(tris[1], glm::uvec3(0, 2, 3));
}

TEST(Triangulate, ConcaveStar66Gon) {
    const auto poly = star(33);
    ASSERT_EQ(poly.size(), 66u);
    expect_good_triangulation(poly, triangulate_polygon(poly));
}

TEST(Triangulate, ConcaveComb) {
    const auto poly = comb(17);
    ASSERT_EQ(poly.size(), 68u);
    expect_good_triangulation(poly, triangulate_polygon(poly));
}

TEST(Triangulate, StarInATiltedFarOffPlane) {
    // The same star rotated into a tilted plane far from the origin: the
    // triangulation works in the polygon's own plane.
    const auto flat = star(33);
    const glm::dvec3 ex = glm::normalize(glm::dvec3(1, 2, 0.5));
    const glm::dvec3 ey = glm::normalize(glm::cross(glm::dvec3(0.3, -0.2, 1.0), ex));
    const glm::dvec3 off(1e5, -2e5, 3e4);
    std::vector<glm::dvec3> poly;
    for (const auto& p : flat) poly.push_back(off + p.x * ex + p.y * ey);
    const auto tris = triangulate_polygon(poly);
    ASSERT_EQ(tris.size(), 64u);
    const glm::dvec3 ez = glm::cross(ex, ey);
    double total = 0.0;
    for (const auto& t : tris) {
        const double a = 0.5 * glm::dot(face_normal_raw(poly[t.x], poly[t.y], poly[t.z]), ez);
        EXPECT_GT(a, 0.0);
        total += a;
    }
    EXPECT_NEAR(total, shoelace(flat), 1e-7);
}

TEST(Triangulate, ClockwiseInputKeepsItsWinding) {
    auto poly = star(5);
    std::reverse(poly.begin(), poly.end());
    const auto tris = triangulate_polygon(poly);
    ASSERT_EQ(tris.size(), 8u);
    double total = 0.0;
    for (const auto& t : tris) {
        const double z = face_normal_raw(poly[t.x], poly[t.y], poly[t.z]).z;
        EXPECT_LT(z, 0.0);
        total += 0.5 * z;
    }
    EXPECT_NEAR(total, shoelace(poly), 1e-12);
}

TEST(Triangulate, CollinearCornersGiveNoSlivers) {
    // A square with a corner in the middle of every side: 8 corners, 6 triangles, none flat.
    const std::vector<glm::dvec3> poly{{-1, -1, 0}, {0, -1, 0}, {1, -1, 0}, {1, 0, 0},
                                       {1, 1, 0},   {0, 1, 0},  {-1, 1, 0}, {-1, 0, 0}};
    expect_good_triangulation(poly, triangulate_polygon(poly));
    // A triangle with extra corners along one side.
    const std::vector<glm::dvec3> tri{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {0, 3, 0}};
    expect_good_triangulation(tri, triangulate_polygon(tri));
}

TEST(Triangulate, DuplicateCornersAreSkipped) {
    const std::vector<glm::dvec3> poly{{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 0}};
    const auto tris = triangulate_polygon(poly);
    ASSERT_EQ(tris.size(), 2u);
    double total = 0.0;
    for (const auto& t : tris) {
        const double z = face_normal_raw(poly[t.x], poly[t.y], poly[t.z]).z;
        EXPECT_GT(z, 0.0);
        total += 0.5 * z;
    }
    EXPECT_DOUBLE_EQ(total, 1.0);
}

TEST(Triangulate, ZeroAreaPolygonsYieldNothing) {
    EXPECT_TRUE(triangulate_polygon({}).empty());
    EXPECT_TRUE(triangulate_polygon({{0, 0, 0}, {1, 0, 0}}).empty());
    EXPECT_TRUE(triangulate_polygon({{1, 2, 3}, {1, 2, 3}, {1, 2, 3}}).empty());
    EXPECT_TRUE(triangulate_polygon({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}).empty());
    EXPECT_TRUE(triangulate_polygon({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {1.5, 0, 0}}).empty());
    // A thin but real triangle is kept.
    EXPECT_EQ(triangulate_polygon({{0, 0, 0}, {1, 0, 0}, {0.5, 1e-6, 0}}).size(), 1u);
}

TEST(Triangulate, ExtremeScalesKeepEveryTriangle) {
    // Squared lengths under/overflow at 1e-90 and 1e160 (and offsets from
    // the centroid overflow at 1e308), but the polygons are real: the same
    // triangulation as at scale 1, and none called degenerate.
    const std::vector<glm::dvec3> tri{{0.3, 0.1, 0.2}, {1.7, 0.4, -0.5}, {0.2, 1.9, 0.8}};
    const auto poly = star(7);
    const auto tri1 = triangulate_polygon(tri);
    const auto poly1 = triangulate_polygon(poly);
    ASSERT_EQ(tri1.size(), 1u);
    for (double s : {1e-300, 1e-160, 1e-90, 1e-78, 1e140, 1e160, 1e200, 1e300}) {
        std::vector<glm::dvec3> t = tri, p = poly;
        for (auto& c : t) c *= s;
        for (auto& c : p) c *= s;
        EXPECT_EQ(triangulate_polygon(t), tri1) << s;
        const auto got = triangulate_polygon(p);
        EXPECT_EQ(got, poly1) << s;
        expect_good_triangulation(poly, got);  // judged on the unscaled star
    }
    // Corners spanning the whole double range.
    EXPECT_EQ(triangulate_polygon({{-1e308, -1e308, 0}, {1e308, -1e308, 0}, {0, 1e308, 0}}).size(), 1u);
    // A real triangle far from the origin at a tiny scale, and non-finite corners give nothing.
    EXPECT_EQ(triangulate_polygon({{1e-200, 0, 0}, {1e-200 + 1e-210, 0, 0}, {1e-200, 1e-210, 0}}).size(), 1u);
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    EXPECT_TRUE(triangulate_polygon({{0, 0, 0}, {1, 0, 0}, {0, nan, 0}}).empty());
    EXPECT_TRUE(triangulate_polygon({{0, 0, 0}, {inf, 0, 0}, {0, 1, 0}}).empty());
}

TEST(AreaWeightedNormals, BigTriangleOutweighsSmallOne) {
    // Vertex 0 is shared by a big triangle in z=0 (normal +Z, area 50) and a
    // small one in x=0 (normal +X, area 0.5): the sum of raw normals is (1, 0, 100).
    const std::vector<glm::vec3> pos{{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 1, 0}, {0, 0, 1}};
    const std::vector<glm::uvec3> tris{{0, 1, 2}, {0, 3, 4}};
    const auto n = area_weighted_normals(pos, tris);
    const glm::dvec3 want = glm::normalize(glm::dvec3(1, 0, 100));
    EXPECT_NEAR(n[0].x, want.x, 1e-6);
    EXPECT_NEAR(n[0].y, want.y, 1e-6);
    EXPECT_NEAR(n[0].z, want.z, 1e-6);
    EXPECT_EQ(n[1], glm::vec3(0, 0, 1));
    EXPECT_EQ(n[4], glm::vec3(1, 0, 0));
}

TEST(AreaWeightedNormals, CancellingSumFallsBackToFirstFace) {
    // The same triangle twice, wound both ways: the sums cancel exactly.
    const std::vector<glm::vec3> pos{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    const auto n = area_weighted_normals(pos, {{0, 1, 2}, {0, 2, 1}});
    for (const auto& v : n) EXPECT_EQ(v, glm::vec3(0, 0, 1));
}

TEST(AreaWeightedNormals, DegenerateTrianglesContributeNothing) {
    // Triangle 1 has zero area (collinear); vertex 3 touches only it.
    const std::vector<glm::vec3> pos{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {3, 3, 3}};
    const auto n = area_weighted_normals(pos, {{0, 1, 2}, {0, 1, 3}, {4, 4, 4}});
    EXPECT_EQ(n[0], glm::vec3(0, 0, 1));
    EXPECT_EQ(n[1], glm::vec3(0, 0, 1));
    EXPECT_EQ(n[3], glm::vec3(0, 0, 1));  // no face at all: +Z
    EXPECT_EQ(n[4], glm::vec3(0, 0, 1));
    for (const auto& v : n) EXPECT_FLOAT_EQ(glm::length(v), 1.0f);
}

TEST(AreaWeightedNormals, UntouchedVertexGetsPlusZ) {
    const auto n = area_weighted_normals({{0, 0, 0}, {0, 1, 0}, {0, 0, 1}, {5, 5, 5}}, {{0, 1, 2}});
    EXPECT_EQ(n[0], glm::vec3(1, 0, 0));
    EXPECT_EQ(n[3], glm::vec3(0, 0, 1));
}

TEST(NormalAccumulator, SlotsSkipsAndFallbacks) {
    NormalAccumulator acc(4);
    EXPECT_EQ(acc.size(), 4u);
    const glm::dvec3 o(0, 0, 0), x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
    // Slot 0 gets +Z (area 0.5) and +X (area 2): sum (4, 0, 1).
    acc.add({0, 1, NormalAccumulator::no_slot}, o, x, y);
    acc.add({0, NormalAccumulator::no_slot, 99}, o, 2.0 * y, 2.0 * z);  // 99: out of range, skipped
    // Slot 1 also gets the same face wound the other way, once per corner.
    acc.add({1, 1, 1}, o, y, x);
    // Zero-area and non-finite triangles contribute nothing to slot 2.
    acc.add({2, 2, 2}, o, x, 2.0 * x);
    const double inf = std::numeric_limits<double>::infinity();
    acc.add({2, 2, 2}, o, glm::dvec3(inf, 0, 0), y);
    const glm::dvec3 want = glm::normalize(glm::dvec3(4, 0, 1));
    const glm::vec3 n0 = acc.resolve(0);
    EXPECT_NEAR(n0.x, want.x, 1e-6);
    EXPECT_NEAR(n0.y, want.y, 1e-6);
    EXPECT_NEAR(n0.z, want.z, 1e-6);
    // Slot 1: +Z once, then -Z three times (one per corner): sum -2Z, not cancelled.
    EXPECT_EQ(acc.resolve(1), glm::vec3(0, 0, -1));
    EXPECT_EQ(acc.resolve(2), glm::vec3(0, 0, 1));  // nothing usable: +Z
    EXPECT_EQ(acc.resolve(3), glm::vec3(0, 0, 1));  // untouched: +Z
}

TEST(NormalAccumulator, CancelledSumUsesFirstFaceNotPlusZ) {
    NormalAccumulator acc(1);
    const glm::dvec3 o(0, 0, 0), x(1, 0, 0), z(0, 0, 1);
    acc.add({0, NormalAccumulator::no_slot, NormalAccumulator::no_slot}, o, z, x);  // +Y
    acc.add({0, NormalAccumulator::no_slot, NormalAccumulator::no_slot}, o, x, z);  // -Y
    EXPECT_EQ(acc.resolve(0), glm::vec3(0, 1, 0));
}

// lone_triangle_normal must be add() then resolve() on a fresh slot, bit for
// bit (the loader's flat faces rely on it): random triangles at many
// scales, a face normal with -0 components (the sum turns them into +0),
// zero-area, non-finite and subnormal-sized ones.
TEST(NormalAccumulator, LoneTriangleNormalIsAddThenResolveBitForBit) {
    const auto same_bits = [](const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
        NormalAccumulator acc(1);
        acc.add({0, NormalAccumulator::no_slot, NormalAccumulator::no_slot}, a, b, c);
        const glm::vec3 want = acc.resolve(0), got = NormalAccumulator::lone_triangle_normal(a, b, c);
        return std::memcmp(&want, &got, sizeof want) == 0;
    };
    const double inf = std::numeric_limits<double>::infinity();
    const glm::dvec3 o(0, 0, 0), x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
    EXPECT_TRUE(same_bits(o, x, y));
    EXPECT_TRUE(same_bits(o, y, x));                             // -Z: x and y of the cross product are -0
    EXPECT_EQ(NormalAccumulator::lone_triangle_normal(o, y, x), glm::vec3(0, 0, -1));
    EXPECT_FALSE(std::signbit(NormalAccumulator::lone_triangle_normal(o, y, x).x));  // +0, as the sum makes it
    EXPECT_TRUE(same_bits(o, x, 2.0 * x));                       // zero area: +Z
    EXPECT_TRUE(same_bits(o, glm::dvec3(inf, 0, 0), y));         // non-finite: +Z
    EXPECT_TRUE(same_bits(1e-160 * x, 1e-160 * y, 1e-160 * z));  // the cross product is subnormal
    EXPECT_TRUE(same_bits(1e150 * x, 1e150 * y, 1e150 * z));     // ... or overflows
    uint64_t state = 12345;
    const auto next = [&] {  // a 64-bit LCG (Knuth's MMIX constants): reproducible
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
    };
    for (int i = 0; i < 2000; ++i) {
        const double scale = std::ldexp(1.0, (i % 61) * 10 - 300);
        const glm::dvec3 a(next(), next(), next()), b(next(), next(), next()), c(next(), next(), next());
        ASSERT_TRUE(same_bits(scale * a, scale * b, scale * c)) << i;
        ASSERT_TRUE(same_bits(a + 1e6, b + 1e6, a + 1e6 + 1e-9 * c)) << i;  // far off, thin
    }
}

double mesh_area(const Mesh& m) {
    double a = 0.0;
    for (const auto& t : m.triangles)
        a += 0.5 * glm::length(face_normal_raw(glm::dvec3(m.positions[t.x]), glm::dvec3(m.positions[t.y]),
                                               glm::dvec3(m.positions[t.z])));
    return a;
}

void expect_valid_sphere(const Mesh& m, int segments, int rings) {
    ASSERT_EQ(m.triangles.size(), static_cast<size_t>(2 * segments * (rings - 1)));
    ASSERT_EQ(m.normals.size(), m.positions.size());
    ASSERT_EQ(m.texcoords.size(), m.positions.size());
    ASSERT_EQ(m.material_of.size(), m.triangles.size());
    ASSERT_EQ(m.materials.size(), 1u);
    for (size_t i = 0; i < m.positions.size(); ++i) {
        EXPECT_NEAR(glm::length(m.positions[i]), 1.0f, 1e-6f);
        EXPECT_EQ(m.normals[i], m.positions[i]);  // analytic: n = p
        EXPECT_GE(m.texcoords[i].x, 0.0f);
        EXPECT_LE(m.texcoords[i].x, 1.0f);
        EXPECT_GE(m.texcoords[i].y, 0.0f);
        EXPECT_LE(m.texcoords[i].y, 1.0f);
    }
    for (const auto& t : m.triangles) {
        ASSERT_LT(std::max({t.x, t.y, t.z}), m.positions.size());
        const glm::dvec3 a(m.positions[t.x]), b(m.positions[t.y]), c(m.positions[t.z]);
        const glm::dvec3 n = face_normal_raw(a, b, c);
        EXPECT_GT(glm::length(n), 1e-9) << "zero-area triangle";
        EXPECT_GT(glm::dot(n, a + b + c), 0.0) << "not counter-clockwise from outside";
    }
}

TEST(UvSphere, CountsNormalsAndWinding) {
    expect_valid_sphere(make_uv_sphere(16, 8), 16, 8);
    expect_valid_sphere(make_uv_sphere(3, 2), 3, 2);
    expect_valid_sphere(make_uv_sphere(7, 5), 7, 5);
}

TEST(UvSphere, TooFewSegmentsAreClamped) { expect_valid_sphere(make_uv_sphere(1, 0), 3, 2); }

TEST(UvSphere, ApproachesTheSphereArea) {
    // Surface area of the unit sphere: 4*pi; the inscribed mesh is slightly smaller.
    const double a = mesh_area(make_uv_sphere(128, 64));
    EXPECT_LT(a, 4.0 * pi);
    EXPECT_GT(a, 0.999 * 4.0 * pi);
}

TEST(UvSphere, WithAboutPicksNearbyCount) {
    // Counts come in steps of about 2*s, coarse (12%) only for tiny spheres.
    EXPECT_NEAR(static_cast<double>(make_uv_sphere_with_about(100).triangles.size()), 100.0, 15.0);
    for (int64_t want : {1000, 10000, 250000}) {
        const Mesh m = make_uv_sphere_with_about(want);
        EXPECT_NEAR(static_cast<double>(m.triangles.size()), static_cast<double>(want), 0.05 * want) << want;
    }
    const Mesh tiny = make_uv_sphere_with_about(0);
    EXPECT_GT(tiny.triangles.size(), 0u);
    // 2*s*(s/2-1) nearest 1000: s = 33 gives 990.
    expect_valid_sphere(make_uv_sphere_with_about(1000), 33, 16);
}

TEST(Plane, SquareFacingPlusZ) {
    const Mesh m = make_plane();
    ASSERT_EQ(m.triangles.size(), 2u);
    EXPECT_DOUBLE_EQ(mesh_area(m), 4.0);
    for (const auto& n : m.normals) EXPECT_EQ(n, glm::vec3(0, 0, 1));
    for (const auto& t : m.triangles) {
        const glm::dvec3 n = face_normal_raw(glm::dvec3(m.positions[t.x]), glm::dvec3(m.positions[t.y]),
                                             glm::dvec3(m.positions[t.z]));
        EXPECT_GT(n.z, 0.0);
    }
    const Bounds b = mesh_bounds(m);
    EXPECT_EQ(b.min, glm::dvec3(-1, -1, 0));
    EXPECT_EQ(b.max, glm::dvec3(1, 1, 0));
    EXPECT_EQ(m.materials.size(), 1u);
    EXPECT_EQ(m.texcoords.size(), 4u);
}

TEST(MeshBounds, EmptyAndDouble) {
    EXPECT_TRUE(mesh_bounds(Mesh{}).empty());
    Mesh m;
    m.positions = {{1e6f, -2, 3}, {-5, 7.5f, 0.25f}};
    const Bounds b = mesh_bounds(m);
    EXPECT_FALSE(b.empty());
    EXPECT_EQ(b.min, glm::dvec3(-5, -2, 0.25));
    EXPECT_EQ(b.max, glm::dvec3(1e6, 7.5, 3));
}

TEST(AppendMesh, RenumbersVerticesAndMaterials) {
    Mesh dst = make_plane();
    Mesh src = make_plane();
    src.materials[0].name = "second";
    for (auto& p : src.positions) p.z = 5.0f;
    append_mesh(dst, src);
    ASSERT_EQ(dst.positions.size(), 8u);
    ASSERT_EQ(dst.normals.size(), 8u);
    ASSERT_EQ(dst.texcoords.size(), 8u);
    ASSERT_EQ(dst.triangles.size(), 4u);
    EXPECT_EQ(dst.triangles[2], glm::uvec3(4, 5, 6));
    EXPECT_EQ(dst.triangles[3], glm::uvec3(4, 6, 7));
    ASSERT_EQ(dst.materials.size(), 2u);
    EXPECT_EQ(dst.material_of, (std::vector<uint32_t>{0, 0, 1, 1}));
    EXPECT_EQ(dst.materials[1].name, "second");
    for (uint32_t i : {4u, 5u, 6u, 7u}) EXPECT_EQ(dst.positions[i].z, 5.0f);
}

TEST(AppendMesh, TexcoordsStayPerVertex) {
    Mesh plain = make_plane();
    plain.texcoords.clear();
    Mesh dst = plain;
    append_mesh(dst, make_plane());  // without + with
    ASSERT_EQ(dst.texcoords.size(), dst.positions.size());
    EXPECT_EQ(dst.texcoords[0], glm::vec2(0.0f));
    EXPECT_EQ(dst.texcoords[6], glm::vec2(1.0f, 1.0f));
    Mesh dst2 = make_plane();
    append_mesh(dst2, plain);  // with + without
    ASSERT_EQ(dst2.texcoords.size(), dst2.positions.size());
    EXPECT_EQ(dst2.texcoords[6], glm::vec2(0.0f));
    Mesh empty;
    append_mesh(empty, plain);  // into an empty mesh: still none
    EXPECT_TRUE(empty.texcoords.empty());
    EXPECT_EQ(empty.triangles, plain.triangles);
}

}  // namespace
}  // namespace shadelab
