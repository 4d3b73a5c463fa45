// bench_traced.cpp — the traced rows of `shadelab bench` ("sphere 2k +
// floor", 1920x1080, Phong, Blinn-Phong, 2 threads) on their own, for
// comparing two builds: it links only the public API, so the same source
// builds against an old and a new lib/libshadelab.a, and
// tests/bench/traced_ab.sh alternates the two binaries in one run.
//
//   bin/bench-traced [-n FRAMES] [-t THREADS] [ROW...]   ROW: plain hard rect soft glass (default: all)
//   FRAMES: at least this many timed frames (default 5) and ~400 ms
//   THREADS: render threads (default 2, the bench rows'); -t 1 for callgrind,
//   whose instruction counts then repeat exactly
//
// Prints one line per row: "<row> <median ms> <frames>". The scenes are
// bench.cpp's traced rows, from the same header (cli/bench_rig.hpp).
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

// bench.cpp's rig and traced rows (src/cli/bench_rig.hpp: header-only, public API).
Scene row_scene(const std::string& row, int threads) {
    Scene s = cli::bench_scene(cli::sphere_on_floor(), 1920, 1080, Shading::phong, 2, false, threads);
    cli::add_traced_effect(s, row);
    return s;
}

// Median frame ms over at least 5 frames and about 400 ms (bench.cpp's budget).
void time_row(const std::string& row, size_t min_frames, int threads) {
    const Scene scene = row_scene(row, threads);
    std::vector<double> ms;
    for (const StageTimes& t : bench::time_frames(scene, min_frames, 40, false)) ms.push_back(t.frame);
    std::printf("%s %.3f %zu\n", row.c_str(), summarize_times(ms).median, ms.size());
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> rows;
    size_t min_frames = 5;
    int threads = 2;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "-n") == 0 && i + 1 < argc) min_frames = std::max(1, std::atoi(argv[++i]));
        else if (std::strcmp(argv[i], "-t") == 0 && i + 1 < argc) threads = std::max(1, std::atoi(argv[++i]));
        else rows.push_back(argv[i]);
    }
    if (rows.empty()) rows = {"plain", "hard", "rect", "soft", "glass"};
    for (const std::string& r : rows) {
        if (r != "plain" && r != "hard" && r != "rect" && r != "soft" && r != "glass") {
            std::fprintf(stderr, "bench-traced: unknown row '%s' (plain hard rect soft glass)\n", r.c_str());
            return 2;
        }
        time_row(r, min_frames, threads);
    }
    return 0;
}
