// render.cpp — one frame: plan in, image out; drives the stages.
//
//   vertices ──transform──► clip space + window fixed point (per vertex)
//   triangles ──clip/bin──► per-strip lists, in input order
//   strip by strip (any thread): rasterize into a visibility buffer
//        (depth, triangle id, perspective-correct barycentrics), then
//        shade each row as one span and encode it into the image.
//
// Visibility first, shading second: every pixel is shaded exactly once,
// whatever the overdraw, and shading runs over contiguous arrays (a span)
// so the kernel vectorises. Strips are disjoint, each strip draws its
// triangles in input order with the strict depth test, so the image is
// the same bit for bit whatever the number of threads.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>

#include "frame.hpp"

namespace shadelab {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

LightArrays make_light_arrays(const Scene& scene, const EffectPlan& plan, std::vector<float>& data) {
    const RenderSettings& s = scene.settings;
    const int np = static_cast<int>(plan.active_point_lights.size());
    const int nd = static_cast<int>(plan.active_directional_lights.size());
    data.assign(static_cast<size_t>(6) * (np + nd) + 1, 0.0f);
    float* p = data.data();
    LightArrays l;
    l.point_count = np;
    l.directional_count = nd;
    float* pos[3] = {p, p + np, p + 2 * np};
    float* inten[3] = {p + 3 * np, p + 4 * np, p + 5 * np};
    float* q = p + 6 * np;
    float* dir[3] = {q, q + nd, q + 2 * nd};
    float* rad[3] = {q + 3 * nd, q + 4 * nd, q + 5 * nd};
    for (int i = 0; i < np; ++i) {
        const PointLight& pl = s.point_lights[plan.active_point_lights[i]];
        // The kernel's bounds (shade.hpp): far beyond anything visible.
        for (int c = 0; c < 3; ++c) pos[c][i] = pl.position[c], inten[c][i] = std::min(pl.intensity[c], max_light);
    }
    for (int i = 0; i < nd; ++i) {
        const DirectionalLight& dl = s.directional_lights[plan.active_directional_lights[i]];
        // The kernel wants the unit vector towards the light.
        const glm::dvec3 d = glm::dvec3(dl.direction);
        const double len = glm::length(d);
        const glm::dvec3 to_light = len > 0.0 ? -d / len : glm::dvec3(0.0);
        for (int c = 0; c < 3; ++c) dir[c][i] = static_cast<float>(to_light[c]), rad[c][i] = std::min(dl.radiance[c], max_light);
    }
    l.pos_x = pos[0], l.pos_y = pos[1], l.pos_z = pos[2];
    l.int_r = inten[0], l.int_g = inten[1], l.int_b = inten[2];
    l.dir_x = dir[0], l.dir_y = dir[1], l.dir_z = dir[2];
    l.rad_r = rad[0], l.rad_g = rad[1], l.rad_b = rad[2];
    const glm::vec3 la = glm::min(s.ambient, glm::vec3(max_reflectance));
    l.ambient_r = la.r, l.ambient_g = la.g, l.ambient_b = la.b;
    l.eye_x = static_cast<float>(s.camera.eye.x);
    l.eye_y = static_cast<float>(s.camera.eye.y);
    l.eye_z = static_cast<float>(s.camera.eye.z);
    return l;
}


}  // namespace

void RenderContextDeleter::operator()(RenderContext* c) const { delete c; }
RenderContextPtr make_render_context() { return RenderContextPtr(new RenderContext()); }


const Image& render_frame(const Scene& scene, const EffectPlan& plan, RenderContext& ctx, RenderStats* stats,
                          std::vector<glm::vec3>* linear) {
    const auto t_frame = Clock::now();
    const RenderSettings& s = scene.settings;
    const int W = s.width, H = s.height;
    Image& image = ctx.image;
    image.width = W;
    image.height = H;
    image.rgb.resize(static_cast<size_t>(W) * H * 3);
    if (linear) linear->resize(static_cast<size_t>(W) * H);
    RenderStats local;
    RenderStats& st = stats ? *stats : local;
    st = RenderStats{};
    st.triangles = scene.mesh.triangles.size();
    if (scene.mesh.triangles.size() > max_triangles) throw std::length_error("too many triangles");

    const int threads = std::max(1, plan.threads);
    FrameJob job{scene, plan, ctx, W, H, threads, nullptr, {}, image, linear, {}};
    job.kernel = select_kernel({plan.reflection, plan.ambient, plan.diffuse, plan.specular});
    job.lights = make_light_arrays(scene, plan, ctx.light_data);
    job.background[0] = encode_channel(s.background.r, plan.srgb);
    job.background[1] = encode_channel(s.background.g, plan.srgb);
    job.background[2] = encode_channel(s.background.b, plan.srgb);

    // Scratch for one row (or one batch of 1024 vertices) per thread.
    const size_t row_len = static_cast<size_t>(std::max(W, 1024));
    ctx.scratch.resize(threads);
    for (RowScratch& sc : ctx.scratch) {
        sc.stride = row_len;
        sc.soa.resize(row_len * SLOTS);
    }
    ctx.materials.resize(scene.mesh.materials.size());
    for (size_t m = 0; m < scene.mesh.materials.size(); ++m) {
        const Material& mat = scene.mesh.materials[m];
        const glm::vec3 cap(max_reflectance);  // the kernel's bound (shade.hpp)
        ctx.materials[m] = {glm::min(mat.ka, cap), glm::min(mat.kd, cap), glm::min(mat.ks, cap), mat.ns};
    }
    const size_t pixels = static_cast<size_t>(W) * H;
    ctx.vis_q.resize(pixels);
    ctx.vis_u.resize(pixels);
    ctx.vis_v.resize(pixels);
    ctx.vis_id.resize(pixels);

    auto t0 = Clock::now();
    transform_vertices(job);
    st.times.transform = ms_since(t0);

    t0 = Clock::now();
    clip_and_bin(job);
    st.times.clip = ms_since(t0);
    for (int t = 0; t < ctx.bin_workers; ++t) {
        st.triangles_culled += ctx.bin_culled[t];
        st.triangles_clipped += ctx.bin_clipped[t];
        st.triangles_outside += ctx.bin_outside[t];
    }

    // Strips in any order on any thread: each is independent.
    const int strips = (H + strip_rows - 1) / strip_rows;
    std::atomic<int> next{0};
    auto& raster_ms = ctx.raster_ms;
    auto& shade_ms = ctx.shade_ms;
    auto& covered = ctx.covered;
    auto& nonfinite = ctx.nonfinite;
    raster_ms.assign(threads, 0.0), shade_ms.assign(threads, 0.0);
    covered.assign(threads, 0), nonfinite.assign(threads, 0);
    const RowShader shade = select_row_shader(plan);
    // Runs raster(strip rows) and/or shade rows for every strip on the pool.
    const auto over_strips = [&](bool raster, bool shade_rows, bool mark_seen) {
        next = 0;
        run_workers(ctx, threads, [&](int t) {
            for (int strip = next++; strip < strips; strip = next++) {
                const int y0 = strip * strip_rows, y1 = std::min(H, y0 + strip_rows);
                const auto r0 = Clock::now();
                if (raster) rasterize_strip(job, y0, y1, mark_seen);
                const auto r1 = Clock::now();
                if (shade_rows)
                    for (int y = y0; y < y1; ++y) shade(job, ctx.scratch[t], y, covered[t], nonfinite[t]);
                raster_ms[t] += std::chrono::duration<double, std::milli>(r1 - r0).count();
                shade_ms[t] += ms_since(r1);
            }
        });
    };
    // Flat and Gouraud light per triangle / per vertex. On a small mesh they
    // light everything up front (cheaper than finding what shows); on a
    // large one they rasterize first, mark the triangles some pixel shows,
    // and light only those. Phong shades each strip right after rasterizing
    // it, while its part of the visibility buffer is still in cache.
    const size_t light_items =
        plan.shading == Shading::flat ? scene.mesh.triangles.size() : scene.mesh.positions.size();
    const bool light_first = plan.shading != Shading::phong && light_items < min_parallel_items;
    const bool light_seen = plan.shading != Shading::phong && !light_first;
    // light_first: every triangle counts as seen.
    ctx.seen.assign(plan.shading == Shading::phong ? 0 : scene.mesh.triangles.size(), light_first ? 1 : 0);
    double light_pass = 0;
    const auto light = [&] {
        t0 = Clock::now();
        if (plan.shading == Shading::flat) light_faces(job);
        else light_vertices(job);
        light_pass = ms_since(t0);
        st.points_lit = ctx.to_light.size();
        st.lit_corners = plan.shading == Shading::gouraud && plan.gouraud_per_corner;
    };
    if (light_first) light();
    if (light_seen) {
        over_strips(true, false, true);
        light();
        over_strips(false, true, false);
    } else {
        over_strips(true, true, false);
    }
    for (int t = 0; t < threads; ++t) {
        st.times.rasterize += raster_ms[t] / threads;
        st.times.shade += shade_ms[t] / threads;
        st.pixels_covered += covered[t];
        st.nonfinite_pixels += nonfinite[t];
    }
    st.times.shade += light_pass;
    st.times.frame = ms_since(t_frame);
    return image;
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
