// bench_floor.cpp — the llvmpipe floor rows of `shadelab bench` (1920x1080,
// Blinn-Phong, 2 point lights, 2 threads) on their own, for comparing two
// builds: it links only the public API, so the same source builds against
// an old and a new lib/libshadelab.a, and tests/bench/floor_ab.sh
// alternates the two binaries in one run.
//
//   bin/bench-floor [-n FRAMES] [-t THREADS] [--cpu] [ROW...]
//   ROW: an index into floor_scenes()
//   (0 full-image Phong, 1 full-image flat, 2 sphere 2k, 3 50k, 4 500k,
//   5 2M, 6 2M culled, 7 bunny; default: all)
//
// Prints one line per row: "<row> <median ms> <xform> <clip> <raster> <shade>"
// (the stage times of the median frame). With --cpu the first figure is the
// process CPU time per frame instead: with -t 1 that is the work alone,
// which time spent waiting for a core on a busy machine does not inflate
// (with 2 threads it would count the pool's spinning too). The scenes are bench.cpp's, from
// the same header (cli/bench_rig.hpp).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "cli/bench_rig.hpp"
#include "frame_timer.hpp"
#include "shadelab/render.hpp"

using namespace shadelab;

namespace {

void time_row(int index, const cli::FloorScene& row, size_t min_frames, int threads, bool cpu) {
    const Scene scene = cli::bench_scene(row.mesh(), 1920, 1080, row.shading, 2, row.cull, threads);
    std::vector<StageTimes> frames = bench::time_frames(scene, min_frames, 60, cpu);
    std::sort(frames.begin(), frames.end(), [](const StageTimes& a, const StageTimes& b) { return a.frame < b.frame; });
    const StageTimes& m = frames[frames.size() / 2];
    std::printf("%d %.3f %.2f %.2f %.2f %.2f\n", index, m.frame, m.transform, m.clip, m.rasterize, m.shade);
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<int> rows;
    size_t min_frames = 5;
    int threads = 2;
    bool cpu = false;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "-n") == 0 && i + 1 < argc) min_frames = std::max(1, std::atoi(argv[++i]));
        else if (std::strcmp(argv[i], "-t") == 0 && i + 1 < argc) threads = std::max(1, std::atoi(argv[++i]));
        else if (std::strcmp(argv[i], "--cpu") == 0) cpu = true;
        else rows.push_back(std::atoi(argv[i]));
    }
    // The bunny is loaded only when its row is asked for (or all rows are).
    const bool want_bunny = rows.empty() || std::find(rows.begin(), rows.end(), 7) != rows.end();
    Mesh bunny_mesh;
    const bool have_bunny = want_bunny && cli::load_bench_bunny(bunny_mesh);
    const cli::MeshMaker bunny = [&bunny_mesh] { return bunny_mesh; };
    const std::vector<cli::FloorScene> scenes = cli::floor_scenes(have_bunny ? &bunny : nullptr);
    if (rows.empty())
        for (int i = 0; i < static_cast<int>(scenes.size()); ++i) rows.push_back(i);
    for (const int r : rows) {
        if (r < 0 || r >= static_cast<int>(scenes.size())) {
            std::fprintf(stderr, "bench-floor: no row %d (0..%zu)\n", r, scenes.size() - 1);
            return 2;
        }
        time_row(r, scenes[r], min_frames, threads, cpu);
    }
    return 0;
}
