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
// Both axes at once in the lanes (x, y) of raster.hpp's CornerBox.
bool set_bounds(const RasterVertex& a, const RasterVertex& b, const RasterVertex& c, int width, int height,
                TriangleSetup& out) {
    const __m128i pa = corner_xy(a), pb = corner_xy(b), pc = corner_xy(c);
    __m128i first, last;
    pixel_centre_lanes(corner_box(pa, pb, pc), width, height, first, last);
    if (no_pixel_centre(first, last)) return false;
    // centroid_pixel of both axes. The corners' sum converts exactly in
    // double (|sum| < 3 * 2^31 < 2^53), as the int64 sum does.
    const __m128d sum = _mm_add_pd(_mm_add_pd(_mm_cvtepi32_pd(pa), _mm_cvtepi32_pd(pb)), _mm_cvtepi32_pd(pc));
    const __m128d third = _mm_mul_pd(_mm_add_pd(sum, _mm_set1_pd(0.5)), _mm_set1_pd(1.0 / (3 * subpixel_one)));
    const __m128i centroid = _mm_cvttpd_epi32(_mm_floor_pd(third));  // |.| < 2^24
    const __m128i ref = _mm_min_epi32(_mm_max_epi32(centroid, first), last);
    out.xmin = _mm_cvtsi128_si32(first), out.ymin = _mm_extract_epi32(first, 1);
    out.xmax = _mm_cvtsi128_si32(last), out.ymax = _mm_extract_epi32(last, 1);
    out.x_ref = _mm_cvtsi128_si32(ref), out.y_ref = _mm_extract_epi32(ref, 1);
    return true;
}

// The three edge functions of a counter-clockwise triangle in AVX2 lanes:
// lane i is edge i (opposite corner i, from corner i+1 to corner i+2), lane
// 3 repeats edge 0 so that every lane holds a real edge. The int32 lanes
// hold ea, eb (|.| < 2^30 within the guard band, raster.hpp), the int64
// lanes the same widened and ec (|ec| < 2^59); every operation is exact, so
// the lanes give the bits of the one-edge integer expressions.
struct EdgeLanes {
    __m128i ea32, eb32;  // E = ea*px + eb*py + ec in window fixed point
    __m256i ea, eb, ec;
};

EdgeLanes edge_lanes(const RasterVertex* const v[3]) {
    const __m128i x = _mm_setr_epi32(v[0]->x, v[1]->x, v[2]->x, v[0]->x);
    const __m128i y = _mm_setr_epi32(v[0]->y, v[1]->y, v[2]->y, v[0]->y);
    // p = corner i+1, q = corner i+2 (mod 3) in lane i.
    const __m128i px = _mm_shuffle_epi32(x, _MM_SHUFFLE(1, 0, 2, 1)), qx = _mm_shuffle_epi32(x, _MM_SHUFFLE(2, 1, 0, 2));
    const __m128i py = _mm_shuffle_epi32(y, _MM_SHUFFLE(1, 0, 2, 1)), qy = _mm_shuffle_epi32(y, _MM_SHUFFLE(2, 1, 0, 2));
    EdgeLanes e;
    // Edge function of the directed edge p -> q (2-D cross product
    // (q - p) x (pt - p)): ea = py - qy, eb = qx - px, ec = qy*px - qx*py,
    // > 0 on the inside. _mm256_mul_epi32 multiplies the low (sign-extended
    // 32-bit) halves into full 64-bit products.
    e.ea32 = _mm_sub_epi32(py, qy), e.eb32 = _mm_sub_epi32(qx, px);
    e.ea = _mm256_cvtepi32_epi64(e.ea32), e.eb = _mm256_cvtepi32_epi64(e.eb32);
    e.ec = _mm256_sub_epi64(_mm256_mul_epi32(_mm256_cvtepi32_epi64(qy), _mm256_cvtepi32_epi64(px)),
                            _mm256_mul_epi32(_mm256_cvtepi32_epi64(qx), _mm256_cvtepi32_epi64(py)));
    return e;
}

// The first three int64 lanes of `v` to dst[0..2].
inline void store3(int64_t* dst, __m256i v) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), _mm256_castsi256_si128(v));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(dst + 2), _mm256_extracti128_si256(v, 1));
}
inline void store3(double* dst, __m256d v) {
    _mm_storeu_pd(dst, _mm256_castpd256_pd128(v));
    _mm_store_sd(dst + 2, _mm256_extractf128_pd(v, 1));
}

// The three edge functions in pixel-index form with the fill rule folded
// in (raster.hpp), from the lanes of edge_lanes.
__m256i set_edges(const EdgeLanes& e, TriangleSetup& out) {
    // Fill rule: with y up and counter-clockwise order, a left edge runs
    // downwards (ea > 0) and a bottom edge runs right (ea == 0, eb > 0).
    // That is (ea, eb) > (0, 0) in lexicographic order, i.e. ea * 2^32 + eb > 0
    // (|ea| < 2^30 and |eb| < 2^31 within the guard band): one comparison.
    // `owns` is -1 for such an edge, 0 otherwise, so its bias is 1 + owns.
    const __m256i owns = _mm256_cmpgt_epi64(_mm256_add_epi64(_mm256_slli_epi64(e.ea, 32), e.eb), _mm256_setzero_si256());
    const __m256i bias = _mm256_add_epi64(owns, _mm256_set1_epi64x(1));
    // E(256x+128, 256y+128) - bias >= 0, regrouped in pixel indices:
    // e_a = 256 ea, e_b = 256 eb, e_c = ec + 128 (ea + eb) - bias.
    store3(out.e_a, _mm256_slli_epi64(e.ea, subpixel_bits));
    store3(out.e_b, _mm256_slli_epi64(e.eb, subpixel_bits));
    const __m256i half_sum = _mm256_slli_epi64(_mm256_add_epi64(e.ea, e.eb), subpixel_bits - 1);
    const __m256i e_c = _mm256_sub_epi64(_mm256_add_epi64(e.ec, half_sum), bias);
    store3(out.e_c, e_c);
    // row_span's first guess, 1 / |e_a| (0 for a horizontal edge); a narrow
    // triangle is scanned instead and needs none.
    if (out.xmax - out.xmin < narrow_width) {
        out.e_inv[0] = out.e_inv[1] = out.e_inv[2] = 0.0;
        return e_c;
    }
    const __m256d abs_a = _mm256_mul_pd(_mm256_cvtepi32_pd(_mm_abs_epi32(e.ea32)), _mm256_set1_pd(subpixel_one));
    const __m256d horizontal = _mm256_cmp_pd(abs_a, _mm256_setzero_pd(), _CMP_EQ_OQ);
    store3(out.e_inv, _mm256_andnot_pd(horizontal, _mm256_div_pd(_mm256_set1_pd(1.0), abs_a)));
    return e_c;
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

// |v| in int64 lanes (v > -2^63): (v ^ s) - s with s the sign mask.
inline __m256i abs64(__m256i v) {
    const __m256i s = _mm256_cmpgt_epi64(_mm256_setzero_si256(), v);
    return _mm256_sub_epi64(_mm256_xor_si256(v, s), s);
}

// The three edge values of a small triangle at its first candidate (xmin,
// ymin), exact in int64, and whether every candidate's value fits in 32
// bits: |E| <= |E(xmin, ymin)| + (w-1)|e_a| + (h-1)|e_b| < 2^31. It does
// for any triangle whose corners are near its candidates (|E| < 2^23 for
// bounds of 16 candidates); a huge triangle that only a few pixels of the
// viewport see may not, and then takes the general path. In lanes: e_a =
// 256 ea, so e_a * xmin = ea * (256 xmin), a product of two int32 values
// (|ea| < 2^30, 256 xmin < 2^23) that _mm256_mul_epi32 makes exactly.
bool small_edge_origins(const EdgeLanes& e, __m256i e_c, const TriangleSetup& t, int64_t origin[4]) {
    const auto times = [](__m256i lanes, int64_t k) { return _mm256_mul_epi32(lanes, _mm256_set1_epi64x(k)); };
    const __m256i at = _mm256_add_epi64(_mm256_add_epi64(times(e.ea, int64_t{t.xmin} * subpixel_one),
                                                         times(e.eb, int64_t{t.ymin} * subpixel_one)), e_c);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(origin), at);
    const __m256i abs_a = _mm256_cvtepi32_epi64(_mm_abs_epi32(e.ea32));
    const __m256i abs_b = _mm256_cvtepi32_epi64(_mm_abs_epi32(e.eb32));
    const __m256i bound = _mm256_add_epi64(abs64(at), _mm256_add_epi64(times(abs_a, int64_t{t.xmax - t.xmin} * subpixel_one),
                                                                     times(abs_b, int64_t{t.ymax - t.ymin} * subpixel_one)));
    const __m256i fits = _mm256_cmpgt_epi64(_mm256_set1_epi64x(int64_t{1} << 31), bound);
    return _mm256_movemask_pd(_mm256_castsi256_pd(fits)) == 0xf;  // lane 3 is edge 0 again
}

// Bit k set when candidate first + k (k < 8) lies outside some edge: its
// three edge values in 8-lane 32-bit vectors (exact, by
// small_edge_origins); a pixel is inside iff no edge value is negative,
// i.e. iff the sign bit of their bitwise or is clear.
inline uint32_t outside_eight(const CandidateGrid& g, int first, const TriangleSetup& t, const int64_t origin[3]) {
    const __m256i col = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.column + first));
    const __m256i row = _mm256_load_si256(reinterpret_cast<const __m256i*>(g.row + first));
    __m256i any = _mm256_setzero_si256();
    for (int i = 0; i < 3; ++i) {
        const __m256i ea = _mm256_set1_epi32(static_cast<int32_t>(t.e_a[i]));
        const __m256i eb = _mm256_set1_epi32(static_cast<int32_t>(t.e_b[i]));
        const __m256i e0 = _mm256_set1_epi32(static_cast<int32_t>(origin[i]));
        any = _mm256_or_si256(any, _mm256_add_epi32(e0, _mm256_add_epi32(_mm256_mullo_epi32(col, ea), _mm256_mullo_epi32(row, eb))));
    }
    return static_cast<uint32_t>(_mm256_movemask_ps(_mm256_castsi256_ps(any)));
}

// The coverage of a triangle of at most max_small_candidates candidate
// pixels (raster.hpp), one bit per candidate, eight candidates per pass
// (no loop per pixel: the scalar scan this replaced cost about 200
// instructions a triangle on a dense mesh). The second eight only when
// there are more than eight: 22M fewer instructions on the 500k sphere's
// 2 frames, for 0.13M more mispredicted branches.
uint32_t candidate_coverage(const TriangleSetup& t, const int64_t origin[3]) {
    const int w = t.xmax - t.xmin + 1, count = w * (t.ymax - t.ymin + 1);
    const CandidateGrid& g = candidate_grids[w];
    uint32_t outside = outside_eight(g, 0, t, origin);
    if (count > 8) outside |= outside_eight(g, 8, t, origin) << 8;
    return ~outside & ((1u << count) - 1);
}

// int64 lanes to double, each rounded to nearest as static_cast<double>
// would (AVX2 has no such conversion): v = hi * 2^32 + lo with hi the
// signed and lo the unsigned 32-bit half; both convert exactly, hi * 2^32
// is exact, and the one sum rounds once.
inline __m256d to_double(__m256i v) {
    const __m128i hi = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(v, _mm256_setr_epi32(1, 3, 5, 7, 1, 3, 5, 7)));
    const __m128i lo = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(v, _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6)));
    const __m256d lo_signed = _mm256_cvtepi32_pd(lo);  // lo - 2^32 where lo >= 2^31
    const __m256d wrap = _mm256_and_pd(_mm256_cmp_pd(lo_signed, _mm256_setzero_pd(), _CMP_LT_OQ), _mm256_set1_pd(0x1p32));
    const __m256d lo_d = _mm256_add_pd(lo_signed, wrap);
    return _mm256_add_pd(_mm256_mul_pd(_mm256_cvtepi32_pd(hi), _mm256_set1_pd(0x1p32)), lo_d);
}

// Barycentric coordinate of each corner as an affine function of the pixel
// indices: lambda_i = E_i / (2 * area) (edge-function form), at the
// reference pixel and per step in x and y; lane i is corner i.
struct BarycentricPlanes {
    __m256d at_ref, dx, dy;
};

BarycentricPlanes barycentric_planes(const EdgeLanes& e, int64_t twice_area, const TriangleSetup& t) {
    const int64_t half = subpixel_one / 2;
    const __m256i px_ref = _mm256_set1_epi64x(int64_t{t.x_ref} * subpixel_one + half);  // < 2^23
    const __m256i py_ref = _mm256_set1_epi64x(int64_t{t.y_ref} * subpixel_one + half);
    // E at the reference centre, exact: |E| < 2^60 (raster.hpp).
    const __m256i e_ref = _mm256_add_epi64(_mm256_add_epi64(_mm256_mul_epi32(e.ea, px_ref), _mm256_mul_epi32(e.eb, py_ref)), e.ec);
    const __m256d inv_area = _mm256_set1_pd(1.0 / static_cast<double>(twice_area));
    const __m256d one_subpixel = _mm256_set1_pd(subpixel_one);
    // e_a = 256 ea and e_b = 256 eb convert exactly (< 2^38).
    return {_mm256_mul_pd(to_double(e_ref), inv_area),
            _mm256_mul_pd(_mm256_mul_pd(_mm256_cvtepi32_pd(e.ea32), one_subpixel), inv_area),
            _mm256_mul_pd(_mm256_mul_pd(_mm256_cvtepi32_pd(e.eb32), one_subpixel), inv_area)};
}

// Lane i of v in every lane.
template <int i>
inline __m256d broadcast_lane(__m256d v) {
    return _mm256_permute4x64_pd(v, i * 0x55);
}

// Perspective-correct interpolation: q = 1/w and q*b are affine in window
// space (attributes linear in clip space, divided by w), so each is the
// barycentric blend of its corner values. Lanes k = 0, 1, 2 are q, q*b1,
// q*b2 (products of two floats, exact in double); each plane is summed
// over the corners in order 0, 1, 2 by fused multiply-adds from +0, the
// contraction g++ gives the scalar loop `p += f * lambda` (test
// Raster.LaneSetupMatchesTheScalarSetup).
void set_planes(const RasterVertex* const v[3], const BarycentricPlanes& lam, TriangleSetup& out) {
    __m256d p0 = _mm256_setzero_pd(), px = p0, py = p0;
    const auto add_corner = [&](const RasterVertex& c, __m256d at, __m256d dx, __m256d dy) {
        const __m256d f = _mm256_mul_pd(_mm256_set1_pd(c.q), _mm256_cvtps_pd(_mm_setr_ps(1.0f, c.b1, c.b2, 0.0f)));
        p0 = _mm256_fmadd_pd(f, at, p0), px = _mm256_fmadd_pd(f, dx, px), py = _mm256_fmadd_pd(f, dy, py);
    };
    add_corner(*v[0], broadcast_lane<0>(lam.at_ref), broadcast_lane<0>(lam.dx), broadcast_lane<0>(lam.dy));
    add_corner(*v[1], broadcast_lane<1>(lam.at_ref), broadcast_lane<1>(lam.dx), broadcast_lane<1>(lam.dy));
    add_corner(*v[2], broadcast_lane<2>(lam.at_ref), broadcast_lane<2>(lam.dx), broadcast_lane<2>(lam.dy));
    alignas(16) float f0[4], fx[4], fy[4];
    _mm_store_ps(f0, _mm256_cvtpd_ps(p0)), _mm_store_ps(fx, _mm256_cvtpd_ps(px)), _mm_store_ps(fy, _mm256_cvtpd_ps(py));
    out.q0 = f0[0], out.qx = fx[0], out.qy = fy[0];
    out.u0 = f0[1], out.ux = fx[1], out.uy = fy[1];
    out.v0 = f0[2], out.vx = fx[2], out.vy = fy[2];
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
    const EdgeLanes edges = edge_lanes(v);
    const __m256i e_c = set_edges(edges, out);
    // On a dense mesh most triangles are smaller than a pixel and many
    // cover no pixel centre at all: their coverage is found first, and for
    // those the planes (a division and some 30 double operations) are not made.
    const int64_t candidates = (int64_t{out.xmax} - out.xmin + 1) * (int64_t{out.ymax} - out.ymin + 1);
    alignas(32) int64_t origin[4];
    const bool small = candidates <= max_small_candidates && small_edge_origins(edges, e_c, out, origin);
    out.small_coverage = small ? static_cast<uint16_t>(candidate_coverage(out, origin)) : 0;
    if (small && out.small_coverage == 0) return false;
    set_planes(v, barycentric_planes(edges, back ? -area2 : area2, out), out);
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
