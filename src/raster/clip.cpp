// clip.cpp — Sutherland–Hodgman clipping (Sutherland & Hodgman 1974) in
// homogeneous clip space.
#include "raster/clip.hpp"
#include "base/basics.hpp"
#include "base/polygon_clip.hpp"

#include <algorithm>
#include <cmath>

namespace shadelab {

namespace {

// A convex polygon cut by one plane can gain at most one corner, but with
// rounding a polygon very close to a plane may look slightly non-convex
// and gain more (at most 1.5x per plane). Scratch buffers are sized for
// the worst case of 6 planes (3 * 1.5^6 < 35) so no input can overflow them.
constexpr int scratch_vertices = 40;

// One Sutherland–Hodgman pass (Sutherland & Hodgman 1974; base/polygon_clip.hpp):
// keeps the part of polygon `in` (n corners) where dot(plane, c) >= 0,
// writes it to `out` and returns its corner count. The shared clipper cuts
// each edge from its inside end, so the same edge met in the other
// direction (by the neighbouring triangle) is cut at bit-for-bit the same
// point; positions and bary are interpolated together, linearly in clip space.
int clip_against(const ClipVertex* in, int n, const glm::dvec4& plane, ClipVertex* out) {
    int m = 0;
    clip_polygon(
        in, n, [&](const ClipVertex& v) { return plane_distance(plane, v.pos); },
        [](const ClipVertex& ins, const ClipVertex& outs, double t) {
            return ClipVertex{ins.pos + t * (outs.pos - ins.pos), ins.bary + t * (outs.bary - ins.bary)};
        },
        [&](const ClipVertex& v) { out[m++] = v; });
    return m;
}

// How far corner i sticks out of the chord of its neighbours: the length
// the boundary loses when the corner is dropped (triangle inequality), 0
// for a corner on the segment between its neighbours.
double corner_excess(const ClipVertex* poly, int n, int i) {
    const glm::dvec4& p = poly[(i + n - 1) % n].pos;
    const glm::dvec4& c = poly[i].pos;
    const glm::dvec4& q = poly[(i + 1) % n].pos;
    return glm::length(c - p) + glm::length(q - c) - glm::length(q - p);
}

}  // namespace

ClipVolume make_clip_volume(int width, int height) {
    // Guard band: x_win = (x/w * 0.5 + 0.5) * width >= -G  <=>  x/w >= -(1 + 2G/width)
    // <=> x + kx*w >= 0 for w > 0 (and x_win <= width + G  <=>  kx*w - x >= 0);
    // the same for y. Near/far are OpenGL's -w <= z <= w.
    const double kx = 1.0 + 2.0 * guard_band_pixels / std::max(width, 1);
    const double ky = 1.0 + 2.0 * guard_band_pixels / std::max(height, 1);
    ClipVolume v;
    v.planes[0] = {0.0, 0.0, 1.0, 1.0};   // near:   z + w >= 0
    v.planes[1] = {0.0, 0.0, -1.0, 1.0};  // far:    w - z >= 0
    v.planes[2] = {1.0, 0.0, 0.0, kx};    // left:   x + kx*w >= 0
    v.planes[3] = {-1.0, 0.0, 0.0, kx};   // right:  kx*w - x >= 0
    v.planes[4] = {0.0, 1.0, 0.0, ky};    // bottom: y + ky*w >= 0
    v.planes[5] = {0.0, -1.0, 0.0, ky};   // top:    ky*w - y >= 0
    return v;
}

int simplify_polygon(ClipVertex* poly, int n, int max_n) {
    // Drop the corner that changes the outline least until the polygon fits.
    // Only reached when rounding made a sliver near a plane look non-convex;
    // then the extra corners lie (within rounding) on the chord of their
    // neighbours and dropping them moves the outline by rounding noise only.
    while (n > max_n && n > 3) {
        int best = 0;
        double best_excess = corner_excess(poly, n, 0);
        for (int i = 1; i < n; ++i) {
            const double e = corner_excess(poly, n, i);
            if (e < best_excess) best_excess = e, best = i;
        }
        std::copy(poly + best + 1, poly + n, poly + best);
        --n;
    }
    return n;
}

int clip_triangle(const ClipVertex tri[3], const ClipVolume& volume, uint32_t planes_mask,
                  ClipVertex out[max_clip_vertices]) {
    // Garbage in (a NaN or infinite coordinate) would only spread NaN.
    for (int i = 0; i < 3; ++i)
        if (!all_finite(tri[i].pos)) return 0;
    ClipVertex buf[2][scratch_vertices];
    ClipVertex* cur = buf[0];
    ClipVertex* nxt = buf[1];
    int n = 3;
    std::copy(tri, tri + 3, cur);
    // Near first: once it is done every corner has w >= 0 (with far, w >= |z|),
    // so the guard-band planes act on points in front of the eye.
    for (int p = 0; p < 6 && n > 0; ++p) {
        if (!(planes_mask & (1u << p))) continue;
        n = clip_against(cur, n, volume.planes[p], nxt);
        std::swap(cur, nxt);
    }
    if (n < 3) return 0;
    n = simplify_polygon(cur, n, max_clip_vertices);
    std::copy(cur, cur + n, out);
    return n;
}

}  // namespace shadelab
