// compare_command.cpp — `shadelab compare`: the labelled sheet (flat /
// Gouraud / Phong shading x Phong / Blinn-Phong reflection), or one knob
// swept (compare --fresnel all, --subsurface all) when the command line
// gave a list.
#include <cstdio>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "cli/cli_flags.hpp"
#include "cli/load_input.hpp"
#include "shadelab/scene_file.hpp"
#include "shadelab/sheet.hpp"

namespace shadelab::cli {

namespace {

// Each step's statement applied to the loaded scene's settings, so a sweep
// changes the one knob and keeps everything the input and flags set.
std::vector<SweepValue> sweep_settings(const Params& p, const Scene& scene) {
    std::vector<SweepValue> values;
    for (const SweepStep& step : p.sweep) {
        SceneDescription d;
        d.settings = scene.settings;
        apply_flag_statement(d, p.sweep_flag, step.statement);
        values.push_back({step.label, d.settings});
    }
    return values;
}

// A subsurface sweep of a scene without a medium draws the same panel
// again and again: most likely the wrong input (or a missing MTL).
void warn_if_no_medium(const Params& p, const Scene& scene) {
    if (p.quiet || p.sweep_flag.rfind("--subsurface", 0) != 0) return;
    for (const Material& m : scene.mesh.materials)
        if (m.subsurface.present) return;
    std::fprintf(stderr, "warning: %s: no material has a subsurface medium, so every %s panel is the same\n",
                 p.input.c_str(), p.sweep_flag.c_str());
}

}  // namespace

int run_compare(const Params& p) {
    double load_ms = 0;  // compare prints no stage times: the panels carry their own
    const Scene scene = load_input(p, &load_ms);
    warn_if_no_medium(p, scene);
    CompareOptions co;
    co.timing = p.timing;
    co.diff = p.diff;
    std::vector<PanelResult> panels;
    const std::vector<SweepValue> values = sweep_settings(p, scene);
    const Image sheet = values.empty() ? compare_sheet(scene, co, &panels)
                                       : sweep_sheet(scene, p.sweep_flag.substr(2), values, co, &panels);
    write_png(p.output, sheet);
    if (!p.quiet) {
        for (const PanelResult& panel : panels) std::printf("  %s\n", panel.label.c_str());
        std::printf("wrote %s (%dx%d)\n", p.output.c_str(), sheet.width, sheet.height);
    }
    return 0;
}

}  // namespace shadelab::cli
