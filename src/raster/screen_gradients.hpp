// screen_gradients.hpp — how the rasterizer's interpolation planes change
// from pixel to pixel, for the exact screen-space derivatives of anything
// interpolated perspective-correctly (the footprint a texture filter needs).
//
// q = 1/w and q·b1, q·b2 are affine in window coordinates (raster.hpp), so
// each has a constant gradient over a triangle. They are found here from
// the triangle's clip-space corners with 2-D homogeneous coordinates
// (Olano & Greer 1997, "Triangle Scan Conversion using 2D Homogeneous
// Coordinates"): with M the 3x3 matrix whose rows are the corners'
// (x, y, w), the row vector (x_ndc, y_ndc, 1)·M⁻¹ holds b_i/w for i = 0..2,
// for corners behind the eye too (no division by w). Its derivative along
// x_ndc is M⁻¹'s first row, along y_ndc its second; a window pixel is
// 2/width of x_ndc (2/height of y_ndc).
//
// Then, at a pixel with depth key q and barycentrics b = (q·b)/q, the
// quotient rule gives the exact derivative of b along x (and y alike):
//   ∂b/∂x = (∂(q·b)/∂x − b·∂q/∂x) / q.
#pragma once
#include <cmath>

#include <glm/glm.hpp>

namespace shadelab {

// Per window pixel: d/dx and d/dy of q, q·b1 and q·b2.
struct ScreenGradients {
    float qx = 0, qy = 0, ux = 0, uy = 0, vx = 0, vy = 0;
};

// The gradients of the triangle with clip-space corners c0, c1, c2 in a
// width x height viewport. A triangle whose plane passes through the eye
// (M singular: seen exactly edge-on) has none: all zero, so a footprint
// built from them is a point (the finest mip level), never NaN.
inline ScreenGradients screen_gradients(const glm::dvec4& c0, const glm::dvec4& c1, const glm::dvec4& c2, int width,
                                        int height) {
    // glm is column-major: m[col][row]; row i of M is corner i's (x, y, w).
    const glm::dmat3 m(c0.x, c1.x, c2.x, c0.y, c1.y, c2.y, c0.w, c1.w, c2.w);
    const double det = glm::determinant(m);
    ScreenGradients g;
    if (!(std::abs(det) > 1e-300) || !std::isfinite(det)) return g;
    const glm::dmat3 inv = glm::inverse(m);  // inv[j][r]: row r, column j
    const double sx = 2.0 / width, sy = 2.0 / height;
    const auto f = [](double v) { return std::isfinite(v) ? static_cast<float>(v) : 0.0f; };
    g.qx = f(sx * (inv[0][0] + inv[1][0] + inv[2][0]));
    g.qy = f(sy * (inv[0][1] + inv[1][1] + inv[2][1]));
    g.ux = f(sx * inv[1][0]), g.uy = f(sy * inv[1][1]);
    g.vx = f(sx * inv[2][0]), g.vy = f(sy * inv[2][1]);
    return g;
}

// ∂b1/∂x, ∂b1/∂y, ∂b2/∂x, ∂b2/∂y at a pixel of depth key q with
// barycentrics (b1, b2) (the quotient rule above).
struct BarycentricDerivatives {
    float b1x, b1y, b2x, b2y;
};
inline BarycentricDerivatives barycentric_derivatives(const ScreenGradients& g, float q, float b1, float b2) {
    const float inv_q = 1.0f / std::max(q, 1e-30f);
    return {(g.ux - b1 * g.qx) * inv_q, (g.uy - b1 * g.qy) * inv_q, (g.vx - b2 * g.qx) * inv_q,
            (g.vy - b2 * g.qy) * inv_q};
}

}  // namespace shadelab
