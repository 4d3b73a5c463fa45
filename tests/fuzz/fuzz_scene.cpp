// fuzz_scene.cpp — libFuzzer target for the `.scn` parser (parse_scene_text).
//
// Any input must either parse into settings that keep every documented
// invariant, or throw InputError with a one-line message. Anything else (a
// crash, a sanitizer report, a leak, another exception, a broken invariant)
// is a finding: the target aborts so libFuzzer keeps the input.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "shadelab/error.hpp"
#include "shadelab/scene_file.hpp"

namespace {

using namespace shadelab;

[[noreturn]] void broken(const char* what) {
    std::fprintf(stderr, "fuzz_scene: invariant broken: %s\n", what);
    std::abort();
}

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool nonnegative(const glm::vec3& v) { return v.x >= 0.0f && v.y >= 0.0f && v.z >= 0.0f; }

// What a parsed description promises its consumers (scene_file.hpp, scene.hpp).
void check(const SceneDescription& d) {
    const RenderSettings& s = d.settings;
    if (s.width < 1 || s.width > max_image_side || s.height < 1 || s.height > max_image_side) broken("image size");
    if (s.threads < 0) broken("threads");
    if (!finite(s.background) || !nonnegative(s.background)) broken("background");
    if (!finite(s.ambient) || !nonnegative(s.ambient)) broken("ambient");
    const Camera& c = s.camera;
    if (!finite(c.eye) || !finite(c.target) || !finite(c.up)) broken("camera vectors");
    if (!(c.fov_deg > 0.0 && c.fov_deg < 180.0)) broken("fov");
    if (!(c.near > 0.0 && c.far > c.near && std::isfinite(c.far))) broken("near/far");
    for (const PointLight& l : s.point_lights)
        if (!finite(l.position) || !finite(l.intensity) || !nonnegative(l.intensity)) broken("point light");
    for (const DirectionalLight& l : s.directional_lights) {
        if (!finite(l.direction) || !finite(l.radiance) || !nonnegative(l.radiance)) broken("directional light");
        if (std::fabs(glm::length(l.direction) - 1.0f) > 1e-4f) broken("light direction not unit");
    }
    for (const ModelRef& m : d.models) {
        if (m.path.empty()) broken("empty model path");
        for (int col = 0; col < 4; ++col)
            for (int row = 0; row < 4; ++row)
                if (!std::isfinite(m.placement.transform[col][row])) broken("model transform");
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        check(parse_scene_text(text, "fuzz/in.scn"));
    } catch (const InputError& e) {
        const std::string_view what = e.what();
        for (const char ch : what)
            if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) broken("error message has a control byte");
        if (!what.starts_with("fuzz/in.scn")) broken("error message does not name the file");
    }
    return 0;
}
