// bin.cpp — reject, cull, clip, set up and bin each triangle (bin.hpp).
#include "raster/bin.hpp"

#include <algorithm>
#include <atomic>
#include <bit>

#include "raster/clip.hpp"
#include "raster/setup_lanes.hpp"

namespace shadelab {

namespace {

// A back face loses a depth tie to a front face. On a closed mesh the two
// meet at every silhouette edge with the same q there; a back face that won
// the tie would show a point the eye cannot see (and its shadow ray would
// leave into the mesh and darken the pixel). Scaling its q plane by
// 1 - 2^-20 puts it a few float steps behind wherever the two are equal up
// to rounding; surfaces really apart by more than a millionth of their
// distance keep their order. The q·b planes scale with it, so the
// barycentrics b = (q·b)/q stay what they were.
constexpr float back_face_depth_scale = 1.0f - 0x1p-20f;
void lose_depth_ties(TriangleSetup& s) {
    for (float* plane : {&s.q0, &s.qx, &s.qy, &s.u0, &s.ux, &s.uy, &s.v0, &s.vx, &s.vy}) *plane *= back_face_depth_scale;
}

// Whether the corners' bounds reach into the viewport at all (a triangle
// between pixel centres does: it is in view, it just covers none). Both
// axes in the lanes of one compare, no branch per test: short-circuit
// branches on them mispredicted often on dense meshes.
inline bool reaches_viewport(const CornerBox& box, int W, int H) {
    const __m128i beyond = _mm_or_si128(_mm_cmpgt_epi32(_mm_setzero_si128(), box.hi),
                                        _mm_cmpgt_epi32(box.lo, _mm_setr_epi32(W * subpixel_one, H * subpixel_one, 0, 0)));
    return (_mm_movemask_ps(_mm_castsi128_ps(beyond)) & 3) == 0;
}

// Sets up one triangle (or clipped piece) of triangle `index` once, stores
// the setup and lists it in every strip its rows reach (none when it covers
// no pixel centre). The caller has checked that it reaches the viewport.
void store_setup(BinnedRange& r, const RasterVertex& a, const RasterVertex& b, const RasterVertex& c, int W, int H,
                 bool cull, uint32_t index) {
    TriangleSetup s;
    uint32_t tag;
    if (!set_up_triangle(a, b, c, W, H, cull, index, s, tag)) return;
    const uint32_t entry = static_cast<uint32_t>(r.setups.size());
    r.setups.push_back(s);
    r.tags.push_back(tag);
    for (int strip = s.ymin / strip_rows; strip <= s.ymax / strip_rows; ++strip) r.strips[strip].push_back(entry);
}

// A triangle inside every clip plane: listed as local when its rows lie in
// one strip (set up there), else set up here.
void bin_unclipped(BinnedRange& r, const ClipSpaceVertices& v, glm::uvec3 tri, int W, int H, bool cull,
                   uint32_t index) {
    // The corners' positions only: their barycentrics (window_corners) are
    // needed only by a triangle set up here, a local one gets them in the
    // rasterizer (callgrind: 12M instructions per 2 frames of the 500k sphere).
    const RasterVertex &c0 = v.window[tri.x], &c1 = v.window[tri.y], &c2 = v.window[tri.z];
    const int64_t area = twice_signed_area(c0, c1, c2);
    if (area == 0) {
        ++r.zero_area;
        return;
    }
    if (cull && area < 0) {
        ++r.culled;
        return;
    }
    const CornerBox box = corner_box(c0, c1, c2);
    if (!reaches_viewport(box, W, H)) {
        ++r.outside;
        return;
    }
    // Between pixel centres, in x or in y: it covers none, and is not
    // listed (its setup would find that again; in lanes both axes cost one test).
    __m128i first, last;
    pixel_centre_lanes(box, W, H, first, last);
    if (no_pixel_centre(first, last)) return;
    const int y0 = _mm_extract_epi32(first, 1), y1 = _mm_extract_epi32(last, 1);
    if (y0 / strip_rows == y1 / strip_rows) return r.strips[y0 / strip_rows].push_back(index | local_bit);
    RasterVertex corners[3];
    window_corners(v, tri, corners);
    store_setup(r, corners[0], corners[1], corners[2], W, H, cull, index);
}

// A triangle crossing some clip plane: clipped to a convex polygon, culled
// as a whole, then set up piece by piece as a fan.
void bin_clipped(BinnedRange& r, const ClipSpaceVertices& v, glm::uvec3 tri, uint32_t planes,
                 const ClipVolume& volume, int W, int H, bool cull, uint32_t index) {
    const ClipVertex in[3] = {{v.clip[tri.x], {0.0, 0.0}}, {v.clip[tri.y], {1.0, 0.0}}, {v.clip[tri.z], {0.0, 1.0}}};
    ClipVertex poly[max_clip_vertices];
    const int n = clip_triangle(in, volume, planes, poly);
    if (n < 3) {  // nothing left inside the view volume
        ++r.outside;
        return;
    }
    RasterVertex rv[max_clip_vertices];
    for (int k = 0; k < n; ++k) rv[k] = to_raster_vertex(poly[k].pos, poly[k].bary, W, H);
    // The clipped polygon faces the way the triangle does: cull it (and
    // count it) here, as a whole, like an unclipped one.
    int64_t area = 0;
    for (int k = 1; k + 1 < n; ++k) area += twice_signed_area(rv[0], rv[k], rv[k + 1]);
    if (cull && area < 0) {
        ++r.culled;
        return;
    }
    if (area == 0) {  // seen edge-on: no piece covers a pixel
        ++r.zero_area;
        return;
    }
    ++r.clipped;
    bool binned = false;
    for (int k = 1; k + 1 < n; ++k) {
        // Snapping can flip a sliver piece: give it the polygon's
        // orientation, so that culling and two-sided lighting treat every
        // piece of one triangle alike (its coverage is the same).
        const int64_t piece = twice_signed_area(rv[0], rv[k], rv[k + 1]);
        const bool flip = (piece < 0) != (area < 0) && piece != 0;
        const RasterVertex &b = flip ? rv[k + 1] : rv[k], &c = flip ? rv[k] : rv[k + 1];
        if (!reaches_viewport(corner_box(rv[0], b, c), W, H)) continue;
        binned = true;
        store_setup(r, rv[0], b, c, W, H, cull, index);
    }
    r.outside += !binned;
}

// What bin_unclipped decides, for 8 triangles at once in int32 lanes (bit
// k: triangle k), for those inside every clip plane whose corners' bounds
// are compact (setup_lanes.hpp; the area is exact in int32 there): the
// drops it counts, in its order (no area, culled, outside the viewport),
// and those it lists (`listed`), with their pixel rows.
struct BinLanes {
    uint32_t compact, zero_area, culled, outside, listed;
    alignas(32) int32_t ymin[setup_batch_size], ymax[setup_batch_size];
};

BinLanes bin_lanes(const int32_t xs[3][setup_batch_size], const int32_t ys[3][setup_batch_size], int W, int H, bool cull) {
    __m256i x[3], y[3];
    for (int j = 0; j < 3; ++j)
        x[j] = _mm256_load_si256(reinterpret_cast<const __m256i*>(xs[j])), y[j] = _mm256_load_si256(reinterpret_cast<const __m256i*>(ys[j]));
    const LaneBox box = lane_box(x, y);
    const __m256i area = lane_area(x, y), zero = _mm256_setzero_si256();
    // reaches_viewport, both axes: beyond when hi < 0 or lo > side * 256.
    const __m256i beyond = _mm256_or_si256(
        _mm256_or_si256(_mm256_cmpgt_epi32(zero, box.xhi), _mm256_cmpgt_epi32(box.xlo, _mm256_set1_epi32(W * subpixel_one))),
        _mm256_or_si256(_mm256_cmpgt_epi32(zero, box.yhi), _mm256_cmpgt_epi32(box.ylo, _mm256_set1_epi32(H * subpixel_one))));
    __m256i xmin, xmax, ymin, ymax;
    centre_range(box.xlo, box.xhi, W, xmin, xmax);
    centre_range(box.ylo, box.yhi, H, ymin, ymax);
    BinLanes b;
    const uint32_t compact = b.compact = lane_bits(box.compact);
    b.zero_area = lane_bits(_mm256_cmpeq_epi32(area, zero)) & compact;
    b.culled = (cull ? lane_bits(_mm256_cmpgt_epi32(zero, area)) : 0u) & compact & ~b.zero_area;
    b.outside = lane_bits(beyond) & compact & ~b.zero_area & ~b.culled;
    const uint32_t no_centre = lane_bits(_mm256_or_si256(_mm256_cmpgt_epi32(xmin, xmax), _mm256_cmpgt_epi32(ymin, ymax)));
    b.listed = compact & ~(b.zero_area | b.culled | b.outside | no_centre);
    _mm256_store_si256(reinterpret_cast<__m256i*>(b.ymin), ymin);
    _mm256_store_si256(reinterpret_cast<__m256i*>(b.ymax), ymax);
    return b;
}

void reset(BinnedRange& r, int strips) {
    r.setups.clear();
    r.tags.clear();
    r.strips.resize(strips);
    for (auto& s : r.strips) s.clear();
    r.culled = r.clipped = r.outside = r.zero_area = 0;
}

}  // namespace

void bin_triangle(BinnedRange& r, const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& v, uint32_t index,
                  const ClipVolume& volume, int W, int H, bool cull) {
    const glm::uvec3 tri = triangles[index];
    const uint32_t o0 = v.outcodes[tri.x], o1 = v.outcodes[tri.y], o2 = v.outcodes[tri.z];
    if (o0 & o1 & o2) ++r.outside;  // wholly outside one plane
    else if ((o0 | o1 | o2) == 0) bin_unclipped(r, v, tri, W, H, cull, index);
    else bin_clipped(r, v, tri, o0 | o1 | o2, volume, W, H, cull, index);
}

// The triangles [first, first + n) (n <= 8) of a chunk, in order, as
// bin_triangle would bin them one by one: those inside every clip plane
// and compact decided in the lanes of bin_lanes (no branch on culling,
// which mispredicted on the culled 2M sphere), the rest by bin_triangle.
void bin_batch(BinnedRange& r, const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& v, size_t first,
               int n, const ClipVolume& volume, int W, int H, bool cull) {
    alignas(32) int32_t x[3][setup_batch_size] = {}, y[3][setup_batch_size] = {};
    uint32_t inside = 0, beyond = 0;  // all corners inside / wholly outside one plane
    for (int k = 0; k < n; ++k) {
        const glm::uvec3 tri = triangles[first + k];
        const uint32_t o0 = v.outcodes[tri.x], o1 = v.outcodes[tri.y], o2 = v.outcodes[tri.z];
        beyond |= uint32_t{(o0 & o1 & o2) != 0} << k, inside |= uint32_t{(o0 | o1 | o2) == 0} << k;
        // A corner outside some plane has a stale window position: its lane is not read.
        const RasterVertex &c0 = v.window[tri.x], &c1 = v.window[tri.y], &c2 = v.window[tri.z];
        x[0][k] = c0.x, x[1][k] = c1.x, x[2][k] = c2.x, y[0][k] = c0.y, y[1][k] = c1.y, y[2][k] = c2.y;
    }
    const BinLanes b = bin_lanes(x, y, W, H, cull);
    const uint32_t lanes = inside & b.compact;
    r.outside += std::popcount(beyond) + std::popcount(b.outside & lanes);
    r.zero_area += std::popcount(b.zero_area & lanes), r.culled += std::popcount(b.culled & lanes);
    const uint32_t one_by_one = ((1u << n) - 1) & ~beyond & ~lanes;
    for (uint32_t left = one_by_one | (b.listed & lanes); left != 0; left &= left - 1) {
        const int k = std::countr_zero(left);
        const uint32_t index = static_cast<uint32_t>(first + k);
        if (one_by_one >> k & 1) {
            bin_triangle(r, triangles, v, index, volume, W, H, cull);
        } else if (b.ymin[k] / strip_rows == b.ymax[k] / strip_rows) {
            r.strips[b.ymin[k] / strip_rows].push_back(index | local_bit);
        } else {
            RasterVertex corners[3];
            window_corners(v, triangles[index], corners);
            store_setup(r, corners[0], corners[1], corners[2], W, H, cull, index);
        }
    }
}

bool set_up_triangle(const RasterVertex& a, const RasterVertex& b, const RasterVertex& c, int width, int height,
                     bool cull, uint32_t index, TriangleSetup& s, uint32_t& tag) {
    if (!setup_triangle(a, b, c, width, height, cull, s)) return false;
    tag = finish_set_up(index, s);
    return true;
}

uint32_t finish_set_up(uint32_t index, TriangleSetup& s) {
    if (s.back_facing) lose_depth_ties(s);
    return index | (s.back_facing ? back_bit : 0u);
}

void setup_and_bin(const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& v, int W, int H, bool cull,
                   WorkerPool& pool, int threads, Bins& out) {
    const size_t nt = triangles.size();
    const int chunks = static_cast<int>(std::max<size_t>(1, (nt + bin_chunk_triangles - 1) / bin_chunk_triangles));
    out.chunks = chunks;
    out.width = W, out.height = H, out.cull = cull;
    if (static_cast<int>(out.ranges.size()) < chunks) out.ranges.resize(chunks);
    const ClipVolume volume = make_clip_volume(W, H);
    std::atomic<int> next{0};
    run_workers(pool, std::min(threads, chunks), [&](int) {
        for (int chunk = next++; chunk < chunks; chunk = next++) {
            BinnedRange& r = out.ranges[chunk];
            reset(r, strip_count(H));
            const size_t b = bin_chunk_triangles * chunk, e = std::min(nt, b + bin_chunk_triangles);
            for (size_t i = b; i < e; i += setup_batch_size)
                bin_batch(r, triangles, v, i, static_cast<int>(std::min<size_t>(setup_batch_size, e - i)), volume, W, H, cull);
        }
    });
}

}  // namespace shadelab
