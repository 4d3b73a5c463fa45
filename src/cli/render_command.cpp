// render_command.cpp — `shadelab render`: load, plan, render (with a
// progress bar, then --frames timed frames), write the PNG, report.
#include <cstdio>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "cli/load_input.hpp"
#include "cli/progress.hpp"
#include "cli/stopwatch.hpp"
#include "shadelab/error.hpp"
#include "shadelab/render.hpp"

namespace shadelab::cli {

namespace {

using ull = unsigned long long;  // what printf's %llu takes, whatever uint64_t is

// The frame to write (owned by ctx) and its stats: the first frame, under
// the progress bar; with --frames, N more timed frames after it (the first
// was the warm-up), and the last one's image and stats. `first_ms` gets the
// first frame's time, `warm_ms` the median of the N (0 without --frames).
const Image& render_frames(const Params& p, const Scene& scene, const EffectPlan& plan, RenderContext& ctx,
                           RenderStats& stats, double& first_ms, double& warm_ms) {
    const Image* image = nullptr;
    {
        const ProgressBar bar(ctx, !p.quiet);
        image = &render_frame(scene, plan, ctx, &stats);
    }
    first_ms = stats.times.frame;
    if (p.frames <= 0) return *image;
    std::vector<double> times;
    for (int f = 0; f < p.frames; ++f) {
        RenderStats s;
        image = &render_frame(scene, plan, ctx, &s);
        times.push_back(s.times.frame);
        stats = s;
    }
    const TimingSummary t = summarize_times(times);
    warm_ms = t.median;
    std::printf("frames: %d  median %.3f ms  min %.3f ms  max %.3f ms\n", p.frames, t.median, t.min, t.max);
    return *image;
}

// --explain, after the plan: what happened to the triangles, what was lit.
void print_counts(const EffectPlan& plan, const RenderStats& stats) {
    std::printf("triangles: %llu in, %llu culled, %llu clipped, %llu outside, %llu zero-area; %llu pixels covered\n",
                ull(stats.triangles), ull(stats.triangles_culled), ull(stats.triangles_clipped),
                ull(stats.triangles_outside), ull(stats.triangles_zero_area), ull(stats.pixels_covered));
    if (plan.shading != Shading::phong)
        std::printf("lit: %llu %s (only those some pixel shows, on a large mesh)\n", ull(stats.points_lit),
                    plan.shading == Shading::flat ? "triangles" : (stats.lit_corners ? "triangle corners" : "vertices"));
}

// --explain on the traced path: the BVH, then the rays by kind, depth and light.
void print_traced(const EffectPlan& plan, const RenderStats& stats) {
    if (plan.needs_bvh) {
        std::printf("bvh: %llu nodes over %llu triangles, ", ull(stats.bvh_nodes), ull(stats.triangles));
        if (stats.bvh_built) std::printf("built in %.2f ms\n", stats.bvh_ms);
        else std::printf("reused\n");
    }
    if (!plan.traced) return;
    std::printf("rays: %llu shadow, %llu secondary", ull(stats.shadow_rays), ull(stats.secondary_rays));
    for (size_t d = 0; d < stats.rays_by_depth.size(); ++d)
        std::printf("%sdepth %zu: %llu", d == 0 ? " (" : ", ", d + 1, ull(stats.rays_by_depth[d]));
    std::printf("%s\n", stats.rays_by_depth.empty() ? "" : ")");
    if (plan.probes) std::printf("  subsurface probes        %llu rays (segments and shadow rays)\n", ull(stats.probe_rays));
    for (const LightRayStats& l : stats.light_rays)
        std::printf("  %-24s %llu shadow rays, %.2f ms\n", l.name.c_str(), ull(l.rays), l.ms);
}

void print_explain(const EffectPlan& plan, const Scene& scene, const RenderStats& stats) {
    std::fputs(describe_plan(plan, scene).c_str(), stdout);
    print_counts(plan, stats);
    print_traced(plan, stats);
    const StageTimes& t = stats.times;
    std::printf("stages (ms): load %.2f  transform %.2f  clip %.2f  rasterize %.2f  shade %.2f  write %.2f\n", t.load,
                t.transform, t.clip, t.rasterize, t.shade, t.write);
}

}  // namespace

int run_render(const Params& p) {
    double load_ms = 0;
    const Scene scene = load_input(p, &load_ms);
    const EffectPlan plan = make_plan(scene);
    RenderContextPtr ctx = make_render_context();
    RenderStats stats;
    double first_ms = 0, warm_ms = 0;
    const Image& image = render_frames(p, scene, plan, *ctx, stats, first_ms, warm_ms);
    const Stopwatch write_watch;
    write_png(p.output, image, plan.threads);
    stats.times.load = load_ms;
    stats.times.write = write_watch.ms();
    if (stats.nonfinite_pixels && !p.quiet)
        std::fprintf(stderr, "warning: %llu pixels were NaN/Inf before encoding (written as 0)\n",
                     ull(stats.nonfinite_pixels));
    // An empty picture is still written (it is what was asked for), but said.
    const std::string nothing = nothing_drawn(stats);
    if (!nothing.empty() && !p.quiet)
        std::fprintf(stderr, "warning: %s: %s\n", printable(p.input).c_str(), nothing.c_str());
    if (p.explain) print_explain(plan, scene, stats);
    // The first frame also pays for first touches (buffers, threads): it is
    // named as such, and the warm median beside it when --frames measured one.
    if (!p.quiet && p.frames > 0)
        std::printf("wrote %s (%dx%d, first frame %.2f ms, warm frame median %.2f ms)\n", p.output.c_str(),
                    image.width, image.height, first_ms, warm_ms);
    else if (!p.quiet)
        std::printf("wrote %s (%dx%d, first frame %.2f ms)\n", p.output.c_str(), image.width, image.height, first_ms);
    return 0;
}

}  // namespace shadelab::cli
