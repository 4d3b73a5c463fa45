// scene.hpp — what to render: settings, camera, lights, models.
// One RenderSettings struct is filled by the scene file and then by the
// CLI flags (which override it), so both always agree.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/mesh.hpp"
#include "shadelab/placement.hpp"

namespace shadelab {

// An area light as the scene describes it (rect and disk lights of the
// scene file, triangle lights from emissive meshes); how it is sampled:
// src/scene/area_light.hpp.
enum class AreaShape { rect, disk, triangle };

struct AreaLight {
    AreaShape shape = AreaShape::rect;
    // rect: corner + s*edge1 + t*edge2 (s, t in [0,1]);
    // triangle: corner, corner+edge1, corner+edge2.
    glm::vec3 corner{0}, edge1{1, 0, 0}, edge2{0, 1, 0};
    glm::vec3 center{0}, normal{0, 0, 1};  // disk (normal need not be unit)
    float radius = 1;                      // disk
    glm::vec3 radiance{1};
    int samples = 16;
    // One-sided lights emit only to the side of their normal
    // (rect, triangle: normalize(edge1 × edge2); disk: normalize(normal)).
    bool two_sided = false;
    bool shadows = true;  // per-light shadow switch (the renderer uses it)
};


enum class Shading { flat, gouraud, phong };
enum class Reflection { phong, blinn };
// How mirrors (illum 5) and glass (illum 7) weight reflection against
// transmission: angle-independent (the normal-incidence value), Schlick's
// approximation, or the exact Fresnel equations.
enum class FresnelModel { none, schlick, exact };
// How attributes are interpolated across a triangle: perspective-correct
// (b = (q·b)/q, the default) or affine in screen space (for teaching: the
// cheap, wrong-on-tilted-surfaces interpolation of early software renderers).
enum class Interpolation { perspective, affine };
// Which world axis points up in the model (y: OpenGL and most OBJ exports;
// z: CAD and 3ds Max exports, whose ground is the XY plane). It turns the
// automatic camera and the default light rig, never a given camera.
enum class UpAxis { x, y, z };
// How a material with a medium (Material::subsurface) is shaded: as a
// Lambertian of the medium's total diffuse reflectance, or with probe rays
// weighted by Jensen et al. 2001's dipole or Christensen & Burley 2015's
// profile, or (walk) a volumetric random walk (README, "Subsurface scattering").
enum class SubsurfaceModel { diffuse, dipole, burley, walk };

// Label tables: the words the scene file, the CLI, --help and --explain use.
inline constexpr std::array<std::string_view, 3> shading_labels = {"flat", "gouraud", "phong"};
inline constexpr std::array<std::string_view, 2> reflection_labels = {"phong", "blinn"};
inline constexpr std::array<std::string_view, 3> fresnel_labels = {"none", "schlick", "exact"};
inline constexpr std::array<std::string_view, 2> interpolation_labels = {"perspective", "affine"};
inline constexpr std::array<std::string_view, 3> up_axis_labels = {"x", "y", "z"};
inline constexpr std::array<std::string_view, 4> subsurface_labels = {"diffuse", "dipole", "burley", "walk"};
inline std::string_view label(Shading s) { return shading_labels[static_cast<int>(s)]; }
inline std::string_view label(Reflection r) { return reflection_labels[static_cast<int>(r)]; }
inline std::string_view label(FresnelModel f) { return fresnel_labels[static_cast<int>(f)]; }
inline std::string_view label(Interpolation i) { return interpolation_labels[static_cast<int>(i)]; }
inline std::string_view label(UpAxis a) { return up_axis_labels[static_cast<int>(a)]; }
inline std::string_view label(SubsurfaceModel m) { return subsurface_labels[static_cast<int>(m)]; }
std::optional<Shading> parse_shading(std::string_view word);
std::optional<Reflection> parse_reflection(std::string_view word);
std::optional<FresnelModel> parse_fresnel(std::string_view word);
std::optional<Interpolation> parse_interpolation(std::string_view word);
std::optional<UpAxis> parse_up_axis(std::string_view word);
std::optional<SubsurfaceModel> parse_subsurface(std::string_view word);

// OpenGL conventions: right-handed world, the camera looks down -Z of its
// own frame, vertical field of view in degrees, projection as glm::perspective.
struct Camera {
    glm::dvec3 eye{0.0, 0.0, 3.0};
    glm::dvec3 target{0.0, 0.0, 0.0};
    glm::dvec3 up{0.0, 1.0, 0.0};
    double fov_deg = 45.0;
    double near = 0.1;
    double far = 100.0;
};

// A point light: RGB intensity, inverse-square falloff.
struct PointLight {
    glm::vec3 position{0.0f};
    glm::vec3 intensity{1.0f};
    bool shadows = true;  // casts shadows when the scene has them on
};

// A directional light: `direction` is the way the light travels (from the
// light into the scene); RGB radiance, no falloff.
struct DirectionalLight {
    glm::vec3 direction{0.0f, 0.0f, -1.0f};
    glm::vec3 radiance{1.0f};
    bool shadows = true;
};

// Limits on what a render may ask for (documented in the README).
inline constexpr int max_image_side = 16384;
inline constexpr int max_light_samples = 4096;  // per area light and shaded point
inline constexpr int max_depth_limit = 16;       // mirror/glass bounces
// Supersampling: N x N samples per pixel, N in 1..max_aa; the supersampled
// image (width*N x height*N) must also fit max_image_side per side.
inline constexpr int max_aa = 16;
inline constexpr int max_subsurface_samples = 1024;  // probe rays per shaded point

struct RenderSettings {
    int width = 800, height = 600;
    glm::vec3 background{0.05f, 0.05f, 0.1f};
    Camera camera;
    bool camera_given = false;  // false: frame the scene automatically
    UpAxis up_axis = UpAxis::y;  // how the automatic camera stands (not a given camera)
    glm::vec3 ambient{0.2f};    // La (OpenGL's default global ambient)
    std::vector<PointLight> point_lights;
    std::vector<DirectionalLight> directional_lights;
    std::vector<AreaLight> area_lights;  // rect, disk (scene file) and Ke mesh lights (load_scene)
    bool lights_given = false;  // false: use the default three-light rig
    Shading shading = Shading::phong;
    Reflection reflection = Reflection::blinn;
    bool cull = false;       // cull back faces
    bool two_sided = false;  // light back faces with the flipped normal
    bool srgb = false;       // sRGB transfer curve on output (else linear)
    bool shadows = false;    // trace shadow rays (lights may opt out one by one)
    int max_depth = 4;       // mirror/glass reflection and refraction bounces
    FresnelModel fresnel = FresnelModel::exact;
    bool normalized = false;  // energy-normalised specular lobes (see README)
    int light_samples = 0;    // > 0: overrides every area light's sample count
    Interpolation interp = Interpolation::perspective;
    int aa = 1;               // N x N supersampling, box filter (1 = one sample at the pixel centre)
    int threads = 0;         // 0 = every core
    TextureFilter filter = TextureFilter::trilinear;  // texture maps (texture.hpp)
    int anisotropy = max_anisotropy;                   // probes at most, for `filter anisotropic`
    SubsurfaceModel subsurface = SubsurfaceModel::dipole;  // materials with a medium only
    int subsurface_samples = 8;                            // probe rays (dipole, burley) or walks per point
};

// A material bound to a model from an MTL file (`model ... material
// FILE.mtl[:NAME]`, --material): it replaces the model's own materials.
struct MaterialBinding {
    std::string mtl_path;  // empty: none
    std::string name;      // empty: the file's first material
    bool given() const { return !mtl_path.empty(); }
};
// "FILE.mtl:NAME" or "FILE.mtl" (split after the last ".mtl:"); the path
// relative to `base_dir` unless absolute.
MaterialBinding parse_material_binding(std::string_view text, const std::string& base_dir);

// One `model` statement.
struct ModelRef {
    std::string path;  // as resolved (relative to the scene file)
    ModelPlacement placement;
    std::string source_file;  // where the statement was (for messages)
    int source_line = 0;
    MaterialBinding material;  // `material FILE.mtl[:NAME]` (none by default)
};

// A scene file (or a lone OBJ) before its models are loaded.
struct SceneDescription {
    RenderSettings settings;
    std::vector<ModelRef> models;
    std::string source_file;  // the scene file (or lone OBJ) it came from, for messages
};

// A scene ready to render: settings complete (camera and lights filled in),
// all models loaded and placed in one world-space mesh.
struct Scene {
    RenderSettings settings;
    Mesh mesh;
    // Where the world's origin was moved for float precision (WorldOrigin,
    // placement.hpp): the mesh, camera and lights are relative to it.
    glm::dvec3 world_origin{0.0};
};

// The default three-light rig (key, fill, rim) for a scene of unit size
// around the origin seen from `camera`.
void add_default_lights(RenderSettings& settings);

// A camera that frames `bounds`, fov 45: looking horizontally with
// `up_axis` up on screen (up-axis y: down -Z from +Z, as always; z: along
// +Y from the -Y side; x: down -Z with +X up). A planar model (one box
// extent under 1% of the largest, the others not) is seen face-on instead,
// along its thin axis from the + side (src/scene/framing.cpp).
Camera auto_camera(const Bounds& bounds, UpAxis up_axis = UpAxis::y);

// Loads every model of `desc` and completes the settings: an automatic
// camera when none was given, the default rig when no light was given.
Scene load_scene(const SceneDescription& desc, std::vector<std::string>* warnings);

}  // namespace shadelab
