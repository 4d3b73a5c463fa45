// render.cpp — one frame: plan in, image out; drives the stages.
//
//   positions ──transform_mesh──► ClipSpaceVertices              (raster/transform)
//     (each distinct position once, and the triangles renumbered to them)
//   triangles ──setup_and_bin──► triangle setups, per strip       (raster/bin)
//   strip by strip (any thread):
//     setups ──rasterize_strip──► VisibilityBuffer               (raster/zbuffer)
//     visibility ──shade_rows──► linear radiance, encoded rows    (shade/shade_rows)
//
// Visibility first, shading second: every pixel is shaded exactly once,
// whatever the overdraw, and shading runs over contiguous arrays (a span)
// so the kernel vectorises. Strips are disjoint, each strip draws its
// triangles in input order with the strict depth test, so the image is
// the same bit for bit whatever the number of threads.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "base/basics.hpp"
#include "base/frame_allocator.hpp"
#include "render/context.hpp"
#include "shade/light_arrays.hpp"
#include "shadelab/error.hpp"
#include "shadelab/limits.hpp"

namespace shadelab {

// The estimate of limits.hpp promises these sizes; the buffers keep them.
static_assert(max_scene_triangles <= max_triangles, "the triangle tags must hold every allowed triangle");
static_assert(sizeof(float) * 3 + sizeof(uint32_t) == frame_bytes_per_pixel, "visibility buffer per pixel");
static_assert(sizeof(glm::dvec4) + sizeof(RasterVertex) + 1 + 1 + 2 * sizeof(glm::vec3) + 4 + 4 ==
                  frame_bytes_per_vertex, "per-vertex buffers");
static_assert(sizeof(TriangleSetup) + 4 + 4 + 1 + 3 * (2 * sizeof(glm::vec3) + 4) <= frame_bytes_per_triangle,
              "per-triangle buffers");
static_assert(SLOTS * sizeof(float) == frame_scratch_bytes_per_row_pixel, "row scratch");
static_assert(sizeof(glm::vec3) == frame_bytes_per_aa_sample, "supersampling buffer");

namespace {

// The active lights whose "casts shadows" flag equals `shadowed`.
std::vector<uint32_t> lights_with(const std::vector<uint32_t>& active, const std::vector<uint8_t>& shadows,
                                  bool shadowed) {
    std::vector<uint32_t> out;
    for (size_t i = 0; i < active.size(); ++i)
        if (static_cast<bool>(shadows[i]) == shadowed) out.push_back(active[i]);
    return out;
}

// The BVH over the scene's triangles: built the first time a plan needs
// it, then kept for later frames of the same mesh.
const Bvh& ensure_bvh(const Scene& scene, BvhCache& cache, RenderStats& st) {
    if (cache.mesh != &scene.mesh || cache.triangles != scene.mesh.triangles.size()) {
        cache.bvh = build_bvh(scene.mesh.positions, scene.mesh.triangles);
        cache.mesh = &scene.mesh;
        cache.triangles = scene.mesh.triangles.size();
        st.bvh_built = true;
        st.bvh_ms = cache.bvh.build_ms;  // build_bvh times itself
    }
    st.bvh_nodes = cache.bvh.node_count();
    return cache.bvh;
}

ShadeOptions shade_options(const EffectPlan& plan) {
    ShadeOptions o;
    o.shading = plan.shading, o.reflection = plan.reflection;
    o.two_sided = plan.two_sided, o.srgb = plan.srgb;
    o.traced = plan.traced, o.extended = plan.extended, o.normalized = plan.normalized;
    o.secondary = plan.secondary, o.gouraud_per_corner = plan.gouraud_per_corner;
    o.textured = plan.textured;
    o.subsurface = plan.probes, o.subsurface_model = plan.subsurface;
    o.fresnel = plan.fresnel, o.max_depth = plan.max_depth, o.interp = plan.interp;
    return o;
}

// The per-frame state of the shade stage in the context's arenas: packed
// materials, per-worker scratch and counters.
void prepare_arenas(const Scene& scene, const EffectPlan& plan, RenderContext& ctx, int W, int threads,
                    size_t traced_lights) {
    // Scratch for one row (or one batch of 1024 points) per thread.
    const size_t row_len = static_cast<size_t>(std::max(W, 1024));
    ctx.scratch.resize(threads);
    for (RowScratch& sc : ctx.scratch) {
        sc.stride = row_len;
        sc.soa.resize(row_len * SLOTS);
        if (plan.traced) sc.ids.resize(row_len * ID_SLOTS);
        if (plan.secondary) sc.hit_soa.resize(row_len * SLOTS), sc.hit_ids.resize(row_len * ID_SLOTS);
    }
    ctx.counters.resize(threads);
    for (ShadeCounters& c : ctx.counters) {
        c = ShadeCounters{};
        c.light_rays.assign(traced_lights, 0);
        c.light_ms.assign(traced_lights, 0.0);
    }
    const size_t nm = scene.mesh.materials.size();
    ctx.materials.resize(nm);
    ctx.optics.resize(nm);
    ctx.media.assign(plan.probes ? nm : 0, MediumProfile{});
    for (size_t m = 0; m < nm; ++m) {
        const Material& mat = scene.mesh.materials[m];
        ctx.materials[m] = pack_material(mat, plan.normalized, plan.reflection, plan.subsurface);
        if (plan.probes) ctx.media[m] = prepare_medium(mat.subsurface, plan.subsurface);
        ctx.optics[m] = surface_optics(scene.mesh.materials[m]);
    }
}

// The lights split by path: those without shadow rays go to the plain
// kernel, those with them (and area lights) to the traced lighting.
struct LightSplit {
    std::vector<uint32_t> plain_points, plain_dirs, shadowed_points, shadowed_dirs;
    size_t traced_count(const EffectPlan& plan) const {
        return shadowed_points.size() + shadowed_dirs.size() + plan.active_area_lights.size();
    }
};
LightSplit split_lights(const EffectPlan& plan) {
    return {lights_with(plan.active_point_lights, plan.point_light_shadows, false),
            lights_with(plan.active_directional_lights, plan.directional_light_shadows, false),
            lights_with(plan.active_point_lights, plan.point_light_shadows, true),
            lights_with(plan.active_directional_lights, plan.directional_light_shadows, true)};
}

// The shade stage's inputs for one frame of W x H samples into `image`.
ShadeFrame shade_frame(const Scene& scene, const EffectPlan& plan, RenderContext& ctx, const LightSplit& lights,
                       const Bvh* bvh, int threads, int W, int H, Image& image, std::vector<glm::vec3>* linear) {
    const RenderSettings& s = scene.settings;
    ShadeFrame f{scene.mesh, s, shade_options(plan),
                 {plan.active_area_lights, plan.area_light_samples, plan.area_light_shadows},
                 plan.vertex_material, ctx.vis, ctx.vertices, ctx.materials, ctx.optics,
                 select_kernel({plan.reflection, plan.ambient, plan.diffuse, plan.specular, plan.normalized}),
                 make_light_arrays(s, lights.plain_points, lights.plain_dirs, ctx.light_data), {}, bvh, ctx.lit,
                 ctx.pool, threads, ctx.scratch, ctx.counters, image, linear, {}, W, H, ctx.media,
                 plan.subsurface_samples};
    if (plan.traced) f.shadowed = make_light_arrays(s, lights.shadowed_points, lights.shadowed_dirs, ctx.shadowed_light_data);
    for (int c = 0; c < 3; ++c) f.background[c] = encode_channel(s.background[c], plan.srgb);
    return f;
}

// The invariant "no NaN or Inf reaches the framebuffer" is counted on every
// frame (RenderStats::nonfinite_pixels). With SHADELAB_CHECK_INVARIANTS set
// (make test sets it for both test runs) a frame that breaks it aborts with
// a message, so no test can pass over one silently.
bool invariants_checked() {
    static const bool on = [] {
        const char* e = std::getenv("SHADELAB_CHECK_INVARIANTS");
        return e && *e && std::string_view(e) != "0";
    }();
    return on;
}

// Transform, then clip, set up and bin: the per-vertex and per-triangle
// stages, before any pixel.
void run_geometry(const Scene& scene, const EffectPlan& plan, RenderContext& ctx, int threads, int W, int H,
                  RenderStats& st) {
    auto t0 = Clock::now();
    transform_mesh(scene.mesh, world_to_clip(scene.settings.camera, W, H), W, H, ctx.pool, threads, ctx.sharing,
                   ctx.vertices);
    st.times.transform = ms_since(t0);
    t0 = Clock::now();
    setup_and_bin(*ctx.vertices.triangles, ctx.vertices, W, H, plan.cull, ctx.pool, threads, ctx.bins);
    st.times.clip = ms_since(t0);
    for (int chunk = 0; chunk < ctx.bins.chunks; ++chunk) {
        const BinnedRange& r = ctx.bins.ranges[chunk];
        st.triangles_culled += r.culled, st.triangles_clipped += r.clipped, st.triangles_outside += r.outside;
        st.triangles_zero_area += r.zero_area;
    }
}

// Rasterizes and/or shades every strip on the pool, strips in any order on
// any thread (each is independent); marks the triangles seen when asked.
void over_strips(const ShadeFrame& frame, RenderContext& ctx, bool raster, bool shade, bool mark) {
    const int strips = strip_count(frame.H);
    // Untextured flat shading reads only the tags.
    const bool barycentrics = frame.opt.shading != Shading::flat || frame.opt.textured;
    std::atomic<int> next{0};
    // No more workers than strips: worker t may then own slot t of a
    // per-worker visibility buffer (run_pixels) of at most one slot per strip.
    run_workers(ctx.pool, std::min(frame.threads, strips), [&](int t) {
        for (int strip = next++; strip < strips; strip = next++) {
            const int y0 = strip * strip_rows, y1 = std::min(frame.H, y0 + strip_rows);
            const auto r0 = Clock::now();
            ctx.vis.use_slot(strip, t);
            if (raster) rasterize_strip(ctx.bins, *ctx.vertices.triangles, ctx.vertices, strip, barycentrics, ctx.cutouts, ctx.vis);
            if (mark) mark_seen(ctx.vis, y0, y1, ctx.lit.seen);
            const auto r1 = Clock::now();
            if (shade) {
                shade_rows(frame, y0, y1, t);
                ctx.strips_shaded.fetch_add(1, std::memory_order_relaxed);
            }
            ctx.raster_ms[t] += std::chrono::duration<double, std::milli>(r1 - r0).count();
            ctx.shade_ms[t] += ms_since(r1);
        }
    });
}

// The pixel stages. Flat and Gouraud light per triangle / per vertex: on a
// small mesh everything up front (cheaper than finding what shows); on a
// large one they rasterize first, mark the triangles some pixel shows, and
// light only those. Phong shades each strip right after rasterizing it,
// while its part of the visibility buffer is still in cache. Returns the
// time of the lighting pass.
double run_pixels(const Scene& scene, const EffectPlan& plan, const ShadeFrame& frame, RenderContext& ctx,
                  RenderStats& st) {
    ctx.raster_ms.assign(frame.threads, 0.0), ctx.shade_ms.assign(frame.threads, 0.0);
    ctx.strips_shaded = 0;
    ctx.strips_total = strip_count(frame.H);
    const bool phong = plan.shading == Shading::phong;
    const size_t light_items = plan.shading == Shading::flat ? scene.mesh.triangles.size() : scene.mesh.positions.size();
    const bool light_first = !phong && light_items < min_parallel_items;
    ctx.lit.seen.assign(phong ? 0 : scene.mesh.triangles.size(), light_first ? 1 : 0);  // light_first: all seen
    // One pass (each strip shaded right after it is rasterized): a strip's
    // room per worker; else the whole image between the passes.
    if (phong || light_first) ctx.vis.resize_per_worker(frame.W, frame.H, std::min(frame.threads, strip_count(frame.H)));
    else ctx.vis.resize(frame.W, frame.H);
    double light_ms = 0;
    const auto light = [&] {
        const auto t0 = Clock::now();
        if (plan.shading == Shading::flat) light_faces(frame);
        else light_vertices(frame);
        light_ms = ms_since(t0);
        st.points_lit = ctx.lit.to_light.size();
        st.lit_corners = plan.shading == Shading::gouraud && plan.gouraud_per_corner;
    };
    if (light_first) light();
    if (!phong && !light_first) {
        over_strips(frame, ctx, true, false, true);
        light();
        over_strips(frame, ctx, false, true, false);
    } else {
        over_strips(frame, ctx, true, true, false);
    }
    return light_ms;
}

// The workers' counts and times into the frame's statistics.
void collect_stats(const EffectPlan& plan, const RenderContext& ctx, const LightSplit& lights, int threads,
                   RenderStats& st) {
    for (int t = 0; t < threads; ++t) {
        const ShadeCounters& c = ctx.counters[t];
        st.times.rasterize += ctx.raster_ms[t] / threads;
        st.times.shade += ctx.shade_ms[t] / threads;
        st.pixels_covered += c.covered;
        st.nonfinite_pixels += c.nonfinite;
        st.shadow_rays += c.shadow_rays;
        st.secondary_rays += c.secondary_rays;
        st.probe_rays += c.probe_rays;
    }
    st.rays_by_depth.assign(plan.secondary ? plan.max_depth : 0, 0);
    for (int t = 0; t < threads; ++t)
        for (size_t d = 0; d < st.rays_by_depth.size(); ++d) st.rays_by_depth[d] += ctx.counters[t].rays_by_depth[d + 1];
    if (!plan.traced) return;
    for (uint32_t i : lights.shadowed_points) st.light_rays.push_back({"point light " + std::to_string(i)});
    for (uint32_t i : lights.shadowed_dirs) st.light_rays.push_back({"directional light " + std::to_string(i)});
    for (uint32_t i : plan.active_area_lights) st.light_rays.push_back({"area light " + std::to_string(i)});
    for (size_t l = 0; l < st.light_rays.size(); ++l)
        for (int t = 0; t < threads; ++t)
            st.light_rays[l].rays += ctx.counters[t].light_rays[l],
                st.light_rays[l].ms += ctx.counters[t].light_ms[l] / threads;
}

// The image's bytes for W x H. A new buffer is reserved and marked for huge
// pages before resize zero-fills it, so the first frame's zero-fill of a
// 1080p image faults a few 2 MiB pages, not 1500 small ones.
void size_image(Image& image, int W, int H) {
    image.width = W;
    image.height = H;
    const size_t bytes = static_cast<size_t>(W) * H * 3;
    if (image.rgb.capacity() < bytes) {
        image.rgb.reserve(bytes);
        advise_huge_pages(image.rgb.data(), bytes);
    }
    image.rgb.resize(bytes);
}

// One frame of W x H samples (the image size, or N times it for --aa N)
// into `image` (and `linear`).
void render_samples(const Scene& scene, const EffectPlan& plan, RenderContext& ctx, int W, int H, Image& image,
                    RenderStats& st, std::vector<glm::vec3>* linear) {
    size_image(image, W, H);
    if (linear) linear->resize(static_cast<size_t>(W) * H);
    st.triangles = scene.mesh.triangles.size();
    const int threads = std::max(1, plan.threads);  // a library caller's plan may say 0
    const LightSplit lights = split_lights(plan);
    const Bvh* bvh = plan.needs_bvh ? &ensure_bvh(scene, ctx.bvh, st) : nullptr;
    prepare_arenas(scene, plan, ctx, W, threads, lights.traced_count(plan));
    ctx.cutouts = plan.cutout ? alpha_cutouts(scene.mesh, scene.settings.filter, scene.settings.anisotropy) : AlphaCutouts{};
    const ShadeFrame frame = shade_frame(scene, plan, ctx, lights, bvh, threads, W, H, image, linear);
    run_geometry(scene, plan, ctx, threads, W, H, st);
    const double light_ms = run_pixels(scene, plan, frame, ctx, st);
    collect_stats(plan, ctx, lights, frame.threads, st);
    st.times.shade += light_ms;
}

// The box filter of N x N supersampling: each output pixel is the mean of
// the N x N samples of its block (a regular grid at the sub-pixel centres
// (x + (i + 0.5)/N, y + (j + 0.5)/N)), in linear radiance, then encoded.
void box_filter(const std::vector<glm::vec3>& samples, int N, int W, int H, bool srgb, Image& image,
                std::vector<glm::vec3>* linear) {
    size_image(image, W, H);
    if (linear) linear->resize(static_cast<size_t>(W) * H);
    const size_t sw = static_cast<size_t>(W) * N;
    const float inv = 1.0f / static_cast<float>(N * N);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            glm::vec3 sum(0.0f);
            for (int j = 0; j < N; ++j) {
                const glm::vec3* row = samples.data() + (static_cast<size_t>(y) * N + j) * sw + static_cast<size_t>(x) * N;
                for (int i = 0; i < N; ++i) sum += row[i];
            }
            const glm::vec3 mean = sum * inv;
            uint8_t* out = image.at(x, y);
            for (int c = 0; c < 3; ++c) out[c] = encode_channel(mean[c], srgb);
            if (linear) (*linear)[static_cast<size_t>(y) * W + x] = mean;
        }
}

}  // namespace

void RenderContextDeleter::operator()(RenderContext* c) const { delete c; }
RenderContextPtr make_render_context() { return RenderContextPtr(new RenderContext()); }

const Image& render_frame(const Scene& scene, const EffectPlan& plan, RenderContext& ctx, RenderStats* stats,
                          std::vector<glm::vec3>* linear) {
    const auto t_frame = Clock::now();
    const RenderSettings& s = scene.settings;
    RenderStats local;
    RenderStats& st = stats ? *stats : local;
    st = RenderStats{};
    // load_scene checks this too; a library caller may have built the scene itself.
    check_render_limits(s, scene.mesh.positions.size(), scene.mesh.triangles.size(), "render");
    const int N = std::max(1, plan.aa);
    if (N == 1) {
        render_samples(scene, plan, ctx, s.width, s.height, ctx.image, st, linear);
    } else {
        const long long w = static_cast<long long>(s.width) * N, h = static_cast<long long>(s.height) * N;
        if (w > max_image_side || h > max_image_side)
            throw InputError("aa " + std::to_string(N), 0,
                             "the supersampled image would be " + std::to_string(w) +
                                 "x" + std::to_string(h) + ", beyond max_image_side " +
                                 std::to_string(max_image_side) + " per side (lower the size or aa)");
        render_samples(scene, plan, ctx, static_cast<int>(w), static_cast<int>(h), ctx.aa_image, st, &ctx.aa_samples);
        box_filter(ctx.aa_samples, N, s.width, s.height, plan.srgb, ctx.image, linear);
    }
    st.times.frame = ms_since(t_frame);
    if (st.nonfinite_pixels > 0 && invariants_checked()) {
        std::fprintf(stderr, "shadelab: invariant broken: %llu pixels were NaN/Inf before encoding\n",
                     static_cast<unsigned long long>(st.nonfinite_pixels));
        std::abort();
    }
    return ctx.image;
}

double frame_progress(const RenderContext& ctx) {
    const int total = ctx.strips_total.load(std::memory_order_relaxed);
    return total > 0 ? std::min(1.0, ctx.strips_shaded.load(std::memory_order_relaxed) / static_cast<double>(total)) : 0.0;
}

TimingSummary summarize_times(std::vector<double> ms) {
    if (ms.empty()) return {};
    std::sort(ms.begin(), ms.end());
    const size_t n = ms.size();
    return {n % 2 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]), ms.front(), ms.back()};
}

Image render(const Scene& scene, RenderStats* stats, std::vector<glm::vec3>* linear) {
    RenderContextPtr ctx = make_render_context();
    render_frame(scene, make_plan(scene), *ctx, stats, linear);
    return std::move(ctx->image);
}

}  // namespace shadelab
