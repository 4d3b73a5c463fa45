// test_clip.cpp — homogeneous clipping: planes, near-plane cuts, degenerate
// w, watertight shared edges, and clip + raster of a mesh through the eye.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "raster/clip.hpp"
#include "raster/raster.hpp"
#include "raster/transform.hpp"

using namespace shadelab;

namespace {

constexpr int kW = 96, kH = 72;

glm::dmat4 test_projection() { return glm::perspective(glm::radians(50.0), double(kW) / kH, 0.1, 100.0); }

// Clip-space position of an eye-space point.
glm::dvec4 eye_to_clip(const glm::dvec3& e) { return test_projection() * glm::dvec4(e, 1.0); }

// Inside plane p up to rounding. A clipped corner is computed from the
// triangle's corners, so its error is relative to their size `scale` (not
// to its own, which can be far smaller).
bool inside_plane(const glm::dvec4& p, const glm::dvec4& c, double scale) {
    const double norm = std::abs(p.x) + std::abs(p.y) + std::abs(p.z) + std::abs(p.w);
    return glm::dot(p, c) >= -1e-12 * norm * scale;
}

// Checks a clipped polygon: corner count, finite values, inside every
// plane, and that the bary interpolates the original corners to the
// clipped position (positions and bary are clipped together).
void check_polygon(const ClipVertex tri[3], const ClipVertex* out, int n, const ClipVolume& vol) {
    ASSERT_TRUE(n == 0 || (n >= 3 && n <= max_clip_vertices)) << n;
    double scale = 0.0;
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 4; ++k) scale = std::max(scale, std::abs(tri[i].pos[k]));
    for (int i = 0; i < n; ++i) {
        const ClipVertex& v = out[i];
        for (int k = 0; k < 4; ++k) ASSERT_TRUE(std::isfinite(v.pos[k])) << "corner " << i;
        ASSERT_TRUE(std::isfinite(v.bary.x) && std::isfinite(v.bary.y));
        EXPECT_GE(v.pos.w, -1e-12 * scale);
        for (int p = 0; p < 6; ++p)
            EXPECT_TRUE(inside_plane(vol.planes[p], v.pos, scale)) << "corner " << i << " plane " << p;
        // Inside the original triangle.
        EXPECT_GE(v.bary.x, -1e-12);
        EXPECT_GE(v.bary.y, -1e-12);
        EXPECT_LE(v.bary.x + v.bary.y, 1.0 + 1e-12);
        const glm::dvec4 rebuilt =
            tri[0].pos + v.bary.x * (tri[1].pos - tri[0].pos) + v.bary.y * (tri[2].pos - tri[0].pos);
        for (int k = 0; k < 4; ++k) EXPECT_NEAR(rebuilt[k], v.pos[k], 1e-12 * scale) << "corner " << i;
    }
}

int clip_all(const ClipVertex tri[3], const ClipVolume& vol, ClipVertex* out) {
    const uint32_t mask = outcode(tri[0].pos, vol) | outcode(tri[1].pos, vol) | outcode(tri[2].pos, vol);
    return clip_triangle(tri, vol, mask, out);
}

}  // namespace

TEST(Clip, PlanesAreTheWindowGuardBand) {
    const ClipVolume vol = make_clip_volume(kW, kH);
    const double G = guard_band_pixels;
    for (double w : {0.01, 1.0, 37.5, 1e4}) {
        // Clip x whose window x is `win`: win = (x/w * 0.5 + 0.5) * W.
        auto cx = [&](double win) { return (win / kW * 2.0 - 1.0) * w; };
        auto cy = [&](double win) { return (win / kH * 2.0 - 1.0) * w; };
        EXPECT_EQ(outcode({cx(-G + 0.5), 0, 0, w}, vol), 0u);
        EXPECT_EQ(outcode({cx(-G - 0.5), 0, 0, w}, vol), 1u << 2);
        EXPECT_EQ(outcode({cx(kW + G - 0.5), 0, 0, w}, vol), 0u);
        EXPECT_EQ(outcode({cx(kW + G + 0.5), 0, 0, w}, vol), 1u << 3);
        EXPECT_EQ(outcode({0, cy(-G + 0.5), 0, w}, vol), 0u);
        EXPECT_EQ(outcode({0, cy(-G - 0.5), 0, w}, vol), 1u << 4);
        EXPECT_EQ(outcode({0, cy(kH + G - 0.5), 0, w}, vol), 0u);
        EXPECT_EQ(outcode({0, cy(kH + G + 0.5), 0, w}, vol), 1u << 5);
        // Near and far: -w <= z <= w, exactly.
        EXPECT_EQ(outcode({0, 0, -w, w}, vol), 0u);
        EXPECT_EQ(outcode({0, 0, w, w}, vol), 0u);
        EXPECT_EQ(outcode({0, 0, -w * 1.001, w}, vol), 1u << 0);
        EXPECT_EQ(outcode({0, 0, w * 1.001, w}, vol), 1u << 1);
        // A point on a guard plane lands on the band's edge in window space.
        const RasterVertex v = to_raster_vertex({-vol.planes[2].w * w, vol.planes[5].w * w, 0, w}, {0, 0}, kW, kH);
        EXPECT_EQ(v.x, -static_cast<int64_t>(G) * 256);
        EXPECT_EQ(v.y, (kH + static_cast<int64_t>(G)) * 256);
    }
    // Behind the eye (w < 0) no point is inside both near and far.
    EXPECT_NE(outcode({0, 0, 0, -1}, vol) & 3u, 0u);
    EXPECT_NE(outcode({0, 0, 1, -1}, vol) & 3u, 0u);
    EXPECT_NE(outcode({0, 0, -1, -1}, vol) & 3u, 0u);
    EXPECT_EQ(outcode({NAN, 0, 0, 1}, vol), 63u);
}

TEST(Clip, InsideTriangleIsUnchanged) {
    const ClipVolume vol = make_clip_volume(kW, kH);
    const ClipVertex tri[3] = {{eye_to_clip({-1, -1, -5}), {0, 0}},
                               {eye_to_clip({1, -1, -5}), {1, 0}},
                               {eye_to_clip({0, 1, -6}), {0, 1}}};
    for (uint32_t mask : {0u, 63u}) {
        ClipVertex out[max_clip_vertices];
        ASSERT_EQ(clip_triangle(tri, vol, mask, out), 3);
        for (int i = 0; i < 3; ++i) {
            EXPECT_EQ(out[i].pos, tri[i].pos);
            EXPECT_EQ(out[i].bary, tri[i].bary);
        }
    }
}

TEST(Clip, TriangleThroughTheEyePlaneIsCut) {
    const ClipVolume vol = make_clip_volume(kW, kH);
    // One corner behind the eye, one beside it, one in front: cut by the
    // near plane (never wrapped through infinity, never dropped).
    const glm::dvec3 e[3] = {{0.0, 0.0, -5.0}, {1.0, 0.2, 2.0}, {-1.0, -0.5, 0.05}};
    ClipVertex tri[3];
    for (int i = 0; i < 3; ++i) tri[i] = {eye_to_clip(e[i]), {i == 1 ? 1.0 : 0.0, i == 2 ? 1.0 : 0.0}};
    ClipVertex out[max_clip_vertices];
    const int n = clip_all(tri, vol, out);
    EXPECT_EQ(n, 3);  // two corners cut away: a smaller triangle
    check_polygon(tri, out, n, vol);
    int on_near = 0;
    for (int i = 0; i < n; ++i) {
        // Every corner is at or beyond the near distance (w = -z_eye >= 0.1).
        EXPECT_GE(out[i].pos.w, 0.1 * (1 - 1e-12));
        on_near += std::abs(out[i].pos.z + out[i].pos.w) < 1e-12;
    }
    EXPECT_EQ(on_near, 2);
    // Two corners in front: a quadrilateral.
    tri[2].pos = eye_to_clip({-1.0, -0.5, -3.0});
    const int m = clip_all(tri, vol, out);
    EXPECT_EQ(m, 4);
    check_polygon(tri, out, m, vol);
}

TEST(Clip, CornerOnAPlaneIsNotDuplicated) {
    const ClipVolume vol = make_clip_volume(kW, kH);
    // Corner 0 exactly on the near plane (z + w = 0), corner 1 inside,
    // corner 2 outside: the cut passes through corner 0, which must appear
    // once (it is its own intersection point), giving a triangle.
    const ClipVertex tri[3] = {{{0.0, 0.0, -1.0, 1.0}, {0, 0}},
                               {{0.5, 0.0, 0.0, 1.0}, {1, 0}},
                               {{0.0, 0.5, -3.0, 1.0}, {0, 1}}};
    for (int rot = 0; rot < 3; ++rot) {
        const ClipVertex r[3] = {{tri[rot].pos, {0, 0}}, {tri[(rot + 1) % 3].pos, {1, 0}}, {tri[(rot + 2) % 3].pos, {0, 1}}};
        ClipVertex out[max_clip_vertices];
        const int n = clip_triangle(r, vol, 1u, out);
        ASSERT_EQ(n, 3) << "rotation " << rot;
        check_polygon(r, out, n, vol);
        int copies = 0;
        for (int i = 0; i < n; ++i) copies += out[i].pos == tri[0].pos;
        EXPECT_EQ(copies, 1);
    }
}

TEST(Clip, TriangleWhollyBehindTheEyeVanishes) {
    const ClipVolume vol = make_clip_volume(kW, kH);
    const ClipVertex tri[3] = {{eye_to_clip({-1, -1, 5}), {0, 0}},
                               {eye_to_clip({1, -1, 5}), {1, 0}},
                               {eye_to_clip({0, 1, 0.01}), {0, 1}}};
    ClipVertex out[max_clip_vertices];
    EXPECT_EQ(clip_all(tri, vol, out), 0);
    // Between the eye and the near plane: also nothing.
    const ClipVertex near_tri[3] = {{eye_to_clip({-0.01, -0.01, -0.05}), {0, 0}},
                                    {eye_to_clip({0.01, -0.01, -0.05}), {1, 0}},
                                    {eye_to_clip({0, 0.01, -0.09}), {0, 1}}};
    EXPECT_EQ(clip_all(near_tri, vol, out), 0);
    // Beyond the far plane.
    const ClipVertex far_tri[3] = {{eye_to_clip({-1, -1, -200}), {0, 0}},
                                   {eye_to_clip({1, -1, -200}), {1, 0}},
                                   {eye_to_clip({0, 1, -150}), {0, 1}}};
    EXPECT_EQ(clip_all(far_tri, vol, out), 0);
}

TEST(Clip, VertexAtOrNearWZeroStaysFinite) {
    const ClipVolume vol = make_clip_volume(kW, kH);
    // glm::perspective has w_clip = -z_eye: put one corner in the eye plane.
    for (double w : {0.0, 1e-30, -1e-30}) {
        for (const glm::dvec3& xy : {glm::dvec3(0.0), glm::dvec3(0.7, -0.3, 0.0), glm::dvec3(-1e-30, 2e-30, 0.0)}) {
            ClipVertex tri[3] = {{eye_to_clip({xy.x, xy.y, -w}), {0, 0}},
                                 {eye_to_clip({1.0, -0.5, -4.0}), {1, 0}},
                                 {eye_to_clip({-0.8, 0.6, -3.0}), {0, 1}}};
            ASSERT_NEAR(tri[0].pos.w, w, 1e-300);
            ClipVertex out[max_clip_vertices];
            const int n = clip_all(tri, vol, out);
            EXPECT_EQ(n, 4) << "w " << w;
            check_polygon(tri, out, n, vol);
            for (int i = 0; i < n; ++i) {
                EXPECT_GE(out[i].pos.w, 0.1 * (1 - 1e-12));
                const RasterVertex r = to_raster_vertex(out[i].pos, out[i].bary, kW, kH);
                EXPECT_TRUE(std::isfinite(r.q) && r.q > 0.0f && r.q <= 10.0f * (1 + 1e-6f));
            }
        }
    }
    // Arbitrary clip-space points with w in {0, +-1e-30} (not from a
    // perspective matrix): whatever is kept is finite and inside.
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    const double ws[] = {0.0, 1e-30, -1e-30};
    for (int trial = 0; trial < 300; ++trial) {
        ClipVertex tri[3] = {{{0, 0, 0, ws[trial % 3]}, {0, 0}}, {{u(rng), u(rng), u(rng), 1.0 + u(rng)}, {1, 0}},
                             {{u(rng), u(rng), u(rng), 1.0 + u(rng)}, {0, 1}}};
        if (trial % 2) tri[0].pos.x = u(rng) * 1e-30, tri[0].pos.z = u(rng) * 1e-30;
        if (trial % 5 == 0) tri[1].pos.w = ws[(trial / 3) % 3];
        ClipVertex out[max_clip_vertices];
        const int n = clip_all(tri, vol, out);
        check_polygon(tri, out, n, vol);
        for (int i = 0; i < n; ++i) {
            const RasterVertex r = to_raster_vertex(out[i].pos, out[i].bary, kW, kH);
            EXPECT_TRUE(std::isfinite(r.q) && std::isfinite(r.b1) && std::isfinite(r.b2));
        }
    }
}

TEST(Clip, NonFiniteInputYieldsNothing) {
    const ClipVolume vol = make_clip_volume(kW, kH);
    const ClipVertex tri[3] = {{{NAN, 0, 0, 1}, {0, 0}}, {{1, 0, 0, 1}, {1, 0}}, {{0, 1, 0, INFINITY}, {0, 1}}};
    ClipVertex out[max_clip_vertices];
    EXPECT_EQ(clip_triangle(tri, vol, 63u, out), 0);
}

TEST(Clip, SharedEdgeIsCutAtTheSamePointFromBothSides) {
    const ClipVolume vol = make_clip_volume(kW, kH);
    std::mt19937_64 rng(23);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int compared = 0;
    for (int trial = 0; trial < 500; ++trial) {
        // P behind the eye, Q in front: the edge PQ crosses the near plane;
        // R and S on either side; sometimes far out to hit the guard band.
        const double far_out = trial % 3 == 0 ? 1e6 : 1.0;
        const glm::dvec4 P = eye_to_clip({u(rng) * far_out, u(rng), 1.0 + u(rng)});
        const glm::dvec4 Q = eye_to_clip({u(rng), u(rng) * far_out, -3.0 + u(rng)});
        const glm::dvec4 R = eye_to_clip({2.0 + u(rng), u(rng), -2.0 + u(rng)});
        const glm::dvec4 S = eye_to_clip({-2.0 + u(rng), u(rng), -2.0 + u(rng)});
        // Triangle A walks P -> Q, triangle B walks Q -> P.
        const ClipVertex A[3] = {{P, {0, 0}}, {Q, {1, 0}}, {R, {0, 1}}};
        const ClipVertex B[3] = {{Q, {0, 0}}, {P, {1, 0}}, {S, {0, 1}}};
        ClipVertex oa[max_clip_vertices], ob[max_clip_vertices];
        const int na = clip_all(A, vol, oa), nb = clip_all(B, vol, ob);
        check_polygon(A, oa, na, vol);
        check_polygon(B, ob, nb, vol);
        // Corners on the shared edge have b2 == 0 exactly in both (the third
        // corner's weight is interpolated from exact zeros).
        std::vector<glm::dvec4> ea, eb;
        for (int i = 0; i < na; ++i)
            if (oa[i].bary.y == 0.0) ea.push_back(oa[i].pos);
        for (int i = 0; i < nb; ++i)
            if (ob[i].bary.y == 0.0) eb.push_back(ob[i].pos);
        ASSERT_EQ(ea.size(), eb.size()) << "trial " << trial;
        auto less = [](const glm::dvec4& a, const glm::dvec4& b) {
            return std::lexicographical_compare(&a[0], &a[0] + 4, &b[0], &b[0] + 4);
        };
        std::sort(ea.begin(), ea.end(), less);
        std::sort(eb.begin(), eb.end(), less);
        for (size_t i = 0; i < ea.size(); ++i) {
            EXPECT_EQ(ea[i], eb[i]) << "trial " << trial;  // bit for bit
            ++compared;
        }
    }
    EXPECT_GT(compared, 500);
}

TEST(Clip, GuardBandCutsHugeTriangles) {
    const ClipVolume vol = make_clip_volume(kW, kH);
    // A triangle reaching ~1e9 pixels beyond every side of the image, and
    // crossing the near plane.
    const ClipVertex tri[3] = {{eye_to_clip({-1e8, -1e8, -5}), {0, 0}},
                               {eye_to_clip({1e8, -1e8, 1}), {1, 0}},
                               {eye_to_clip({0, 1e8, -5}), {0, 1}}};
    ClipVertex out[max_clip_vertices];
    const int n = clip_all(tri, vol, out);
    EXPECT_GE(n, 4);
    check_polygon(tri, out, n, vol);
    int on_band = 0;
    for (int i = 0; i < n; ++i) {
        // Window coordinates within the band up to rounding.
        const double xw = (out[i].pos.x / out[i].pos.w * 0.5 + 0.5) * kW;
        const double yw = (out[i].pos.y / out[i].pos.w * 0.5 + 0.5) * kH;
        EXPECT_GE(xw, -guard_band_pixels - 1e-3);
        EXPECT_LE(xw, kW + guard_band_pixels + 1e-3);
        EXPECT_GE(yw, -guard_band_pixels - 1e-3);
        EXPECT_LE(yw, kH + guard_band_pixels + 1e-3);
        on_band += std::abs(xw + guard_band_pixels) < 1e-3 || std::abs(xw - kW - guard_band_pixels) < 1e-3 ||
                   std::abs(yw + guard_band_pixels) < 1e-3 || std::abs(yw - kH - guard_band_pixels) < 1e-3;
    }
    EXPECT_GE(on_band, 2);  // cut by the band, not dropped
}

TEST(Clip, RandomTrianglesStayWithinBounds) {
    const ClipVolume vol = make_clip_volume(kW, kH);
    std::mt19937_64 rng(31);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::uniform_int_distribution<int> pick(0, 5);
    int counts[max_clip_vertices + 1] = {};
    for (int trial = 0; trial < 20000; ++trial) {
        ClipVertex tri[3];
        const glm::dvec2 bary[3] = {{0, 0}, {1, 0}, {0, 1}};
        for (int i = 0; i < 3; ++i) {
            const double mag = std::pow(10.0, 7.0 * std::abs(u(rng)));
            glm::dvec4 p(u(rng) * mag, u(rng) * mag, u(rng) * mag, u(rng) * mag);
            // Often put the corner exactly on a plane, or on two.
            if (pick(rng) < 2) p.z = -p.w;
            if (pick(rng) < 1) p.x = vol.planes[3].w * p.w;
            tri[i] = {p, bary[i]};
        }
        ClipVertex out[max_clip_vertices];
        const int n = clip_all(tri, vol, out);
        ASSERT_TRUE(n == 0 || (n >= 3 && n <= max_clip_vertices));
        ++counts[n];
        check_polygon(tri, out, n, vol);
        if (HasFailure()) FAIL() << "trial " << trial;
    }
    EXPECT_GT(counts[0], 100);
    EXPECT_GT(counts[3] + counts[4], 100);
    EXPECT_GT(counts[5] + counts[6] + counts[7], 10);
}

TEST(Clip, SimplifyPolygonDropsFlattestCorners) {
    // A square with three extra corners on its sides (what rounding could
    // add along a plane): simplifying to 4 keeps exactly the square.
    const glm::dvec4 sq[4] = {{0, 0, 0, 1}, {4, 0, 0, 1}, {4, 4, 0, 1}, {0, 4, 0, 1}};
    ClipVertex poly[7] = {{sq[0], {0, 0}},        {{1, 0, 0, 1}, {0, 0}}, {{3, 0, 0, 1}, {0, 0}},
                          {sq[1], {0, 0}},        {sq[2], {0, 0}},        {{2, 4 + 1e-9, 0, 1}, {0, 0}},
                          {sq[3], {0, 0}}};
    const int n = simplify_polygon(poly, 7, 4);
    ASSERT_EQ(n, 4);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(poly[i].pos, sq[i]);
    // Already small enough: untouched.
    EXPECT_EQ(simplify_polygon(poly, 4, 9), 4);
}

namespace {

// Clips and rasterizes one world-space triangle the way the renderer does
// (outcodes, clip when needed, fan the polygon) into `count`.
struct ClipStats {
    int near = 0, guard = 0, whole = 0;
};
void render_triangle(const glm::dmat4& m, const ClipVolume& vol, const glm::dvec3 v[3], std::vector<int>& count,
                     ClipStats& stats) {
    ClipVertex tri[3];
    uint32_t o[3];
    for (int i = 0; i < 3; ++i) {
        tri[i] = {m * glm::dvec4(v[i], 1.0), {i == 1 ? 1.0 : 0.0, i == 2 ? 1.0 : 0.0}};
        o[i] = outcode(tri[i].pos, vol);
    }
    if (o[0] & o[1] & o[2]) return;
    ClipVertex poly[max_clip_vertices];
    int n = 3;
    if (o[0] | o[1] | o[2]) {
        const uint32_t mask = o[0] | o[1] | o[2];
        stats.near += (mask & 1u) != 0;
        stats.guard += (mask & 0x3cu) != 0;
        n = clip_triangle(tri, vol, mask, poly);
    } else {
        ++stats.whole;
        std::copy(tri, tri + 3, poly);
    }
    RasterVertex rv[max_clip_vertices];
    for (int k = 0; k < n; ++k) rv[k] = to_raster_vertex(poly[k].pos, poly[k].bary, kW, kH);
    for (int k = 1; k + 1 < n; ++k) {
        TriangleSetup t;
        if (!setup_triangle(rv[0], rv[k], rv[k + 1], kW, kH, false, t)) continue;
        raster_spans(t, 0, kH, [&](int y, int x0, int x1) {
            for (int x = x0; x < x1; ++x) ++count[static_cast<size_t>(y) * kW + x];
        });
    }
}

}  // namespace

TEST(Clip, MeshThroughTheEyeAndPastTheGuardBandIsWatertight) {
    // A tilted wall in front of the camera that every eye ray of the
    // frustum hits (at 4..6.2 units), tessellated with cells growing
    // geometrically out to 2e5 units: its triangles cross the eye plane
    // (behind the camera) and reach millions of pixels beyond the image.
    // After clipping and rasterizing, every pixel is drawn exactly once.
    const glm::dmat4 m = test_projection();  // camera at the origin looking down -z
    const glm::dvec3 n = glm::normalize(glm::dvec3(0.3, 0.0, 1.0)), p0(0.0, 0.0, -5.0);
    const glm::dvec3 e1 = glm::normalize(glm::cross(glm::dvec3(0, 1, 0), n)), e2 = glm::cross(n, e1);
    const double ticks[] = {0.0, 0.35, 0.8, 1.3, 2.1, 3.0, 4.5, 7.0, 12.0, 30.0, 200.0, 5e3, 2e5};
    std::vector<double> s;
    for (double t : ticks) {
        s.push_back(t);
        if (t != 0.0) s.push_back(-t);
    }
    std::sort(s.begin(), s.end());
    const int N = static_cast<int>(s.size());
    std::mt19937_64 rng(41);
    std::uniform_real_distribution<double> u(-0.15, 0.15);
    for (int variant = 0; variant < 4; ++variant) {
        std::vector<glm::dvec3> pts(static_cast<size_t>(N * N));
        for (int j = 0; j < N; ++j)
            for (int i = 0; i < N; ++i) {
                // Jitter inner points by a fraction of the smaller adjacent cell.
                const bool inner = i > 0 && j > 0 && i < N - 1 && j < N - 1;
                const double di = inner ? std::min(s[i + 1] - s[i], s[i] - s[i - 1]) * u(rng) : 0.0;
                const double dj = inner ? std::min(s[j + 1] - s[j], s[j] - s[j - 1]) * u(rng) : 0.0;
                pts[static_cast<size_t>(j * N + i)] = p0 + (s[i] + di) * e1 + (s[j] + dj) * e2;
            }
        auto P = [&](int i, int j) { return pts[static_cast<size_t>(j * N + i)]; };
        std::vector<int> count(static_cast<size_t>(kW) * kH, 0);
        const ClipVolume vol = make_clip_volume(kW, kH);
        ClipStats stats;
        std::uniform_int_distribution<int> coin(0, 1);
        for (int j = 0; j + 1 < N; ++j)
            for (int i = 0; i + 1 < N; ++i) {
                glm::dvec3 t1[3], t2[3];
                if (coin(rng)) {
                    t1[0] = P(i, j), t1[1] = P(i + 1, j), t1[2] = P(i + 1, j + 1);
                    t2[0] = P(i, j), t2[1] = P(i + 1, j + 1), t2[2] = P(i, j + 1);
                } else {
                    t1[0] = P(i, j), t1[1] = P(i + 1, j), t1[2] = P(i, j + 1);
                    t2[0] = P(i + 1, j), t2[1] = P(i + 1, j + 1), t2[2] = P(i, j + 1);
                }
                if (variant % 2) std::swap(t1[1], t1[2]), std::swap(t2[1], t2[2]);
                render_triangle(m, vol, t1, count, stats);
                render_triangle(m, vol, t2, count, stats);
            }
        EXPECT_GT(stats.near, 4);
        EXPECT_GT(stats.guard, 4);
        EXPECT_GT(stats.whole, 20);
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x)
                ASSERT_EQ(count[static_cast<size_t>(y) * kW + x], 1) << "pixel " << x << "," << y << " variant " << variant;
    }
}

// The transform stage's four-lane path against the one-vertex computation
// it replaced (glm's matrix product, outcode, to_raster_vertex): in the
// optimised build the same bits, for clip position, outcode and window
// corner, on random points seen by a camera and by random matrices, and on
// points on, behind and far beyond the planes, at 10^30, Inf and NaN. The
// sanitizer build contracts the two into fmas differently: there the clip
// positions agree to a few ulps and the window corners to one 1/256 step.
namespace {
struct OneVertex {
    glm::dvec4 clip;
    uint8_t code;
    RasterVertex window;
};
OneVertex transform_one(glm::vec3 p, const glm::dmat4& m, const ClipVolume& volume, int w, int h) {
    OneVertex v{m * glm::dvec4(glm::dvec3(p), 1.0), 0, RasterVertex{0, 0, 0.0f, 0.0f, 0.0f}};
    v.code = static_cast<uint8_t>(outcode(v.clip, volume));
    if (v.code == 0) v.window = to_raster_vertex(v.clip, glm::dvec2(0.0), w, h);
    return v;
}
bool same_bits(const void* a, const void* b, size_t n) { return std::memcmp(a, b, n) == 0; }
// |a - b| within a few ulps of the terms' size: a component that cancels
// to near zero keeps only the rounding of its terms.
bool near(double a, double b, const glm::dmat4& m, glm::vec3 p, int c) {
    const double scale = std::abs(m[0][c] * p.x) + std::abs(m[1][c] * p.y) + std::abs(m[2][c] * p.z) + std::abs(m[3][c]);
    return a == b || std::abs(a - b) <= 1e-14 * scale;
}
}  // namespace

TEST(Transform, FourLanesMatchOneByOne) {
#if defined(__SANITIZE_ADDRESS__)
    constexpr bool exact = false;
#else
    constexpr bool exact = true;
#endif
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-4.0f, 4.0f), wide(-1e6f, 1e6f);
    std::vector<glm::vec3> points;
    for (int i = 0; i < 40000; ++i) points.push_back({u(rng), u(rng), u(rng)});
    for (int i = 0; i < 4000; ++i) points.push_back({wide(rng), wide(rng), wide(rng)});
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    for (const float v : {0.0f, -0.0f, 1e30f, -1e30f, inf, -inf, nan, 3.0f, 2.9f, 1e-30f})
        for (const glm::vec3 p : {glm::vec3(v, 0, 0), glm::vec3(0, v, 2), glm::vec3(0, 0, v), glm::vec3(v, v, v)})
            points.push_back(p);
    points.push_back({0.5f, 0.25f, 0.0f});  // 44041 points: the last one takes the padded group
    std::vector<glm::dmat4> matrices = {
        glm::perspective(glm::radians(45.0), 1920.0 / 1080.0, 0.1, 100.0) *
            glm::lookAt(glm::dvec3(0, 0, 3), glm::dvec3(0), glm::dvec3(0, 1, 0))};
    std::uniform_real_distribution<double> entry(-3.0, 3.0);
    for (int k = 0; k < 3; ++k) {
        glm::dmat4 m;
        for (int a = 0; a < 4; ++a)
            for (int b = 0; b < 4; ++b) m[a][b] = entry(rng);
        matrices.push_back(m);
    }
    for (const glm::dmat4& m : matrices)
        for (const glm::ivec2 size : {glm::ivec2(1920, 1080), glm::ivec2(7, 3)}) {
            const size_t n = points.size();
            std::vector<glm::dvec4> clip(n);
            std::vector<WindowVertex> window(n);
            transform_range(points.data(), n, m, size.x, size.y, clip.data(), window.data());
            const ClipVolume volume = make_clip_volume(size.x, size.y);
            int inside = 0, codes_differ = 0;
            for (size_t i = 0; i < n; ++i) {
                const OneVertex one = transform_one(points[i], m, volume, size.x, size.y);
                if (exact) {
                    ASSERT_TRUE(same_bits(&one.clip, &clip[i], sizeof one.clip)) << i;
                    ASSERT_EQ(one.code, window[i].outcode) << i;
                } else {
                    for (int c = 0; c < 4; ++c) {
                        if (std::isfinite(one.clip[c])) {
                            ASSERT_TRUE(near(one.clip[c], clip[i][c], m, points[i], c)) << i;
                        }
                    }
                    codes_differ += one.code != window[i].outcode;
                }
                if (one.code != 0 || window[i].outcode != 0) continue;
                ++inside;
                if (exact) {
                    ASSERT_EQ(one.window.x, window[i].x) << i;
                    ASSERT_EQ(one.window.y, window[i].y) << i;
                    ASSERT_TRUE(same_bits(&one.window.q, &window[i].q, sizeof one.window.q)) << i;
                } else {
                    ASSERT_LE(std::abs(one.window.x - window[i].x), 1) << i;
                    ASSERT_LE(std::abs(one.window.y - window[i].y), 1) << i;
                    ASSERT_NEAR(one.window.q, window[i].q, 1e-6f * std::abs(one.window.q)) << i;
                }
            }
            EXPECT_GT(inside, 1000);
            EXPECT_LE(codes_differ, 4);
        }
}
