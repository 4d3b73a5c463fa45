// obj_load.hpp — Wavefront OBJ + MTL in (through tinyobjloader, double build).
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/mesh.hpp"

namespace shadelab {

// Where a model goes in the world. `fit` first moves the centre of the
// model's axis-aligned bounding box to the origin and scales uniformly so
// that the farthest vertex lies on the unit sphere; then `transform`
// (model -> world) applies. Both happen in double before the positions
// are rounded to float, so a model far from the origin keeps its precision.
struct ModelPlacement {
    bool fit = false;
    glm::dmat4 transform{1.0};
};

// The point of the world that the float positions of a scene are relative
// to. CAD and GIS exports sit far from the origin (1e6 away, say): float
// positions there keep only a few bits for the model's own detail. The
// first model loaded with a WorldOrigin that is not yet chosen chooses it:
// the centre of its placed bounding box (in double) when that centre is
// more than 1024 times the box's size away from the origin, else the
// origin itself. Every model then subtracts it in double before rounding to
// float, and load_scene moves the camera and lights by the same amount, so
// the image does not change, only its precision.
struct WorldOrigin {
    bool chosen = false;
    glm::dvec3 at{0.0};
};

// Loads an OBJ file (and the MTL files it names) as a world-space mesh.
// Polygons are triangulated in their own plane (fan where convex, ear
// clipping where not). Normals: the file's `vn` where given, otherwise
// area-weighted vertex normals within each smoothing group (`s off` or
// `s 0` gives face normals). Problems that still leave a usable mesh (a
// missing MTL, an unknown material, dropped degenerate faces) are appended
// to `warnings` as one-line messages naming the file; anything else throws
// InputError (missing file, malformed line, NaN/Inf coordinates, indices
// out of range, no faces at all).
// Positions are relative to `origin` when given (see WorldOrigin).
Mesh load_obj(const std::string& path, const ModelPlacement& placement,
              std::vector<std::string>* warnings, WorldOrigin* origin = nullptr);

}  // namespace shadelab
