// bin.cpp — triangle setup before rasterization: reject, cull, clip, and
// bin each triangle into the strips of rows it may cover.
//
// Triangles wholly outside one clip plane are dropped; triangles inside
// every plane (the common case) go straight to the strips with their
// per-vertex window positions; the rest are clipped (clip.hpp) and their
// pieces stored beside the bins. Each worker bins a contiguous range of
// triangles, so reading the workers' lists in order is input order.
#include <algorithm>

#include "frame.hpp"

namespace shadelab {

namespace {
// Pixel rows whose centres lie within [lo, hi] (window fixed point).
inline void covered_rows(int32_t lo, int32_t hi, int H, int& r0, int& r1) {
    // centre of row r is r*256 + 128; r0 = ceil((lo-128)/256), r1 = floor((hi-128)/256)
    const int64_t half = subpixel_one / 2;
    r0 = static_cast<int>(-((-(static_cast<int64_t>(lo) - half)) >> subpixel_bits));
    r1 = static_cast<int>((static_cast<int64_t>(hi) - half) >> subpixel_bits);
    r0 = std::max(r0, 0);
    r1 = std::min(r1, H - 1);
}

inline void push_to_strips(std::vector<std::vector<uint32_t>>& strips, const RasterVertex& a, const RasterVertex& b,
                           const RasterVertex& c, int W, int H, uint32_t entry) {
    int x0, x1, y0, y1;
    covered_rows(std::min({a.x, b.x, c.x}), std::max({a.x, b.x, c.x}), W, x0, x1);
    if (x0 > x1) return;
    covered_rows(std::min({a.y, b.y, c.y}), std::max({a.y, b.y, c.y}), H, y0, y1);
    for (int s = y0 / strip_rows; s <= y1 / strip_rows && y0 <= y1; ++s) strips[s].push_back(entry);
}

}  // namespace

void clip_and_bin(FrameJob& job) {
    RenderContext& c = job.ctx;
    const Mesh& mesh = job.scene.mesh;
    const size_t nt = mesh.triangles.size();
    const int strips = (job.H + strip_rows - 1) / strip_rows;
    // Each bin worker takes a contiguous range of triangles; strips read the
    // workers' lists in worker order, which is input order.
    const int workers = nt < min_parallel_items ? 1 : job.threads;
    c.bin_workers = workers;
    c.bins.resize(workers);
    c.pieces.resize(workers);
    c.bin_culled.assign(workers, 0);
    c.bin_clipped.assign(workers, 0);
    c.bin_outside.assign(workers, 0);
    const ClipVolume volume = make_clip_volume(job.W, job.H);
    const bool cull = job.plan.cull;
    run_workers(c, workers, [&](int t) {
        auto& bins = c.bins[t];
        bins.resize(strips);
        for (auto& b : bins) b.clear();
        auto& pieces = c.pieces[t];
        pieces.clear();
        uint64_t culled = 0, clipped = 0, outside = 0;
        const size_t b = nt * t / workers, e = nt * (t + 1) / workers;
        for (size_t i = b; i < e; ++i) {
            const glm::uvec3 tri = mesh.triangles[i];
            const uint32_t o0 = c.outcodes[tri.x], o1 = c.outcodes[tri.y], o2 = c.outcodes[tri.z];
            if (o0 & o1 & o2) {  // wholly outside one plane
                ++outside;
                continue;
            }
            if ((o0 | o1 | o2) == 0) {
                const RasterVertex &va = c.window[tri.x], &vb = c.window[tri.y], &vc = c.window[tri.z];
                // Twice the signed area in window fixed point: exact in int64.
                const int64_t area = static_cast<int64_t>(vb.x - va.x) * (vc.y - va.y) -
                                     static_cast<int64_t>(vb.y - va.y) * (vc.x - va.x);
                if (area == 0) continue;
                if (cull && area < 0) {
                    ++culled;
                    continue;
                }
                push_to_strips(bins, va, vb, vc, job.W, job.H, static_cast<uint32_t>(i));
                continue;
            }
            ++clipped;
            const ClipVertex in[3] = {{c.clip[tri.x], {0.0, 0.0}}, {c.clip[tri.y], {1.0, 0.0}},
                                      {c.clip[tri.z], {0.0, 1.0}}};
            ClipVertex poly[max_clip_vertices];
            const int n = clip_triangle(in, volume, o0 | o1 | o2, poly);
            if (n < 3) continue;
            RasterVertex rv[max_clip_vertices];
            for (int k = 0; k < n; ++k) rv[k] = to_raster_vertex(poly[k].pos, poly[k].bary, job.W, job.H);
            for (int k = 1; k + 1 < n; ++k) {  // the clipped polygon is convex: a fan
                const uint32_t index = static_cast<uint32_t>(pieces.size());
                pieces.push_back({{rv[0], rv[k], rv[k + 1]}, static_cast<uint32_t>(i)});
                push_to_strips(bins, rv[0], rv[k], rv[k + 1], job.W, job.H, clipped_bit | index);
            }
        }
        c.bin_culled[t] = culled;
        c.bin_clipped[t] = clipped;
        c.bin_outside[t] = outside;
    });
}


}  // namespace shadelab
