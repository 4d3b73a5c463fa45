// raster.cpp — triangle setup and exact scanline spans (see raster.hpp).
#include "raster/raster.hpp"

#include <immintrin.h>

#include <array>
#include <cfloat>
#include <cmath>
#include <cstdlib>

#include "raster/clip.hpp"

namespace shadelab {

namespace {

// Triangles whose bounds are narrower than this many pixels are scanned
// pixel by pixel in row_span instead of solving for the span's ends.
constexpr int narrow_width = 8;

// x rounded to the nearest integer, halves away from zero (std::llround),
// for |x| < 2^52, without a library call: x - trunc(x) is exact there, so
// comparing it with ±0.5 decides the rounding exactly (adding 0.5 first
// would round wrongly just below a half).
inline int64_t round_half_away(double x) {
    const double whole = std::trunc(x);
    const double frac = x - whole;
    return static_cast<int64_t>(whole) + (frac >= 0.5) - (frac <= -0.5);
}

// Window coordinate of one axis in 1/256 pixel, rounded to nearest, from
// the normalised device coordinate ndc = clip / w:
// win = (ndc * 0.5 + 0.5) * side (OpenGL viewport transform).
inline int32_t to_fixed(double ndc, int side) {
    const double win = (ndc * 0.5 + 0.5) * side;
    // Clamped to the guard band; the comparisons map NaN to its low end
    // (see raster.hpp), as std::fmax(NaN, lo) would.
    const double lo = -guard_band_pixels, hi = side + guard_band_pixels;
    const double clamped = win > lo ? (win < hi ? win : hi) : lo;
    return static_cast<int32_t>(round_half_away(clamped * subpixel_one));
}

}  // namespace

RasterVertex to_raster_vertex(const glm::dvec4& clip, const glm::dvec2& bary, int width, int height) {
    // After near-plane clipping w >= near > 0 for any perspective matrix; the
    // floor only guards the degenerate all-zero homogeneous point.
    const double w = clip.w > 1e-300 ? clip.w : 1e-300;
    const double q = 1.0 / w;  // perspective divide: q = 1 / w_clip
    RasterVertex v;
    v.x = to_fixed(clip.x * q, width);
    v.y = to_fixed(clip.y * q, height);
    v.q = static_cast<float>(q < static_cast<double>(FLT_MAX) ? q : static_cast<double>(FLT_MAX));
    v.b1 = static_cast<float>(bary.x);
    v.b2 = static_cast<float>(bary.y);
    return v;
}

namespace {

// The candidate pixels (those whose centres lie within the corners'
// bounds, clamped to the viewport) and the reference pixel of the float
// planes: the one holding the centroid, clamped to the bounds, so that dx,
// dy stay small where the triangle is. False when no centre is inside.
bool set_bounds(const RasterVertex& a, const RasterVertex& b, const RasterVertex& c, int width, int height,
                TriangleSetup& out) {
    const int64_t x_lo = min3(a.x, b.x, c.x), x_hi = max3(a.x, b.x, c.x);
    const int64_t y_lo = min3(a.y, b.y, c.y), y_hi = max3(a.y, b.y, c.y);
    int64_t xmin, xmax, ymin, ymax;
    pixel_centre_range(x_lo, x_hi, width, xmin, xmax);
    pixel_centre_range(y_lo, y_hi, height, ymin, ymax);
    if (xmin > xmax || ymin > ymax) return false;
    out.xmin = static_cast<int>(xmin), out.xmax = static_cast<int>(xmax);
    out.ymin = static_cast<int>(ymin), out.ymax = static_cast<int>(ymax);
    const int64_t cx = centroid_pixel(int64_t{a.x} + b.x + c.x);
    const int64_t cy = centroid_pixel(int64_t{a.y} + b.y + c.y);
    out.x_ref = static_cast<int32_t>(std::clamp(cx, xmin, xmax));
    out.y_ref = static_cast<int32_t>(std::clamp(cy, ymin, ymax));
    return true;
}

// One edge function in window fixed point, E = ea*px + eb*py + ec (the
// 2-D cross product of the directed edge with the point), > 0 inside.
struct FixedEdge {
    int64_t ea, eb, ec;
};

// The three edge functions in pixel-index form with the fill rule folded
// in (raster.hpp). `v` is the counter-clockwise corner order; `fixed`
// receives the edges in window fixed point for the barycentric planes.
void set_edges(const RasterVertex* const v[3], TriangleSetup& out, FixedEdge fixed[3]) {
    const int64_t half = subpixel_one / 2;
    for (int i = 0; i < 3; ++i) {
        const RasterVertex& p = *v[(i + 1) % 3];
        const RasterVertex& q = *v[(i + 2) % 3];
        // Edge function of the directed edge p -> q (2-D cross product
        // (q - p) x (pt - p)): E = ea*px + eb*py + ec, > 0 on the inside.
        const int64_t ea = int64_t{p.y} - q.y;
        const int64_t eb = int64_t{q.x} - p.x;
        const int64_t ec = int64_t{q.y} * p.x - int64_t{q.x} * p.y;
        // Fill rule: with y up and counter-clockwise order, a left edge runs
        // downwards (ea > 0) and a bottom edge runs right (ea == 0, eb > 0).
        // That is (ea, eb) > (0, 0) in lexicographic order, i.e. ea * 2^32 + eb > 0
        // (|ea| < 2^30 and |eb| < 2^31 within the guard band): one comparison.
        const int64_t bias = (ea * (int64_t{1} << 32) + eb) <= 0;
        // E(256x+128, 256y+128) - bias >= 0, regrouped in pixel indices.
        out.e_a[i] = ea * subpixel_one;
        out.e_b[i] = eb * subpixel_one;
        out.e_c[i] = ec + half * (ea + eb) - bias;
        // row_span's first guess; a narrow triangle is scanned instead.
        out.e_inv[i] = ea != 0 && out.xmax - out.xmin >= narrow_width
                           ? 1.0 / static_cast<double>(ea > 0 ? out.e_a[i] : -out.e_a[i])
                           : 0.0;
        fixed[i] = {ea, eb, ec};
    }
}

// Where candidate pixel c (0..15) of a small triangle's bounds lies,
// row by row from (xmin, ymin), in bounds `w` candidates wide: column
// c % w, row c / w (lanes past the last candidate are masked off later).
struct CandidateGrid {
    alignas(32) int32_t column[16];
    alignas(32) int32_t row[16];
};
constexpr std::array<CandidateGrid, max_small_candidates + 1> candidate_grids = [] {
    std::array<CandidateGrid, max_small_candidates + 1> grids{};
    for (int w = 1; w <= max_small_candidates; ++w)
        for (int c = 0; c < 16; ++c) grids[w].column[c] = c % w, grids[w].row[c] = c / w;
    return grids;
}();

// The three edge values of a small triangle at its first candidate (xmin,
// ymin), exact in int64, and whether every candidate's value fits in 32
// bits: |E| <= |E(xmin, ymin)| + (w-1)|e_a| + (h-1)|e_b| < 2^31. It does
// for any triangle whose corners are near its candidates (|E| < 2^23 for
// bounds of 16 candidates); a huge triangle that only a few pixels of the
// viewport see may not, and then takes the general path.
bool small_edge_origins(const TriangleSetup& t, int64_t origin[3]) {
    const int64_t w = t.xmax - t.xmin, h = t.ymax - t.ymin;
    bool fits = true;
    for (int i = 0; i < 3; ++i) {
        origin[i] = t.e_a[i] * t.xmin + t.e_b[i] * t.ymin + t.e_c[i];
        const int64_t bound = std::abs(origin[i]) + w * std::abs(t.e_a[i]) + h * std::abs(t.e_b[i]);
        fits &= bound < (int64_t{1} << 31);
    }
    return fits;
}

// The coverage of a triangle of at most max_small_candidates candidate
// pixels (raster.hpp), one bit per candidate: all 16 candidates' edge
// values at once in two 8-lane 32-bit vectors per edge (exact, by
// small_edge_origins), a pixel inside iff no edge value is negative, i.e.
// iff the sign bit of their bitwise or is clear. One pass, no loop per
// pixel: the scalar scan it replaced cost about 200 instructions a
// triangle on a dense mesh.
uint32_t candidate_coverage(const TriangleSetup& t, const int64_t origin[3]) {
    const int w = t.xmax - t.xmin + 1, count = w * (t.ymax - t.ymin + 1);
    const CandidateGrid& g = candidate_grids[w];
    const __m256i col_lo = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.column));
    const __m256i col_hi = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.column + 8));
    const __m256i row_lo = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.row));
    const __m256i row_hi = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.row + 8));
    __m256i any_lo = _mm256_setzero_si256(), any_hi = _mm256_setzero_si256();
    for (int i = 0; i < 3; ++i) {
        const __m256i ea = _mm256_set1_epi32(static_cast<int32_t>(t.e_a[i]));
        const __m256i eb = _mm256_set1_epi32(static_cast<int32_t>(t.e_b[i]));
        const __m256i e0 = _mm256_set1_epi32(static_cast<int32_t>(origin[i]));
        const auto at = [&](__m256i col, __m256i row) {
            return _mm256_add_epi32(e0, _mm256_add_epi32(_mm256_mullo_epi32(col, ea), _mm256_mullo_epi32(row, eb)));
        };
        any_lo = _mm256_or_si256(any_lo, at(col_lo, row_lo));
        any_hi = _mm256_or_si256(any_hi, at(col_hi, row_hi));
    }
    const uint32_t negative = static_cast<uint32_t>(_mm256_movemask_ps(_mm256_castsi256_ps(any_lo))) |
                              static_cast<uint32_t>(_mm256_movemask_ps(_mm256_castsi256_ps(any_hi))) << 8;
    return ~negative & ((1u << count) - 1);
}

// Barycentric coordinate of each corner as an affine function of the pixel
// indices: lambda_i = E_i / (2 * area) (edge-function form), at the
// reference pixel and per step in x and y.
struct BarycentricPlanes {
    double at_ref[3], dx[3], dy[3];
};

BarycentricPlanes barycentric_planes(const FixedEdge fixed[3], int64_t twice_area, const TriangleSetup& t) {
    const int64_t half = subpixel_one / 2;
    const int64_t px_ref = int64_t{t.x_ref} * subpixel_one + half;
    const int64_t py_ref = int64_t{t.y_ref} * subpixel_one + half;
    const double inv_area = 1.0 / static_cast<double>(twice_area);
    BarycentricPlanes lam;
    for (int i = 0; i < 3; ++i) {
        const int64_t e_ref = fixed[i].ea * px_ref + fixed[i].eb * py_ref + fixed[i].ec;  // exact, |E| < 2^60
        lam.at_ref[i] = static_cast<double>(e_ref) * inv_area;
        lam.dx[i] = static_cast<double>(t.e_a[i]) * inv_area;
        lam.dy[i] = static_cast<double>(t.e_b[i]) * inv_area;
    }
    return lam;
}

// Perspective-correct interpolation: q = 1/w and q*b are affine in window
// space (attributes linear in clip space, divided by w), so each is the
// barycentric blend of its corner values.
void set_planes(const RasterVertex* const v[3], const BarycentricPlanes& lam, TriangleSetup& out) {
    double f[3][3];  // [q, q*b1, q*b2][corner]
    for (int i = 0; i < 3; ++i) {
        const double q = v[i]->q;
        f[0][i] = q, f[1][i] = q * v[i]->b1, f[2][i] = q * v[i]->b2;
    }
    float* planes[3][3] = {{&out.q0, &out.qx, &out.qy}, {&out.u0, &out.ux, &out.uy}, {&out.v0, &out.vx, &out.vy}};
    for (int k = 0; k < 3; ++k) {
        double p0 = 0, px = 0, py = 0;
        for (int i = 0; i < 3; ++i) {
            p0 += f[k][i] * lam.at_ref[i];
            px += f[k][i] * lam.dx[i];
            py += f[k][i] * lam.dy[i];
        }
        *planes[k][0] = static_cast<float>(p0);
        *planes[k][1] = static_cast<float>(px);
        *planes[k][2] = static_cast<float>(py);
    }
}

}  // namespace

bool setup_triangle(const RasterVertex& a, const RasterVertex& b, const RasterVertex& c,
                    int width, int height, bool cull_back, TriangleSetup& out) {
    // Twice the signed area (2-D cross product of two edges), exact in int64
    // (< 2^61, see raster.hpp): > 0 is counter-clockwise with y up = front.
    const int64_t area2 = twice_signed_area(a, b, c);
    if (area2 == 0) return false;
    const bool back = area2 < 0;
    if (back && cull_back) return false;
    // Make the corner order counter-clockwise; every corner keeps its own
    // q, b1, b2, so the planes still describe the original triangle.
    const RasterVertex* const v[3] = {&a, back ? &c : &b, back ? &b : &c};
    if (!set_bounds(a, b, c, width, height, out)) return false;
    out.back_facing = back;
    FixedEdge fixed[3];
    set_edges(v, out, fixed);
    // On a dense mesh most triangles are smaller than a pixel and many
    // cover no pixel centre at all: their coverage is found first, and for
    // those the planes (a division and some 30 double operations) are not made.
    const int64_t candidates = (int64_t{out.xmax} - out.xmin + 1) * (int64_t{out.ymax} - out.ymin + 1);
    int64_t origin[3];
    const bool small = candidates <= max_small_candidates && small_edge_origins(out, origin);
    out.small_coverage = small ? static_cast<uint16_t>(candidate_coverage(out, origin)) : 0;
    if (small && out.small_coverage == 0) return false;
    set_planes(v, barycentric_planes(fixed, back ? -area2 : area2, out), out);
    return true;
}

void row_span(const TriangleSetup& t, int y, int& x0, int& x1) {
    if (t.xmax - t.xmin < narrow_width) {
        // Narrow (most triangles of a dense mesh): test each candidate
        // pixel against the three edges, stepping the exact edge values
        // by e_a per pixel. A pixel is inside iff no edge value is
        // negative, i.e. iff their bitwise or is not (two's complement).
        // Coverage of a row is contiguous, so its count and last pixel
        // give the span, without a branch per pixel.
        int64_t e0 = t.e_a[0] * t.xmin + t.e_b[0] * y + t.e_c[0];
        int64_t e1 = t.e_a[1] * t.xmin + t.e_b[1] * y + t.e_c[1];
        int64_t e2 = t.e_a[2] * t.xmin + t.e_b[2] * y + t.e_c[2];
        int count = 0, last = t.xmax;
        for (int x = t.xmin; x <= t.xmax; ++x) {
            const bool in = (e0 | e1 | e2) >= 0;
            count += in;
            last = in ? x : last;
            e0 += t.e_a[0], e1 += t.e_a[1], e2 += t.e_a[2];
        }
        x1 = count > 0 ? last + 1 : t.xmax + 1;
        x0 = x1 - count;
        return;
    }
    // Pixel x of this row is inside edge i iff A*x + K >= 0, K = B*y + C.
    // A > 0 (left edge) bounds x from below, A < 0 (right edge) from above,
    // A == 0 (horizontal) lets the whole row in or out. The bound is
    // guessed in double (error << 1 pixel once clamped to the bounds) and
    // then corrected with the exact integer test, so no division is needed.
    int64_t lo = t.xmin, hi = int64_t{t.xmax} + 1;  // half-open [lo, hi)
    for (int i = 0; i < 3; ++i) {
        const int64_t A = t.e_a[i];
        const int64_t K = t.e_b[i] * y + t.e_c[i];
        if (A > 0) {
            // first covered x = ceil(-K / A)
            double g = static_cast<double>(-K) * t.e_inv[i];
            g = g < static_cast<double>(lo) ? static_cast<double>(lo) : (g > static_cast<double>(hi) ? static_cast<double>(hi) : g);
            int64_t x = static_cast<int64_t>(g);
            while (x > lo && A * (x - 1) + K >= 0) --x;
            while (x < hi && A * x + K < 0) ++x;
            lo = x;
        } else if (A < 0) {
            // first uncovered x = floor(K / -A) + 1
            double g = static_cast<double>(K) * t.e_inv[i] + 1.0;
            g = g < static_cast<double>(lo) ? static_cast<double>(lo) : (g > static_cast<double>(hi) ? static_cast<double>(hi) : g);
            int64_t x = static_cast<int64_t>(g);
            while (x < hi && A * x + K >= 0) ++x;
            while (x > lo && A * (x - 1) + K < 0) --x;
            hi = x;
        } else if (K < 0) {
            hi = lo;
        }
    }
    x0 = static_cast<int>(lo);
    x1 = static_cast<int>(hi);
}

}  // namespace shadelab
