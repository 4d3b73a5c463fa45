// parse_args.cpp — argv into one Params, in phases: the command word, then
// each argument by the command's own rules, then the checks that need the
// whole line. Everything a later phase reads is decided here, so a usage
// error (exit 2) is reported before any input file is read.
#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "cli/cli_flags.hpp"
#include "shadelab/scene.hpp"

namespace shadelab::cli {

namespace {

using Args = std::vector<std::string>;

// The command word; false when the first word asks for --help.
bool parse_command(const Args& args, Params& p) {
    if (args.empty()) throw UsageError("missing command (render, compare, bench or report); see --help");
    const std::string& first = args[0];
    if (first == "--help" || first == "-h" || first == "help") {
        p.help = true;
        return false;
    }
    p.command = first;
    if (p.command != "render" && p.command != "compare" && p.command != "bench" && p.command != "report")
        throw UsageError("unknown command '" + p.command + "' (render, compare, bench or report); see --help");
    return true;
}

// bench takes only --quick, --load (and --help).
void parse_bench_arg(const std::string& arg, Params& p) {
    if (arg == "--quick") p.quick = true;
    else if (arg == "--load") p.load_only = true;
    else if (arg == "--help" || arg == "-h") p.help = true;
    else throw UsageError("bench: unknown argument '" + arg + "'");
}

// report takes --quick, --quiet, -o DIR (and --help); returns the index of
// the last argument used.
size_t parse_report_arg(const Args& args, size_t i, Params& p) {
    const std::string& arg = args[i];
    if (arg == "--quick") {
        p.quick = true;
    } else if (arg == "--quiet") {
        p.quiet = true;
    } else if (arg == "-o") {
        if (i + 1 >= args.size() || args[i + 1].empty()) throw UsageError("report: -o needs a folder");
        p.output = args[++i];
    } else if (arg == "--help" || arg == "-h") {
        p.help = true;
    } else {
        throw UsageError("report: unknown argument '" + arg + "'");
    }
    return i;
}

int parse_frames(const Flag& f, const std::string& value) {
    checked_fields(f, value);  // strtol alone would skip leading blanks
    char* end = nullptr;
    const long n = std::strtol(value.c_str(), &end, 10);
    if (value.empty() || *end || n < 1 || n > 100000)
        throw UsageError("--frames: expected a whole number from 1 to 100000, got '" + value + "'");
    return static_cast<int>(n);
}

// A scene flag's statement, checked on a scratch scene so that a bad value
// is reported as bad usage before any input file is read.
std::string checked_statement(const Flag& f, const std::string& value) {
    std::string stmt = flag_to_statement(f, value);
    SceneDescription scratch;
    apply_flag_statement(scratch, f.name, stmt);
    return stmt;
}

// compare with a list of values for one knob: one checked step per value.
void add_sweep(const Flag& f, const std::string& value, Params& p) {
    if (!p.sweep_flag.empty())
        throw UsageError("compare sweeps one knob at a time: " + p.sweep_flag + " and " + f.name);
    p.sweep_flag = f.name;
    for (const std::string& v : sweep_values(f, value))
        p.sweep.push_back({sweep_label(p.sweep_flag, v), checked_statement(f, v)});
}

void apply_flag(const Flag& f, const std::string& value, Params& p) {
    switch (f.kind) {
        case FlagKind::output:
            // An empty -o would silently fall back to the default path.
            if (value.empty()) throw UsageError("-o needs a file name, got ''");
            p.output = value;
            break;
        case FlagKind::explain: p.explain = true; break;
        case FlagKind::no_timing: p.timing = false; break;
        case FlagKind::diff: p.diff = true; break;
        case FlagKind::quiet: p.quiet = true; break;
        case FlagKind::help: p.help = true; break;
        case FlagKind::frames: p.frames = parse_frames(f, value); break;
        case FlagKind::material:
            if (value.empty()) throw UsageError("--material needs an MTL file, got ''");
            p.material = value;
            break;
        case FlagKind::scene:
            if (p.command == "compare" && is_sweep(f, value)) add_sweep(f, value, p);
            else p.scene_statements.push_back({f.name, checked_statement(f, value)});
            break;
    }
}

// render and compare: the input, or a flag from the table and its value;
// returns the index of the last argument used.
size_t parse_render_arg(const Args& args, size_t i, Params& p) {
    const std::string& arg = args[i];
    if (arg.empty() || arg[0] != '-' || arg == "-") {
        if (!p.input.empty()) throw UsageError("more than one input: '" + p.input + "' and '" + arg + "'");
        p.input = arg;
        return i;
    }
    const Flag* f = find_flag(arg);
    if (!f) throw UsageError("unknown option '" + arg + "'; see --help");
    std::string value;
    if (f->value) {
        if (i + 1 >= args.size()) throw UsageError(std::string(f->name) + " needs a value: " + f->value);
        value = args[++i];
    }
    apply_flag(*f, value, p);
    return i;
}

// The checks that need the whole command line.
void check_params(const Params& p) {
    if (p.command != "bench" && p.command != "report" && p.input.empty())
        throw UsageError(p.command + ": missing INPUT (.obj or .scn)");
    // A flag the command would ignore is a mistake worth reporting.
    if (p.diff && p.command != "compare") throw UsageError("--diff goes with compare");
    if (!p.timing && p.command != "compare") throw UsageError("--no-timing goes with compare");
    if (p.explain && p.command != "render") throw UsageError("--explain goes with render");
    if (p.frames > 0 && p.command != "render") throw UsageError("--frames goes with render");
}

// out/<input name>.png (compare: out/<input name>-compare.png).
std::string default_image_path(const Params& p) {
    std::string stem = p.input;
    const size_t slash = stem.find_last_of('/');
    if (slash != std::string::npos) stem = stem.substr(slash + 1);
    const size_t dot = stem.find_last_of('.');
    if (dot != std::string::npos && dot > 0) stem = stem.substr(0, dot);
    return "out/" + stem + (p.command == "compare" ? "-compare" : "") + ".png";
}

void resolve_output(Params& p) {
    if (!p.output.empty() || p.command == "bench") return;
    p.output = p.command == "report" ? "out/report" : default_image_path(p);
}

}  // namespace

Params parse_args(int argc, char** argv) {
    Params p;
    const Args args(argv + 1, argv + std::max(argc, 1));
    if (!parse_command(args, p)) return p;
    for (size_t i = 1; i < args.size(); ++i) {
        if (p.command == "bench") parse_bench_arg(args[i], p);
        else if (p.command == "report") i = parse_report_arg(args, i, p);
        else i = parse_render_arg(args, i, p);
    }
    if (p.help) return p;
    check_params(p);
    resolve_output(p);
    return p;
}

}  // namespace shadelab::cli
