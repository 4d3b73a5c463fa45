// subsurface_knob.cpp — knob 11 of the accuracy report (subsurface_knob.hpp).
//
// The scenes are scene-file text through the public parser and loader, so
// the knob renders exactly what `shadelab render` would: the same MTL
// keys, the same `subsurface` statements.
#include "report/subsurface_knob.hpp"

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "shadelab/scene_file.hpp"

namespace shadelab {

namespace {

struct KnobModel {
    const char* name;      // in the labels and the plot's series
    const char* obj;       // the mesh (fitted into the unit sphere)
    const char* material;  // the MTL binding that gives it a medium
};
const KnobModel knob_models[] = {{"marble bunny", subsurface_knob_bunny, "models/marble.mtl"},
                                 {"skin Suzanne", subsurface_knob_suzanne, "models/skin.mtl:skin1"}};

// One model seen from the front, a light behind it (up and a little to the
// right) and one at its right side: most of what the camera sees is either
// lit at a grazing angle or lit only through the medium. Two-sided: the
// bunny's base has holes and Suzanne's eyes are open.
std::string scene_text(const KnobModel& m, int side) {
    const std::string size = std::to_string(side);
    return "size " + size + " " + size + "\n" +
           "background 0.05 0.05 0.1\n"
           "camera eye 0 0.1 3 target 0 0 0 up 0 1 0 fov 40 near 0.1 far 100\n"
           "model " + m.obj + " fit material " + m.material + "\n" +
           "ambient 0.02 0.02 0.02\n"
           "light point position 0.5 1.5 -3 intensity 14 14 14\n"
           "light point position 3 0.3 0.5 intensity 9 8.6 8.2\n"
           "shading phong\n"
           "reflection blinn\n"
           "shadows on\n"
           "two-sided on\n";
}

Scene knob_scene(const KnobModel& m, int side) {
    // No folder in the name: paths are relative to the working folder.
    const std::string where = std::string("report knob 11 (") + m.name + ")";
    std::vector<std::string> warnings;  // a clean mesh and MTL: none expected, none that matter here
    return load_scene(parse_scene_text(scene_text(m, side), where), &warnings);
}

// The settings of one model, cheapest first (as measured, on both models),
// so that the model's line in the plot runs from left to right: one line
// per model, as its legend has room for two.
struct Step {
    const char* model;
    int samples;  // probe rays or walks per point (0: none, diffuse)
};
constexpr Step steps[] = {{"diffuse", 0}, {"burley", 8},  {"dipole", 8}, {"walk", 1},
                          {"burley", 32}, {"dipole", 32}, {"walk", 4}};

std::string step_label(const Step& s) {
    if (s.samples == 0) return s.model;
    const std::string n = std::to_string(s.samples);
    if (std::string_view(s.model) == "walk") return std::string("walk, ") + n + (s.samples == 1 ? " walk" : " walks");
    return std::string(s.model) + ", " + n + " probes";
}

void add_settings(Knob& k, int variant) {
    const std::string model = knob_models[variant].name;
    for (const Step& s : steps) {
        std::string statements = std::string("subsurface ") + s.model;
        if (s.samples > 0) statements += "; subsurface-samples " + std::to_string(s.samples);
        k.settings.push_back({model + ": " + step_label(s), variant, statements, double(s.samples), model});
    }
}

std::string missing_models() {
    std::string missing;
    for (const KnobModel& m : knob_models)
        if (!std::filesystem::is_regular_file(m.obj)) missing += (missing.empty() ? "" : ", ") + std::string(m.obj);
    return missing;
}

}  // namespace

Knob subsurface_knob(int side) {
    const std::string px = std::to_string(side);
    const std::string walks = std::to_string(subsurface_reference_walks);
    Knob k;
    k.name = "11. Subsurface model: diffuse / dipole / burley / walk (marble bunny, skin Suzanne; " + px + "×" + px +
             ", lit from behind and the side)";
    k.reference = "the same scene with the volumetric random walk at " + walks +
                  " walks per point (`subsurface walk; subsurface-samples " + walks +
                  "`); its own Monte Carlo noise (fireflies included) is part of every error";
    k.scene = [side](int v) { return knob_scene(knob_models[v], side); };
    add_settings(k, 0);
    add_settings(k, 1);
    k.reference_scene = -1;  // each model against its own walk
    k.reference_statements = "subsurface walk; subsurface-samples " + walks;
    // A walk frame takes seconds: three timed frames at most.
    k.max_frames = 3;
    const std::string missing = missing_models();
    if (!missing.empty()) k.unavailable = missing + " absent";
    return k;
}

}  // namespace shadelab
