// cli.hpp — what the command line parsed, shared by main.cpp and bench.cpp.
#pragma once
#include <string>
#include <utility>
#include <vector>

namespace shadelab::cli {

struct Options {
    std::string command;  // render | compare | bench
    std::string input;
    std::string output;   // render/compare: the PNG; report: the folder (default out/report)
    bool explain = false, timing = true, diff = false, quiet = false, help = false, bench_quick = false;
    int frames = 0;
    std::vector<std::pair<std::string, std::string>> scene_statements;  // (flag, statement)
    // compare over one knob: --fresnel none,schlick,exact and the like
    std::string sweep_flag;
    std::vector<std::pair<std::string, std::string>> sweep;  // (value, statement)
};

std::string help_text();
Options parse_args(int argc, char** argv);
int run(const Options& opt);
int run_bench(const Options& opt);
int run_report(const Options& opt);  // report.cpp: `shadelab report` (make report)

}  // namespace shadelab::cli
