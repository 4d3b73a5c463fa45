// cli.hpp — the parsed command line (Params) and the commands that read it.
//
// argv is parsed once, by parse_args, into one plain Params; every later
// phase (--help, render, compare, bench, report) reads only that struct.
#pragma once
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace shadelab::cli {

// Bad usage (exit 2), as opposed to bad input (InputError, exit 1).
struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// One value of a compare sweep (compare --fresnel none,schlick,exact).
struct SweepStep {
    std::string label;      // the panel's label, e.g. "16 samples"
    std::string statement;  // the scene statement that sets the knob, already checked
};

struct Params {
    std::string command;  // render | compare | bench | report (empty with --help alone)
    std::string input;
    // render/compare: the PNG; report: the folder. Resolved by parse_args
    // (out/<input name>[-compare].png, out/report) when -o is not given.
    std::string output;
    bool explain = false, timing = true, diff = false, quiet = false, help = false, quick = false;
    int frames = 0;
    bool load_only = false;  // bench --load: only the loading table (bench_load.hpp)
    // (flag, statement): each scene flag as the scene-file statement it stands
    // for, checked on a scratch scene, applied in order to the input's scene.
    std::vector<std::pair<std::string, std::string>> scene_statements;
    std::string material;    // --material FILE.mtl[:NAME] (empty: none)
    std::string sweep_flag;  // compare over one knob: "--fresnel" and the like (empty: no sweep)
    std::vector<SweepStep> sweep;
};

std::string help_text();
Params parse_args(int argc, char** argv);

int run_render(const Params& params);   // render_command.cpp
int run_compare(const Params& params);  // compare_command.cpp
int run_bench(const Params& params);    // bench.cpp: `shadelab bench` (make bench)
int run_report(const Params& params);   // report_command.cpp: `shadelab report` (make report)

}  // namespace shadelab::cli
