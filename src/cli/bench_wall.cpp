// bench_wall.cpp — print_showcase_wall of bench_wall.hpp. The goal it
// checks: a 1080p PNG in at most 5 warm frames' time, everything counted.
#include "cli/bench_wall.hpp"

#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include <unistd.h>

#include "base/png.hpp"
#include "cli/stopwatch.hpp"
#include "shadelab/image.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene.hpp"
#include "shadelab/scene_file.hpp"

namespace shadelab::cli {

namespace {

struct WallRun {
    double load, first, write, total, warm;  // ms; warm: median of the frames after the first
    double encode;  // of write, the PNG's encoding alone, timed again after the run (not in total)
};

// One render in a fresh context, each part timed as render_command does;
// then `warm_frames` more frames of the same context.
WallRun one_run(const std::string& png, int warm_frames) {
    const Stopwatch whole;
    SceneDescription desc = parse_scene_file("models/showcase.scn");
    apply_statement(desc, "size 1920 1080", "bench", 1, "models");
    std::vector<std::string> warnings;
    const Scene scene = load_scene(desc, &warnings);
    const EffectPlan plan = make_plan(scene);
    RenderContextPtr ctx = make_render_context();
    WallRun r{};
    r.load = whole.ms();
    RenderStats st;
    const Image& image = render_frame(scene, plan, *ctx, &st);
    r.first = st.times.frame;
    const Stopwatch write;
    write_png(png, image, plan.threads);
    r.write = write.ms();
    r.total = whole.ms();
    const Stopwatch encode;
    (void)encode_png(image, plan.threads);
    r.encode = encode.ms();
    std::vector<double> warm;
    for (int f = 0; f < warm_frames; ++f) {
        render_frame(scene, plan, *ctx, &st);
        warm.push_back(st.times.frame);
    }
    r.warm = summarize_times(warm).median;
    return r;
}

double median_of(const std::vector<WallRun>& runs, double WallRun::*field) {
    std::vector<double> v;
    for (const WallRun& r : runs) v.push_back(r.*field);
    return summarize_times(v).median;
}

}  // namespace

void print_showcase_wall(bool quick) {
    namespace fs = std::filesystem;
    const std::string png = (fs::temp_directory_path() / ("shadelab-bench-" + std::to_string(::getpid()) + ".png")).string();
    const int runs = quick ? 3 : 7;
    std::vector<WallRun> all;
    for (int i = 0; i < runs; ++i) all.push_back(one_run(png, 5));
    std::error_code ec;
    fs::remove(png, ec);
    const double total = median_of(all, &WallRun::total), warm = median_of(all, &WallRun::warm);
    std::printf("\nshadelab bench: one render of models/showcase.scn at 1920x1080 as `shadelab render` does it, "
                "in process; medians of %d runs (ms)\n", runs);
    std::printf("%8s %12s %14s %10s %8s %12s %12s\n", "load", "first frame", "encode+write", "(encode)", "total",
                "warm frame", "total/warm");
    std::printf("%8.2f %12.2f %14.2f %10.2f %8.2f %12.2f %11.1fx\n", median_of(all, &WallRun::load),
                median_of(all, &WallRun::first), median_of(all, &WallRun::write), median_of(all, &WallRun::encode), total,
                warm, total / warm);
    std::printf("(encode): encode_png alone on the same image, timed after each run; the rest of encode+write is "
                "the file: temporary, write, fsync, rename over the last run's file\n");
    std::fflush(stdout);
}

}  // namespace shadelab::cli
