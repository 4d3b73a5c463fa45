// setup_lanes.cpp — area, culling, bounds and small coverage of 8 triangles
// at once (setup_lanes.hpp).
#include "raster/setup_lanes.hpp"

#include <immintrin.h>

#include <algorithm>
#include <bit>

namespace shadelab {

namespace {

inline __m256i load(const int32_t* p) { return _mm256_load_si256(reinterpret_cast<const __m256i*>(p)); }
inline __m256i splat(int32_t v) { return _mm256_set1_epi32(v); }
inline uint32_t lane_bits(__m256i m) { return static_cast<uint32_t>(_mm256_movemask_ps(_mm256_castsi256_ps(m))); }

// raster.hpp's pixel_centre_lanes for one axis of 8 triangles: the pixels
// first..last whose centres lie in [lo, hi], clamped to [0, side - 1]
// (ceil((lo - 128) / 256) = q + (r > 128), floor((hi - 128) / 256) =
// q - (r < 128) for v = 256 q + r; a true compare is -1).
inline void centre_range(__m256i lo, __m256i hi, int side, __m256i& first, __m256i& last) {
    const __m256i half = splat(subpixel_one / 2), fraction = splat(subpixel_one - 1);
    const __m256i up = _mm256_cmpgt_epi32(_mm256_and_si256(lo, fraction), half);
    const __m256i down = _mm256_cmpgt_epi32(half, _mm256_and_si256(hi, fraction));
    first = _mm256_max_epi32(_mm256_setzero_si256(), _mm256_sub_epi32(_mm256_srai_epi32(lo, subpixel_bits), up));
    last = _mm256_min_epi32(splat(side - 1), _mm256_add_epi32(_mm256_srai_epi32(hi, subpixel_bits), down));
}

// The three edges of each lane's counter-clockwise ordered triangle:
// edge i runs from corner p = i+1 to q = i+2 (raster.cpp's edge_lanes),
// ea = py - qy, eb = qx - px; `owns` is -1 where the fill rule gives the
// edge its pixels, (ea, eb) > (0, 0) lexicographically (set_edges), so its
// bias is 1 + owns.
struct Edges {
    __m256i ea[3], eb[3], owns[3];
};

Edges edges_of(const __m256i x[3], const __m256i y[3]) {
    Edges e;
    const __m256i zero = _mm256_setzero_si256();
    for (int i = 0; i < 3; ++i) {
        const int p = (i + 1) % 3, q = (i + 2) % 3;
        e.ea[i] = _mm256_sub_epi32(y[p], y[q]), e.eb[i] = _mm256_sub_epi32(x[q], x[p]);
        e.owns[i] = _mm256_or_si256(_mm256_cmpgt_epi32(e.ea[i], zero),
                                    _mm256_and_si256(_mm256_cmpeq_epi32(e.ea[i], zero), _mm256_cmpgt_epi32(e.eb[i], zero)));
    }
    return e;
}

// The edges of each compact lane at its first candidate (xmin, ymin), the
// bias subtracted, and their steps per pixel: the values setup_triangle's
// pixel-index form e_a x + e_b y + e_c gives there, in int32 (exact, see
// compact_extent), as E(c) - bias with E(c) = ea (cx - px) + eb (cy - py),
// which is ea cx + eb cy + ec (E(p) = 0).
struct EdgeValues {
    __m256i at[3], step_x[3], step_y[3];
};

EdgeValues edge_values(const Edges& e, const __m256i x[3], const __m256i y[3], __m256i xmin, __m256i ymin) {
    const __m256i cx = _mm256_add_epi32(_mm256_slli_epi32(xmin, subpixel_bits), splat(subpixel_one / 2));
    const __m256i cy = _mm256_add_epi32(_mm256_slli_epi32(ymin, subpixel_bits), splat(subpixel_one / 2));
    EdgeValues v;
    for (int i = 0; i < 3; ++i) {
        const int p = (i + 1) % 3;
        const __m256i at = _mm256_add_epi32(_mm256_mullo_epi32(e.ea[i], _mm256_sub_epi32(cx, x[p])),
                                            _mm256_mullo_epi32(e.eb[i], _mm256_sub_epi32(cy, y[p])));
        v.at[i] = _mm256_sub_epi32(_mm256_sub_epi32(at, e.owns[i]), splat(1));  // E - (1 + owns)
        v.step_x[i] = _mm256_slli_epi32(e.ea[i], subpixel_bits), v.step_y[i] = _mm256_slli_epi32(e.eb[i], subpixel_bits);
    }
    return v;
}

// setup_triangle's small_coverage in each lane: bit k set when candidate k
// (row by row from (xmin, ymin), `w` per row) is inside all three edges,
// i.e. the sign bit of their values' bitwise or is clear; candidates
// 0..`candidates` - 1 of a lane count, the first `passes` are visited.
__m256i small_coverage(const EdgeValues& e, __m256i w, __m256i candidates, int passes) {
    __m256i value[3] = {e.at[0], e.at[1], e.at[2]}, row_start[3] = {e.at[0], e.at[1], e.at[2]};
    __m256i column = _mm256_setzero_si256(), bit = splat(1), coverage = _mm256_setzero_si256();
    for (int k = 0; k < passes; ++k) {
        const __m256i any = _mm256_or_si256(value[0], _mm256_or_si256(value[1], value[2]));
        coverage = _mm256_or_si256(coverage, _mm256_and_si256(_mm256_cmpgt_epi32(any, splat(-1)), bit));
        bit = _mm256_add_epi32(bit, bit);
        // The next candidate: one pixel right, or the next row's first.
        column = _mm256_add_epi32(column, splat(1));
        const __m256i wrap = _mm256_cmpeq_epi32(column, w);
        column = _mm256_andnot_si256(wrap, column);
        for (int i = 0; i < 3; ++i) {
            row_start[i] = _mm256_add_epi32(row_start[i], _mm256_and_si256(wrap, e.step_y[i]));
            value[i] = _mm256_blendv_epi8(_mm256_add_epi32(value[i], e.step_x[i]), row_start[i], wrap);
        }
    }
    const __m256i wanted = _mm256_sub_epi32(_mm256_sllv_epi32(splat(1), candidates), splat(1));
    return _mm256_and_si256(coverage, wanted);
}

// What the lanes made, per triangle k (bit k of the masks, lane k of the
// arrays): `scalar` not compact, so set up by set_up_triangle; `none`
// compact and covering no pixel centre (no area, culled, between centres,
// or small with no candidate inside). For the rest, every field of their
// TriangleSetup, or what it is made of: edge i's ea, eb (unscaled), bias
// and start corner p (e_c = E(128, 128) - bias = ea (128 - px) + eb (128 -
// py) - bias, which can reach 2^43, is made in int64 when stored).
struct LaneSetups {
    uint32_t scalar, none, back;
    alignas(32) int32_t coverage[setup_batch_size];
    alignas(32) int32_t xmin[setup_batch_size], xmax[setup_batch_size], ymin[setup_batch_size], ymax[setup_batch_size];
    alignas(32) int32_t x_ref[setup_batch_size], y_ref[setup_batch_size];
    alignas(32) int32_t ea[3][setup_batch_size], eb[3][setup_batch_size], bias[3][setup_batch_size];
    alignas(32) int32_t px[3][setup_batch_size], py[3][setup_batch_size];
    alignas(32) float plane[9][setup_batch_size];  // q0, qx, qy, u0, ux, uy, v0, vx, vy (TriangleSetup's order)
};

inline void store(int32_t* p, __m256i v) { _mm256_store_si256(reinterpret_cast<__m256i*>(p), v); }

// The largest candidate count of the small lanes: the passes they need.
inline int most_candidates(__m256i candidates, __m256i small) {
    alignas(32) int32_t counts[setup_batch_size];
    store(counts, _mm256_and_si256(candidates, small));
    int most = 0;
    for (const int32_t c : counts) most = std::max(most, c);
    return most;
}

// The planes' reference pixel of each lane (raster.cpp's set_bounds): the
// one holding the centroid, floor((sum + 0.5) / 768) in double (exact, see
// centroid_pixel; the corners' sum fits in int32 within the guard band),
// clamped to the bounds.
inline __m256i reference_pixel(__m256i sum, __m256i first, __m256i last) {
    const auto third = [](__m128i s) {
        const __m256d d = _mm256_mul_pd(_mm256_add_pd(_mm256_cvtepi32_pd(s), _mm256_set1_pd(0.5)), _mm256_set1_pd(1.0 / (3 * subpixel_one)));
        return _mm256_cvttpd_epi32(_mm256_floor_pd(d));
    };
    const __m256i centroid = _mm256_setr_m128i(third(_mm256_castsi256_si128(sum)), third(_mm256_extracti128_si256(sum, 1)));
    return _mm256_min_epi32(_mm256_max_epi32(centroid, first), last);
}

// Perspective-correct interpolation planes of four lanes (`half` 0 or 1 of
// the batch), as raster.cpp's barycentric_planes and set_planes make them
// for one triangle: lambda_i = E_i / (2 area) at the reference centre and
// per pixel step; each plane summed over the corners 0, 1, 2 by fused
// multiply-adds from +0, of the corner values q_i, q_i b1_i, q_i b2_i
// (products in double). `e_ref` is E_i at the reference centre (exact in
// int32 for a compact lane), b1, b2 the corners' barycentrics (0 or 1).
void planes_of_half(int half, const __m256i e_ref[3], const __m256i ea[3], const __m256i eb[3], __m256i area,
                    const __m256 q[3], const __m256 b1[3], const __m256 b2[3], LaneSetups& out) {
    const auto lanes = [half](__m256i v) { return _mm256_cvtepi32_pd(half ? _mm256_extracti128_si256(v, 1) : _mm256_castsi256_si128(v)); };
    const auto floats = [half](__m256 v) { return _mm256_cvtps_pd(half ? _mm256_extractf128_ps(v, 1) : _mm256_castps256_ps128(v)); };
    const __m256d inv_area = _mm256_div_pd(_mm256_set1_pd(1.0), lanes(_mm256_abs_epi32(area)));
    const __m256d one_subpixel = _mm256_set1_pd(subpixel_one);
    __m256d p[9];
    for (__m256d& v : p) v = _mm256_setzero_pd();
    for (int i = 0; i < 3; ++i) {
        const __m256d at = _mm256_mul_pd(lanes(e_ref[i]), inv_area);
        const __m256d dx = _mm256_mul_pd(_mm256_mul_pd(lanes(ea[i]), one_subpixel), inv_area);
        const __m256d dy = _mm256_mul_pd(_mm256_mul_pd(lanes(eb[i]), one_subpixel), inv_area);
        const __m256d qi = floats(q[i]);
        const __m256d f[3] = {_mm256_mul_pd(qi, _mm256_set1_pd(1.0)), _mm256_mul_pd(qi, floats(b1[i])), _mm256_mul_pd(qi, floats(b2[i]))};
        for (int k = 0; k < 3; ++k) {
            p[3 * k] = _mm256_fmadd_pd(f[k], at, p[3 * k]);
            p[3 * k + 1] = _mm256_fmadd_pd(f[k], dx, p[3 * k + 1]);
            p[3 * k + 2] = _mm256_fmadd_pd(f[k], dy, p[3 * k + 2]);
        }
    }
    for (int j = 0; j < 9; ++j) _mm_store_ps(out.plane[j] + 4 * half, _mm256_cvtpd_ps(p[j]));
}

// Edges, reference pixel and planes of the compact lanes, from their
// counter-clockwise corners (cx, cy, cq) and bounds.
void lane_edges_and_planes(const Edges& e, const __m256i cx[3], const __m256i cy[3], const __m256 cq[3], __m256i back,
                           __m256i area, __m256i first_x, __m256i first_y, __m256i last_x, __m256i last_y, LaneSetups& out) {
    const __m256i x_ref = reference_pixel(_mm256_add_epi32(cx[0], _mm256_add_epi32(cx[1], cx[2])), first_x, last_x);
    const __m256i y_ref = reference_pixel(_mm256_add_epi32(cy[0], _mm256_add_epi32(cy[1], cy[2])), first_y, last_y);
    store(out.x_ref, x_ref), store(out.y_ref, y_ref);
    const __m256i rx = _mm256_add_epi32(_mm256_slli_epi32(x_ref, subpixel_bits), splat(subpixel_one / 2));
    const __m256i ry = _mm256_add_epi32(_mm256_slli_epi32(y_ref, subpixel_bits), splat(subpixel_one / 2));
    __m256i e_ref[3];
    for (int i = 0; i < 3; ++i) {
        const int p = (i + 1) % 3;  // edge i starts at corner p
        e_ref[i] = _mm256_add_epi32(_mm256_mullo_epi32(e.ea[i], _mm256_sub_epi32(rx, cx[p])),
                                    _mm256_mullo_epi32(e.eb[i], _mm256_sub_epi32(ry, cy[p])));
        store(out.ea[i], e.ea[i]), store(out.eb[i], e.eb[i]), store(out.px[i], cx[p]), store(out.py[i], cy[p]);
        store(out.bias[i], _mm256_add_epi32(e.owns[i], splat(1)));
    }
    // The corners' barycentrics (window_corners: (0, 0), (1, 0), (0, 1)),
    // corners 1 and 2 swapped for a back face.
    const __m256 flip = _mm256_castsi256_ps(back), zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
    const __m256 b1[3] = {zero, _mm256_blendv_ps(one, zero, flip), _mm256_blendv_ps(zero, one, flip)};
    const __m256 b2[3] = {zero, _mm256_blendv_ps(zero, one, flip), _mm256_blendv_ps(one, zero, flip)};
    planes_of_half(0, e_ref, e.ea, e.eb, area, cq, b1, b2, out);
    planes_of_half(1, e_ref, e.ea, e.eb, area, cq, b1, b2, out);
}

// Every lane's bounds, area, culling, small coverage, edges and planes.
void decide(const SetupBatch& b, int width, int height, bool cull, LaneSetups& out) {
    __m256i x[3], y[3];
    for (int j = 0; j < 3; ++j) x[j] = load(b.x[j]), y[j] = load(b.y[j]);
    const __m256i xlo = _mm256_min_epi32(x[0], _mm256_min_epi32(x[1], x[2]));
    const __m256i xhi = _mm256_max_epi32(x[0], _mm256_max_epi32(x[1], x[2]));
    const __m256i ylo = _mm256_min_epi32(y[0], _mm256_min_epi32(y[1], y[2]));
    const __m256i yhi = _mm256_max_epi32(y[0], _mm256_max_epi32(y[1], y[2]));
    // Corners lie in the guard band (|v| < 2^29), so the extents do not wrap.
    const __m256i compact = _mm256_and_si256(_mm256_cmpgt_epi32(splat(compact_extent), _mm256_sub_epi32(xhi, xlo)),
                                             _mm256_cmpgt_epi32(splat(compact_extent), _mm256_sub_epi32(yhi, ylo)));
    // twice_signed_area (raster.hpp), exact for a compact lane.
    const __m256i area = _mm256_sub_epi32(_mm256_mullo_epi32(_mm256_sub_epi32(x[1], x[0]), _mm256_sub_epi32(y[2], y[0])),
                                          _mm256_mullo_epi32(_mm256_sub_epi32(x[2], x[0]), _mm256_sub_epi32(y[1], y[0])));
    const __m256i back = _mm256_cmpgt_epi32(_mm256_setzero_si256(), area);
    __m256i xmin, xmax, ymin, ymax;
    centre_range(xlo, xhi, width, xmin, xmax);
    centre_range(ylo, yhi, height, ymin, ymax);
    store(out.xmin, xmin), store(out.xmax, xmax), store(out.ymin, ymin), store(out.ymax, ymax);
    const __m256i empty = _mm256_or_si256(_mm256_cmpgt_epi32(xmin, xmax), _mm256_cmpgt_epi32(ymin, ymax));
    const __m256i rejected = _mm256_or_si256(_mm256_or_si256(_mm256_cmpeq_epi32(area, _mm256_setzero_si256()), empty),
                                             cull ? back : _mm256_setzero_si256());
    // Candidates of a compact lane with a centre: at most 65 x 65.
    const __m256i w = _mm256_add_epi32(_mm256_sub_epi32(xmax, xmin), splat(1));
    const __m256i candidates = _mm256_mullo_epi32(w, _mm256_add_epi32(_mm256_sub_epi32(ymax, ymin), splat(1)));
    const __m256i small = _mm256_andnot_si256(rejected, _mm256_and_si256(compact, _mm256_cmpgt_epi32(splat(max_small_candidates + 1), candidates)));
    const uint32_t in_batch = (1u << b.count) - 1;
    out.scalar = ~lane_bits(compact) & in_batch, out.back = lane_bits(back);
    uint32_t none = lane_bits(rejected);
    // Counter-clockwise corner order, as setup_triangle's: a back face
    // swaps corners 1 and 2.
    const __m256i cx[3] = {x[0], _mm256_blendv_epi8(x[1], x[2], back), _mm256_blendv_epi8(x[2], x[1], back)};
    const __m256i cy[3] = {y[0], _mm256_blendv_epi8(y[1], y[2], back), _mm256_blendv_epi8(y[2], y[1], back)};
    const Edges edges = edges_of(cx, cy);
    __m256i coverage = _mm256_setzero_si256();
    if (const int passes = most_candidates(candidates, small); passes > 0) {
        coverage = _mm256_and_si256(small, small_coverage(edge_values(edges, cx, cy, xmin, ymin), w, candidates, passes));
        none |= lane_bits(_mm256_and_si256(small, _mm256_cmpeq_epi32(coverage, _mm256_setzero_si256())));
    }
    store(out.coverage, coverage);
    out.none = none & ~out.scalar;
    if ((~out.none & ~out.scalar & in_batch) == 0) return;  // no setup to make
    const __m256 q1 = _mm256_load_ps(b.q[1]), q2 = _mm256_load_ps(b.q[2]), flip = _mm256_castsi256_ps(back);
    const __m256 cq[3] = {_mm256_load_ps(b.q[0]), _mm256_blendv_ps(q1, q2, flip), _mm256_blendv_ps(q2, q1, flip)};
    lane_edges_and_planes(edges, cx, cy, cq, back, area, xmin, ymin, xmax, ymax, out);
}

// Lane k of `l` as a TriangleSetup, the fields in setup_triangle's form:
// the edges in pixel-index form and int64 (set_edges), e_inv only for a
// triangle not narrow.
void store_setup(const LaneSetups& l, int k, TriangleSetup& s) {
    s.xmin = l.xmin[k], s.xmax = l.xmax[k], s.ymin = l.ymin[k], s.ymax = l.ymax[k];
    s.x_ref = l.x_ref[k], s.y_ref = l.y_ref[k];
    const bool wide = s.xmax - s.xmin >= narrow_width;
    for (int i = 0; i < 3; ++i) {
        const int64_t ea = l.ea[i][k], eb = l.eb[i][k], half = subpixel_one / 2;
        s.e_a[i] = ea * subpixel_one, s.e_b[i] = eb * subpixel_one;
        s.e_c[i] = ea * (half - l.px[i][k]) + eb * (half - l.py[i][k]) - l.bias[i][k];
        s.e_inv[i] = wide && ea != 0 ? 1.0 / (static_cast<double>(std::abs(ea)) * subpixel_one) : 0.0;
    }
    s.q0 = l.plane[0][k], s.qx = l.plane[1][k], s.qy = l.plane[2][k];
    s.u0 = l.plane[3][k], s.ux = l.plane[4][k], s.uy = l.plane[5][k];
    s.v0 = l.plane[6][k], s.vx = l.plane[7][k], s.vy = l.plane[8][k];
    s.small_coverage = static_cast<uint16_t>(l.coverage[k]);
    s.back_facing = (l.back >> k & 1) != 0;
}

}  // namespace

uint32_t set_up_batch(const SetupBatch& b, const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& v,
                      int width, int height, bool cull, TriangleSetup setups[setup_batch_size],
                      uint32_t tags[setup_batch_size]) {
    LaneSetups l;
    decide(b, width, height, cull, l);
    uint32_t covered = ~(l.none | l.scalar) & ((1u << b.count) - 1);
    for (uint32_t left = covered; left != 0; left &= left - 1) {
        const int k = std::countr_zero(left);
        store_setup(l, k, setups[k]);
        tags[k] = finish_set_up(b.index[k], setups[k]);
    }
    // Triangles beyond the lanes' exact range (rare on a mesh: corners'
    // bounds of 64 pixels or more), one by one.
    for (uint32_t left = l.scalar; left != 0; left &= left - 1) {
        const int k = std::countr_zero(left);
        RasterVertex c[3];
        window_corners(v, triangles[b.index[k]], c);
        covered |= uint32_t{set_up_triangle(c[0], c[1], c[2], width, height, cull, b.index[k], setups[k], tags[k])} << k;
    }
    return covered;
}

}  // namespace shadelab
