// scene.cpp — label parsing, the default light rig and scene loading
// (models merged into one world-space mesh; the automatic camera is
// framing.cpp's).
#include "shadelab/scene.hpp"
#include "shadelab/geometry.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <filesystem>

#include "shadelab/error.hpp"
#include "shadelab/limits.hpp"
#include "shadelab/obj_load.hpp"
#include "base/basics.hpp"
#include "scene/framing.hpp"
#include "scene/lights.hpp"
#include "scene/tangent_frame.hpp"

namespace shadelab {

namespace {

template <typename Enum, size_t N>
std::optional<Enum> parse_label(const std::array<std::string_view, N>& labels, std::string_view word) {
    for (size_t i = 0; i < N; ++i)
        if (labels[i] == word) return static_cast<Enum>(i);
    return std::nullopt;
}


glm::dvec3 centre_of(const Bounds& b) { return 0.5 * (b.min + b.max); }

// One light of the rig, in the unit frame of the benchmark camera:
// +X right, +Y up, +Z towards the viewer; the model's centre at the origin.
struct RigLight {
    glm::dvec3 offset;
    glm::dvec3 intensity;
};

// Classic three-point lighting for a unit-size model seen from (0,0,3):
//  key  — the main light, upper right in front, warm, brightest;
//  fill — lower and opposite the key, cool and dim, softens key shadows;
//  rim  — behind and above, separates the silhouette from the background.
// Irradiance at the origin (inverse-square, I/d^2): key 14/27 = 0.52,
// fill about 4/21 = 0.19, rim 7/33 = 0.21, so the key dominates.
constexpr RigLight rig[] = {
    {{3.0, 3.0, 3.0}, {14.0, 13.0, 12.0}},   // key
    {{-4.0, 1.0, 2.0}, {3.0, 4.0, 6.0}},     // fill
    {{1.0, 4.0, -4.0}, {7.0, 7.0, 7.5}},     // rim
};

// Everything positioned in world space, moved by -by (the scene's world
// origin moved to `by`).
void shift_world(RenderSettings& s, const glm::dvec3& by) {
    s.camera.eye -= by;
    s.camera.target -= by;
    for (PointLight& l : s.point_lights) l.position = glm::vec3(glm::dvec3(l.position) - by);
    for (AreaLight& l : s.area_lights) {
        l.corner = glm::vec3(glm::dvec3(l.corner) - by);
        l.center = glm::vec3(glm::dvec3(l.center) - by);
    }
}

}  // namespace

std::optional<Shading> parse_shading(std::string_view word) {
    return parse_label<Shading>(shading_labels, word);
}

std::optional<Reflection> parse_reflection(std::string_view word) {
    return parse_label<Reflection>(reflection_labels, word);
}

std::optional<FresnelModel> parse_fresnel(std::string_view word) {
    return parse_label<FresnelModel>(fresnel_labels, word);
}

std::optional<Interpolation> parse_interpolation(std::string_view word) {
    return parse_label<Interpolation>(interpolation_labels, word);
}

std::optional<UpAxis> parse_up_axis(std::string_view word) { return parse_label<UpAxis>(up_axis_labels, word); }

std::optional<SubsurfaceModel> parse_subsurface(std::string_view word) {
    return parse_label<SubsurfaceModel>(subsurface_labels, word);
}

// The rig follows the camera: its offsets are in the camera's frame (right,
// up, back) around the target, scaled by s = |eye - target| / 3 so that a
// scene framed like the benchmark (distance 3) gets the offsets as written.
// Intensities scale by s^2 so the irradiance at the target is the same at
// every scale (inverse-square law). Replaces any lights already present;
// `lights_given` stays false: these lights are the default, not the user's.
void add_default_lights(RenderSettings& settings) {
    const Camera& cam = settings.camera;
    glm::dvec3 right{1.0, 0.0, 0.0}, up{0.0, 1.0, 0.0}, back{0.0, 0.0, 1.0};
    glm::dvec3 centre{0.0};  // a broken camera falls back to the benchmark frame
    double scale = 1.0;
    const glm::dvec3 view = cam.eye - cam.target;
    const double dist = glm::length(view);
    if (all_finite(cam.eye) && all_finite(cam.target) && std::isfinite(dist) && dist > 0.0) {
        const glm::dvec3 b = view / dist;
        const glm::dvec3 r = glm::cross(cam.up, b);  // right = up x back (right-handed camera frame)
        const double rl = glm::length(r);
        if (std::isfinite(rl) && rl > 1e-12) {
            back = b;
            right = r / rl;
            up = glm::cross(back, right);  // true up, orthogonal to both
            centre = cam.target;
            scale = dist / 3.0;
        }
    }
    // Guard the float conversion: a huge scene must not turn into Inf.
    const double intensity_scale = std::min(scale * scale, static_cast<double>(FLT_MAX) / 16.0);
    settings.point_lights.clear();
    settings.directional_lights.clear();
    for (const RigLight& l : rig) {
        const glm::dvec3 world =
            centre + scale * (l.offset.x * right + l.offset.y * up + l.offset.z * back);
        PointLight p;
        p.position = glm::vec3(glm::clamp(world, -static_cast<double>(FLT_MAX), static_cast<double>(FLT_MAX)));
        p.intensity = glm::vec3(l.intensity * intensity_scale);
        settings.point_lights.push_back(p);
    }
}

MaterialBinding parse_material_binding(std::string_view text, const std::string& base_dir) {
    MaterialBinding b;
    std::string_view path = text;
    for (const std::string_view ext : {".mtl:", ".MTL:"}) {
        const size_t at = text.rfind(ext);
        if (at != std::string_view::npos && at + ext.size() <= text.size()) {
            path = text.substr(0, at + ext.size() - 1);
            b.name = std::string(text.substr(at + ext.size()));
            break;
        }
    }
    const std::filesystem::path p{std::string(path)};
    b.mtl_path = p.is_relative() && !base_dir.empty() && !path.empty() ? (std::filesystem::path(base_dir) / p).string()
                                                                        : p.string();
    return b;
}

namespace {

// `model ... material FILE.mtl[:NAME]`: the MTL's material replaces every
// material of the model (its textures come with it).
void bind_material(Mesh& part, const ModelRef& ref, std::vector<std::string>* warnings) {
    std::vector<SharedTexture> textures;
    Material m = load_material(ref.material.mtl_path, ref.material.name, textures, warnings);
    part.materials.assign(1, std::move(m));
    part.textures = std::move(textures);
    std::fill(part.material_of.begin(), part.material_of.end(), 0u);
}

}  // namespace

Scene load_scene(const SceneDescription& desc, std::vector<std::string>* warnings) {
    const std::string where = !desc.source_file.empty() ? desc.source_file
                              : !desc.models.empty()    ? desc.models.front().source_file
                                                        : std::string("scene");
    if (desc.models.empty())
        throw InputError(where, 0, "the scene has no models (add a 'model path.obj' statement)");

    // Limits (limits.hpp): the image alone before any model is read, the
    // whole render after each model is merged; both before the frame allocates.
    check_render_limits(desc.settings, 0, 0, where);
    Scene scene;
    scene.settings = desc.settings;
    WorldOrigin origin;
    for (const ModelRef& ref : desc.models) {
        Mesh part;
        try {
            part = load_obj(ref.path, ref.placement, warnings, &origin);
            if (ref.material.given()) bind_material(part, ref, warnings);
        } catch (const InputError& e) {
            // Name the scene line too, so a user knows which `model` failed.
            if (ref.source_line <= 0) throw;
            throw InputError(ref.source_file, ref.source_line, std::string("model: ") + e.what());
        }
        append_mesh(scene.mesh, part);
        check_render_limits(scene.settings, scene.mesh.positions.size(), scene.mesh.triangles.size(), where);
    }
    if (scene.mesh.triangles.empty())
        throw InputError(where, 0, "the scene's models have no triangles");

    // Camera and lights move with the world origin, in double (WorldOrigin).
    scene.world_origin = origin.at;
    if (origin.at != glm::dvec3(0.0)) shift_world(scene.settings, origin.at);
    if (!scene.settings.camera_given) {
        // The sphere around the box centre through the farthest vertex: tighter
        // than the box's own sphere, so a fitted model (every vertex within the
        // unit sphere) gets exactly the benchmark camera.
        const Bounds b = mesh_bounds(scene.mesh);
        const glm::dvec3 c = centre_of(b);
        double r2 = 0.0;
        for (const glm::vec3& p : scene.mesh.positions) {
            const glm::dvec3 d = glm::dvec3(p) - c;
            r2 = std::max(r2, glm::dot(d, d));
        }
        scene.settings.camera = frame_sphere(c, std::sqrt(r2), view_axes(b, scene.settings.up_axis));
    }
    if (!scene.settings.lights_given) add_default_lights(scene.settings);
    // The scene file's rect/disk lights get geometry after the mesh lights
    // are found, so that they are not taken for mesh lights too.
    const size_t scene_lights = scene.settings.area_lights.size();
    add_mesh_lights(scene, warnings, where);
    add_light_geometry(scene, scene_lights);
    bool anisotropic = false;
    for (const Material& m : scene.mesh.materials) anisotropic |= m.aniso > 0.0f;
    if (anisotropic) scene.mesh.tangents = vertex_tangents(scene.mesh);
    bool normal_mapped = false;
    for (const Material& m : scene.mesh.materials) normal_mapped |= m.norm.present();
    if (normal_mapped) scene.mesh.tangent_frames = vertex_tangent_frames(scene.mesh);
    return scene;
}

}  // namespace shadelab
