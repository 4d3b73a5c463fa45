// obj_load_mesh.hpp — the mesh of an OBJ from tinyobjloader's flat arrays,
// in one pass over its faces: every index bounds-checked, each polygon
// triangulated in its own plane (in file coordinates), each triangle
// corner given its output vertex; then the placement in double, the
// computed normals, and the float arrays. Internal to src/scene/obj_load*.cpp.
#pragma once
#ifndef TINYOBJLOADER_USE_DOUBLE
#define TINYOBJLOADER_USE_DOUBLE
#endif
#include <tiny_obj_loader.h>

#include <string>
#include <vector>

#include "shadelab/mesh.hpp"
#include "shadelab/placement.hpp"

namespace shadelab::obj_mesh {

// What tinyobjloader parsed, and what the pre-scan learnt of the text.
struct Parsed {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    size_t materials = 0;  // tinyobjloader's material count (a face's id beyond it has none)
    bool has_s = false;    // some `s` statement: smoothing groups are explicit
    int short_faces = 0;   // faces tinyobjloader dropped (fewer than 3 corners)
};

// What was repaired on the way (load_obj warns about each kind once).
struct Repairs {
    int degenerate = 0, missing_vn_faces = 0, zero_vn = 0, bad_vt = 0, nonfinite_vt = 0;
};

// Fills out.positions, normals, texcoords, triangles and material_of from
// `p`, whose arrays it consumes (they are freed as soon as they are used).
// A face without a (known) material gets index p.materials: the default
// material, which load_obj appends when `default_used`. Throws InputError
// as the loader's phases do, in their order: a bad index (with the face's
// line), no faces, a vertex the placement makes non-finite (with its line),
// all faces degenerate. The warning about ignored `l`/`p` elements is
// appended to `warnings` on the way.
void build_mesh(const std::string& path, Parsed& p, const ModelPlacement& placement, WorldOrigin* origin,
                std::vector<std::string>* warnings, Mesh& out, Repairs& repairs, bool& default_used);

}  // namespace shadelab::obj_mesh
