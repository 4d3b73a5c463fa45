// cli_flags.hpp — the table of command-line flags and the checks on their
// values. One table drives parsing (parse_args.cpp) and --help, and every
// scene flag becomes the scene-file statement it stands for, handed to the
// scene parser, so the CLI and the `.scn` format cannot drift apart.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "shadelab/scene.hpp"

namespace shadelab::cli {

enum class FlagKind { output, explain, frames, no_timing, diff, quiet, help, material, scene };

// A flag's value has a fixed shape: groups separated by ':', each of a
// fixed number of fields separated by `sep` (',' or the 'x' of WxH). The
// shape is checked before the value becomes a statement, so that blanks,
// '#', quotes or a stray separator cannot change what the statement says.
// A scene flag's groups then become
// "<statement> <kw[0]> <group 0> <kw[1]> <group 1> ..." with fields as tokens.
struct Flag {
    const char* name;
    const char* value;  // nullptr: a switch
    FlagKind kind;
    const char* statement;                 // scene statement (kind == scene)
    std::vector<const char*> keywords;     // inserted before each ':' group
    std::vector<int> fields;               // fields per ':' group (empty: no value, or -o taken as is)
    char sep;                              // between the fields of a group
    const char* help;
};

const std::vector<Flag>& cli_flags();
const Flag* find_flag(std::string_view name);  // nullptr: not a flag ("-h" is --help)

// The value of `f` as its groups of fields, or a usage error naming the
// flag, the value and what is wrong with its shape.
std::vector<std::vector<std::string>> checked_fields(const Flag& f, const std::string& value);

// "--light point:1,2,3:4,5,6" -> "light point position 1 2 3 intensity 4 5 6"
std::string flag_to_statement(const Flag& f, const std::string& value);

// compare --fresnel none,schlick,exact | all, --light-samples 1,4,16,
// --max-depth 0,1,2,4, --subsurface diffuse,walk | all (diffuse, dipole,
// burley, walk), --subsurface-samples 1,8,64: a list of values for one
// knob is a sweep.
bool is_sweep(const Flag& f, const std::string& value);
std::vector<std::string> sweep_values(const Flag& f, const std::string& value);
std::string sweep_label(const std::string& flag, const std::string& value);

// Applies one scene flag's statement; its errors are usage errors (exit 2).
void apply_flag_statement(SceneDescription& desc, const std::string& flag, const std::string& stmt);

}  // namespace shadelab::cli
