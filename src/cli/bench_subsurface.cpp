// bench_subsurface.cpp — the subsurface table of `shadelab bench`
// (bench_subsurface.hpp; README, "Performance").
//
// Issue 12 prices the models on the 69k bunny: dipole at 1920x1080 with 8
// and 32 probe rays per point, the walk with 1, 4 and 16 walks. A walk
// frame at 1080p takes minutes (16 walks), so the walk rows run at
// 480x270: the same camera and framing with 1/16 of the pixels, each
// against the plain frame of its own size.
#include "cli/bench_subsurface.hpp"

#include <cstdio>
#include <string>
#include <vector>

#include "cli/bench_rig.hpp"
#include "shadelab/error.hpp"
#include "shadelab/obj_load.hpp"
#include "shadelab/render.hpp"

namespace shadelab::cli {

namespace {

constexpr const char* marble_mtl = "models/marble.mtl";

struct SubsurfaceRow {
    int width, height;
    bool marble;  // false: the plain (opaque, untextured) bunny, the baseline
    SubsurfaceModel model;
    int samples;  // probe rays or walks per point
};

const SubsurfaceRow rows[] = {
    {1920, 1080, false, SubsurfaceModel::dipole, 0},  {1920, 1080, true, SubsurfaceModel::dipole, 8},
    {1920, 1080, true, SubsurfaceModel::dipole, 32},  {480, 270, false, SubsurfaceModel::walk, 0},
    {480, 270, true, SubsurfaceModel::walk, 1},       {480, 270, true, SubsurfaceModel::walk, 4},
    {480, 270, true, SubsurfaceModel::walk, 16},
};

// Frames of a row: a plain frame takes milliseconds, a marble one seconds.
constexpr int max_frames = 5;
constexpr double budget_ms = 3000;  // no more frames past this (once one is in)

struct RowTiming {
    TimingSummary ms;
    int frames = 0;
    uint64_t rays = 0;  // subsurface rays of the last frame (RenderStats::probe_rays)
};

// A warm-up frame with one sample per point (the BVH is built, the buffers
// sized: what the timed frames reuse), then frames until the budget.
RowTiming time_row(Scene& scene) {
    RenderContextPtr ctx = make_render_context();
    const int samples = scene.settings.subsurface_samples;
    scene.settings.subsurface_samples = 1;
    render_frame(scene, make_plan(scene), *ctx);
    scene.settings.subsurface_samples = samples;
    const EffectPlan plan = make_plan(scene);
    RowTiming t;
    std::vector<double> ms;
    double total = 0;
    while (static_cast<int>(ms.size()) < max_frames && (ms.empty() || total < budget_ms)) {
        RenderStats st;
        render_frame(scene, plan, *ctx, &st);
        ms.push_back(st.times.frame);
        total += st.times.frame;
        t.rays = st.probe_rays;
    }
    t.ms = summarize_times(ms);
    t.frames = static_cast<int>(ms.size());
    return t;
}

std::string row_name(const SubsurfaceRow& r) {
    return r.marble ? std::string("marble, ") + std::string(label(r.model)) : std::string("plain");
}

}  // namespace

void print_subsurface_table(const Mesh* bunny) {
    if (!bunny) {
        std::printf("\nsubsurface rows skipped: the bunny is absent\n");
        return;
    }
    std::vector<SharedTexture> textures;
    std::vector<std::string> warnings;
    Material marble;
    try {
        marble = load_material(marble_mtl, "", textures, &warnings);
    } catch (const InputError& e) {
        std::printf("\nsubsurface rows skipped: %s\n", e.what());
        return;
    }
    std::printf("\nshadelab bench, subsurface: bunny 69k, Blinn-Phong, 2 point lights, no shadows, 2 threads; "
                "marble = %s\n", marble_mtl);
    std::printf("%-9s %-16s %7s %26s %6s %9s %10s\n", "size", "model", "samples", "ms/frame (min-max)", "frames",
                "vs plain", "Mrays");
    double plain_ms = 0;
    for (const SubsurfaceRow& r : rows) {
        Scene scene = bench_scene(*bunny, r.width, r.height, Shading::phong, 2, false, 2);
        if (r.marble) {
            scene.mesh.materials = {marble};
            scene.mesh.textures = textures;
            scene.settings.subsurface = r.model;
            scene.settings.subsurface_samples = r.samples;
        }
        const RowTiming t = time_row(scene);
        if (!r.marble) plain_ms = t.ms.median;
        const std::string size = std::to_string(r.width) + "x" + std::to_string(r.height);
        std::printf("%-9s %-16s %7s %10.2f (%7.2f-%8.2f) %6d %8.1fx %10.2f\n", size.c_str(), row_name(r).c_str(),
                    r.marble ? std::to_string(r.samples).c_str() : "-", t.ms.median, t.ms.min, t.ms.max, t.frames,
                    plain_ms > 0 ? t.ms.median / plain_ms : 0.0, static_cast<double>(t.rays) * 1e-6);
        std::fflush(stdout);
    }
    std::printf("vs plain: the median over the plain bunny's of the same size; Mrays: the frame's subsurface rays "
                "(probe segments or walk flights, and the shadow rays they send), millions\n");
}

}  // namespace shadelab::cli
