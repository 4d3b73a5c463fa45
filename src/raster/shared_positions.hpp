// shared_positions.hpp — each distinct vertex position transformed once.
//
// A mesh whose vertices are split for their normals or texture
// coordinates repeats its positions: an OBJ with `s off` (face normals)
// has three vertices per triangle, each position written in the file once
// but stored once per face using it (the 100k koala: 299,982 vertices,
// 49,999 positions). The transform and the raster stages read only
// positions, so for such a mesh the transform runs over the distinct
// positions, and the bin and raster stages read the corners through the
// mesh's triangles renumbered to them: a sixth of the transforms, and of
// the clip-space records written (koala: 14.4 -> 2.4 MB). One thread, koala:
// transform stage 1.52 -> 0.75 ms CPU, with the check and the renumbering
// below; frame CPU 0.91 of before (README "Scaling: one thread against
// two"). Positions are told apart by their bits, so every corner gets the
// bits it had: the images do not change.
//
// The sharing is worked out once per mesh (a hash of the position bits, in
// order of first use, so it depends on nothing but the positions) and kept
// in the render context; every frame checks it against the positions
// still (a mesh may be changed in place between frames) and renumbers the
// triangles again, both in the transform's job.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace shadelab {

struct SharedPositions {
    // What it was worked out for: the mesh's arrays (addresses and sizes).
    const glm::vec3* for_positions = nullptr;
    size_t for_vertices = 0, for_triangles = 0;
    bool shares = false;  // false: the mesh's own positions and triangles are used
    std::vector<glm::vec3> positions;   // each distinct position (by bits) once, in order of first use
    std::vector<uint32_t> position_of;  // per mesh vertex: its index in `positions`
    std::vector<glm::uvec3> triangles;  // the mesh's triangles through position_of (renumbered each frame)
};

// Whether a mesh may repeat enough positions to be worth the hash: more
// vertices than triangles (a mesh that shares its vertices has about half
// as many) and at least min_parallel_items of them.
bool may_share_positions(size_t vertices, size_t triangles);

// Works out the sharing of `positions` into `out` (for_positions, sizes,
// positions, position_of; the triangles are left to renumber_triangles).
// `shares` is set when the distinct positions are at most two thirds of the
// vertices; else the mesh's own arrays are the cheaper choice.
void share_positions(const std::vector<glm::vec3>& positions, size_t triangles, SharedPositions& out);

// Whether vertices [b, e) still have, bit for bit, the positions the
// sharing gave them.
bool positions_unchanged(const std::vector<glm::vec3>& positions, const SharedPositions& s, size_t b, size_t e);

// Triangles [b, e) of `triangles` through s.position_of into s.triangles.
void renumber_triangles(const std::vector<glm::uvec3>& triangles, SharedPositions& s, size_t b, size_t e);

}  // namespace shadelab
