// bench_threads.cpp — print_scaling_table of bench_threads.hpp.
//
// One context per thread count, both warmed, then frames alternated
// (1, 2, 1, 2, ...): whatever else the machine does at a moment falls on
// both columns alike. Medians; the stage split is that of each column's
// median frame (rasterize and shade: the mean over the workers).
#include "cli/bench_threads.hpp"

#include <algorithm>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "cli/bench_rig.hpp"
#include "shadelab/error.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/obj_load.hpp"
#include "shadelab/render.hpp"

namespace shadelab::cli {

namespace {

struct Column {
    std::vector<std::pair<double, StageTimes>> frames;
    double median() const {
        std::vector<double> ms;
        for (const auto& f : frames) ms.push_back(f.first);
        return summarize_times(ms).median;
    }
    StageTimes median_stages() const {
        auto sorted = frames;
        std::sort(sorted.begin(), sorted.end(), [](auto& a, auto& b) { return a.first < b.first; });
        return sorted[sorted.size() / 2].second;
    }
};

void print_stages(const StageTimes& t) {
    std::printf("  %5.2f %5.2f %6.2f %6.2f", t.transform, t.clip, t.rasterize, t.shade);
}

// One row: `frames` frames per column, alternated.
void scaling_row(const std::string& name, const Mesh& mesh, int frames) {
    const auto rig = [&mesh](int threads) { return bench_scene(mesh, 1920, 1080, Shading::phong, 2, false, threads); };
    const Scene scenes[2] = {rig(1), rig(2)};
    const EffectPlan plans[2] = {make_plan(scenes[0]), make_plan(scenes[1])};
    RenderContextPtr ctx[2] = {make_render_context(), make_render_context()};
    Column col[2];
    for (int c = 0; c < 2; ++c) render_frame(scenes[c], plans[c], *ctx[c]);  // warm-up
    for (int f = 0; f < frames; ++f)
        for (int c = 0; c < 2; ++c) {
            RenderStats st;
            render_frame(scenes[c], plans[c], *ctx[c], &st);
            col[c].frames.push_back({st.times.frame, st.times});
        }
    const double one = col[0].median(), two = col[1].median();
    std::printf("%-22s %9zu %8.2f %8.2f %6.2fx", name.c_str(), mesh.triangles.size(), one, two, one / two);
    print_stages(col[0].median_stages());
    std::printf("  |");
    print_stages(col[1].median_stages());
    std::printf("\n");
    std::fflush(stdout);
}

}  // namespace

void print_scaling_table(bool quick) {
    std::printf("\nScaling: 1920x1080, Phong, Blinn-Phong, 2 point lights; 1 and 2 threads, frames alternated, "
                "medians (ms); goal: 2 threads >= 1.8x\n");
    std::printf("%-22s %9s %8s %8s %7s  %-28s  | %s\n", "scene", "tris", "1 thread", "2 thr", "ratio",
                "1 thread: xform clip raster shade", "2 threads: xform clip raster shade");
    const int frames = quick ? 7 : 21;
    scaling_row("full-image triangle", full_image_triangle(), frames);
    Mesh koala;
    if (load_bench_model("../shared/models/koala/koala.obj", "koala row", koala)) scaling_row("koala 100k, fitted", koala, frames);
    scaling_row("sphere 2M", make_uv_sphere_with_about(2000000), quick ? 5 : 11);
}

}  // namespace shadelab::cli
