// framing.cpp — the automatic camera of framing.hpp and auto_camera.
#include "scene/framing.hpp"

#include <algorithm>
#include <cmath>

#include "base/basics.hpp"

namespace shadelab {

namespace {

// The usual view for each up axis: horizontal, the up axis up on screen.
// y is OpenGL's (from +Z, the benchmark camera); z is the y view turned
// +90 degrees about X (a CAD front view, from -Y, +X still to the right);
// x is the y view turned -90 degrees about Z (from +Z, +X up).
ViewAxes upright_view(UpAxis up_axis) {
    switch (up_axis) {
        case UpAxis::x: return {{0.0, 0.0, 1.0}, {1.0, 0.0, 0.0}};
        case UpAxis::z: return {{0.0, -1.0, 0.0}, {0.0, 0.0, 1.0}};
        case UpAxis::y: break;
    }
    return {};
}

// The camera of the llvmpipe benchmark, turned to look along `view`: the
// unit sphere around the origin, seen from distance 3. With the upright
// y view it is exactly Camera's defaults.
Camera benchmark_camera(const ViewAxes& view) {
    Camera cam;
    cam.eye = 3.0 * view.back;
    cam.up = view.up;
    return cam;
}

}  // namespace

int thin_axis(const Bounds& bounds) {
    if (bounds.empty()) return -1;
    const glm::dvec3 e = bounds.max - bounds.min;
    if (!all_finite(e)) return -1;
    int lo = 0, hi = 0;
    for (int k = 1; k < 3; ++k) {
        if (e[k] < e[lo]) lo = k;
        if (e[k] > e[hi]) hi = k;
    }
    if (lo == hi || !(e[hi] > 0.0)) return -1;  // a cube-like box or a point
    const int mid = 3 - lo - hi;
    const double thin = planar_ratio * e[hi];
    return e[lo] < thin && e[mid] >= thin ? lo : -1;
}

ViewAxes view_axes(const Bounds& bounds, UpAxis up_axis) {
    const ViewAxes upright = upright_view(up_axis);
    const int k = thin_axis(bounds);
    if (k < 0) return upright;
    glm::dvec3 normal(0.0);
    normal[k] = 1.0;
    // Looking down the up axis itself, the camera tilts from the upright
    // view: what faced the viewer there is now at the bottom of the screen.
    return {normal, normal == upright.up ? -upright.back : upright.up};
}

// With the benchmark's proportions: a sphere of radius r seen from
// distance 3r subtends asin(1/3) = 19.5 degrees of half-angle, inside the
// 22.5 degree half of the vertical fov (a 15% margin; the horizontal fov
// is wider for every landscape aspect). The sphere spans distances
// [2r, 4r], well inside [0.1r, 100r]: the far/near ratio stays 1000 at
// every scale. A sphere inside the unit sphere around the origin gets the
// benchmark camera (turned along `view`), so a fitted model renders like
// the reference.
Camera frame_sphere(const glm::dvec3& centre, double radius, const ViewAxes& view) {
    if (!all_finite(centre) || !std::isfinite(radius)) return benchmark_camera(view);
    constexpr double tolerance = 1e-5;  // float rounding of fitted positions
    if (glm::length(centre) + radius <= 1.0 + tolerance) return benchmark_camera(view);
    // A zero-size scene (all vertices equal) still needs near > 0 and eye != target.
    radius = std::max(radius, 1e-6 * std::max(1.0, glm::length(centre)));
    Camera cam;
    cam.target = centre;
    cam.eye = centre + 3.0 * radius * view.back;
    cam.up = view.up;
    cam.fov_deg = 45.0;
    cam.near = 0.1 * radius;
    cam.far = 100.0 * radius;
    return cam;
}

Camera auto_camera(const Bounds& bounds, UpAxis up_axis) {
    const ViewAxes view = view_axes(bounds, up_axis);
    if (bounds.empty()) return benchmark_camera(view);
    // Bounding sphere of the box: its centre and half its diagonal.
    return frame_sphere(0.5 * (bounds.min + bounds.max), 0.5 * glm::length(bounds.max - bounds.min), view);
}

}  // namespace shadelab
