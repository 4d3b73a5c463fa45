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

//
// The buffer is cut into slots of strip_rows rows; strip s of the image is
// kept in slot slot_of[s]. When a frame shades each strip right after
// rasterizing it (Phong, and flat/Gouraud lit up front), every worker owns
// one slot and reuses it strip after strip (resize_per_worker): the
// buffer is then 16 rows per worker, it stays in the worker's L2 cache,
// and no byte of it goes to memory. A full 1080p buffer is 33 MB, more than
// the cache: each frame read it for ownership and wrote it back, ~66 MB of
// memory traffic, and on this machine two cores write no faster than one
// (13 GB/s for one thread, 10 for two, measured), so that part of the frame
// did not scale. Passes that need the whole image at once (mark_seen, then
// lighting, then shading) keep one slot per strip (resize).
struct VisibilityBuffer {
    int width = 0, height = 0;
    // Not initialised by resize: rasterize_strip clears q and tag per strip,
    // and q·b1, q·b2 are read only where a triangle was drawn.
    FrameVector<float> q, qb1, qb2;  // q = 1/w (0: nothing drawn), q·b1, q·b2
    FrameVector<uint32_t> tag;       // no_triangle where nothing was drawn
    std::vector<int> slot_of;        // per strip of the image: its slot
    bool per_worker = false;         // slots are the workers' (use_slot)
    // One slot per strip: the whole image at once.
    void resize(int w, int h);
    // One slot per worker, for `workers` workers.
    void resize_per_worker(int w, int h, int workers);
    // Worker `worker` is about to rasterize and shade strip `strip`.
    void use_slot(int strip, int worker) {
        if (per_worker) slot_of[strip] = worker;
    }
    // Where row y starts; a strip's rows are contiguous.
    size_t row_offset(int y) const {
        return (static_cast<size_t>(slot_of[y / strip_rows]) * strip_rows + y % strip_rows) * static_cast<size_t>(width);
    }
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

// Sets seen[t] for every triangle t that a pixel of rows [y0, y1) (within
// one strip) shows
// (flat and Gouraud light only those). Other strips may mark the same
// triangle at the same time: relaxed atomic stores.
void mark_seen(const VisibilityBuffer& vis, int y0, int y1, std::vector<uint8_t>& seen);

}  // namespace shadelab
