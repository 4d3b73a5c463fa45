// scene_file.hpp — the line-based `.scn` scene format and its CLI overrides.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "shadelab/scene.hpp"

namespace shadelab {

// Parses a scene file. Paths inside are relative to the scene file.
// Unknown statements, missing or extra numbers and bad values throw
// InputError with file:line.
SceneDescription parse_scene_file(const std::string& path);

// Parses scene text as if it came from `path` (for tests and fuzzing).
SceneDescription parse_scene_text(std::string_view text, const std::string& path);

// Applies one statement (one line of a scene file, without the newline) to
// `desc`. `file` and `line` name it in errors; relative model paths resolve
// against `base_dir`. The CLI turns each of its scene flags into such a
// statement, so the scene file and the CLI share one parser. A `light`
// statement from the CLI replaces the scene file's lights as a group: see
// `replace_lights`.
void apply_statement(SceneDescription& desc, std::string_view statement,
                     const std::string& file, int line, const std::string& base_dir);

// Drops every light gathered so far (the CLI calls this before its first
// --light, so CLI lights replace the scene's lights).
void clear_lights(RenderSettings& settings);

// A description for a lone OBJ: the model with `fit`, automatic camera,
// default lights.
SceneDescription describe_lone_obj(const std::string& obj_path);

}  // namespace shadelab
