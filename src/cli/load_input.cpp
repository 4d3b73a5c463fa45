// load_input.cpp — load_input of load_input.hpp.
#include "cli/load_input.hpp"

#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "cli/cli_flags.hpp"
#include "cli/stopwatch.hpp"
#include "shadelab/error.hpp"
#include "shadelab/scene_file.hpp"

namespace shadelab::cli {

namespace {

bool ends_with(const std::string& s, std::string_view suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

SceneDescription describe(const Params& p) {
    SceneDescription desc;
    if (ends_with(p.input, ".scn")) desc = parse_scene_file(p.input);
    else if (ends_with(p.input, ".obj") || ends_with(p.input, ".OBJ")) desc = describe_lone_obj(p.input);
    else throw InputError(p.input, 0, "unknown input type (expected .obj or .scn)");
    bool cli_lights = false;
    for (const auto& [flag, stmt] : p.scene_statements) {
        if (flag == "--light" && !cli_lights) {
            clear_lights(desc.settings);  // CLI lights replace the scene's
            cli_lights = true;
        }
        // Checked on a scratch scene by parse_args; applied here to the real
        // one, where it can still clash with the file (aa against size).
        apply_flag_statement(desc, flag, stmt);
    }
    // --material binds to every model (relative to the working folder).
    if (!p.material.empty())
        for (ModelRef& m : desc.models) m.material = parse_material_binding(p.material, "");
    return desc;
}

}  // namespace

Scene load_input(const Params& params, double* load_ms) {
    const Stopwatch watch;
    const SceneDescription desc = describe(params);
    std::vector<std::string> warnings;
    Scene scene = load_scene(desc, &warnings);
    *load_ms = watch.ms();
    if (!params.quiet)
        for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", printable(w).c_str());
    return scene;
}

}  // namespace shadelab::cli
