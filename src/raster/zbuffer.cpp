// zbuffer.cpp — rasterize one strip of rows into the visibility buffer (zbuffer.hpp).
#include "raster/zbuffer.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <immintrin.h>

#include "raster/screen_gradients.hpp"
#include "raster/setup_lanes.hpp"
#include "scene/texture_filter.hpp"

namespace shadelab {

namespace {

void size_slots(VisibilityBuffer& vis, int w, int h, int slots) {
    vis.width = w, vis.height = h;
    const size_t pixels = static_cast<size_t>(w) * strip_rows * static_cast<size_t>(slots);
    vis.q.resize(pixels), vis.qb1.resize(pixels), vis.qb2.resize(pixels), vis.tag.resize(pixels);
    vis.slot_of.resize(strip_count(h));
}

}  // namespace

void VisibilityBuffer::resize(int w, int h) {
    size_slots(*this, w, h, strip_count(h));
    for (size_t s = 0; s < slot_of.size(); ++s) slot_of[s] = static_cast<int>(s);
    per_worker = false;
}

void VisibilityBuffer::resize_per_worker(int w, int h, int workers) {
    size_slots(*this, w, h, workers);
    per_worker = true;
}

namespace {

// Calls fragment(i, q, q·b1, q·b2) for every covered pixel i (= the row's
// offset in `vis` + x)
// of rows [y0, y1) whose depth key q passes the depth test against vq:
// "less" on window z is "greater" on q = 1/w, the same order.
template <class Fragment>
inline void passing_fragments(const TriangleSetup& s, int y0, int y1, const VisibilityBuffer& vis, const float* vq,
                              Fragment&& fragment) {
    raster_spans(s, y0, y1, [&](int y, int x0, int x1) {
        const PlaneRow row_planes = planes_at_row(s, y);
        const size_t row = vis.row_offset(y);
        for (int x = x0; x < x1; ++x) {
            const float dx = static_cast<float>(x - s.x_ref);
            const float q = row_planes.q + s.qx * dx;
            if (q > vq[row + x]) fragment(row + x, q, row_planes.qb1 + s.ux * dx, row_planes.qb2 + s.vx * dx);
        }
    });
}

// One row's covered pixels [x0, x1) of a triangle through the depth test.
// g++ vectorises the loop with masked stores (AVX2).
template <bool Barycentrics>
inline void depth_test_row(const TriangleSetup& s, PlaneRow row, int x0, int x1, uint32_t tag, float* __restrict vq,
                           float* __restrict vu, float* __restrict vv, uint32_t* __restrict vid) {
    for (int x = x0; x < x1; ++x) {
        const float dx = static_cast<float>(x - s.x_ref);
        const float q = row.q + s.qx * dx;
        if (q > vq[x]) {
            vq[x] = q;
            if constexpr (Barycentrics) vu[x] = row.qb1 + s.ux * dx, vv[x] = row.qb2 + s.vx * dx;
            vid[x] = tag;
        }
    }
}

// A triangle's terms of one row's depth test, each broadcast to 8 lanes
// once per row: the buffer rows stored through may alias the setup, so
// g++ would load them again on every 8-pixel step.
struct RowLanes {
    __m256 qx, q_row, ux, u_row, vx, v_row, id;
    int x_ref;
};
inline RowLanes row_lanes(const TriangleSetup& s, PlaneRow row, uint32_t tag) {
    return {_mm256_set1_ps(s.qx), _mm256_set1_ps(row.q),     _mm256_set1_ps(s.ux),
            _mm256_set1_ps(row.qb1), _mm256_set1_ps(s.vx), _mm256_set1_ps(row.qb2),
            _mm256_castsi256_ps(_mm256_set1_epi32(static_cast<int32_t>(tag))), s.x_ref};
}

// The offsets dx = x0 + k - x_ref (k < 8) of 8 pixels, as integers.
inline __m256i lane_offsets(int x0, int x_ref) {
    return _mm256_add_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_set1_epi32(x0 - x_ref));
}

// The 8 pixels x0 + k of a row, inside the row (x0 + 8 <= width), whose
// lane k of `wanted` is set (-1) through the depth test: the same
// operations per pixel as depth_test_row (q = fma(qx, dx, q_row), g++'s
// contraction there), so the same bits. They are read, blended and
// written back whole: a lane not drawn gets its own value back, and the
// row is this worker's alone. A `wanted` of all lanes costs nothing (g++
// folds the and). The one step of depth_test_span and depth_test_lanes.
template <bool Barycentrics>
inline void depth_test_step(const RowLanes& l, int x0, __m256 dx, __m256i wanted, float* vq, float* vu, float* vv,
                            float* vid_f) {
    const __m256 q = _mm256_fmadd_ps(l.qx, dx, l.q_row), old = _mm256_loadu_ps(vq + x0);
    const __m256 pass = _mm256_castsi256_ps(_mm256_and_si256(wanted, _mm256_castps_si256(_mm256_cmp_ps(q, old, _CMP_GT_OQ))));
    _mm256_storeu_ps(vq + x0, _mm256_blendv_ps(old, q, pass));
    if constexpr (Barycentrics) {
        _mm256_storeu_ps(vu + x0, _mm256_blendv_ps(_mm256_loadu_ps(vu + x0), _mm256_fmadd_ps(l.ux, dx, l.u_row), pass));
        _mm256_storeu_ps(vv + x0, _mm256_blendv_ps(_mm256_loadu_ps(vv + x0), _mm256_fmadd_ps(l.vx, dx, l.v_row), pass));
    }
    _mm256_storeu_ps(vid_f + x0, _mm256_blendv_ps(_mm256_loadu_ps(vid_f + x0), l.id, pass));
}

// The pixels x0 + k (k < 8) of one row whose lane k of `wanted` is set
// through the depth test, in one pass of AVX2 lanes, with no loop and no
// branch per pixel (the span loop's scalar tail mispredicted on short
// rows): depth_test_step where the 8 pixels lie in the row. Masked stores
// (vmaskmovps) instead, everywhere, made the floor rows 17-24 % slower on
// this machine's AMD cores, where they are microcoded; they are kept for
// the row's right end only, where they touch no pixel whose lane is clear.
template <bool Barycentrics>
inline void depth_test_lanes(const RowLanes& l, int x0, int width, __m256i wanted, float* vq, float* vu, float* vv,
                             uint32_t* vid) {
    const __m256 dx = _mm256_cvtepi32_ps(lane_offsets(x0, l.x_ref));
    float* const vid_f = reinterpret_cast<float*>(vid);
    if (x0 + 8 <= width) return depth_test_step<Barycentrics>(l, x0, dx, wanted, vq, vu, vv, vid_f);
    const __m256 q = _mm256_fmadd_ps(l.qx, dx, l.q_row);
    const __m256 old = _mm256_maskload_ps(vq + x0, wanted);
    const __m256i pass = _mm256_and_si256(wanted, _mm256_castps_si256(_mm256_cmp_ps(q, old, _CMP_GT_OQ)));
    _mm256_maskstore_ps(vq + x0, pass, q);
    if constexpr (Barycentrics) {
        _mm256_maskstore_ps(vu + x0, pass, _mm256_fmadd_ps(l.ux, dx, l.u_row));
        _mm256_maskstore_ps(vv + x0, pass, _mm256_fmadd_ps(l.vx, dx, l.v_row));
    }
    _mm256_maskstore_ps(vid_f + x0, pass, l.id);
}

// A big triangle's span [x0, x1) of one row through the depth test, 8
// pixels per step (depth_test_step, all lanes wanted). This replaced
// depth_test_row here, whose loop g++ vectorised with masked stores
// (vmaskmovps), microcoded on this machine's AMD cores: they were ~70 % of
// the full-image triangle's raster time. The span's last pixels (fewer
// than 8) take one more step, moved left so that it ends inside the row
// where the row's right end is near; its lanes outside the span are
// cleared, and pixels it covers twice pass the second time only if they
// did not pass the first (q > q is false). Only a row narrower than 8
// pixels needs depth_test_lanes' masked stores.
template <bool Barycentrics>
inline void depth_test_span(const TriangleSetup& s, PlaneRow row, int x0, int x1, int width, uint32_t tag,
                            float* vq, float* vu, float* vv, uint32_t* vid) {
    const RowLanes l = row_lanes(s, row, tag);
    float* const vid_f = reinterpret_cast<float*>(vid);
    const __m256i all = _mm256_set1_epi32(-1);
    __m256i d = lane_offsets(x0, l.x_ref);
    int x = x0;
    for (; x + 8 <= x1; x += 8, d = _mm256_add_epi32(d, _mm256_set1_epi32(8)))
        depth_test_step<Barycentrics>(l, x, _mm256_cvtepi32_ps(d), all, vq, vu, vv, vid_f);
    if (x == x1) return;
    const int at = width >= 8 ? std::min(x, width - 8) : x;
    const __m256i k = _mm256_add_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_set1_epi32(at));
    const __m256i wanted = _mm256_andnot_si256(_mm256_cmpgt_epi32(_mm256_set1_epi32(x), k),
                                               _mm256_cmpgt_epi32(_mm256_set1_epi32(x1), k));
    depth_test_lanes<Barycentrics>(l, at, width, wanted, vq, vu, vv, vid);
}

// Row y's buffer rows, with depth_test_lanes on them.
struct BufferRow {
    float *q, *qb1, *qb2;
    uint32_t* tag;
};
inline BufferRow buffer_row(VisibilityBuffer& vis, int y) {
    const size_t row = vis.row_offset(y);
    return {vis.q.data() + row, vis.qb1.data() + row, vis.qb2.data() + row, vis.tag.data() + row};
}

// A small triangle's rows [y0, y1) from its coverage bits: each row's
// covered candidates are contiguous, so its span runs from the row's
// lowest set bit to its highest (no edge function is evaluated again).
// (Through depth_test_lanes instead, one pass per row, callgrind counted
// 1.2M fewer mispredicted branches on the 500k sphere, but the row ran
// slower: see the README's "What did not pay off".)
template <bool Barycentrics>
void draw_small_triangle(const TriangleSetup& s, uint32_t tag, int y0, int y1, VisibilityBuffer& vis) {
    const int w = s.xmax - s.xmin + 1;
    const uint32_t row_bits = (1u << w) - 1;  // w <= max_small_candidates
    for (int y = std::max(y0, s.ymin); y <= std::min(y1 - 1, s.ymax); ++y) {
        const uint32_t bits = (s.small_coverage >> ((y - s.ymin) * w)) & row_bits;
        if (bits == 0) continue;
        const BufferRow b = buffer_row(vis, y);
        const int x0 = s.xmin + std::countr_zero(bits), x1 = s.xmin + 32 - std::countl_zero(bits);
        depth_test_row<Barycentrics>(s, planes_at_row(s, y), x0, x1, tag, b.q, b.qb1, b.qb2, b.tag);
    }
}

// The rows [ya, yb] of a triangle at most 8 * Groups pixels wide, from the
// edge values `e` of its first row's pixels xmin + k (k < 8) in int32 lanes
// (exact, see draw_lane_triangle): a pixel is covered iff no edge value is
// negative (the sign of their bitwise or), the test row_span makes in int64.
// Group g holds the pixels 8g + k, its values e + 8g e_a; every row steps
// the values by e_b.
template <bool Barycentrics, int Groups>
void draw_lane_rows(const TriangleSetup& s, uint32_t tag, int ya, int yb, const __m256i e_first[3], VisibilityBuffer& vis) {
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    __m256i e[Groups][3], in_bounds[Groups];
    for (int g = 0; g < Groups; ++g) {
        for (int i = 0; i < 3; ++i)
            e[g][i] = _mm256_add_epi32(e_first[i], _mm256_set1_epi32(static_cast<int32_t>(8 * g * s.e_a[i])));
        in_bounds[g] = _mm256_cmpgt_epi32(_mm256_set1_epi32(s.xmax - s.xmin + 1 - 8 * g), lane);
    }
    for (int y = ya; y <= yb; ++y) {
        const BufferRow b = buffer_row(vis, y);
        const RowLanes l = row_lanes(s, planes_at_row(s, y), tag);
        for (int g = 0; g < Groups; ++g) {
            const __m256i any = _mm256_or_si256(e[g][0], _mm256_or_si256(e[g][1], e[g][2]));
            const __m256i inside = _mm256_and_si256(in_bounds[g], _mm256_cmpgt_epi32(any, _mm256_set1_epi32(-1)));
            depth_test_lanes<Barycentrics>(l, s.xmin + 8 * g, vis.width, inside, b.q, b.qb1, b.qb2, b.tag);
            for (int i = 0; i < 3; ++i) e[g][i] = _mm256_add_epi32(e[g][i], _mm256_set1_epi32(static_cast<int32_t>(s.e_b[i])));
        }
    }
}

// A triangle's rows [y0, y1) when its bounds are at most lane_width pixels
// wide: each row's pixels tested against the edges in int32 lanes
// (draw_lane_rows), with no span search and no loop per pixel. Exact when
// every value in the rows drawn fits in 32 bits: |E(xmin, y_first)| +
// (w-1)|e_a| + (rows-1)|e_b| < 2^31 (as a small triangle's, raster.cpp);
// false, drawing nothing, when some edge does not (a huge triangle only a
// sliver of which is in view), and then row_span draws it. A convex
// triangle's covered pixels in a row are contiguous, so they are the span
// row_span finds. Test Raster.LaneRowsDrawWhatTheSpansDraw.
constexpr int lane_width = 32;
template <bool Barycentrics>
bool draw_lane_triangle(const TriangleSetup& s, uint32_t tag, int y0, int y1, VisibilityBuffer& vis) {
    const int ya = std::max(y0, s.ymin), yb = std::min(y1 - 1, s.ymax);
    const int64_t w = s.xmax - s.xmin, h = std::max(0, yb - ya);
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    __m256i e[3];
    for (int i = 0; i < 3; ++i) {
        const int64_t origin = s.e_a[i] * s.xmin + s.e_b[i] * ya + s.e_c[i];
        if (std::abs(origin) + w * std::abs(s.e_a[i]) + h * std::abs(s.e_b[i]) >= (int64_t{1} << 31)) return false;
        // Lanes past w may wrap (defined for the intrinsics); they are masked off.
        e[i] = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int32_t>(origin)),
                                _mm256_mullo_epi32(lane, _mm256_set1_epi32(static_cast<int32_t>(s.e_a[i]))));
    }
    switch (w / 8) {
        case 0: draw_lane_rows<Barycentrics, 1>(s, tag, ya, yb, e, vis); break;
        case 1: draw_lane_rows<Barycentrics, 2>(s, tag, ya, yb, e, vis); break;
        case 2: draw_lane_rows<Barycentrics, 3>(s, tag, ya, yb, e, vis); break;
        default: draw_lane_rows<Barycentrics, 4>(s, tag, ya, yb, e, vis); break;
    }
    return true;
}

// One triangle's covered pixels of rows [y0, y1) through the depth test.
template <bool Barycentrics>
void draw_triangle(const TriangleSetup& s, uint32_t tag, int y0, int y1, VisibilityBuffer& vis) {
    if (s.small_coverage != 0) return draw_small_triangle<Barycentrics>(s, tag, y0, y1, vis);
    if (s.xmax - s.xmin < lane_width && draw_lane_triangle<Barycentrics>(s, tag, y0, y1, vis)) return;
    raster_spans(s, y0, y1, [&](int y, int x0, int x1) {
        const BufferRow b = buffer_row(vis, y);
        depth_test_span<Barycentrics>(s, planes_at_row(s, y), x0, x1, vis.width, tag, b.q, b.qb1, b.qb2, b.tag);
    });
}

// The alpha of a map_d texel: the image's alpha channel when it has one,
// else its (grey or red) value.
inline float cutout_alpha(const Texture& tex, glm::vec4 texel) {
    return tex.channels == 2 || tex.channels == 4 ? texel.a : texel.r;
}

// draw_triangle for a triangle with a cut-out: the same depth test, and a
// fragment that passes it is kept only where the map_d alpha reaches
// alpha_cutoff (its footprint from the exact screen derivatives).
void draw_cutout_triangle(const TriangleSetup& s, uint32_t tag, int y0, int y1, const AlphaCutouts& cut,
                          const ClipSpaceVertices& vertices, VisibilityBuffer& vis) {
    const Mesh& mesh = *cut.mesh;
    const uint32_t t = tag & ~back_bit;
    const glm::uvec3 tri = mesh.triangles[t], corners = corner_triangles(vertices, mesh.triangles)[t];
    const TextureMap& map = mesh.materials[mesh.material_of[t]].map_d;
    const Texture& tex = *mesh.textures[map.texture];
    const ScreenGradients g = screen_gradients(vertices.clip[corners.x], vertices.clip[corners.y],
                                               vertices.clip[corners.z], vis.width, vis.height);
    glm::vec2 uv0(0.0f), e1(0.0f), e2(0.0f);
    if (!mesh.texcoords.empty())
        uv0 = mesh.texcoords[tri.x], e1 = mesh.texcoords[tri.y] - uv0, e2 = mesh.texcoords[tri.z] - uv0;
    passing_fragments(s, y0, y1, vis, vis.q.data(), [&](size_t i, float q, float qb1, float qb2) {
        const float b1 = qb1 * inverse_depth_key(q), b2 = qb2 * inverse_depth_key(q);
        const BarycentricDerivatives d = barycentric_derivatives(g, q, b1, b2);
        const UvFootprint f{uv0 + b1 * e1 + b2 * e2, d.b1x * e1 + d.b2x * e2, d.b1y * e1 + d.b2y * e2};
        if (!(cutout_alpha(tex, sample_texture(tex, map, f, cut.filter, cut.anisotropy)) >= alpha_cutoff)) return;
        vis.q[i] = q, vis.qb1[i] = qb1, vis.qb2[i] = qb2, vis.tag[i] = tag;
    });
}

// A strip's local triangles are read from the index and vertex arrays in
// the order the strip lists them, tens of megabytes apart on a dense mesh:
// add_to_batch waited on those loads (perf: about half of rasterize's own
// samples on the 2M sphere). So entry i + 2 * fetch_ahead of the list has
// its triangle's indices fetched, and entry i + fetch_ahead, whose indices
// are by then in cache, its three corners. An entry that is a bin-stage
// setup has its setup (160 bytes, 3 or 4 lines) and tag fetched at i +
// fetch_ahead: a strip lists only the range's setups that reach it, so
// they are read with gaps the hardware prefetcher does not follow, and
// perf put a fifth of rasterize's samples on the 500k sphere just after
// the tag's load. A hint only: nothing read changes.
// Always inlined: g++ 12 finds a function of loads and prefetches pure and
// drops the call, prefetches and all (none reached the object otherwise).
constexpr size_t fetch_ahead = 8;
[[gnu::always_inline]] inline void fetch_setup(const BinnedRange& r, uint32_t entry) {
    const char* s = reinterpret_cast<const char*>(&r.setups[entry]);
    __builtin_prefetch(s), __builtin_prefetch(s + 64), __builtin_prefetch(s + 128);
    __builtin_prefetch(s + sizeof(TriangleSetup) - 1), __builtin_prefetch(&r.tags[entry]);
}
[[gnu::always_inline]] inline void fetch_ahead_of(const BinnedRange& r, const std::vector<uint32_t>& list, size_t i,
                                                  const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& v) {
    if (i + 2 * fetch_ahead < list.size() && (list[i + 2 * fetch_ahead] & local_bit))
        __builtin_prefetch(&triangles[list[i + 2 * fetch_ahead] & ~local_bit]);
    if (i + fetch_ahead >= list.size()) return;
    const uint32_t ahead = list[i + fetch_ahead];
    if (!(ahead & local_bit)) return fetch_setup(r, ahead);
    const glm::uvec3 tri = triangles[ahead & ~local_bit];
    __builtin_prefetch(&v.window[tri.x]), __builtin_prefetch(&v.window[tri.y]), __builtin_prefetch(&v.window[tri.z]);
}

template <bool Barycentrics>
void rasterize(const Bins& bins, const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& vertices,
               int strip, const AlphaCutouts& cut, VisibilityBuffer& vis) {
    const int W = vis.width;
    const int y0 = strip * strip_rows, y1 = std::min(vis.height, y0 + strip_rows);
    const size_t first = vis.row_offset(y0), count = static_cast<size_t>(y1 - y0) * W;
    std::fill_n(vis.q.data() + first, count, 0.0f);  // q = 1/w > 0 for every fragment
    std::fill_n(vis.tag.data() + first, count, no_triangle);
    // A cut-out triangle takes draw_cutout_triangle: one branch per triangle.
    const auto draw = [&](const TriangleSetup& s, uint32_t tag) {
        if (cut.mesh && cut.by_material[cut.mesh->material_of[tag & ~back_bit]])
            draw_cutout_triangle(s, tag, y0, y1, cut, vertices, vis);
        else
            draw_triangle<Barycentrics>(s, tag, y0, y1, vis);
    };
    // A triangle within this strip has its one setup made here, eight at a
    // time (setup_lanes.hpp). The entries in between (setups from the bin
    // stage) wait with them, and all are drawn in input order: a batch cut
    // at every such entry held 2.8 triangles on the bunny, not 8.
    SetupBatch batch{};
    struct Waiting {
        const BinnedRange* range;
        uint32_t entry;  // with local_bit: the batch's next triangle
    };
    constexpr int max_waiting = 4 * setup_batch_size;
    Waiting waiting[max_waiting];
    int n_waiting = 0;
    const auto flush = [&] {
        TriangleSetup setups[setup_batch_size];
        uint32_t tags[setup_batch_size];
        const uint32_t covered = set_up_batch(batch, triangles, vertices, bins.width, bins.height, bins.cull, setups, tags);
        for (int i = 0, k = 0; i < n_waiting; ++i) {
            const Waiting& w = waiting[i];
            if (!(w.entry & local_bit)) draw(w.range->setups[w.entry], w.range->tags[w.entry]);
            else if (covered >> k++ & 1) draw(setups[k - 1], tags[k - 1]);
        }
        batch.count = 0, n_waiting = 0;
    };
    for (int chunk = 0; chunk < bins.chunks; ++chunk) {
        const BinnedRange& r = bins.ranges[chunk];
        const std::vector<uint32_t>& list = r.strips[strip];
        for (size_t i = 0; i < list.size(); ++i) {
            fetch_ahead_of(r, list, i, triangles, vertices);
            const uint32_t entry = list[i];
            if (entry & local_bit) add_to_batch(batch, vertices, triangles, entry & ~local_bit);
            waiting[n_waiting++] = {&r, entry};
            if (batch.count == setup_batch_size || n_waiting == max_waiting) flush();
        }
    }
    if (n_waiting != 0) flush();
}

}  // namespace

void rasterize_strip(const Bins& bins, const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& vertices,
                     int strip, bool barycentrics, const AlphaCutouts& cutouts, VisibilityBuffer& vis) {
    if (barycentrics) rasterize<true>(bins, triangles, vertices, strip, cutouts, vis);
    else rasterize<false>(bins, triangles, vertices, strip, cutouts, vis);
}

AlphaCutouts alpha_cutouts(const Mesh& mesh, TextureFilter filter, int anisotropy) {
    AlphaCutouts cut;
    cut.filter = filter, cut.anisotropy = anisotropy;
    cut.by_material.resize(mesh.materials.size());
    bool any = false;
    for (size_t m = 0; m < mesh.materials.size(); ++m) any |= (cut.by_material[m] = mesh.materials[m].map_d.present());
    if (any) cut.mesh = &mesh;
    return cut;
}

// A load first (and skipping repeats of the previous tag) so that a
// triangle seen by both cores is not written over and over (its cache line
// would bounce between them).
void mark_seen(const VisibilityBuffer& vis, int y0, int y1, std::vector<uint8_t>& seen_flags) {
    const uint32_t* vid = vis.tag.data() + vis.row_offset(y0);
    const size_t n = static_cast<size_t>(y1 - y0) * vis.width;
    uint8_t* seen = seen_flags.data();
    uint32_t last = no_triangle;
    for (size_t i = 0; i < n; ++i) {
        const uint32_t tag = vid[i];
        if (tag == last || tag == no_triangle) continue;
        last = tag;
        std::atomic_ref<uint8_t> mark(seen[tag & ~back_bit]);
        if (!mark.load(std::memory_order_relaxed)) mark.store(1, std::memory_order_relaxed);
    }
}

}  // namespace shadelab
