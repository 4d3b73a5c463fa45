// bin.cpp — reject, cull, clip, set up and bin each triangle (bin.hpp).
#include "raster/bin.hpp"

#include <algorithm>
#include <atomic>

#include "raster/clip.hpp"
#include "raster/setup_lanes.hpp"

namespace shadelab {

namespace {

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
// c0, c1, c2 are its corners' records: their positions only, as their
// barycentrics (window_corners) are needed only by a triangle set up here,
// a local one gets them in the rasterizer (callgrind: 12M instructions per
// 2 frames of the 500k sphere).
void bin_unclipped(BinnedRange& r, const ClipSpaceVertices& v, glm::uvec3 tri, const WindowVertex& c0,
                   const WindowVertex& c1, const WindowVertex& c2, int W, int H, bool cull, uint32_t index) {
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
    const int s0 = y0 / strip_rows, s1 = y1 / strip_rows;
    if (s0 == s1) return r.strips[s0].push_back(index | local_bit);
    // A compact triangle across one strip boundary is local to both strips
    // (bin.hpp's local_bit): each sets it up in its lanes.
    if (s1 == s0 + 1 && is_compact(box)) {
        r.strips[s0].push_back(index | local_bit);
        return r.strips[s1].push_back(index | local_bit);
    }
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

// The corners (with their outcodes) of triangle i + fetch_ahead, fetched
// while triangle i is binned: the triangles are read in order, but the
// vertices they name are scattered over tens of megabytes on a dense mesh,
// and binning waited on those loads (perf: a fifth of the stage's samples
// on the 2M sphere sat after the corner loads). A hint only: nothing read
// changes.
constexpr size_t fetch_ahead = 8;
[[gnu::always_inline]] inline void fetch_corners(const WindowVertex* window, glm::uvec3 tri) {
    __builtin_prefetch(&window[tri.x]), __builtin_prefetch(&window[tri.y]), __builtin_prefetch(&window[tri.z]);
}

void reset(BinnedRange& r, int strips) {
    r.setups.clear();
    r.tags.clear();
    r.strips.resize(strips);
    for (auto& s : r.strips) s.clear();
    r.culled = r.clipped = r.outside = r.zero_area = 0;
}

}  // namespace

bool set_up_triangle(const RasterVertex& a, const RasterVertex& b, const RasterVertex& c, int width, int height,
                     bool cull, uint32_t index, TriangleSetup& s, uint32_t& tag) {
    if (!setup_triangle(a, b, c, width, height, cull, s)) return false;
    tag = finish_set_up(index, s);
    return true;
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
            // The arrays' addresses held here: the stores to r (counts,
            // lists) may alias the vectors, so g++ would load them again
            // for every triangle.
            const glm::uvec3* tris = triangles.data();
            const WindowVertex* window = v.window.data();
            for (size_t i = b; i < e; ++i) {
                if (i + fetch_ahead < e) fetch_corners(window, tris[i + fetch_ahead]);
                const glm::uvec3 tri = tris[i];
                const WindowVertex &c0 = window[tri.x], &c1 = window[tri.y], &c2 = window[tri.z];
                const uint32_t o0 = c0.outcode, o1 = c1.outcode, o2 = c2.outcode;
                if (o0 & o1 & o2) ++r.outside;  // wholly outside one plane
                else if ((o0 | o1 | o2) == 0) bin_unclipped(r, v, tri, c0, c1, c2, W, H, cull, static_cast<uint32_t>(i));
                else bin_clipped(r, v, tri, o0 | o1 | o2, volume, W, H, cull, static_cast<uint32_t>(i));
            }
        }
    });
}

}  // namespace shadelab
