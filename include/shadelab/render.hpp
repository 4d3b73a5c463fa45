// render.hpp — the frame: effect plan, render, timings.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/image.hpp"
#include "shadelab/scene.hpp"

namespace shadelab {

// The work a scene actually needs, derived once from scene + settings.
// The plan picks one specialised shading kernel; nothing in the per-pixel
// loops branches on an option.
struct EffectPlan {
    Shading shading = Shading::phong;
    Reflection reflection = Reflection::blinn;
    bool specular = true;   // some material has Ks > 0 (and some light is active)
    bool diffuse = true;    // some material has Kd > 0
    bool ambient = true;    // La > 0 and some Ka > 0
    bool two_sided = false;
    bool cull = false;
    bool srgb = false;
    std::vector<uint32_t> active_point_lights;        // indices into settings
    std::vector<uint32_t> active_directional_lights;  // indices into settings
    std::vector<uint8_t> point_light_shadows, directional_light_shadows;  // per active light: casts shadows
    std::vector<uint32_t> active_area_lights;         // indices into settings.area_lights
    std::vector<int> area_light_samples;              // per active area light
    std::vector<uint8_t> area_light_shadows;          // per active area light
    // The traced path (direct_light.cpp, secondary.cpp): taken when the
    // scene needs shadow rays, area lights, emission, translucent or
    // anisotropic materials, or mirror/glass rays; otherwise the plain
    // kernel runs and no BVH exists.
    bool shadows = false;     // some active light casts shadows
    bool extended = false;    // the extended kernel: anisotropic, translucent or emissive materials
    bool normalized = false;  // energy-normalised lobes
    bool secondary = false;   // mirror, glass or dissolve rays (Phong shading only)
    bool traced = false;      // any of the above, or area lights
    bool needs_bvh = false;   // shadows or secondary rays
    FresnelModel fresnel = FresnelModel::exact;
    int max_depth = 4;
    Interpolation interp = Interpolation::perspective;  // chosen once per frame (select_barycentrics)
    int aa = 1;               // N x N supersampling: rendered at N x size, N x N blocks averaged
    std::vector<std::string> skipped;                 // why each skipped effect/light was dropped
    // Gouraud: the material of each vertex, or, when some vertex is shared by
    // triangles of two materials (it then has no single colour), lighting
    // per triangle corner instead. A property of the mesh, found once here.
    bool gouraud_per_corner = false;
    std::vector<uint32_t> vertex_material;
    int threads = 1;
};

EffectPlan make_plan(const Scene& scene);
std::string describe_plan(const EffectPlan& plan, const Scene& scene);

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
    std::vector<uint64_t> rays_by_depth;  // secondary rays per depth 1..max_depth
    std::vector<LightRayStats> light_rays;  // per shadowed or area light
};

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
