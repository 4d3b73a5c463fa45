// zbuffer.hpp — the rasterize stage: triangle setups in, visibility buffer out.
//
// The buffer holds, per pixel, the depth key q = 1/w, the perspective
// numerators q·b1 and q·b2, and the tag of the triangle seen (its index,
// with back_bit when drawn back-facing). A fragment replaces what is there
// only when its q is strictly greater: the same order as GL_LESS on window
// z, and the first triangle in input order wins a tie, whatever the thread
// count. Rows are window rows (y up).
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "base/frame_allocator.hpp"
#include "raster/bin.hpp"

#include "raster/transform.hpp"
#include "shadelab/mesh.hpp"

namespace shadelab {

struct VisibilityBuffer {
    int width = 0, height = 0;
    // Not initialised by resize: rasterize_strip clears q and tag per strip,
    // and q·b1, q·b2 are read only where a triangle was drawn.
    FrameVector<float> q, qb1, qb2;  // q = 1/w (0: nothing drawn), q·b1, q·b2
    FrameVector<uint32_t> tag;       // no_triangle where nothing was drawn
    void resize(int w, int h);
};

// Alpha cut-outs (map_d, mesh.hpp): a fragment of a triangle whose
// material has a map_d is drawn only where that map's alpha is at least
// alpha_cutoff, so what lies behind shows through the holes (as an OpenGL
// alpha test before the depth write). Built once per frame, only when some
// used material has a map_d.
struct AlphaCutouts {
    const Mesh* mesh = nullptr;          // null: no cut-outs this frame
    std::vector<uint8_t> by_material;    // 1: the material has a map_d
    TextureFilter filter = TextureFilter::trilinear;
    int anisotropy = max_anisotropy;
};
// The cut-outs of `mesh`'s materials (mesh null when none has a map_d).
AlphaCutouts alpha_cutouts(const Mesh& mesh, TextureFilter filter, int anisotropy);

// Rasterizes strip `strip` (rows strip_rows·strip ..) of `bins` into `vis`;
// `triangles` and `vertices` are what the bins were made from (the strip's
// local triangles are set up from them). Without `barycentrics` (flat
// shading reads only the tags) the numerators are left stale.
void rasterize_strip(const Bins& bins, const std::vector<glm::uvec3>& triangles, const ClipSpaceVertices& vertices,
                     int strip, bool barycentrics, const AlphaCutouts& cutouts, VisibilityBuffer& vis);

// Sets seen[t] for every triangle t that a pixel of rows [y0, y1) shows
// (flat and Gouraud light only those). Other strips may mark the same
// triangle at the same time: relaxed atomic stores.
void mark_seen(const VisibilityBuffer& vis, int y0, int y1, std::vector<uint8_t>& seen);

}  // namespace shadelab
