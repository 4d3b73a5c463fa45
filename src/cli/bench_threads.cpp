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
void scaling_row(const std::string& name, const Mesh& mesh, const BenchRig& rig, int frames) {
    const Scene scenes[2] = {rig(mesh, 1), rig(mesh, 2)};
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

bool load_koala(Mesh& koala) {
    std::vector<std::string> warnings;
    try {
        koala = load_obj("../shared/models/koala/koala.obj", ModelPlacement{true, glm::dmat4(1.0)}, &warnings);
        return true;
    } catch (const InputError& e) {
        std::fprintf(stderr, "bench: %s (koala row skipped)\n", e.what());
        return false;
    }
}

}  // namespace

void print_scaling_table(bool quick, const BenchRig& rig, const Mesh& full) {
    std::printf("\nScaling: 1920x1080, Phong, Blinn-Phong, 2 point lights; 1 and 2 threads, frames alternated, "
                "medians (ms); goal: 2 threads >= 1.8x\n");
    std::printf("%-22s %9s %8s %8s %7s  %-28s  | %s\n", "scene", "tris", "1 thread", "2 thr", "ratio",
                "1 thread: xform clip raster shade", "2 threads: xform clip raster shade");
    const int frames = quick ? 7 : 21;
    scaling_row("full-image triangle", full, rig, frames);
    Mesh koala;
    if (load_koala(koala)) scaling_row("koala 100k, fitted", koala, rig, frames);
    scaling_row("sphere 2M", make_uv_sphere_with_about(2000000), rig, quick ? 5 : 11);
}

}  // namespace shadelab::cli
