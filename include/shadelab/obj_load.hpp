// obj_load.hpp — Wavefront OBJ + MTL in: through tinyobjloader (double build), or
// for a plain file (v/vn/vt/f/s/g/o only) its parse done without it, to the same bits.
#pragma once
#include <string>
#include <vector>

#include "shadelab/mesh.hpp"
#include "shadelab/placement.hpp"

namespace shadelab {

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

// Reads material `name` (the first one when `name` is empty) of an MTL
// file, with its texture maps, whose textures are appended to `textures`
// (the material's maps index them). Throws InputError naming the file when
// it cannot be read or has no such material. For `model ... material
// FILE.mtl[:NAME]` (a model whose OBJ names no material).
Material load_material(const std::string& mtl_path, const std::string& name, std::vector<SharedTexture>& textures,
                       std::vector<std::string>* warnings);

}  // namespace shadelab
