// limits.hpp — what one render may ask for, checked before anything is allocated.
// The README (Conventions, "Limits") documents these numbers; each limit is one
// constant here (the image side is max_image_side, the ray depth
// max_depth_limit and the light samples max_light_samples, in scene.hpp,
// next to the settings they bound).
#pragma once
#include <cstdint>
#include <string>

#include "shadelab/scene.hpp"

namespace shadelab {

// Triangles in one scene (all models together). The frame's triangle tags
// allow more (raster/bin.hpp); in practice the memory budget binds first.
inline constexpr uint64_t max_scene_triangles = 100'000'000;

// Bytes a render may need for its frame buffers plus its per-vertex and
// per-triangle buffers (see estimate_render_bytes): 8 GiB.
inline constexpr uint64_t render_memory_budget = uint64_t{8} << 30;

// What the render stage allocates per pixel, vertex, triangle and row
// pixel of scratch, in bytes, in the costliest shading mode: the numbers
// the estimate below promises. src/render/context.cpp checks each against
// the types of its buffers (static_assert), so neither can drift.
//   per pixel:    the visibility buffer (q, q*b1, q*b2, triangle tag)
//   per vertex:   clip position, window position, outcode, seen flag,
//                 front and back Gouraud colours, an entry to light, its material
//   per triangle: its setup (once per triangle) and tag, one strip entry at
//                 least, its seen flag, and Gouraud per corner, two-sided
//                 (3 corners x front and back colours, 3 entries to light),
//                 which outweighs flat's colour and encoded colour per side
inline constexpr uint64_t frame_bytes_per_pixel = 16;
inline constexpr uint64_t frame_bytes_per_vertex = 32 + 20 + 1 + 1 + 2 * 12 + 4 + 4;
inline constexpr uint64_t frame_bytes_per_triangle = 160 + 4 + 4 + 1 + 3 * (2 * 12 + 4);
inline constexpr uint64_t frame_scratch_bytes_per_row_pixel = 55 * 4;
inline constexpr uint64_t frame_bytes_per_aa_sample = 12;  // its linear radiance, for the box filter

// The deepest chain of secondary rays (reflection/refraction) a render may
// ask for is max_depth_limit (scene.hpp): `max-depth N` must lie in 0..16.

// An upper estimate of the bytes a render of a `width` x `height` image of a
// mesh with `vertices` and `triangles` needs on `threads` threads: the mesh,
// the frame's per-pixel buffers (visibility buffer and image), its
// per-vertex and per-triangle buffers in the costliest shading mode, and
// per-thread row scratch. Saturates instead of overflowing.
uint64_t estimate_render_bytes(uint64_t width, uint64_t height, uint64_t vertices, uint64_t triangles,
                               uint64_t threads);

// Throws InputError naming `where` when the settings' image is larger than
// max_image_side, when `triangles` exceeds max_scene_triangles, or when the
// estimate exceeds render_memory_budget; the message is one line with the
// numbers. threads = 0 counts every core, as RenderSettings does.
void check_render_limits(const RenderSettings& settings, uint64_t vertices, uint64_t triangles,
                         const std::string& where);

}  // namespace shadelab
