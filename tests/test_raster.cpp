// test_raster.cpp — fixed-point setup, fill rule, exact spans, interpolation.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <type_traits>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "base/parallel.hpp"
#include "raster/clip.hpp"
#include "raster/bin.hpp"
#include "raster/raster.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/scene.hpp"
#include "raster/transform.hpp"
#include "raster/zbuffer.hpp"
#include "setup_fixture.hpp"

using namespace shadelab;

namespace {

// A corner at window position (x, y) in pixels, snapped to 1/256.
RasterVertex at_px(double x, double y, float q = 1.0f, float b1 = 0.0f, float b2 = 0.0f) {
    return {static_cast<int32_t>(std::llround(x * 256.0)), static_cast<int32_t>(std::llround(y * 256.0)), q, b1,
            b2};
}
RasterVertex at_fixed(int64_t x, int64_t y) {
    return {static_cast<int32_t>(x), static_cast<int32_t>(y), 1.0f, 0.0f, 0.0f};
}

// Coverage counter: how many triangles drew each pixel.
struct Canvas {
    int w, h;
    std::vector<int> count;
    Canvas(int w_, int h_) : w(w_), h(h_), count(static_cast<size_t>(w_) * h_, 0) {}
    int& at(int x, int y) { return count[static_cast<size_t>(y) * w + x]; }
    int at(int x, int y) const { return count[static_cast<size_t>(y) * w + x]; }
    int max() const { return *std::max_element(count.begin(), count.end()); }
    int min() const { return *std::min_element(count.begin(), count.end()); }
    int total() const {
        int s = 0;
        for (int c : count) s += c;
        return s;
    }
};

// Draws a triangle through setup_triangle + raster_spans; returns whether
// setup accepted it.
bool draw(Canvas& cv, const RasterVertex& a, const RasterVertex& b, const RasterVertex& c, bool cull = false) {
    TriangleSetup t;
    if (!setup_triangle(a, b, c, cv.w, cv.h, cull, t)) return false;
    raster_spans(t, 0, cv.h, [&](int y, int x0, int x1) {
        EXPECT_GE(x0, 0);
        EXPECT_LE(x1, cv.w);
        EXPECT_GE(y, 0);
        EXPECT_LT(y, cv.h);
        for (int x = x0; x < x1; ++x) ++cv.at(x, y);
    });
    return true;
}

// Independent reference for coverage, straight from the definition in
// 128-bit integers: the centre (256x+128, 256y+128) is strictly inside every
// edge of the counter-clockwise triangle, or on an edge that runs downwards
// (a left edge) or runs right horizontally (a bottom edge).
bool oracle_covers(RasterVertex a, RasterVertex b, RasterVertex c, int x, int y) {
    using i128 = __int128;
    const i128 area = (i128(b.x) - a.x) * (i128(c.y) - a.y) - (i128(c.x) - a.x) * (i128(b.y) - a.y);
    if (area == 0) return false;
    if (area < 0) std::swap(b, c);
    const i128 px = i128(x) * 256 + 128, py = i128(y) * 256 + 128;
    const RasterVertex* ring[4] = {&a, &b, &c, &a};
    for (int i = 0; i < 3; ++i) {
        const RasterVertex& p = *ring[i];
        const RasterVertex& q = *ring[i + 1];
        const i128 e = (i128(q.x) - p.x) * (py - p.y) - (i128(q.y) - p.y) * (px - p.x);
        if (e < 0) return false;
        if (e == 0) {
            const bool left = q.y < p.y;
            const bool bottom = q.y == p.y && q.x > p.x;
            if (!left && !bottom) return false;
        }
    }
    return true;
}

int64_t twice_area(const RasterVertex& a, const RasterVertex& b, const RasterVertex& c) {
    return (int64_t{b.x} - a.x) * (int64_t{c.y} - a.y) - (int64_t{c.x} - a.x) * (int64_t{b.y} - a.y);
}

}  // namespace

// ---- to_raster_vertex --------------------------------------------------------

TEST(Raster, ToRasterVertexViewportMapping) {
    // ndc (0,0) -> window centre; ndc (-1,-1) -> (0,0); y up.
    RasterVertex v = to_raster_vertex({0.0, 0.0, 0.3, 2.0}, {0.25, 0.5}, 640, 480);
    EXPECT_EQ(v.x, 320 * 256);
    EXPECT_EQ(v.y, 240 * 256);
    EXPECT_FLOAT_EQ(v.q, 0.5f);
    EXPECT_FLOAT_EQ(v.b1, 0.25f);
    EXPECT_FLOAT_EQ(v.b2, 0.5f);
    v = to_raster_vertex({-4.0, -4.0, 0.0, 4.0}, {0, 0}, 640, 480);
    EXPECT_EQ(v.x, 0);
    EXPECT_EQ(v.y, 0);
    v = to_raster_vertex({4.0, 4.0, 0.0, 4.0}, {0, 0}, 640, 480);
    EXPECT_EQ(v.x, 640 * 256);
    EXPECT_EQ(v.y, 480 * 256);  // top of the image is the largest y
}

TEST(Raster, ToRasterVertexRoundsToNearestSubpixel) {
    const int w = 256;  // ndc step of 2/256 per pixel
    for (double frac : {0.1, 0.3, 0.49, 0.51, 0.9}) {
        const double win = 100.0 + (7.0 + frac) / 256.0;  // between two grid points
        const double ndc = win / w * 2.0 - 1.0;
        const RasterVertex v = to_raster_vertex({ndc, ndc, 0.0, 1.0}, {0, 0}, w, w);
        const int32_t expect = 100 * 256 + 7 + (frac < 0.5 ? 0 : 1);
        EXPECT_EQ(v.x, expect) << frac;
        EXPECT_EQ(v.y, expect) << frac;
    }
    // Negative coordinates round to nearest too.
    const double ndc = (-3.0 - 0.3 / 256.0) / w * 2.0 - 1.0;
    EXPECT_EQ(to_raster_vertex({ndc, 0.0, 0.0, 1.0}, {0, 0}, w, w).x, -3 * 256);
}

TEST(Raster, ToRasterVertexDegenerateWStaysFinite) {
    for (double w : {0.0, 1e-30, -1e-30, -1.0, 1e-320}) {
        for (glm::dvec4 c : {glm::dvec4(0, 0, 0, w), glm::dvec4(1, -1, 0, w), glm::dvec4(NAN, 0, 0, w)}) {
            const RasterVertex v = to_raster_vertex(c, {0.5, 0.25}, 100, 80);
            EXPECT_TRUE(std::isfinite(v.q)) << w;
            EXPECT_GT(v.q, 0.0f);
            EXPECT_GE(v.x, -static_cast<int64_t>(guard_band_pixels) * 256);
            EXPECT_LE(v.x, (100 + static_cast<int64_t>(guard_band_pixels)) * 256);
            EXPECT_GE(v.y, -static_cast<int64_t>(guard_band_pixels) * 256);
            EXPECT_LE(v.y, (80 + static_cast<int64_t>(guard_band_pixels)) * 256);
        }
    }
    // A tiny positive w on a sane point still gives its exact window position.
    const RasterVertex v = to_raster_vertex({0.5e-30, 0.0, 0.0, 1e-30}, {0, 0}, 100, 80);
    EXPECT_EQ(v.x, 75 * 256);
    EXPECT_FLOAT_EQ(v.q, 1e30f);
}

// ---- setup -------------------------------------------------------------------

TEST(Raster, ZeroAreaIsRejected) {
    TriangleSetup t;
    EXPECT_FALSE(setup_triangle(at_px(1, 1), at_px(5, 5), at_px(9, 9), 20, 20, false, t));
    EXPECT_FALSE(setup_triangle(at_px(1, 1), at_px(1, 1), at_px(9, 3), 20, 20, false, t));
    EXPECT_FALSE(setup_triangle(at_px(4, 4), at_px(4, 4), at_px(4, 4), 20, 20, false, t));
}

TEST(Raster, OrientationBackFacingAndCulling) {
    const RasterVertex a = at_px(2, 2), b = at_px(15, 3), c = at_px(6, 14);  // CCW with y up
    ASSERT_GT(twice_area(a, b, c), 0);
    TriangleSetup t;
    ASSERT_TRUE(setup_triangle(a, b, c, 20, 20, false, t));
    EXPECT_FALSE(t.back_facing);
    ASSERT_TRUE(setup_triangle(a, b, c, 20, 20, true, t));  // front faces survive culling
    EXPECT_FALSE(t.back_facing);
    ASSERT_TRUE(setup_triangle(a, c, b, 20, 20, false, t));  // clockwise
    EXPECT_TRUE(t.back_facing);
    EXPECT_FALSE(setup_triangle(a, c, b, 20, 20, true, t));
    EXPECT_FALSE(setup_triangle(c, b, a, 20, 20, true, t));
    EXPECT_FALSE(setup_triangle(b, a, c, 20, 20, true, t));
    // Culling a back face draws nothing; drawing it unculled draws what the front face draws.
    Canvas front(20, 20), back(20, 20), culled(20, 20);
    draw(front, a, b, c);
    draw(back, b, a, c);
    EXPECT_FALSE(draw(culled, b, a, c, true));
    EXPECT_EQ(front.count, back.count);
    EXPECT_EQ(culled.total(), 0);
    EXPECT_GT(front.total(), 40);
}

TEST(Raster, BoundsClampedToViewport) {
    TriangleSetup t;
    ASSERT_TRUE(setup_triangle(at_px(-50, -40), at_px(90, -40), at_px(-50, 120), 30, 20, false, t));
    EXPECT_EQ(t.xmin, 0);
    EXPECT_EQ(t.ymin, 0);
    EXPECT_EQ(t.xmax, 29);
    EXPECT_EQ(t.ymax, 19);
    // Tight bounds on pixel centres: corners at 2.5 and 7.4 cover centres 2.5 .. 6.5.
    ASSERT_TRUE(setup_triangle(at_px(2.5, 3.6), at_px(7.4, 3.6), at_px(2.5, 9.5), 30, 20, false, t));
    EXPECT_EQ(t.xmin, 2);
    EXPECT_EQ(t.xmax, 6);
    EXPECT_EQ(t.ymin, 4);
    EXPECT_EQ(t.ymax, 9);
    // Wholly outside the viewport, or between two centres: empty bounds.
    EXPECT_FALSE(setup_triangle(at_px(-9, 1), at_px(-1, 1), at_px(-5, 8), 30, 20, false, t));
    EXPECT_FALSE(setup_triangle(at_px(3.6, 1), at_px(4.4, 1), at_px(4, 8), 30, 20, false, t));
    EXPECT_FALSE(setup_triangle(at_px(1, 1), at_px(9, 5), at_px(3, 8), 0, 20, false, t));
}

// A triangle with one candidate pixel (its bounds hold the centre (4.5, 4.5))
// that misses that centre is rejected before its planes are made; one a
// little larger that covers it is set up and draws exactly that pixel.
TEST(Raster, SmallTriangleMissingItsOnlyCandidateIsRejected) {
    TriangleSetup t;
    EXPECT_FALSE(setup_triangle(at_px(3.6, 4.3), at_px(4.6, 4.3), at_px(3.6, 4.7), 20, 20, false, t));
    EXPECT_FALSE(setup_triangle(at_px(3.6, 4.3), at_px(3.6, 4.7), at_px(4.6, 4.3), 20, 20, false, t));  // clockwise
    ASSERT_TRUE(setup_triangle(at_px(3.6, 4.3), at_px(5.4, 4.3), at_px(3.6, 5.4), 20, 20, false, t));
    int covered = 0;
    raster_spans(t, 0, 20, [&](int y, int x0, int x1) {
        EXPECT_EQ(y, 4);
        EXPECT_EQ(x0, 4);
        covered += x1 - x0;
    });
    EXPECT_EQ(covered, 1);
}

// ---- fill rule -----------------------------------------------------------------

TEST(Raster, FillRuleSpotChecks) {
    // A rectangle [5.5, 10.5] x [3.5, 8.5] as two triangles: its left and
    // bottom sides pass through pixel centres (column 5, row 3) and are drawn,
    // its right and top sides (column 10, row 8) are not.
    for (int winding = 0; winding < 2; ++winding) {
        Canvas cv(16, 12);
        const RasterVertex p00 = at_px(5.5, 3.5), p10 = at_px(10.5, 3.5), p11 = at_px(10.5, 8.5),
                           p01 = at_px(5.5, 8.5);
        if (winding == 0) {
            draw(cv, p00, p10, p11);
            draw(cv, p00, p11, p01);
        } else {
            draw(cv, p00, p11, p10);
            draw(cv, p00, p01, p11);
        }
        for (int y = 0; y < 12; ++y)
            for (int x = 0; x < 16; ++x) {
                const bool in = x >= 5 && x < 10 && y >= 3 && y < 8;
                EXPECT_EQ(cv.at(x, y), in ? 1 : 0) << x << "," << y << " winding " << winding;
            }
    }
    // Single triangles: a centre on a vertical left edge is drawn, on a
    // vertical right edge is not; on a horizontal bottom edge drawn, top not.
    struct Case {
        RasterVertex a, b, c;
        int x, y;
        bool drawn;
    };
    const Case cases[] = {
        {at_px(2.5, 0.2), at_px(9, 5), at_px(2.5, 9.7), 2, 4, true},      // left vertical edge
        {at_px(9.5, 0.2), at_px(9.5, 9.7), at_px(2, 5), 9, 4, false},     // right vertical edge
        {at_px(0.2, 2.5), at_px(9.7, 2.5), at_px(5, 9), 4, 2, true},      // bottom horizontal edge
        {at_px(0.2, 7.5), at_px(5, 1), at_px(9.7, 7.5), 4, 7, false},     // top horizontal edge
        {at_px(1.5, 1.5), at_px(9.5, 1.5), at_px(1.5, 9.5), 4, 6, false}, // hypotenuse (right/top side)
        {at_px(9.5, 1.5), at_px(9.5, 9.5), at_px(1.5, 9.5), 4, 6, true},  // same diagonal, left side
    };
    for (const Case& k : cases) {
        for (int order = 0; order < 6; ++order) {
            const RasterVertex* v[3] = {&k.a, &k.b, &k.c};
            if (order & 1) std::swap(v[1], v[2]);
            std::rotate(v, v + order / 2, v + 3);
            Canvas cv(12, 12);
            draw(cv, *v[0], *v[1], *v[2]);
            EXPECT_EQ(cv.at(k.x, k.y), k.drawn ? 1 : 0) << "case pixel " << k.x << "," << k.y << " order " << order;
        }
    }
}

// ---- exact spans against an independent reference ------------------------------

TEST(Raster, SpansMatchReferenceInEveryVertexOrder) {
    std::mt19937_64 rng(12345);
    const int w = 48, h = 40;
    // Coordinates: anywhere near the image in 1/256 steps, or on the
    // half-pixel grid (pixel centres and pixel edges) where ties are common.
    std::uniform_int_distribution<int64_t> fine(-20 * 256, 68 * 256), half(-40, 136);
    for (int trial = 0; trial < 300; ++trial) {
        RasterVertex v[3];
        for (auto& p : v)
            p = trial % 2 ? at_fixed(fine(rng), fine(rng)) : at_fixed(half(rng) * 128, half(rng) * 128);
        Canvas ref(w, h);
        draw(ref, v[0], v[1], v[2]);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                ASSERT_EQ(ref.at(x, y), oracle_covers(v[0], v[1], v[2], x, y) ? 1 : 0)
                    << "trial " << trial << " pixel " << x << "," << y;
        // Every rotation and both windings: the same set.
        const int perm[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
        for (const auto& p : perm) {
            Canvas cv(w, h);
            draw(cv, v[p[0]], v[p[1]], v[p[2]]);
            ASSERT_EQ(cv.count, ref.count) << "trial " << trial;
        }
    }
}

// ---- tilings: every pixel exactly once -----------------------------------------

namespace {

// A grid of quads split into two triangles each, covering more than the
// image. `jitter` moves inner corners by up to that fraction of a cell;
// `diagonal` picks the split; `ccw` the winding. Checks every triangle has
// the intended orientation (so the tiling is valid) and every pixel is
// drawn exactly once.
void check_grid(int w, int h, double x0, double y0, double sx, double sy, double jitter, int diagonal, bool ccw,
                uint64_t seed) {
    const int nx = static_cast<int>(std::ceil((w - x0) / sx)) + 2, ny = static_cast<int>(std::ceil((h - y0) / sy)) + 2;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-jitter, jitter);
    std::vector<RasterVertex> corner(static_cast<size_t>((nx + 1) * (ny + 1)));
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i) {
            const bool inner = i > 0 && j > 0 && i < nx && j < ny;
            corner[static_cast<size_t>(j * (nx + 1) + i)] =
                at_px(x0 + (i + (inner ? u(rng) : 0.0)) * sx, y0 + (j + (inner ? u(rng) : 0.0)) * sy);
        }
    auto c = [&](int i, int j) { return corner[static_cast<size_t>(j * (nx + 1) + i)]; };
    Canvas cv(w, h);
    auto tri = [&](RasterVertex a, RasterVertex b, RasterVertex d) {
        if (!ccw) std::swap(b, d);
        ASSERT_EQ(twice_area(a, b, d) > 0, ccw) << "the test grid folded";
        draw(cv, a, b, d);
    };
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const bool diag = diagonal == 2 ? ((i + j) % 2 == 0) : diagonal == 1;
            if (diag) {
                tri(c(i, j), c(i + 1, j), c(i + 1, j + 1));
                tri(c(i, j), c(i + 1, j + 1), c(i, j + 1));
            } else {
                tri(c(i, j), c(i + 1, j), c(i, j + 1));
                tri(c(i + 1, j), c(i + 1, j + 1), c(i, j + 1));
            }
        }
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) ASSERT_EQ(cv.at(x, y), 1) << "pixel " << x << "," << y;
}

}  // namespace

TEST(Raster, GridOfQuadsCoversEveryPixelOnce) {
    for (int diagonal = 0; diagonal < 3; ++diagonal)
        for (bool ccw : {true, false}) {
            // Corners on pixel centres and pixel edges (half-pixel grid).
            check_grid(37, 29, -2.5, -1.0, 2.5, 1.5, 0.0, diagonal, ccw, 1);
            check_grid(37, 29, -1.0, -1.0, 1.0, 1.0, 0.0, diagonal, ccw, 2);  // one quad per pixel, edges on pixel edges
            check_grid(37, 29, -0.5, -0.5, 1.0, 1.0, 0.0, diagonal, ccw, 3);  // corners on every pixel centre
            check_grid(37, 29, -3.0, -3.0, 4.0, 3.0, 0.0, diagonal, ccw, 4);
            // Jittered to arbitrary 1/256 positions.
            check_grid(37, 29, -2.0, -2.0, 3.3, 2.7, 0.22, diagonal, ccw, 5 + diagonal);
            check_grid(37, 29, -1.0, -1.0, 1.7, 1.3, 0.2, diagonal, ccw, 9 + diagonal);
        }
}

TEST(Raster, FanAroundPixelCentreCoversEveryPixelOnce) {
    const int w = 41, h = 31;
    const double cx = 20.5, cy = 15.5;  // exactly on the centre of pixel (20, 15)
    // Spokes along rational directions: each passes through many pixel
    // centres (horizontal, vertical, diagonal, 1:2, 2:3, ...).
    std::vector<glm::dvec2> dirs;
    for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx)
            if ((dx || dy) && std::gcd(std::abs(dx), std::abs(dy)) == 1) dirs.push_back({dx, dy});
    std::sort(dirs.begin(), dirs.end(),
              [](const glm::dvec2& a, const glm::dvec2& b) { return std::atan2(a.y, a.x) < std::atan2(b.y, b.x); });
    for (int winding = 0; winding < 2; ++winding) {
        Canvas cv(w, h);
        const RasterVertex centre = at_px(cx, cy);
        for (size_t k = 0; k < dirs.size(); ++k) {
            const glm::dvec2 p = dirs[k] * 60.0, q = dirs[(k + 1) % dirs.size()] * 60.0;
            const RasterVertex a = at_px(cx + p.x, cy + p.y), b = at_px(cx + q.x, cy + q.y);
            if (winding == 0) draw(cv, centre, a, b);
            else draw(cv, b, a, centre);
        }
        EXPECT_EQ(cv.min(), 1);
        EXPECT_EQ(cv.max(), 1);
    }
    // A dense random fan (many thin triangles meeting at the centre).
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<double> ang(500);
    for (double& a : ang) a = u(rng) * 2.0 * M_PI;
    std::sort(ang.begin(), ang.end());
    Canvas cv(w, h);
    const RasterVertex centre = at_px(cx, cy);
    std::vector<RasterVertex> ring;
    for (double a : ang) ring.push_back(at_px(cx + 80.0 * std::cos(a), cy + 80.0 * std::sin(a)));
    for (size_t k = 0; k < ring.size(); ++k) draw(cv, centre, ring[k], ring[(k + 1) % ring.size()]);
    EXPECT_EQ(cv.min(), 1);
    EXPECT_EQ(cv.max(), 1);
}

TEST(Raster, RandomTriangulationsOfASquareCoverItOnce) {
    // The square [x0, x1) x [y0, y1) in pixels, its corners on pixel centres;
    // by the fill rule exactly the centres with x0 <= cx < x1 and
    // y0 <= cy < y1 are inside it.
    const int w = 40, h = 36;
    const double x0 = 3.5, x1 = 35.5, y0 = 2.5, y1 = 32.5;
    auto expect_square = [&](const Canvas& cv) {
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const bool in = x + 0.5 >= x0 && x + 0.5 < x1 && y + 0.5 >= y0 && y + 0.5 < y1;
                ASSERT_EQ(cv.at(x, y), in ? 1 : 0) << "pixel " << x << "," << y;
            }
    };
    std::mt19937_64 rng(99);
    // Points snapped to the half-pixel grid: on pixel centres and pixel edges.
    std::uniform_int_distribution<int> hx(static_cast<int>(x0 * 2), static_cast<int>(x1 * 2)),
        hy(static_cast<int>(y0 * 2), static_cast<int>(y1 * 2));
    for (int trial = 0; trial < 12; ++trial) {
        // (1) Random point insertion: split a random triangle at a random
        // point strictly inside it (exact integer orientation tests).
        std::vector<std::array<RasterVertex, 3>> tris = {
            {at_px(x0, y0), at_px(x1, y0), at_px(x1, y1)}, {at_px(x0, y0), at_px(x1, y1), at_px(x0, y1)}};
        for (int insert = 0; insert < 150;) {
            auto& t = tris[std::uniform_int_distribution<size_t>(0, tris.size() - 1)(rng)];
            const RasterVertex p = at_px(hx(rng) * 0.5, hy(rng) * 0.5);
            if (twice_area(t[0], t[1], p) <= 0 || twice_area(t[1], t[2], p) <= 0 || twice_area(t[2], t[0], p) <= 0)
                continue;
            const std::array<RasterVertex, 3> old = t;
            t = {old[0], old[1], p};
            tris.push_back({old[1], old[2], p});
            tris.push_back({old[2], old[0], p});
            ++insert;
        }
        const bool reverse = trial % 2;
        Canvas cv(w, h);
        for (const auto& t : tris) reverse ? draw(cv, t[0], t[2], t[1]) : draw(cv, t[0], t[1], t[2]);
        expect_square(cv);

        // (2) A fan from a random interior point to random points on the
        // square's boundary (including its four corners).
        std::vector<RasterVertex> ring;
        std::vector<std::pair<double, RasterVertex>> pts;
        const RasterVertex c = at_px(std::uniform_int_distribution<int>(9, 69)(rng) * 0.5,
                                     std::uniform_int_distribution<int>(7, 63)(rng) * 0.5);
        auto add = [&](double x, double y) { pts.push_back({0.0, at_px(x, y)}); };
        add(x0, y0), add(x1, y0), add(x1, y1), add(x0, y1);
        for (int k = 0; k < 40; ++k) {
            switch (k % 4) {
                case 0: add(hx(rng) * 0.5, y0); break;
                case 1: add(x1, hy(rng) * 0.5); break;
                case 2: add(hx(rng) * 0.5, y1); break;
                default: add(x0, hy(rng) * 0.5); break;
            }
        }
        for (auto& [key, p] : pts) key = std::atan2(double(p.y) - c.y, double(p.x) - c.x);
        std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
        Canvas fan(w, h);
        for (size_t k = 0; k < pts.size(); ++k) {
            const RasterVertex& a = pts[k].second;
            const RasterVertex& b = pts[(k + 1) % pts.size()].second;
            if (a.x == b.x && a.y == b.y) continue;  // duplicate boundary point
            reverse ? draw(fan, c, b, a) : draw(fan, c, a, b);
        }
        expect_square(fan);
    }
}

// ---- slivers --------------------------------------------------------------------

TEST(Raster, SliversNeverDoubleCover) {
    const int w = 32, h = 24;
    // A sliver between two rows of centres (y = 0.5 and 1.5) draws nothing.
    Canvas empty(w, h);
    draw(empty, at_px(0.6, 0.6), at_px(30.4, 0.62), at_px(30.4, 1.45));
    draw(empty, at_px(3.6, 0.55), at_px(4.4, 0.55), at_px(4.0, 23.0));  // between two columns
    EXPECT_EQ(empty.total(), 0);
    // A sliver through exactly one pixel centre draws exactly that pixel.
    Canvas one(w, h);
    draw(one, at_px(9.3, 5.49), at_px(9.7, 5.49), at_px(9.5, 5.52));
    EXPECT_EQ(one.total(), 1);
    EXPECT_EQ(one.at(9, 5), 1);

    // Strips of random slivers: a long thin band cut into many sub-pixel
    // triangles, and sliver fans sharing edges: never a pixel twice, and the
    // same pixels as the band drawn as two triangles.
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int used = 0;
    for (int trial = 0; trial < 60; ++trial) {
        const glm::dvec2 a(u(rng) * w, u(rng) * h), b(u(rng) * w, u(rng) * h);
        glm::dvec2 n(a.y - b.y, b.x - a.x);  // left normal of a -> b
        const double len = glm::length(n);
        if (len < 1.0) continue;
        n *= (0.05 + 0.5 * u(rng)) / len;  // band width: sub-pixel
        std::vector<double> s(59);
        for (double& v : s) v = u(rng);
        s.push_back(0.0), s.push_back(1.0);
        std::sort(s.begin(), s.end());
        // Cells (p0, p1, p1+n, p0+n) along the band, two triangles each.
        std::vector<std::array<RasterVertex, 3>> tris;
        for (size_t k = 0; k + 1 < s.size(); ++k) {
            const glm::dvec2 p0 = a + (b - a) * s[k], p1 = a + (b - a) * s[k + 1];
            const RasterVertex q00 = at_px(p0.x, p0.y), q10 = at_px(p1.x, p1.y), q11 = at_px(p1.x + n.x, p1.y + n.y),
                               q01 = at_px(p0.x + n.x, p0.y + n.y);
            tris.push_back({q00, q10, q11});
            tris.push_back({q00, q11, q01});
        }
        // Snapping can fold a cell shorter than 1/256 pixel; then the test's
        // tiling is invalid (overlap is legitimate): skip such a band.
        bool folded = false;
        for (const auto& t : tris) folded = folded || twice_area(t[0], t[1], t[2]) < 0;
        if (folded) continue;
        ++used;
        Canvas band(w, h);
        for (const auto& t : tris) (trial % 2) ? draw(band, t[0], t[2], t[1]) : draw(band, t[0], t[1], t[2]);
        EXPECT_LE(band.max(), 1) << "trial " << trial;
    }
    EXPECT_GT(used, 30);
}

// ---- huge triangles ---------------------------------------------------------------

TEST(Raster, TriangleThousandTimesTheImageCoversItOnce) {
    const int w = 50, h = 40;
    for (int winding = 0; winding < 2; ++winding) {
        Canvas cv(w, h);
        const RasterVertex a = at_px(-1000.0 * w, -1000.0 * h), b = at_px(3000.0 * w, -1000.0 * h),
                           c = at_px(-1000.0 * w, 3000.0 * h);
        winding ? draw(cv, a, c, b) : draw(cv, a, b, c);
        EXPECT_EQ(cv.min(), 1);
        EXPECT_EQ(cv.max(), 1);
    }
    // A quad 2000x the image split through the image (both diagonals cross it).
    for (int diagonal = 0; diagonal < 2; ++diagonal) {
        Canvas cv(w, h);
        const RasterVertex p00 = at_px(-1000.0 * w, -1000.0 * h), p10 = at_px(1001.0 * w, -1000.0 * h),
                           p11 = at_px(1001.0 * w, 1001.0 * h), p01 = at_px(-1000.0 * w, 1001.0 * h);
        if (diagonal) {
            draw(cv, p00, p10, p11);
            draw(cv, p00, p11, p01);
        } else {
            draw(cv, p00, p10, p01);
            draw(cv, p10, p11, p01);
        }
        EXPECT_EQ(cv.min(), 1);
        EXPECT_EQ(cv.max(), 1);
    }
}

TEST(Raster, GuardBandExtremesStayExact) {
    // The largest accepted image with corners at the guard band's far
    // corners (made the way the renderer makes them: clip-space points on
    // the guard planes through to_raster_vertex). Checks the stated bound:
    // spans stay exact against 128-bit arithmetic.
    const int side = max_image_side;
    const ClipVolume vol = make_clip_volume(side, side);
    const double k = vol.planes[3].w;  // x = +-k*w on the left/right planes
    const double w = 7.25;
    const int64_t lo = -static_cast<int64_t>(guard_band_pixels) * 256;
    const int64_t hi = (side + static_cast<int64_t>(guard_band_pixels)) * 256;
    RasterVertex corner[4];
    const glm::dvec2 sign[4] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (int i = 0; i < 4; ++i) {
        corner[i] = to_raster_vertex({sign[i].x * k * w, sign[i].y * k * w, 0.0, w}, {0, 0}, side, side);
        EXPECT_EQ(corner[i].x, sign[i].x < 0 ? lo : hi);
        EXPECT_EQ(corner[i].y, sign[i].y < 0 ? lo : hi);
    }
    std::mt19937_64 rng(5);
    std::uniform_int_distribution<int64_t> any(lo, hi), view(0, int64_t{side} * 256);
    std::vector<std::array<RasterVertex, 3>> tris;
    for (int skip = 0; skip < 4; ++skip) {  // the four corner triangles of the band
        std::array<RasterVertex, 3> t;
        for (int i = 0, j = 0; i < 4; ++i)
            if (i != skip) t[static_cast<size_t>(j++)] = corner[i];
        tris.push_back(t);
        tris.push_back({t[0], t[2], t[1]});
    }
    for (int i = 0; i < 10; ++i) {
        // Long edges from the band's far corners through the viewport.
        tris.push_back({corner[i % 4], at_fixed(view(rng), view(rng)), corner[(i + 2) % 4]});
        tris.push_back({at_fixed(any(rng), any(rng)), at_fixed(any(rng), any(rng)), at_fixed(any(rng), any(rng))});
    }
    const int rows[] = {0, 1, 2, 4095, 8191, 8192, 12000, side - 2, side - 1};
    int covered_rows = 0;
    for (const auto& t : tris) {
        TriangleSetup s;
        if (!setup_triangle(t[0], t[1], t[2], side, side, false, s)) continue;
        for (int y : rows) {
            int x0 = 0, x1 = 0;
            if (y >= s.ymin && y <= s.ymax) row_span(s, y, x0, x1);
            int ref0 = -1, ref1 = -1;  // first covered, one past last covered
            for (int x = 0; x < side; ++x) {
                if (oracle_covers(t[0], t[1], t[2], x, y)) {
                    if (ref0 < 0) ref0 = x;
                    ref1 = x + 1;
                }
            }
            if (ref0 < 0) {
                EXPECT_GE(x0, x1) << "row " << y;
            } else {
                ++covered_rows;
                EXPECT_EQ(x0, ref0) << "row " << y;
                EXPECT_EQ(x1, ref1) << "row " << y;
                // Interpolation stays finite even for triangles 2^21 pixels wide.
                const Interpolated in = interpolate_at(s, ref0, y);
                EXPECT_TRUE(std::isfinite(in.q) && std::isfinite(in.b1) && std::isfinite(in.b2));
            }
        }
    }
    EXPECT_GT(covered_rows, 100);
}

// ---- interpolation -------------------------------------------------------------

TEST(Raster, AffineInterpolationMatchesBarycentrics) {
    // With w = 1 everywhere, b1, b2 are the plain barycentric coordinates of
    // the pixel centre in the snapped triangle.
    const RasterVertex a = at_px(3.3, 2.1, 1.0f, 0.0f, 0.0f), b = at_px(40.7, 9.9, 1.0f, 1.0f, 0.0f),
                       c = at_px(12.2, 35.6, 1.0f, 0.0f, 1.0f);
    for (int order = 0; order < 2; ++order) {
        TriangleSetup t;
        ASSERT_TRUE(order ? setup_triangle(a, c, b, 48, 40, false, t) : setup_triangle(a, b, c, 48, 40, false, t));
        const double area = static_cast<double>(twice_area(a, b, c));
        int n = 0;
        raster_spans(t, 0, 40, [&](int y, int x0, int x1) {
            for (int x = x0; x < x1; ++x) {
                const double px = x * 256.0 + 128, py = y * 256.0 + 128;
                // Barycentric coordinate = sub-triangle area / area.
                const double l1 = ((px - a.x) * (c.y - a.y) - (c.x - a.x) * (py - a.y)) / area;
                const double l2 = ((b.x - a.x) * (py - a.y) - (px - a.x) * (b.y - a.y)) / area;
                const Interpolated in = interpolate_at(t, x, y);
                EXPECT_NEAR(in.b1, l1, 2e-6);
                EXPECT_NEAR(in.b2, l2, 2e-6);
                EXPECT_NEAR(in.q, 1.0, 1e-6);
                ++n;
            }
        });
        EXPECT_GT(n, 400);
    }
}

TEST(Raster, BarycentricsReferToTheOriginalCorners) {
    // A clockwise triangle is reordered internally; the interpolated b1, b2
    // must still be those of the corners as given.
    const RasterVertex a = at_px(2.5, 2.5, 1.0f, 0.0f, 0.0f), b = at_px(2.5, 30.5, 1.0f, 1.0f, 0.0f),
                       c = at_px(30.5, 2.5, 1.0f, 0.0f, 1.0f);
    ASSERT_LT(twice_area(a, b, c), 0);
    TriangleSetup t;
    ASSERT_TRUE(setup_triangle(a, b, c, 32, 32, false, t));
    EXPECT_TRUE(t.back_facing);
    const Interpolated at_a = interpolate_at(t, 2, 2), at_b = interpolate_at(t, 2, 30), at_c = interpolate_at(t, 30, 2);
    EXPECT_NEAR(at_a.b1, 0.0, 1e-5);
    EXPECT_NEAR(at_a.b2, 0.0, 1e-5);
    EXPECT_NEAR(at_b.b1, 1.0, 1e-5);
    EXPECT_NEAR(at_b.b2, 0.0, 1e-5);
    EXPECT_NEAR(at_c.b1, 0.0, 1e-5);
    EXPECT_NEAR(at_c.b2, 1.0, 1e-5);
}

namespace {

// Renders a world-space quad (two triangles) through the real pipeline
// (perspective matrix, clipping, fixed point, spans) and checks, for every
// drawn pixel, that the point reconstructed from the interpolated b1, b2
// is the exact intersection of the pixel's eye ray with the quad's plane
// (relative to the distance from the eye: `rel_tol`; this includes the
// effect of snapping corners to 1/256 pixel), and that b1, b2 match a
// double-precision perspective-correct interpolation over the snapped
// corners (`bary_tol`: the float planes' own error). Returns the number of
// pixels checked and the worst world error in `worst`.
int check_perspective_quad(const glm::dvec3 quad[4], const glm::dvec3& eye, const glm::dvec3& target, int w, int h,
                           double rel_tol, double bary_tol, double* worst) {
    const glm::dmat4 view = glm::lookAt(eye, target, glm::dvec3(0, 1, 0));
    const glm::dmat4 proj = glm::perspective(glm::radians(50.0), double(w) / h, 0.1, 100.0);
    const glm::dmat4 m = proj * view, inv = glm::inverse(m);
    const glm::dvec3 normal = glm::cross(quad[1] - quad[0], quad[2] - quad[0]);
    const ClipVolume vol = make_clip_volume(w, h);
    int checked = 0;
    const int tri_idx[2][3] = {{0, 1, 2}, {0, 2, 3}};
    for (const auto& ti : tri_idx) {
        const glm::dvec3 V[3] = {quad[ti[0]], quad[ti[1]], quad[ti[2]]};
        ClipVertex in[3] = {{m * glm::dvec4(V[0], 1.0), {0, 0}},
                            {m * glm::dvec4(V[1], 1.0), {1, 0}},
                            {m * glm::dvec4(V[2], 1.0), {0, 1}}};
        const uint32_t mask = outcode(in[0].pos, vol) | outcode(in[1].pos, vol) | outcode(in[2].pos, vol);
        ClipVertex poly[max_clip_vertices];
        const int n = clip_triangle(in, vol, mask, poly);
        RasterVertex rv[max_clip_vertices];
        for (int k = 0; k < n; ++k) rv[k] = to_raster_vertex(poly[k].pos, poly[k].bary, w, h);
        for (int k = 1; k + 1 < n; ++k) {
            TriangleSetup t;
            if (!setup_triangle(rv[0], rv[k], rv[k + 1], w, h, false, t)) continue;
            raster_spans(t, 0, h, [&](int y, int x0, int x1) {
                for (int x = x0; x < x1; ++x) {
                    const Interpolated ip = interpolate_at(t, x, y);
                    const glm::dvec3 p = V[0] + double(ip.b1) * (V[1] - V[0]) + double(ip.b2) * (V[2] - V[0]);
                    // Eye ray through the pixel centre: unproject ndc at z = -1 and z = 1.
                    const double nx = (x + 0.5) / w * 2.0 - 1.0, ny = (y + 0.5) / h * 2.0 - 1.0;
                    const glm::dvec4 n4 = inv * glm::dvec4(nx, ny, -1.0, 1.0), f4 = inv * glm::dvec4(nx, ny, 1.0, 1.0);
                    const glm::dvec3 o = glm::dvec3(n4) / n4.w, d = glm::dvec3(f4) / f4.w - o;
                    // Ray–plane intersection: o + s*d with dot(normal, x - quad[0]) = 0.
                    const double s = glm::dot(normal, quad[0] - o) / glm::dot(normal, d);
                    const glm::dvec3 exact = o + s * d;
                    const double err = glm::length(p - exact) / glm::length(exact - eye);
                    *worst = std::max(*worst, err);
                    EXPECT_LT(err, rel_tol) << "pixel " << x << "," << y;
                    // Reference over the snapped corners: window-space barycentrics
                    // l_i, then b = sum(l_i q_i b_i) / sum(l_i q_i) (perspective-correct
                    // interpolation of clip-linear attributes).
                    const RasterVertex* sv[3] = {&rv[0], &rv[k], &rv[k + 1]};
                    const ClipVertex* cv[3] = {&poly[0], &poly[k], &poly[k + 1]};
                    const double px = x * 256.0 + 128, py = y * 256.0 + 128;
                    double l[3], den = 0, n1 = 0, n2 = 0;
                    for (int i = 0; i < 3; ++i) {
                        const RasterVertex& pa = *sv[(i + 1) % 3];
                        const RasterVertex& pb = *sv[(i + 2) % 3];
                        l[i] = (double(pb.x) - pa.x) * (py - pa.y) - (double(pb.y) - pa.y) * (px - pa.x);
                    }
                    for (int i = 0; i < 3; ++i) {
                        const double qi = 1.0 / cv[i]->pos.w;
                        den += l[i] * qi, n1 += l[i] * qi * cv[i]->bary.x, n2 += l[i] * qi * cv[i]->bary.y;
                    }
                    EXPECT_NEAR(ip.b1, n1 / den, bary_tol) << "pixel " << x << "," << y;
                    EXPECT_NEAR(ip.b2, n2 / den, bary_tol) << "pixel " << x << "," << y;
                    // q = 1/w_clip = 1 / (distance along the view axis).
                    const double w_exact = (m * glm::dvec4(exact, 1.0)).w;
                    EXPECT_NEAR(ip.q * w_exact, 1.0, 1e-3);
                    ++checked;
                }
            });
        }
    }
    return checked;
}

}  // namespace

TEST(Raster, PerspectiveCorrectInterpolationOnTiltedQuad) {
    const int w = 160, h = 120;
    // A quad tilted steeply away from the camera, wholly in view.
    const glm::dvec3 c(0.1, -0.2, -0.5), u(1.3, 0.2, -1.6), v(-0.3, 1.1, 0.4);
    const glm::dvec3 quad[4] = {c - 0.5 * u - 0.5 * v, c + 0.5 * u - 0.5 * v, c + 0.5 * u + 0.5 * v,
                                c - 0.5 * u + 0.5 * v};
    double worst = 0.0;
    const int n = check_perspective_quad(quad, {0.3, 0.4, 3.0}, {0, 0, 0}, w, h, 1e-4, 1e-5, &worst);
    EXPECT_GT(n, 2000);
    EXPECT_LT(worst, 1e-4);

    // A ground plane running from behind the camera to far away: clipped by
    // the near plane, with q varying a thousandfold across one triangle.
    // Near the horizon a 1/512-pixel snap moves the hit point by ~1e-3 of
    // its distance (grazing angle), so the world check is looser there; the
    // interpolation itself is still checked tightly against the snapped corners.
    const glm::dvec3 ground[4] = {{-30, -1, 10}, {30, -1, 10}, {30, -1, -60}, {-30, -1, -60}};
    worst = 0.0;
    const int m = check_perspective_quad(ground, {0, 0, 0}, {0, -0.3, -1}, w, h, 2e-3, 2e-5, &worst);
    EXPECT_GT(m, 5000);
}

TEST(Raster, AffineInterpolationWouldFailThePerspectiveTest) {
    // Guard against a test that cannot fail: on the same tilted quad,
    // interpolating b1, b2 affinely in window space (q forced to 1) differs
    // from the perspective-correct result by far more than the 1e-4 above.
    const int w = 160, h = 120;
    const glm::dmat4 m = glm::perspective(glm::radians(50.0), double(w) / h, 0.1, 100.0) *
                         glm::lookAt(glm::dvec3(0.3, 0.4, 3.0), glm::dvec3(0.0), glm::dvec3(0, 1, 0));
    const glm::dvec3 c(0.1, -0.2, -0.5), u(1.3, 0.2, -1.6), v(-0.3, 1.1, 0.4);
    const glm::dvec3 V[3] = {c - 0.5 * u - 0.5 * v, c + 0.5 * u - 0.5 * v, c + 0.5 * u + 0.5 * v};
    const glm::dvec2 bary[3] = {{0, 0}, {1, 0}, {0, 1}};
    RasterVertex persp[3], affine[3];
    for (int i = 0; i < 3; ++i) {
        persp[i] = affine[i] = to_raster_vertex(m * glm::dvec4(V[i], 1.0), bary[i], w, h);
        affine[i].q = 1.0f;
    }
    TriangleSetup tp, ta;
    ASSERT_TRUE(setup_triangle(persp[0], persp[1], persp[2], w, h, false, tp));
    ASSERT_TRUE(setup_triangle(affine[0], affine[1], affine[2], w, h, false, ta));
    double worst = 0.0;
    raster_spans(tp, 0, h, [&](int y, int x0, int x1) {
        for (int x = x0; x < x1; ++x) {
            const Interpolated p = interpolate_at(tp, x, y), a = interpolate_at(ta, x, y);
            worst = std::max(worst, double(std::abs(p.b1 - a.b1) + std::abs(p.b2 - a.b2)));
        }
    });
    EXPECT_GT(worst, 0.02);
}

// The hard-case suite's coverage case at the rasterizer: a closed mesh (a
// welded UV sphere) seen from many random views, back faces culled. Its
// front faces tile the silhouette: no pixel is drawn twice, and every pixel
// well inside the silhouette is drawn (holes are what test_hard_cases.cpp
// checks through the whole renderer).
TEST(Raster, ClosedMeshFrontFacesNeverDoubleCoverFromRandomViews) {
    Mesh sphere = make_uv_sphere(40, 17);
    // Weld: the seam and pole copies of a vertex become one index, so shared
    // edges have bit-identical corners (the generator's copies can differ in
    // the last bit of sin(2π)).
    std::vector<uint32_t> weld(sphere.positions.size());
    for (size_t i = 0; i < weld.size(); ++i) {
        weld[i] = static_cast<uint32_t>(i);
        for (size_t j = 0; j < i; ++j)
            if (glm::length(sphere.positions[i] - sphere.positions[j]) < 1e-6f) {
                weld[i] = weld[j];
                break;
            }
    }
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0), dist(1.5, 8.0);
    const int W = 96, H = 72;
    for (int view = 0; view < 60; ++view) {
        glm::dvec3 dir(u(rng), u(rng), u(rng));
        if (glm::length(dir) < 1e-3) dir = {0, 0, 1};
        dir = glm::normalize(dir);
        Camera cam;
        cam.eye = dir * dist(rng);
        cam.target = glm::dvec3(u(rng), u(rng), u(rng)) * 0.3;  // off-centre too
        cam.up = std::fabs(dir.y) > 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        cam.fov_deg = 50.0;
        const glm::dmat4 m = projection_matrix(cam, W, H) * view_matrix(cam);
        Canvas cv(W, H);
        for (const glm::uvec3& t : sphere.triangles) {
            RasterVertex v[3];
            for (int k = 0; k < 3; ++k) {
                const glm::dvec4 clip = m * glm::dvec4(glm::dvec3(sphere.positions[weld[t[k]]]), 1.0);
                ASSERT_GT(clip.w, cam.near);  // the whole sphere is in front of the eye: no clipping
                v[k] = to_raster_vertex(clip, {0.0, 0.0}, W, H);
            }
            draw(cv, v[0], v[1], v[2], /*cull=*/true);
        }
        EXPECT_LE(cv.max(), 1) << "view " << view;
        EXPECT_GT(cv.total(), 0) << "view " << view;
    }
}

// to_raster_vertex rounds and clamps without library calls; it must give
// exactly what std::llround(std::fmin(std::fmax(win, lo), hi) * 256) gives,
// on random coordinates, exact halves of a 1/256 step and their float
// neighbours, values at and beyond the guard band, and NaN.
TEST(Raster, WindowRoundingMatchesTheLibraryForm) {
    const auto reference = [](double ndc, int side) {
        const double win = (ndc * 0.5 + 0.5) * side;
        const double clamped = std::fmin(std::fmax(win, -guard_band_pixels), side + guard_band_pixels);
        return static_cast<int32_t>(std::llround(clamped * subpixel_one));
    };
    std::mt19937_64 rng(11);
    std::vector<double> ndcs = {0.0, -0.0, 1.0, -1.0, 1e300, -1e300, std::nan(""), 3e5, -3e5};
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    for (int i = 0; i < 20000; ++i) ndcs.push_back(u(rng));
    for (int k = -2000; k <= 2000; ++k) {
        // win * 256 = k + 0.5 exactly for side 2 (win = ndc + 1), and the neighbours.
        const double half = (k + 0.5) / 256.0 - 1.0;
        ndcs.push_back(half);
        ndcs.push_back(std::nextafter(half, 10.0));
        ndcs.push_back(std::nextafter(half, -10.0));
    }
    for (const int side : {2, 1920, 1080, 16384})
        for (const double ndc : ndcs) {
            const RasterVertex v = to_raster_vertex(glm::dvec4(ndc, ndc, 0.0, 1.0), glm::dvec2(0.0), side, side);
            ASSERT_EQ(v.x, reference(ndc, side)) << ndc << " side " << side;
        }
}

// centroid_pixel against exact integer floor division by 768: around
// every multiple of 768 near zero, at the ends of the range three 32-bit
// coordinates can sum to, and on random sums of three coordinates.
TEST(Raster, CentroidPixelIsTheFloorOfAThird) {
    const auto floor_third = [](int64_t n) {
        const int64_t q = n / 768;
        return (n % 768 != 0 && n < 0) ? q - 1 : q;
    };
    int wrong = 0;
    for (int64_t k = -3000; k <= 3000; ++k)
        for (int64_t d = -2; d <= 2; ++d) wrong += centroid_pixel(768 * k + d) != floor_third(768 * k + d);
    const int64_t ends = 3 * int64_t{INT32_MAX};
    for (int64_t d = 0; d < 2000; ++d) {
        wrong += centroid_pixel(ends - d) != floor_third(ends - d);
        wrong += centroid_pixel(-ends - 3 + d) != floor_third(-ends - 3 + d);
    }
    std::mt19937_64 rng(11);
    std::uniform_int_distribution<int32_t> coord(INT32_MIN, INT32_MAX);
    for (int i = 0; i < 200000; ++i) {
        const int64_t sum = int64_t{coord(rng)} + coord(rng) + coord(rng);
        wrong += centroid_pixel(sum) != floor_third(sum);
    }
    EXPECT_EQ(wrong, 0);
}

// A huge triangle of which the viewport sees at most 16 pixel centres has
// edge values beyond 32 bits at those pixels: it is not taken for a small
// one (whose coverage is found in 32-bit lanes) but set up in full, and its
// spans cover exactly the pixels inside it.
TEST(Raster, HugeTriangleWithFewCandidatesTakesTheGeneralPath) {
    const int32_t far = 1 << 26;  // 2^18 pixels: far beyond the 4x4 viewport, within the guard band
    const RasterVertex a = at_fixed(-far, -far), b = at_fixed(3 * far, -far), c = at_fixed(-far, 3 * far);
    TriangleSetup t;
    ASSERT_TRUE(setup_triangle(a, b, c, 4, 4, false, t));
    EXPECT_EQ(t.small_coverage, 0);  // 16 candidates, but not in lanes
    int covered = 0;
    raster_spans(t, 0, 4, [&](int, int x0, int x1) { covered += x1 - x0; });
    EXPECT_EQ(covered, 16);
    // The same triangle cut down so its corners are near the pixels is small.
    const RasterVertex d = at_fixed(-256, -256), e = at_fixed(10 * 256, -256), f = at_fixed(-256, 10 * 256);
    ASSERT_TRUE(setup_triangle(d, e, f, 4, 4, false, t));
    EXPECT_EQ(t.small_coverage, 0xffff);
}

// A small triangle's coverage bits (what the rasterizer draws it from)
// name exactly the pixels row_span finds, on random triangles of up to a
// few pixels at random subpixel positions, both orientations.
TEST(Raster, SmallCoverageBitsMatchTheSpans) {
    std::mt19937 rng(5);
    std::uniform_int_distribution<int32_t> pos(0, 40 * 256), step(-5 * 256, 5 * 256);
    int small = 0;
    for (int i = 0; i < 200000; ++i) {
        const int32_t x = pos(rng), y = pos(rng);
        const RasterVertex a = at_fixed(x, y), b = at_fixed(x + step(rng), y + step(rng)),
                           c = at_fixed(x + step(rng), y + step(rng));
        TriangleSetup t;
        if (!setup_triangle(a, b, c, 40, 40, false, t)) continue;
        if (t.small_coverage == 0) {
            // Near its candidates every triangle's edge values fit the 32-bit lanes.
            EXPECT_GT((t.xmax - t.xmin + 1) * (t.ymax - t.ymin + 1), max_small_candidates);
            continue;
        }
        ++small;
        const int w = t.xmax - t.xmin + 1;
        uint32_t from_spans = 0;
        raster_spans(t, 0, 40, [&](int row, int x0, int x1) {
            for (int px = x0; px < x1; ++px) from_spans |= 1u << ((row - t.ymin) * w + (px - t.xmin));
        });
        ASSERT_EQ(t.small_coverage, from_spans) << i;
    }
    EXPECT_GT(small, 10000);
}

namespace {

// The scalar triangle setup that the AVX2 lanes of setup_triangle replaced,
// kept as their reference: edges one by one in int64, the coverage of a
// small triangle pixel by pixel, the planes by `p += f * lambda` (as fmas).
void reference_edges(const RasterVertex* const v[3], TriangleSetup& out, int64_t fixed[3][3]) {
    for (int i = 0; i < 3; ++i) {
        const RasterVertex& p = *v[(i + 1) % 3];
        const RasterVertex& q = *v[(i + 2) % 3];
        const int64_t ea = int64_t{p.y} - q.y, eb = int64_t{q.x} - p.x;
        const int64_t ec = int64_t{q.y} * p.x - int64_t{q.x} * p.y;
        const int64_t bias = (ea > 0 || (ea == 0 && eb > 0)) ? 0 : 1;
        out.e_a[i] = ea * 256, out.e_b[i] = eb * 256, out.e_c[i] = ec + 128 * (ea + eb) - bias;
        out.e_inv[i] = ea != 0 && out.xmax - out.xmin >= 8 ? 1.0 / static_cast<double>(std::abs(out.e_a[i])) : 0.0;
        fixed[i][0] = ea, fixed[i][1] = eb, fixed[i][2] = ec;
    }
}

// Whether the triangle is a small one (raster.hpp), and then its coverage bits.
bool reference_small(const TriangleSetup& t, uint16_t& coverage) {
    const int64_t w = t.xmax - t.xmin, h = t.ymax - t.ymin;
    coverage = 0;
    if ((w + 1) * (h + 1) > max_small_candidates) return false;
    uint32_t bits = 0;
    for (int i = 0; i < 3; ++i) {
        const int64_t origin = t.e_a[i] * t.xmin + t.e_b[i] * t.ymin + t.e_c[i];
        if (std::abs(origin) + w * std::abs(t.e_a[i]) + h * std::abs(t.e_b[i]) >= (int64_t{1} << 31)) return false;
    }
    for (int64_t k = 0; k < (w + 1) * (h + 1); ++k) {
        const int64_t x = t.xmin + k % (w + 1), y = t.ymin + k / (w + 1);
        bool in = true;
        for (int i = 0; i < 3; ++i) in &= t.e_a[i] * x + t.e_b[i] * y + t.e_c[i] >= 0;
        bits |= static_cast<uint32_t>(in) << k;
    }
    coverage = static_cast<uint16_t>(bits);
    return true;
}

void reference_planes(const RasterVertex* const v[3], const int64_t fixed[3][3], int64_t area, TriangleSetup& out) {
    const int64_t px_ref = int64_t{out.x_ref} * 256 + 128, py_ref = int64_t{out.y_ref} * 256 + 128;
    const double inv_area = 1.0 / static_cast<double>(area);
    double at[3], dx[3], dy[3], f[3][3];
    for (int i = 0; i < 3; ++i) {
        at[i] = static_cast<double>(fixed[i][0] * px_ref + fixed[i][1] * py_ref + fixed[i][2]) * inv_area;
        dx[i] = static_cast<double>(out.e_a[i]) * inv_area, dy[i] = static_cast<double>(out.e_b[i]) * inv_area;
        const double q = v[i]->q;
        f[0][i] = q, f[1][i] = q * v[i]->b1, f[2][i] = q * v[i]->b2;
    }
    float* planes[3][3] = {{&out.q0, &out.qx, &out.qy}, {&out.u0, &out.ux, &out.uy}, {&out.v0, &out.vx, &out.vy}};
    for (int k = 0; k < 3; ++k) {
        double p0 = 0, px = 0, py = 0;
        // The fused multiply-adds g++ makes of `p += f * lambda` in the
        // optimised build, written out so that any build (the sanitizer
        // one contracts differently) computes the reference the same way.
        for (int i = 0; i < 3; ++i)
            p0 = std::fma(f[k][i], at[i], p0), px = std::fma(f[k][i], dx[i], px), py = std::fma(f[k][i], dy[i], py);
        *planes[k][0] = static_cast<float>(p0), *planes[k][1] = static_cast<float>(px), *planes[k][2] = static_cast<float>(py);
    }
}

bool reference_setup(const RasterVertex& a, const RasterVertex& b, const RasterVertex& c, int width, int height,
                     bool cull, TriangleSetup& out) {
    const int64_t area2 = twice_signed_area(a, b, c);
    if (area2 == 0 || (area2 < 0 && cull)) return false;
    const bool back = area2 < 0;
    const RasterVertex* const v[3] = {&a, back ? &c : &b, back ? &b : &c};
    int64_t xmin, xmax, ymin, ymax;
    pixel_centre_range(min3(a.x, b.x, c.x), max3(a.x, b.x, c.x), width, xmin, xmax);
    pixel_centre_range(min3(a.y, b.y, c.y), max3(a.y, b.y, c.y), height, ymin, ymax);
    if (xmin > xmax || ymin > ymax) return false;
    out.xmin = static_cast<int>(xmin), out.xmax = static_cast<int>(xmax);
    out.ymin = static_cast<int>(ymin), out.ymax = static_cast<int>(ymax);
    out.x_ref = static_cast<int32_t>(std::clamp(centroid_pixel(int64_t{a.x} + b.x + c.x), xmin, xmax));
    out.y_ref = static_cast<int32_t>(std::clamp(centroid_pixel(int64_t{a.y} + b.y + c.y), ymin, ymax));
    out.back_facing = back;
    int64_t fixed[3][3];
    reference_edges(v, out, fixed);
    const bool small = reference_small(out, out.small_coverage);
    if (small && out.small_coverage == 0) return false;
    reference_planes(v, fixed, back ? -area2 : area2, out);
    return true;
}

}  // namespace

namespace {

// A corner coordinate of one of the test's kinds: near the pixels, anywhere
// in the guard band, or on its very ends.
int32_t corner_coordinate(std::mt19937& rng, int kind, int side, int32_t near) {
    const int32_t lo = -(1 << 28), hi = (side + (1 << 20)) * 256;
    switch (kind) {
        case 0: return near + std::uniform_int_distribution<int32_t>(-6 * 256, 6 * 256)(rng);
        case 1: return near + std::uniform_int_distribution<int32_t>(-80 * 256, 80 * 256)(rng);
        case 2: return std::uniform_int_distribution<int32_t>(lo, hi)(rng);
        default: return std::bernoulli_distribution(0.5)(rng) ? lo + static_cast<int32_t>(rng() % 3) : hi - static_cast<int32_t>(rng() % 3);
    }
}

float corner_q(std::mt19937& rng) {
    const float special[] = {FLT_MAX, 1e-30f, 1.0f, 0.5f, 1e30f, FLT_MIN};
    if (rng() % 4 == 0) return special[rng() % 6];
    return std::exp(std::uniform_real_distribution<float>(-20.0f, 20.0f)(rng));
}

}  // namespace

// setup_triangle's AVX2 lanes give bit for bit the scalar setup they
// replaced (reference_setup above), on random triangles near the pixels, of
// tens of pixels (row_span's 1/|e_a|), across the guard band and at its
// ends (the overflow bounds of raster.hpp), with zero area, slivers along
// a line, both orientations, culling on and off, and corner q and b values
// from tiny to FLT_MAX (the planes' products and fma chain).
TEST(Raster, LaneSetupMatchesTheScalarSetup) {
    std::mt19937 rng(11);
    int set_up = 0, small = 0, wide = 0;
    for (int i = 0; i < 400000; ++i) {
        const int width = i % 5 == 0 ? 1920 : 1 + static_cast<int>(rng() % 64);
        const int height = i % 5 == 0 ? 1080 : 1 + static_cast<int>(rng() % 64);
        const int kind = static_cast<int>(rng() % 8) < 5 ? static_cast<int>(rng() % 2) : 2 + static_cast<int>(rng() % 2);
        const int32_t nx = static_cast<int32_t>(rng() % (width * 256)), ny = static_cast<int32_t>(rng() % (height * 256));
        RasterVertex v[3];
        for (RasterVertex& c : v) {
            c = {corner_coordinate(rng, kind, width, nx), corner_coordinate(rng, kind, height, ny), corner_q(rng),
                 std::uniform_real_distribution<float>(-2.0f, 2.0f)(rng), std::uniform_real_distribution<float>(-2.0f, 2.0f)(rng)};
        }
        if (i % 7 == 0) {  // on one line (zero area) or a sliver just off it
            const int64_t t = rng() % 1000;
            v[2].x = static_cast<int32_t>(v[0].x + (int64_t{v[1].x} - v[0].x) * t / 1000);
            v[2].y = static_cast<int32_t>(v[0].y + (int64_t{v[1].y} - v[0].y) * t / 1000) + static_cast<int32_t>(rng() % 3) - 1;
        }
        const bool cull = i % 3 == 0;
        TriangleSetup s{}, r{};
        const bool got = setup_triangle(v[0], v[1], v[2], width, height, cull, s);
        ASSERT_EQ(got, reference_setup(v[0], v[1], v[2], width, height, cull, r)) << i;
        if (!got) continue;
        ++set_up, small += s.small_coverage != 0, wide += s.e_inv[0] != 0.0 || s.e_inv[1] != 0.0;
        fixture::expect_same_setup(s, r, i);
    }
    EXPECT_GT(set_up, 100000);
    EXPECT_GT(small, 20000);
    EXPECT_GT(wide, 10000);
}

namespace {

// The depth test pixel by pixel over row_span's spans, as the rasterizer
// made it before its lanes: q and the numerators by fma from the row's
// planes (g++'s contraction of `row.q + qx * dx`, written out so that any
// build computes it the same way), a strictly greater q wins.
struct ReferenceBuffer {
    int width, height;
    std::vector<float> q, qb1, qb2;
    std::vector<uint32_t> tag;
};

void reference_draw(const TriangleSetup& s, uint32_t tag, ReferenceBuffer& ref) {
    raster_spans(s, 0, ref.height, [&](int y, int x0, int x1) {
        const PlaneRow row = planes_at_row(s, y);
        for (int x = x0; x < x1; ++x) {
            const float dx = static_cast<float>(x - s.x_ref);
            const float q = std::fma(s.qx, dx, row.q);
            const size_t i = static_cast<size_t>(y) * ref.width + x;
            if (!(q > ref.q[i])) continue;
            ref.q[i] = q, ref.qb1[i] = std::fma(s.ux, dx, row.qb1), ref.qb2[i] = std::fma(s.vx, dx, row.qb2);
            ref.tag[i] = tag;
        }
    });
}

// Whether `vis` holds bit for bit what `ref` does: every pixel's tag and
// depth key, and a drawn pixel's numerators. `drawn` counts drawn pixels.
::testing::AssertionResult holds_the_reference(const VisibilityBuffer& vis, const ReferenceBuffer& ref, int& drawn) {
    for (int y = 0; y < ref.height; ++y) {
        for (int x = 0; x < ref.width; ++x) {
            const size_t i = static_cast<size_t>(y) * ref.width + x, j = vis.row_offset(y) + x;
            const bool numerators_differ = std::bit_cast<uint32_t>(vis.qb1[j]) != std::bit_cast<uint32_t>(ref.qb1[i]) ||
                                           std::bit_cast<uint32_t>(vis.qb2[j]) != std::bit_cast<uint32_t>(ref.qb2[i]);
            if (vis.tag[j] != ref.tag[i] || std::bit_cast<uint32_t>(vis.q[j]) != std::bit_cast<uint32_t>(ref.q[i]) ||
                (ref.tag[i] != no_triangle && numerators_differ))
                return ::testing::AssertionFailure() << "pixel " << x << " " << y << ": tag " << vis.tag[j] << " against " << ref.tag[i];
            drawn += ref.tag[i] != no_triangle;
        }
    }
    return ::testing::AssertionSuccess();
}

}  // namespace

// The rasterizer's lanes (zbuffer.cpp: a triangle up to 32 pixels wide
// tested against its edges in int32 lanes, one pass of 8 pixels per row
// and group, blended and stored whole inside the row, masked at its right
// end) and a small triangle's coverage bits draw bit for bit what
// row_span's spans and a pixel-by-pixel depth test draw: the same pixels,
// depth keys, numerators and tags. On overlapping random triangles near
// the pixels and tens of pixels wide, slivers and zero-area ones, both
// orientations with culling on and off, and huge ones across the guard
// band, whose edge values in a narrow viewport leave int32 (they take the
// span path) or do not.
TEST(Raster, LaneRowsDrawWhatTheSpansDraw) {
    std::mt19937 rng(17);
    int lanes = 0, too_big = 0, small = 0, drawn = 0;
    for (int image = 0; image < 1500; ++image) {
        const int width = image % 10 == 0 ? 300 : 1 + static_cast<int>(rng() % 70);
        const int height = image % 10 == 0 ? 200 : 1 + static_cast<int>(rng() % 70);
        const bool cull = image % 3 == 0;
        Bins bins;
        bins.width = width, bins.height = height, bins.cull = cull, bins.chunks = 1;
        bins.ranges.resize(1);
        BinnedRange& r = bins.ranges[0];
        r.strips.resize(strip_count(height));
        for (int k = 0; k < 40; ++k) {
            const int kind = static_cast<int>(rng() % 10) < 8 ? static_cast<int>(rng() % 2) : 2 + static_cast<int>(rng() % 2);
            const int32_t nx = static_cast<int32_t>(rng() % (width * 256)), ny = static_cast<int32_t>(rng() % (height * 256));
            RasterVertex v[3];
            for (RasterVertex& c : v) {
                c = {corner_coordinate(rng, kind, width, nx), corner_coordinate(rng, kind, height, ny),
                     std::uniform_real_distribution<float>(0.5f, 2.0f)(rng), 0.0f, 0.0f};
            }
            v[1].b1 = 1.0f, v[2].b2 = 1.0f;
            if (k % 7 == 0) {  // on one line (zero area) or a sliver just off it
                const int64_t t = rng() % 1000;
                v[2].x = static_cast<int32_t>(v[0].x + (int64_t{v[1].x} - v[0].x) * t / 1000);
                v[2].y = static_cast<int32_t>(v[0].y + (int64_t{v[1].y} - v[0].y) * t / 1000) + static_cast<int32_t>(rng() % 3) - 1;
            }
            TriangleSetup s;
            uint32_t tag;
            if (!set_up_triangle(v[0], v[1], v[2], width, height, cull, static_cast<uint32_t>(k), s, tag)) continue;
            if (s.small_coverage != 0) ++small;
            else if (s.xmax - s.xmin < 32) {
                // The lanes' int32 bound over the whole bounds (rasterize
                // checks it per strip, over fewer rows).
                bool fits = true;
                for (int i = 0; i < 3; ++i) {
                    const int64_t origin = s.e_a[i] * s.xmin + s.e_b[i] * s.ymin + s.e_c[i];
                    fits &= std::abs(origin) + (s.xmax - s.xmin) * std::abs(s.e_a[i]) + (s.ymax - s.ymin) * std::abs(s.e_b[i]) < (int64_t{1} << 31);
                }
                fits ? ++lanes : ++too_big;
            }
            const uint32_t entry = static_cast<uint32_t>(r.setups.size());
            r.setups.push_back(s), r.tags.push_back(tag);
            for (int strip = s.ymin / strip_rows; strip <= s.ymax / strip_rows; ++strip) r.strips[strip].push_back(entry);
        }
        const size_t pixels = static_cast<size_t>(width) * height;
        ReferenceBuffer ref{width, height, std::vector<float>(pixels, 0.0f), std::vector<float>(pixels, 0.0f),
                            std::vector<float>(pixels, 0.0f), std::vector<uint32_t>(pixels, no_triangle)};
        for (size_t e = 0; e < r.setups.size(); ++e) reference_draw(r.setups[e], r.tags[e], ref);
        VisibilityBuffer vis;
        vis.resize(width, height);
        for (int strip = 0; strip < strip_count(height); ++strip)
            rasterize_strip(bins, {}, ClipSpaceVertices{}, strip, true, AlphaCutouts{}, vis);
        ASSERT_TRUE(holds_the_reference(vis, ref, drawn)) << image;
    }
    RecordProperty("lanes", lanes), RecordProperty("too_big", too_big), RecordProperty("drawn", drawn);
    EXPECT_GT(lanes, 5000);
    EXPECT_GT(too_big, 200);
    EXPECT_GT(small, 3000);
    EXPECT_GT(drawn, 500000);
}

// A compact triangle whose rows reach two strips is listed as local in both
// (bin.cpp, bin.hpp's local_bit): each strip's rasterizer sets it up in its
// lanes, where the bin stage used to store one setup for both. The frame
// still draws bit for bit what one set_up_triangle per triangle, drawn pixel
// by pixel in input order, draws: the same pixels, depth keys, numerators
// and tags. A dense sphere (many triangles across a strip boundary), with
// and without culling, in front of it wide slivers across strip boundaries
// (not compact: the bin stage still stores their one setup).
TEST(Raster, TwoStripTrianglesAreLocalToBothStrips) {
    Mesh mesh = make_uv_sphere(96, 48);
    for (int k = 0; k < 24; ++k) {  // 260 pixels wide, about 9 rows high
        const float y = -0.55f + 0.045f * static_cast<float>(k);
        const uint32_t first = static_cast<uint32_t>(mesh.positions.size());
        mesh.positions.push_back({-0.5f, y, 1.2f}), mesh.positions.push_back({0.5f, y + 0.01f, 1.2f});
        mesh.positions.push_back({0.1f * static_cast<float>(k % 5), y + 0.05f, 1.2f});
        mesh.triangles.push_back({first, first + 1, first + 2});
    }
    const int W = 301, H = 203;
    Camera camera;
    camera.eye = {0.2, 0.1, 2.6};
    const glm::dmat4 m = world_to_clip(camera, W, H);
    WorkerPool pool;
    for (const bool cull : {false, true}) {
        ClipSpaceVertices v;
        Bins bins;
        transform_vertices(mesh.positions, m, W, H, pool, 2, v);
        setup_and_bin(mesh.triangles, v, W, H, cull, pool, 2, bins);
        std::vector<int> local_lists(mesh.triangles.size(), 0);
        int stored_across_one_boundary = 0;
        for (int c = 0; c < bins.chunks; ++c) {
            const BinnedRange& r = bins.ranges[c];
            ASSERT_EQ(r.clipped, 0u);
            for (const auto& list : r.strips)
                for (const uint32_t e : list) local_lists[e & ~local_bit] += (e & local_bit) != 0;
            for (const TriangleSetup& s : r.setups) stored_across_one_boundary += s.ymin / strip_rows + 1 == s.ymax / strip_rows;
        }
        const size_t pixels = static_cast<size_t>(W) * H;
        ReferenceBuffer ref{W, H, std::vector<float>(pixels, 0.0f), std::vector<float>(pixels, 0.0f),
                            std::vector<float>(pixels, 0.0f), std::vector<uint32_t>(pixels, no_triangle)};
        int local_to_two = 0;
        for (size_t t = 0; t < mesh.triangles.size(); ++t) {
            RasterVertex c[3];
            window_corners(v, mesh.triangles[t], c);
            TriangleSetup s;
            uint32_t tag;
            if (!set_up_triangle(c[0], c[1], c[2], W, H, cull, static_cast<uint32_t>(t), s, tag)) continue;
            reference_draw(s, tag, ref);
            if (local_lists[t] < 2) continue;
            ASSERT_EQ(local_lists[t], 2) << t;
            ASSERT_EQ(s.ymin / strip_rows + 1, s.ymax / strip_rows) << t;
            ++local_to_two;
        }
        EXPECT_GT(local_to_two, 400) << cull;
        EXPECT_GT(stored_across_one_boundary, 5) << cull;
        VisibilityBuffer vis;
        vis.resize(W, H);
        for (int strip = 0; strip < strip_count(H); ++strip)
            rasterize_strip(bins, mesh.triangles, v, strip, true, AlphaCutouts{}, vis);
        int drawn = 0;
        ASSERT_TRUE(holds_the_reference(vis, ref, drawn)) << cull;
        EXPECT_GT(drawn, W * H / 4) << cull;
    }
}

namespace {

// One random corner of a triangle meant for the span path (wider than the
// lanes' 32 pixels): kind 0 anywhere around a width x height image, 1 on a
// near-vertical left edge at fixed-point x `left` (the span's first pixel
// is near there, its last beyond the right end: x1 == width), 2 anywhere in
// the guard band, 3 on its very ends.
int32_t span_corner(std::mt19937& rng, int kind, int side, int32_t near) {
    if (kind == 0) return std::uniform_int_distribution<int32_t>(-100 * 256, (side + 100) * 256)(rng);
    if (kind == 1) return near + std::uniform_int_distribution<int32_t>(-300, 300)(rng);
    return corner_coordinate(rng, kind, side, near);
}

// Triangles whose rows end at the image's right end, spans of 1 to 17
// pixels there: a left edge near x = width - length, the others far right.
void right_end_triangle(std::mt19937& rng, int width, int height, RasterVertex v[3]) {
    const int length = 1 + static_cast<int>(rng() % 17);
    const int32_t left = (width - length) * 256 + static_cast<int32_t>(rng() % 256);
    v[0].x = left, v[0].y = -20 * 256;
    v[1].x = (width + 40 + static_cast<int32_t>(rng() % 200)) * 256, v[1].y = span_corner(rng, 0, height, 0);
    v[2].x = left + static_cast<int32_t>(rng() % 512) - 256, v[2].y = (height + 20) * 256;
    if (rng() % 2) std::swap(v[1], v[2]);  // both orientations
}

// Whether rasterize draws strip `strip` of a set-up triangle through its
// spans (draw_triangle): not small, and wider than the lanes' 32 pixels or
// beyond their int32 bound over the strip's rows (draw_lane_triangle).
bool takes_spans(const TriangleSetup& s, int strip) {
    if (s.small_coverage != 0) return false;
    if (s.xmax - s.xmin >= 32) return true;
    const int ya = std::max(strip * strip_rows, s.ymin), yb = std::min(strip * strip_rows + strip_rows - 1, s.ymax);
    for (int i = 0; i < 3; ++i) {
        const int64_t origin = s.e_a[i] * s.xmin + s.e_b[i] * ya + s.e_c[i];
        if (std::abs(origin) + (s.xmax - s.xmin) * std::abs(s.e_a[i]) + std::max(0, yb - ya) * std::abs(s.e_b[i]) >= (int64_t{1} << 31))
            return true;
    }
    return false;
}

}  // namespace

// The span path's AVX2 depth test (zbuffer.cpp, depth_test_span: 8 pixels
// per step, a plain load, blend and store, its last step moved left to end
// inside the row, masked stores only in rows narrower than 8 pixels) draws
// bit for bit what row_span's spans and a pixel-by-pixel fma depth test
// draw: the same pixels, depth keys, numerators and tags; without
// barycentrics it writes no numerator. Overlapping triangles wider than
// the lanes: random ones, spans of 1 to 17 pixels ending at the row's
// right end (x1 == width), huge ones across the guard band and at its
// ends, slivers and zero-area ones, both orientations with culling on and
// off, in images 1 to 300 pixels wide.
TEST(Raster, SpanDepthTestDrawsWhatThePixelLoopDraws) {
    std::mt19937 rng(23);
    int spans = 0, at_right_end = 0, narrow_rows = 0;
    for (int image = 0; image < 1200; ++image) {
        const int width = image % 4 == 0 ? 1 + static_cast<int>(rng() % 8) : 8 + static_cast<int>(rng() % 293);
        const int height = 1 + static_cast<int>(rng() % 60);
        const bool cull = image % 3 == 0, barycentrics = image % 2 == 0;
        Bins bins;
        bins.width = width, bins.height = height, bins.cull = cull, bins.chunks = 1;
        bins.ranges.resize(1);
        BinnedRange& r = bins.ranges[0];
        r.strips.resize(strip_count(height));
        for (int k = 0; k < 12; ++k) {
            const int kind = std::min(3, static_cast<int>(rng() % 5));  // 3 twice as often: narrow rows
            RasterVertex v[3];
            if (kind == 1 || k % 2 == 1) {
                right_end_triangle(rng, width, height, v);
            } else {
                for (RasterVertex& c : v) c.x = span_corner(rng, kind, width, 0), c.y = span_corner(rng, kind, height, 0);
            }
            for (RasterVertex& c : v) c.q = std::uniform_real_distribution<float>(0.5f, 2.0f)(rng), c.b1 = c.b2 = 0.0f;
            v[1].b1 = 1.0f, v[2].b2 = 1.0f;
            if (k % 5 == 4) {  // on one line (zero area) or a sliver just off it
                const int64_t t = rng() % 1000;
                v[2].x = static_cast<int32_t>(v[0].x + (int64_t{v[1].x} - v[0].x) * t / 1000);
                v[2].y = static_cast<int32_t>(v[0].y + (int64_t{v[1].y} - v[0].y) * t / 1000) + static_cast<int32_t>(rng() % 3) - 1;
            }
            TriangleSetup s;
            uint32_t tag;
            if (!set_up_triangle(v[0], v[1], v[2], width, height, cull, static_cast<uint32_t>(k), s, tag)) continue;
            for (int strip = s.ymin / strip_rows; strip <= s.ymax / strip_rows; ++strip) {
                if (!takes_spans(s, strip)) continue;
                ++spans;
                raster_spans(s, strip * strip_rows, (strip + 1) * strip_rows, [&](int, int x0, int x1) {
                    at_right_end += x1 == width && x1 - x0 <= 17;
                    narrow_rows += width < 8;
                });
            }
            const uint32_t entry = static_cast<uint32_t>(r.setups.size());
            r.setups.push_back(s), r.tags.push_back(tag);
            for (int strip = s.ymin / strip_rows; strip <= s.ymax / strip_rows; ++strip) r.strips[strip].push_back(entry);
        }
        const size_t pixels = static_cast<size_t>(width) * height;
        ReferenceBuffer ref{width, height, std::vector<float>(pixels, 0.0f), std::vector<float>(pixels, 0.0f),
                            std::vector<float>(pixels, 0.0f), std::vector<uint32_t>(pixels, no_triangle)};
        for (size_t e = 0; e < r.setups.size(); ++e) reference_draw(r.setups[e], r.tags[e], ref);
        VisibilityBuffer vis;
        vis.resize(width, height);
        std::fill(vis.qb1.begin(), vis.qb1.end(), -7.0f), std::fill(vis.qb2.begin(), vis.qb2.end(), -7.0f);
        for (int strip = 0; strip < strip_count(height); ++strip)
            rasterize_strip(bins, {}, ClipSpaceVertices{}, strip, barycentrics, AlphaCutouts{}, vis);
        for (int y = 0; y < height; ++y) {
            for (int x = 0; x < width; ++x) {
                const size_t i = static_cast<size_t>(y) * width + x, j = vis.row_offset(y) + x;
                ASSERT_EQ(vis.tag[j], ref.tag[i]) << image << " " << x << " " << y;
                ASSERT_EQ(std::bit_cast<uint32_t>(vis.q[j]), std::bit_cast<uint32_t>(ref.q[i])) << image;
                const bool numerators = barycentrics && ref.tag[i] != no_triangle;
                ASSERT_EQ(std::bit_cast<uint32_t>(vis.qb1[j]), std::bit_cast<uint32_t>(numerators ? ref.qb1[i] : -7.0f)) << image;
                ASSERT_EQ(std::bit_cast<uint32_t>(vis.qb2[j]), std::bit_cast<uint32_t>(numerators ? ref.qb2[i] : -7.0f)) << image;
            }
        }
    }
    RecordProperty("spans", spans), RecordProperty("at_right_end", at_right_end), RecordProperty("narrow_rows", narrow_rows);
    EXPECT_GT(spans, 5000);
    EXPECT_GT(at_right_end, 5000);
    EXPECT_GT(narrow_rows, 1000);
}

// raster_spans' stepped edges (raster.hpp, EdgeStep: the first row's
// bounds by integer division, then one add and one carry per row and edge)
// give row_span's spans row by row, and the same rows: on random triangles
// near the pixels, tens to hundreds of pixels wide, across the guard band
// and at its very ends (edge values near 2^60), slivers and zero-area
// ones, both orientations with culling on and off, horizontal and vertical
// edges, over random row ranges (a strip's rows, as the rasterizer asks).
TEST(Raster, SteppedSpansAreRowSpans) {
    std::mt19937 rng(31);
    int stepped = 0, rows = 0, horizontal = 0;
    for (int i = 0; i < 60000; ++i) {
        const int width = i % 3 == 0 ? 1920 : 8 + static_cast<int>(rng() % 400);
        const int height = i % 3 == 0 ? 1080 : 1 + static_cast<int>(rng() % 300);
        const int kind = static_cast<int>(rng() % 8) < 5 ? static_cast<int>(rng() % 2) : 2 + static_cast<int>(rng() % 2);
        const int32_t nx = static_cast<int32_t>(rng() % (width * 256)), ny = static_cast<int32_t>(rng() % (height * 256));
        RasterVertex v[3];
        for (RasterVertex& c : v) {
            c = {span_corner(rng, kind, width, nx), span_corner(rng, kind, height, ny), 1.0f, 0.0f, 0.0f};
            if (kind == 1) c.x = nx + (c.x - nx) * 8;  // hundreds of pixels wide
        }
        if (i % 7 == 0) {  // on one line (zero area) or a sliver just off it
            const int64_t t = rng() % 1000;
            v[2].x = static_cast<int32_t>(v[0].x + (int64_t{v[1].x} - v[0].x) * t / 1000);
            v[2].y = static_cast<int32_t>(v[0].y + (int64_t{v[1].y} - v[0].y) * t / 1000) + static_cast<int32_t>(rng() % 3) - 1;
        }
        if (i % 11 == 0) v[1].y = v[0].y;  // a horizontal edge
        if (i % 13 == 0) v[2].x = v[1].x;  // a vertical one
        TriangleSetup s;
        if (!setup_triangle(v[0], v[1], v[2], width, height, i % 4 == 0, s)) continue;
        const int y_begin = static_cast<int>(rng() % height), y_end = y_begin + 1 + static_cast<int>(rng() % (height + 1));
        std::vector<std::array<int, 3>> got, want;
        raster_spans(s, y_begin, y_end, [&](int y, int x0, int x1) { got.push_back({y, x0, x1}); });
        for (int y = std::max(y_begin, s.ymin); y <= std::min(y_end - 1, s.ymax); ++y) {
            int x0, x1;
            row_span(s, y, x0, x1);
            if (x0 < x1) want.push_back({y, x0, x1});
        }
        ASSERT_EQ(got, want) << i;
        const int span_rows = std::min(y_end - 1, s.ymax) - std::max(y_begin, s.ymin) + 1;
        if (s.xmax - s.xmin >= narrow_width && span_rows >= stepped_min_rows) {
            ++stepped, rows += static_cast<int>(want.size());
            horizontal += s.e_a[0] == 0 || s.e_a[1] == 0 || s.e_a[2] == 0;
        }
    }
    RecordProperty("stepped", stepped), RecordProperty("rows", rows), RecordProperty("horizontal", horizontal);
    EXPECT_GT(stepped, 10000);
    EXPECT_GT(rows, 500000);
    EXPECT_GT(horizontal, 500);
}
