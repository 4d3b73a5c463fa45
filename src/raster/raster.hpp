// raster.hpp — scanline rasterization with exact fixed-point edge functions.
//
// Window coordinates follow OpenGL: x right, y UP, pixel (x, y) has its
// centre at (x + 0.5, y + 0.5); PNG row r is window row height-1-r.
// Corners are snapped to a grid of 1/256 pixel (subpixel_bits = 8).
//
// Overflow bound: clipping keeps every corner within the guard band,
// [-guard_band_pixels, max_image_side + guard_band_pixels] = [-2^20, 2^20 + 2^14]
// pixels, so |fixed| < 2^29 (to_raster_vertex also clamps to that band).
// Edge coefficients a, b are differences of two coordinates: |a|,|b| < 2^30;
// c = Qy*Px - Qx*Py is a difference of two products: |c| < 2^59; twice the
// area is a difference of products of differences: |2A| < 2^61. E is only
// evaluated at pixel centres inside the viewport (|p| <= 2^22 fixed), so
// |a*px| < 2^52 and |E| < 2^59 + 2^53 < 2^63: int64 arithmetic is exact for
// every accepted image size and triangle (tested at the guard band's corners).
//
// Fill rule (OpenGL's, in y-up window coordinates): a pixel centre exactly
// on an edge belongs to the triangle when that edge is a left edge or a
// bottom edge. Two triangles sharing an edge never both draw a pixel
// and never leave a gap between them.
#pragma once
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <glm/glm.hpp>

namespace shadelab {

inline constexpr int subpixel_bits = 8;
inline constexpr int32_t subpixel_one = 1 << subpixel_bits;

// A corner in window fixed point with what perspective-correct
// interpolation needs: q = 1/w_clip, and its barycentric coordinates
// (b1, b2) with respect to the original triangle (see clip.hpp).
struct RasterVertex {
    int32_t x, y;  // window coordinates * 256, rounded to nearest
    float q;       // 1 / w_clip (> 0 after near-plane clipping)
    float b1, b2;  // barycentric coords in the original triangle
};

// A vertex as the transform stage stores it for the bin stage and the
// rasterizer: its window corner and its outcode (clip.hpp) in one aligned
// 16-byte record. Both stages read the corners in triangle order, scattered
// over the vertex array (a UV sphere's column of triangles steps a whole
// ring of vertices each time): one record is one cache line, where a
// 20-byte RasterVertex and a byte in an outcode array were two or three.
struct alignas(16) WindowVertex {
    int32_t x, y;      // as RasterVertex's; meaningful only when outcode is 0
    float q;           // as RasterVertex's
    uint32_t outcode;  // 0: inside every clip plane
    friend bool operator==(const WindowVertex&, const WindowVertex&) = default;
};
static_assert(sizeof(WindowVertex) == 16);

// Window fixed-point corner from a clip-space position (w > 0, inside the
// guard band). Uses double so that 8 sub-pixel bits survive at 2^20 pixels.
// Defensive for any input: window coordinates are clamped to the guard
// band (NaN goes to its low end), w <= 1e-300 is taken as 1e-300 and q is
// capped at FLT_MAX, so the result is always finite.
RasterVertex to_raster_vertex(const glm::dvec4& clip, const glm::dvec2& bary, int width, int height);

// The least and greatest of three corner coordinates. Not std::min({...}):
// g++ compiles that into branches, which mispredict on dense meshes, and
// this into conditional moves.
inline int32_t min3(int32_t a, int32_t b, int32_t c) { return std::min(a, std::min(b, c)); }
inline int32_t max3(int32_t a, int32_t b, int32_t c) { return std::max(a, std::max(b, c)); }

// Twice the signed area of a window-space triangle (2-D cross product of two
// edges), exact in int64 (see the bound above): > 0 is counter-clockwise
// with y up, i.e. front-facing.
// Corner: RasterVertex or WindowVertex (both have x, y).
template <class Corner>
inline int64_t twice_signed_area(const Corner& a, const Corner& b, const Corner& c) {
    return (int64_t{b.x} - a.x) * (int64_t{c.y} - a.y) - (int64_t{c.x} - a.x) * (int64_t{b.y} - a.y);
}

// The pixels of one axis whose centres (256 p + 128 in fixed point) lie in
// [lo, hi], clamped to [0, side - 1]: first..last, empty when first > last.
// Triangle setup and binning both bound triangles with it.
inline void pixel_centre_range(int64_t lo, int64_t hi, int side, int64_t& first, int64_t& last) {
    const int64_t half = subpixel_one / 2;
    // ceil((lo - half) / 256) and floor((hi - half) / 256), exact for
    // negative values too (arithmetic shifts round towards -infinity).
    first = std::max<int64_t>(0, -((half - lo) >> subpixel_bits));
    last = std::min<int64_t>(side - 1, (hi - half) >> subpixel_bits);
}

// The corners' bounds in window fixed point, both axes in one vector:
// x in lane 0, y in lane 1 (lanes 2 and 3 are 0).
struct CornerBox {
    __m128i lo, hi;
};
// (x, y) of a corner in lanes 0 and 1: the first 8 bytes of a RasterVertex
// or a WindowVertex.
template <class Corner>
inline __m128i corner_xy(const Corner& v) {
    static_assert(offsetof(Corner, x) == 0 && offsetof(Corner, y) == 4);
    return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(&v));
}
inline CornerBox corner_box(__m128i a, __m128i b, __m128i c) {
    return {_mm_min_epi32(a, _mm_min_epi32(b, c)), _mm_max_epi32(a, _mm_max_epi32(b, c))};
}
template <class Corner>
inline CornerBox corner_box(const Corner& a, const Corner& b, const Corner& c) {
    return corner_box(corner_xy(a), corner_xy(b), corner_xy(c));
}

// pixel_centre_range of both axes at once, in the lanes of CornerBox:
// first..last of x in lane 0, of y in lane 1, exact for any int32 corner
// (no lane can overflow): with v = 256 q + r (0 <= r < 256),
// ceil((lo - 128) / 256) = q + (r > 128) and floor((hi - 128) / 256) =
// q - (r < 128). Test Raster.LaneSetupMatchesTheScalarSetup.
inline void pixel_centre_lanes(const CornerBox& box, int width, int height, __m128i& first, __m128i& last) {
    const __m128i half = _mm_set1_epi32(subpixel_one / 2), fraction = _mm_set1_epi32(subpixel_one - 1);
    // A true compare is -1.
    const __m128i up = _mm_cmpgt_epi32(_mm_and_si128(box.lo, fraction), half);
    const __m128i down = _mm_cmpgt_epi32(half, _mm_and_si128(box.hi, fraction));
    first = _mm_max_epi32(_mm_setzero_si128(), _mm_sub_epi32(_mm_srai_epi32(box.lo, subpixel_bits), up));
    last = _mm_min_epi32(_mm_setr_epi32(width - 1, height - 1, 0, 0), _mm_add_epi32(_mm_srai_epi32(box.hi, subpixel_bits), down));
}

// Whether first..last is empty along x or y (lanes 0 and 1).
inline bool no_pixel_centre(__m128i first, __m128i last) {
    return (_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpgt_epi32(first, last))) & 3) != 0;
}

// The pixel holding the centroid along one axis: floor(sum / (3 * 256))
// for the sum of three corner coordinates in 1/256 pixel (|sum| < 3 * 2^31),
// in double without an integer division. Exact: (sum + 0.5) / 768 lies at
// least 0.5/768 from every integer and has the same floor as sum / 768,
// while the two roundings (of 1/768 and of the product) move it by at most
// 2^-52 * 2^24 = 2^-28. Test Raster.CentroidPixelIsTheFloorOfAThird.
inline int64_t centroid_pixel(int64_t sum) {
    return static_cast<int64_t>(std::floor((static_cast<double>(sum) + 0.5) * (1.0 / (3 * subpixel_one))));
}

// Everything the span loop needs for one triangle.
struct TriangleSetup {
    // Edge i (opposite corner i of the counter-clockwise-ordered triangle)
    // in pixel-index form, with the fill rule folded in: pixel (x, y) is
    // covered iff e_a[i]*x + e_b[i]*y + e_c[i] >= 0 for i = 0, 1, 2.
    // (That is E(px, py) - bias >= 0 at the centre px = 256x + 128, where
    // E is the exact fixed-point edge function and bias = 0 for an edge that
    // owns its pixels (left/bottom), 1 otherwise.)
    int64_t e_a[3], e_b[3], e_c[3];
    double e_inv[3];  // 1 / |e_a[i]| (0 when e_a[i] == 0): row_span's first guess
    // Perspective-correct interpolation planes at pixel centres, in float:
    // value(x, y) = p0 + px * (x - x_ref) + py * (y - y_ref)
    float q0, qx, qy;      // q = 1/w (affine in window space)
    float u0, ux, uy;      // q * b1
    float v0, vx, vy;      // q * b2
    int32_t x_ref, y_ref;  // integer pixel the planes are centred on (near the centroid)
    int xmin, xmax, ymin, ymax;  // inclusive pixel bounds, clamped to the viewport
    // A triangle of at most max_small_candidates candidate pixels (its
    // bounds' area): bit k set when candidate k (row by row from (xmin,
    // ymin), xmax - xmin + 1 per row) is covered. 0 for a larger triangle,
    // whose spans row_span finds. Either way the same pixels.
    uint16_t small_coverage;
    bool back_facing;  // clockwise in window space (y up)
};

inline constexpr int64_t max_small_candidates = 16;  // the bits of small_coverage
// Triangles whose bounds are narrower than this many pixels are scanned
// pixel by pixel (row_span; the rasterizer's 8 lanes, zbuffer.cpp) instead
// of solving for the span's ends; they need no e_inv.
inline constexpr int narrow_width = 8;

// Sets up a triangle for a width x height viewport. Returns false when it
// covers no pixel centre: zero area, empty bounds, or (for a triangle of at
// most max_small_candidates candidate pixels, whose coverage is found
// before its planes are made) no candidate inside. `cull_back` also
// rejects back-facing (clockwise) triangles. The corners must lie in the
// guard band (as clipping and to_raster_vertex put them): the edges are
// made in 32-bit lanes, exact because |ea|, |eb| < 2^30 there.
bool setup_triangle(const RasterVertex& a, const RasterVertex& b, const RasterVertex& c,
                    int width, int height, bool cull_back, TriangleSetup& out);

// Covered pixels of one window row y as a half-open span [x0, x1) within
// [xmin, xmax + 1]; x0 >= x1 when the row is empty. Exact: a float guess
// corrected against the integer edge functions; no heap, no division.
void row_span(const TriangleSetup& t, int y, int& x0, int& x1);

// One edge's bound on a triangle's spans, stepped exactly from row to row
// (the incremental form of a line's x at each row, after Bresenham, 1965).
// Edge i as `a x + k >= 0` with a > 0: for a left edge (e_a > 0) the
// pixels x >= x are inside it, for a right edge (e_a < 0, the test written
// as (-e_a) x + (-K - 1) >= 0 for "outside") those x < x are. x is the
// least x passing the test on the current row and r = a x + k, in [0, a).
// The next row adds b to k: x - q with r + m (b = q a + m, 0 <= m < a),
// then at most one step back. A horizontal edge (e_a == 0) lets a row in
// iff k >= 0.
struct EdgeStep {
    enum Kind : int { left, right, horizontal };
    Kind kind;
    int64_t x, r, a, q, m;  // left/right
    int64_t k, b;           // horizontal
};

// Edge i of t stepped to row y (two integer divisions).
EdgeStep edge_step(const TriangleSetup& t, int i, int y);

// Moves an EdgeStep one row up, exact: one add, one compare.
inline void next_row(EdgeStep& e) {
    if (e.kind == EdgeStep::horizontal) {
        e.k += e.b;
        return;
    }
    e.x -= e.q, e.r += e.m;
    const bool carry = e.r >= e.a;
    e.x -= carry, e.r -= carry ? e.a : 0;
}

// The row's span within [lo, hi) from one edge's bound.
inline void bound_span(const EdgeStep& e, int64_t& lo, int64_t& hi) {
    if (e.kind == EdgeStep::left) lo = std::max(lo, e.x);
    else if (e.kind == EdgeStep::right) hi = std::min(hi, e.x);
    else if (e.k < 0) hi = lo;
}

// A triangle at least narrow_width pixels wide with at least this many
// rows in the rows asked for has its spans stepped (EdgeStep: two
// divisions per edge, then a few adds per row) instead of solved per row
// by row_span (a float guess and its integer corrections, per edge).
inline constexpr int stepped_min_rows = 3;

// Calls span(y, x0, x1) for every non-empty row y in [y_begin, y_end)
// intersected with the triangle's bounds, bottom to top: row_span's spans
// (test Raster.SteppedSpansAreRowSpans).
template <class SpanFn>
inline void raster_spans(const TriangleSetup& t, int y_begin, int y_end, SpanFn&& span) {
    const int y0 = std::max(y_begin, t.ymin), y1 = std::min(y_end - 1, t.ymax);
    if (t.xmax - t.xmin < narrow_width || y1 - y0 + 1 < stepped_min_rows) {
        for (int y = y0; y <= y1; ++y) {
            int x0, x1;
            row_span(t, y, x0, x1);
            if (x0 < x1) span(y, x0, x1);
        }
        return;
    }
    EdgeStep e[3] = {edge_step(t, 0, y0), edge_step(t, 1, y0), edge_step(t, 2, y0)};
    for (int y = y0; y <= y1; ++y) {
        int64_t lo = t.xmin, hi = int64_t{t.xmax} + 1;
        for (EdgeStep& edge : e) bound_span(edge, lo, hi), next_row(edge);
        if (lo < hi) span(y, static_cast<int>(lo), static_cast<int>(hi));
    }
}

// The three interpolation planes evaluated at the start of row y (x = x_ref).
// The rasterizer (zbuffer.cpp) and interpolate_at both step from here, in
// this order, so what the tests check is what the renderer computes.
struct PlaneRow {
    float q, qb1, qb2;
};
inline PlaneRow planes_at_row(const TriangleSetup& t, int y) {
    const float dy = static_cast<float>(y - t.y_ref);
    return {t.q0 + t.qy * dy, t.u0 + t.uy * dy, t.v0 + t.vy * dy};
}

// 1/q for the perspective divide b = (q·b)/q. q is a convex combination of
// positive corner values at a covered centre; the floor only keeps float
// cancellation from dividing by 0.
inline float inverse_depth_key(float q) { return 1.0f / std::max(q, 1e-30f); }

// Perspective-correct interpolation at the centre of pixel (x, y).
struct Interpolated {
    float q;       // 1/w: the depth key (larger = nearer)
    float b1, b2;  // barycentric coordinates in the original triangle
};
inline Interpolated interpolate_at(const TriangleSetup& t, int x, int y) {
    const PlaneRow row = planes_at_row(t, y);
    const float dx = static_cast<float>(x - t.x_ref);
    const float q = row.q + t.qx * dx;
    const float inv_q = inverse_depth_key(q);
    return {q, (row.qb1 + t.ux * dx) * inv_q, (row.qb2 + t.vx * dx) * inv_q};
}

}  // namespace shadelab
