// framing.hpp — the automatic camera: which way it looks (upright for the
// scene's up axis, or face-on for a planar model) and how far back it
// stands so that the model's bounding sphere fits the view.
#pragma once
#include <glm/glm.hpp>

#include "shadelab/mesh.hpp"
#include "shadelab/scene.hpp"

namespace shadelab {

// A planar model: its thinnest box extent is under this share of its
// largest (and the middle one is not: a needle has no face to show).
inline constexpr double planar_ratio = 0.01;

// Which way the automatic camera looks: `back` is the unit axis from the
// target to the eye, `up` the camera's up (never parallel to `back`).
struct ViewAxes {
    glm::dvec3 back{0.0, 0.0, 1.0};
    glm::dvec3 up{0.0, 1.0, 0.0};
};

// The axis (0, 1, 2) a planar box is thin along, or -1 when it is not planar.
int thin_axis(const Bounds& bounds);

// Upright for `up_axis`, unless the box is planar: then along its thin axis
// from the + side.
ViewAxes view_axes(const Bounds& bounds, UpAxis up_axis);

// Frames the sphere (centre, radius) seen along `view` (scene.cpp's rules:
// eye at 3r, fov 45, near 0.1r, far 100r; the benchmark distance for a
// sphere inside the unit sphere around the origin).
Camera frame_sphere(const glm::dvec3& centre, double radius, const ViewAxes& view);

}  // namespace shadelab
