// clip.hpp — clipping in homogeneous clip space, before the divide.
//
// A triangle is cut exactly (Sutherland–Hodgman) against the near and far
// planes and against a guard band: four planes far outside the viewport
// (guard_band_pixels beyond each image edge). Inside the guard band the
// rasterizer clips to the viewport by itself, for free, by limiting its
// bounding box; the guard band only exists to keep window coordinates
// inside the range where the fixed-point edge functions cannot overflow
// (see raster.hpp). So no triangle is ever wrapped through the eye or
// dropped whole because it crosses a plane.
#pragma once
#include <cstdint>

#include <glm/glm.hpp>

namespace shadelab {

// Window coordinates stay within [-guard_band_pixels, side + guard_band_pixels].
inline constexpr double guard_band_pixels = 1 << 20;
// A triangle clipped by 6 planes has at most 3 + 6 corners.
inline constexpr int max_clip_vertices = 9;

// A vertex in clip space with its barycentric coordinates (b1, b2) with
// respect to the original, unclipped triangle (b0 = 1 - b1 - b2). The
// original corners carry (0,0), (1,0), (0,1).
struct ClipVertex {
    glm::dvec4 pos;
    glm::dvec2 bary;
};

// Six planes as clip-space coefficient vectors p: a point c is inside
// when dot(p, c) >= 0. Order: near, far, left, right, bottom, top (the
// last four are the guard band).
struct ClipVolume {
    glm::dvec4 planes[6];
};

// Guard-band planes for a width x height viewport (sides < 1 are taken as 1).
ClipVolume make_clip_volume(int width, int height);

// Signed distance of a clip-space point to a plane (up to the plane's
// scale): the half-space test dot(p, c) >= 0.
inline double plane_distance(const glm::dvec4& plane, const glm::dvec4& c) {
    return plane.x * c.x + plane.y * c.y + plane.z * c.z + plane.w * c.w;
}

// Bit i set: outside plane i. 0 = inside all six (no clipping needed).
// A NaN coordinate counts as outside every plane. Inline: the transform
// stage calls it once per vertex.
inline uint32_t outcode(const glm::dvec4& clip_pos, const ClipVolume& volume) {
    uint32_t code = 0;
    for (int i = 0; i < 6; ++i)
        // `!(d >= 0)` so that a NaN coordinate counts as outside every plane.
        code |= static_cast<uint32_t>(!(plane_distance(volume.planes[i], clip_pos) >= 0.0)) << i;
    return code;
}

// Clips triangle `tri` against the planes in `planes_mask` (an OR of
// outcodes) and writes the resulting convex polygon to `out`. Returns the
// corner count: 0 when nothing is left, otherwise 3..max_clip_vertices.
// Intersections are computed so that an edge shared by two triangles is
// cut at the same point for both (the edge is always parameterised from
// its inside end), keeping clipped meshes watertight. Positions and bary
// are interpolated together, linearly in clip space (before the divide,
// which is what makes the bary perspective-correct). A triangle with a
// non-finite coordinate yields 0. Output corners lie inside every clipped
// plane up to rounding (|dot| ~ 1e-16 of the input corners' size).
int clip_triangle(const ClipVertex tri[3], const ClipVolume& volume, uint32_t planes_mask,
                  ClipVertex out[max_clip_vertices]);

// Drops the corners that change the outline least until at most `max_n`
// remain; returns the new count. clip_triangle's safety net: rounding can
// make a polygon lying along a plane look non-convex and gain more corners
// than the exact 3 + 6 bound, all of them within rounding of a straight
// chord. Exposed for tests.
int simplify_polygon(ClipVertex* poly, int n, int max_n);

}  // namespace shadelab
