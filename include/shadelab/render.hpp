// render.hpp — the frame: render a scene with its effect plan (plan.hpp),
// the statistics and timings of a frame.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/image.hpp"
#include "shadelab/plan.hpp"
#include "shadelab/scene.hpp"

namespace shadelab {

// Milliseconds per stage of one frame. Stages that run inside the
// parallel strip loop (rasterize, shade) are summed over threads and
// scaled to wall time by the thread count.
struct StageTimes {
    double load = 0, transform = 0, clip = 0, rasterize = 0, shade = 0, write = 0;
    double frame = 0;  // wall time of the whole frame (transform..shade)
};

// One light of the traced path: its shadow rays this frame and the time
// spent on it (rays and shading), summed over threads.
struct LightRayStats {
    std::string name;
    uint64_t rays = 0;
    double ms = 0;
};

struct RenderStats {
    StageTimes times;
    uint64_t triangles = 0;          // in the mesh
    uint64_t triangles_culled = 0;   // back faces dropped by --cull (clipped or not)
    uint64_t triangles_clipped = 0;  // cut by a clip plane (and drawn)
    uint64_t triangles_outside = 0;  // wholly outside the view volume or the viewport
    uint64_t triangles_zero_area = 0;  // no area on screen: seen edge-on (or degenerate)
    uint64_t pixels_covered = 0;     // pixels with a surface after the z-buffer
    uint64_t points_lit = 0;         // flat: triangles lit, Gouraud: vertices (or corners) lit; once each
    bool lit_corners = false;        // Gouraud lit triangle corners (a vertex shared by two materials)
    uint64_t nonfinite_pixels = 0;   // NaN/Inf caught before encoding (must be 0)
    // the traced path
    bool bvh_built = false;          // this frame built the BVH (else reused or none)
    double bvh_ms = 0;               // its build time (when built)
    uint64_t bvh_nodes = 0;
    uint64_t shadow_rays = 0;
    uint64_t secondary_rays = 0;
    uint64_t probe_rays = 0;          // subsurface probe segments and the shadow rays at their hits
    std::vector<uint64_t> rays_by_depth;  // secondary rays per depth 1..max_depth
    std::vector<LightRayStats> light_rays;  // per shadowed or area light
};

// Why a frame drew nothing, from its triangle counts (nothing_drawn.cpp):
// one line such as "nothing drawn: the model lies outside the view (all 12
// triangles)"; empty when some pixel was covered.
std::string nothing_drawn(const RenderStats& stats);

// Reusable buffers between frames (no allocation after the first frame).
struct RenderContext;
struct RenderContextDeleter { void operator()(RenderContext*) const; };
using RenderContextPtr = std::unique_ptr<RenderContext, RenderContextDeleter>;
RenderContextPtr make_render_context();

// Renders one frame into the context's image and returns it (valid until
// the next frame rendered with `ctx`; copy it to keep it). When `linear`
// is non-null it also receives the linear radiance of every pixel (row 0
// at the top), before clamping.
const Image& render_frame(const Scene& scene, const EffectPlan& plan, RenderContext& ctx,
                   RenderStats* stats = nullptr, std::vector<glm::vec3>* linear = nullptr);

// How far the frame being rendered with `ctx` is, in [0, 1]: the share of
// its strips shaded so far. Safe to call from another thread while
// render_frame runs (a progress bar); 0 before the first frame starts.
double frame_progress(const RenderContext& ctx);

// Median (mean of the middle two for an even count), min and max of a
// non-empty sample of frame times: what --frames, compare and bench print.
struct TimingSummary {
    double median = 0, min = 0, max = 0;
};
TimingSummary summarize_times(std::vector<double> ms);

// Convenience: plan + context + one frame.
Image render(const Scene& scene, RenderStats* stats = nullptr,
             std::vector<glm::vec3>* linear = nullptr);

}  // namespace shadelab
