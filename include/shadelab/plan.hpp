// plan.hpp — the effect plan: what a scene needs simulated, derived once
// from the scene and its settings (src/render/plan.cpp).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "shadelab/scene.hpp"

namespace shadelab {

// The work a scene actually needs, derived once from scene + settings.
// The plan picks one specialised shading kernel; nothing in the per-pixel
// loops branches on an option.
struct EffectPlan {
    Shading shading = Shading::phong;
    Reflection reflection = Reflection::blinn;
    bool specular = true;   // some material has Ks > 0 (and some light is active)
    bool diffuse = true;    // some material has Kd > 0
    bool ambient = true;    // La > 0 and some Ka > 0
    bool two_sided = false;
    bool cull = false;
    bool srgb = false;
    std::vector<uint32_t> active_point_lights;        // indices into settings
    std::vector<uint32_t> active_directional_lights;  // indices into settings
    std::vector<uint8_t> point_light_shadows, directional_light_shadows;  // per active light: casts shadows
    std::vector<uint32_t> active_area_lights;         // indices into settings.area_lights
    std::vector<int> area_light_samples;              // per active area light
    std::vector<uint8_t> area_light_shadows;          // per active area light
    // The traced path (src/shade/direct_light.cpp, secondary.cpp): taken when the
    // scene needs shadow rays, area lights, emission, translucent or
    // anisotropic materials, or mirror/glass rays; otherwise the plain
    // kernel runs and no BVH exists.
    bool shadows = false;     // some active light casts shadows
    bool extended = false;    // the extended kernel: anisotropic, translucent or emissive materials
    bool normalized = false;  // energy-normalised lobes
    bool secondary = false;   // mirror, glass or dissolve rays (Phong shading only)
    bool traced = false;      // any of the above, or area lights
    bool needs_bvh = false;   // shadows, secondary rays or subsurface probe rays
    // Subsurface scattering (README, "Subsurface scattering"): only when a
    // used material has a medium.
    bool media = false;       // some used material has a medium
    SubsurfaceModel subsurface = SubsurfaceModel::dipole;  // the model that runs (when `media`)
    bool probes = false;      // dipole, burley or walk: rays on the traced path
    int subsurface_samples = 8;
    FresnelModel fresnel = FresnelModel::exact;
    int max_depth = 4;
    Interpolation interp = Interpolation::perspective;  // chosen once per frame (select_barycentrics)
    // Texture maps (texture.hpp): only when a used material has one.
    bool textured = false;    // a colour, bump or normal map: the textured row shaders
    bool cutout = false;      // a map_d: the rasterizer's alpha test
    std::vector<uint32_t> used_textures;  // indices into mesh.textures, for --explain
    int aa = 1;               // N x N supersampling: rendered at N x size, N x N blocks averaged
    std::vector<std::string> skipped;                 // why each skipped effect/light was dropped
    // Gouraud: the material of each vertex, or, when some vertex is shared by
    // triangles of two materials (it then has no single colour), lighting
    // per triangle corner instead. A property of the mesh, found once here.
    bool gouraud_per_corner = false;
    std::vector<uint32_t> vertex_material;
    int threads = 1;
};

EffectPlan make_plan(const Scene& scene);
std::string describe_plan(const EffectPlan& plan, const Scene& scene);

}  // namespace shadelab
