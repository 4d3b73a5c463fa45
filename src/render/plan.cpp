// plan.cpp — the effect plan: simulate only what the scene calls for.
#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "shadelab/plan.hpp"
#include "scene/area_light.hpp"
#include "scene/framing.hpp"
#include "shade/material.hpp"
#include "shade/medium.hpp"
#include "shadelab/threads.hpp"

namespace shadelab {

namespace {

bool any_positive(glm::vec3 v) { return v.r > 0.0f || v.g > 0.0f || v.b > 0.0f; }
float max_component(glm::vec3 v) { return std::max(v.r, std::max(v.g, v.b)); }

// Squared distance from a point to an axis-aligned box (0 inside).
double distance2_to_box(glm::dvec3 p, const Bounds& b) {
    const glm::dvec3 d = glm::max(glm::max(b.min - p, p - b.max), glm::dvec3(0.0));
    return glm::dot(d, d);
}

// A contribution this small stays below half an 8-bit step even after the
// sRGB curve (12.92 * 1e-7 * 255 << 0.5): the light cannot change a pixel.
constexpr double invisible_radiance = 1e-7;

// What the used materials (those some triangle uses) contain at all.
struct MaterialTerms {
    bool ka = false, kd = false, ks = false, extended = false, rays = false;
    bool media = false;  // some material has a medium (it reflects whatever its Kd)
    bool textured = false, cutout = false;
    std::vector<uint32_t> textures;  // used by some used material, in index order
    // The most any material sends back of the light falling on it
    // (max Kd + max Ks + max Kt): bounds what a far light can add.
    float brightest_response = 0.0f;
};

std::array<const TextureMap*, 8> maps_of(const Material& m) {
    return {&m.map_ka, &m.map_kd, &m.map_ks, &m.map_ns, &m.map_d, &m.map_ke, &m.bump, &m.norm};
}
int count_maps(const Material& m) {
    int n = 0;
    for (const TextureMap* map : maps_of(m)) n += map->present();
    return n;
}

MaterialTerms scan_materials(const Mesh& mesh) {
    std::vector<char> used(mesh.materials.size(), 0);
    for (uint32_t m : mesh.material_of) used[m] = 1;
    MaterialTerms t;
    for (size_t m = 0; m < used.size(); ++m) {
        if (!used[m]) continue;
        const Material& mat = mesh.materials[m];
        t.ka |= any_positive(mat.ka);
        t.kd |= any_positive(mat.kd) || mat.subsurface.present;
        t.media |= mat.subsurface.present;
        t.ks |= any_positive(mat.ks);
        // A medium reflects at most all the light (R_d <= 1).
        t.brightest_response = std::max(t.brightest_response, max_component(mat.kd) + max_component(mat.ks) +
                                                                  max_component(mat.kt) +
                                                                  (mat.subsurface.present ? 1.0f : 0.0f));
        t.extended |= mat.aniso > 0.0f || any_positive(mat.kt) || any_positive(mat.ke);
        t.rays |= ray_kind(mat) != RayKind::none || mat.d < 1.0f;
        t.cutout |= mat.map_d.present();
        t.textured |= mat.textured() && !(mat.map_d.present() && count_maps(mat) == 1);
        for (const TextureMap* map : maps_of(mat))
            if (map->present()) t.textures.push_back(static_cast<uint32_t>(map->texture));
    }
    std::sort(t.textures.begin(), t.textures.end());
    t.textures.erase(std::unique(t.textures.begin(), t.textures.end()), t.textures.end());
    return t;
}

// The options copied from the settings as they are.
void copy_settings(const RenderSettings& s, EffectPlan& plan) {
    plan.shading = s.shading;
    plan.reflection = s.reflection;
    plan.two_sided = s.two_sided;
    plan.cull = s.cull;
    plan.srgb = s.srgb;
    plan.normalized = s.normalized;
    plan.fresnel = s.fresnel;
    plan.max_depth = s.max_depth;
    plan.interp = s.interp;
    plan.aa = std::clamp(s.aa, 1, max_aa);
    plan.threads = resolve_threads(s.threads);
}

// Why a light cannot change any pixel ("" when it can): no power, or
// nothing in the scene reflects light.
std::string why_dark(glm::vec3 power, const char* no_power, bool any_reflective) {
    if (!any_positive(power)) return no_power;
    if (!any_reflective) return "no material reflects light (Kd = Ks = 0)";
    return "";
}

// True when `why` is empty (the light is active); otherwise the plan
// records why light `kind` i was dropped.
bool keep_light(EffectPlan& plan, const char* kind, uint32_t i, const std::string& why) {
    if (!why.empty()) plan.skipped.push_back(std::string(kind) + " " + std::to_string(i) + ": " + why);
    return why.empty();
}

// Lights: keep those that can change some pixel, with their shadow
// switches (and, for area lights, their samples per point).
void plan_lights(const Scene& scene, const MaterialTerms& terms, EffectPlan& plan) {
    const RenderSettings& s = scene.settings;
    const Bounds bounds = mesh_bounds(scene.mesh);
    const bool reflective = terms.kd || terms.ks;
    for (uint32_t i = 0; i < s.point_lights.size(); ++i) {
        const PointLight& l = s.point_lights[i];
        std::string why = why_dark(l.intensity, "zero intensity", reflective);
        if (why.empty() && !bounds.empty()) {
            // Inverse-square bound on what it can add anywhere on the scene.
            const double d2 = distance2_to_box(glm::dvec3(l.position), bounds);
            if (d2 > 0.0 && max_component(l.intensity) * terms.brightest_response / d2 < invisible_radiance)
                why = "too far to change any pixel";
        }
        if (!keep_light(plan, "point light", i, why)) continue;
        plan.active_point_lights.push_back(i);
        plan.point_light_shadows.push_back(s.shadows && l.shadows);
    }
    for (uint32_t i = 0; i < s.directional_lights.size(); ++i) {
        const DirectionalLight& l = s.directional_lights[i];
        if (!keep_light(plan, "directional light", i, why_dark(l.radiance, "zero radiance", reflective))) continue;
        plan.active_directional_lights.push_back(i);
        plan.directional_light_shadows.push_back(s.shadows && l.shadows);
    }
    for (uint32_t i = 0; i < s.area_lights.size(); ++i) {
        const AreaLight& l = s.area_lights[i];
        const bool zero_area = any_positive(l.radiance) && !(light_area(l) > 0.0f);
        if (!keep_light(plan, "area light", i, zero_area ? "zero area" : why_dark(l.radiance, "zero radiance", reflective)))
            continue;
        plan.active_area_lights.push_back(i);
        plan.area_light_samples.push_back(s.light_samples > 0 ? s.light_samples : l.samples);
        plan.area_light_shadows.push_back(s.shadows && l.shadows);
    }
}

// The material terms the kernel computes: only those that exist and can
// be lit.
void plan_terms(const RenderSettings& s, const MaterialTerms& terms, EffectPlan& plan) {
    plan.ambient = terms.ka && any_positive(s.ambient);
    if (!plan.ambient) plan.skipped.push_back(terms.ka ? "ambient term: La is zero" : "ambient term: every Ka is zero");
    plan.diffuse = terms.kd;
    if (!terms.kd) plan.skipped.push_back("diffuse term: every Kd is zero");
    const bool any_light = !plan.active_point_lights.empty() || !plan.active_directional_lights.empty() ||
                           !plan.active_area_lights.empty();
    plan.specular = terms.ks && any_light;
    if (!terms.ks) plan.skipped.push_back("specular term: every Ks is zero");
    else if (!any_light) plan.skipped.push_back("specular term: no light reaches the scene");
    if (!any_light) plan.diffuse = false;
}

// The traced path: only what the scene calls for.
void plan_traced_path(const RenderSettings& s, const MaterialTerms& terms, EffectPlan& plan) {
    const auto any_set = [](const std::vector<uint8_t>& v) { return std::find(v.begin(), v.end(), 1) != v.end(); };
    plan.shadows = any_set(plan.point_light_shadows) || any_set(plan.directional_light_shadows) ||
                   any_set(plan.area_light_shadows);
    plan.extended = terms.extended;
    plan.secondary = terms.rays && s.max_depth > 0 && s.shading == Shading::phong;
    if (terms.rays && !plan.secondary)
        plan.skipped.push_back(s.max_depth == 0 ? "mirror/glass rays: max-depth is 0"
                                                : "mirror/glass rays: traced per pixel, with Phong shading only");
    if (!s.shadows) plan.skipped.push_back("shadow rays: shadows are off");
    plan.traced = plan.shadows || plan.extended || plan.secondary || !plan.active_area_lights.empty() || plan.probes;
    plan.needs_bvh = plan.shadows || plan.secondary || plan.probes;
}

// Subsurface scattering: nothing unless a used material has a medium;
// then `diffuse` changes only its Kd, the probe models need the traced
// path and the BVH.
void plan_subsurface(const RenderSettings& s, const MaterialTerms& terms, EffectPlan& plan) {
    plan.media = terms.media;
    plan.subsurface = s.subsurface;
    plan.subsurface_samples = s.subsurface_samples;
    if (!terms.media) return;
    plan.probes = plan.subsurface != SubsurfaceModel::diffuse;
}

// Gouraud: the material of each vertex, or, when some vertex is shared by
// triangles of two materials, lighting per corner instead.
void plan_vertex_materials(const Mesh& mesh, EffectPlan& plan) {
    constexpr uint32_t no_material = 0xffffffffu;
    plan.vertex_material.assign(mesh.positions.size(), no_material);
    for (size_t t = 0; t < mesh.triangles.size() && !plan.gouraud_per_corner; ++t)
        for (int k = 0; k < 3; ++k) {
            uint32_t& vm = plan.vertex_material[mesh.triangles[t][k]];
            if (vm == no_material) vm = mesh.material_of[t];
            else if (vm != mesh.material_of[t]) plan.gouraud_per_corner = true;
        }
    for (uint32_t& vm : plan.vertex_material) vm = vm == no_material ? 0 : vm;  // unused vertices: any material
    if (plan.gouraud_per_corner) plan.vertex_material.clear();
}

}  // namespace

EffectPlan make_plan(const Scene& scene) {
    EffectPlan plan;
    copy_settings(scene.settings, plan);
    const MaterialTerms terms = scan_materials(scene.mesh);
    plan_lights(scene, terms, plan);
    plan_terms(scene.settings, terms, plan);
    plan_subsurface(scene.settings, terms, plan);
    plan_traced_path(scene.settings, terms, plan);
    plan.textured = terms.textured, plan.cutout = terms.cutout, plan.used_textures = terms.textures;
    if (plan.shading == Shading::gouraud) plan_vertex_materials(scene.mesh, plan);
    return plan;
}

namespace {

// --explain: each texture a used material reads, and the filter.
void describe_textures(const EffectPlan& plan, const Scene& scene, std::ostream& o) {
    if (plan.used_textures.empty()) return;
    const RenderSettings& s = scene.settings;
    o << "  textures     " << plan.used_textures.size() << ", filter " << label(s.filter);
    if (s.filter == TextureFilter::anisotropic) o << " (up to " << s.anisotropy << " probes)";
    if (plan.cutout) o << "; map_d cut-outs in the rasterizer (alpha below " << alpha_cutoff << " is a hole)";
    o << "\n";
    for (const uint32_t i : plan.used_textures) {
        const Texture& t = *scene.mesh.textures[i];
        const MipLevel& top = t.levels.front();
        o << "    " << t.path << ": " << top.width << "x" << top.height << ", " << t.channels << " channel(s), "
          << t.bits << "-bit " << (t.encoding == TexelEncoding::srgb ? "sRGB" : "linear") << ", " << t.levels.size()
          << " mip level(s), " << (t.bytes() + (1 << 19)) / (1 << 20) << " MB\n";
    }
}

// How the camera was chosen: given (up-axis leaves it alone), or automatic
// for the up axis, face-on when the model is planar (scene/framing.hpp).
std::string describe_camera(const Scene& scene) {
    const RenderSettings& s = scene.settings;
    const std::string up = "up-axis " + std::string(label(s.up_axis));
    if (s.camera_given) return s.up_axis == UpAxis::y ? "given" : "given (" + up + " turns only the automatic camera)";
    const int thin = thin_axis(mesh_bounds(scene.mesh));
    return "automatic, " + up +
           (thin >= 0 ? std::string(", face-on along ") + "xyz"[thin] + " (a planar model)" : std::string());
}
// --explain: the subsurface model that runs.
std::string describe_subsurface(const EffectPlan& plan) {
    switch (plan.subsurface) {
        case SubsurfaceModel::diffuse: return "diffuse: each medium a Lambertian of its total diffuse reflectance R_d";
        case SubsurfaceModel::walk:
            return "walk: a volumetric random walk (Henyey-Greenstein scattering, Fresnel boundary, Russian "
                   "roulette; safety cap " + std::to_string(max_walk_bounces) + " bounces), " +
                   std::to_string(plan.subsurface_samples) + " walks per point";
        case SubsurfaceModel::burley:
        case SubsurfaceModel::dipole: break;
    }
    return std::string(label(plan.subsurface)) +
           (plan.subsurface == SubsurfaceModel::burley ? " (Christensen-Burley 2015 profile)" : " (Jensen 2001 dipole)") +
           ", " + std::to_string(plan.subsurface_samples) + " probe rays per point (King et al. 2013)";
}
}  // namespace

std::string describe_plan(const EffectPlan& plan, const Scene& scene) {
    const RenderSettings& s = scene.settings;
    std::ostringstream o;
    o << "effect plan:\n";
    o << "  image        " << s.width << "x" << s.height << ", " << plan.threads << " thread(s)\n";
    o << "  geometry     " << scene.mesh.triangles.size() << " triangles, " << scene.mesh.positions.size()
      << " vertices, " << scene.mesh.materials.size() << " material(s)\n";
    o << "  camera       " << describe_camera(scene) << "\n";
    if (scene.world_origin != glm::dvec3(0.0))
        o << "  world origin moved to (" << scene.world_origin.x << ", " << scene.world_origin.y << ", "
          << scene.world_origin.z << ") for float precision\n";
    o << "  shading      " << label(plan.shading);
    switch (plan.shading) {
        case Shading::flat: o << " (lighting once per triangle at its centroid)\n"; break;
        case Shading::gouraud:
            o << (plan.gouraud_per_corner ? " (lighting per triangle corner: a vertex is shared by two materials;"
                                            " colours interpolated)\n"
                                          : " (lighting per vertex, colours interpolated)\n");
            break;
        case Shading::phong: o << " (position and normal interpolated, lighting per pixel)\n"; break;
    }
    o << "  reflection   " << (plan.specular ? std::string(label(plan.reflection)) : std::string("none (no specular)"))
      << "\n";
    std::string terms = std::string(plan.ambient ? " ambient" : "") + (plan.diffuse ? " diffuse" : "") +
                        (plan.specular ? " specular" : "");
    o << "  terms       " << (terms.empty() ? " none (background only)" : terms) << "\n";
    o << "  lights       " << plan.active_point_lights.size() << " point, " << plan.active_directional_lights.size()
      << " directional active\n";
    if (!plan.active_area_lights.empty()) {
        o << "  area lights  " << plan.active_area_lights.size() << " active:";
        for (size_t j = 0; j < plan.active_area_lights.size(); ++j) {
            const AreaLight& l = s.area_lights[plan.active_area_lights[j]];
            o << " " << (l.shape == AreaShape::rect ? "rect" : l.shape == AreaShape::disk ? "disk" : "triangle") << "("
              << plan.area_light_samples[j] << " samples" << (plan.area_light_shadows[j] ? ", soft shadows" : "")
              << ")";
            if (j >= 7 && plan.active_area_lights.size() > 9) {
                o << " ... and " << plan.active_area_lights.size() - j - 1 << " more";
                break;
            }
        }
        o << "\n";
    }
    o << "  shadows      " << (plan.shadows ? "shadow rays against the BVH" : "none") << "\n";
    if (plan.secondary)
        o << "  rays         mirror/glass/dissolve, up to depth " << plan.max_depth << ", Fresnel "
          << label(plan.fresnel) << "\n";
    if (plan.media) o << "  subsurface   " << describe_subsurface(plan) << "\n";
    o << "  lobes        " << (plan.normalized ? "energy-normalised" : "plain (OpenGL)")
      << (plan.extended ? "; extended kernel (anisotropic Ward / translucent / emissive materials)" : "") << "\n";
    o << "  faces        " << (plan.cull ? "back faces culled" : "no culling") << ", "
      << (plan.two_sided ? "two-sided lighting" : "one-sided lighting") << "\n";
    o << "  interpolate  " << label(plan.interp)
      << (plan.interp == Interpolation::affine ? " (screen-space barycentrics, wrong on tilted surfaces; for teaching)\n"
                                               : " (perspective-correct barycentrics)\n");
    if (plan.aa > 1)
        o << "  aa           " << plan.aa << "x" << plan.aa << " samples per pixel (regular grid at sub-pixel centres,"
          << " box filter): rendered at " << s.width * plan.aa << "x" << s.height * plan.aa << "\n";
    o << "  output       " << (plan.srgb ? "sRGB" : "linear") << " 8-bit\n";
    describe_textures(plan, scene, o);
    if (plan.textured)
        o << "  textured     row shaders with texture maps (" << label(plan.shading)
          << (plan.shading == Shading::phong ? ": every map per pixel)\n"
                                             : ": diffuse x map_Kd + specular per pixel, as GL_MODULATE)\n");
    if (plan.traced)
        o << "  kernel       traced_lighting<" << label(plan.reflection) << ", normalized=" << plan.normalized
          << ", extended=" << plan.extended << "> (direct_light.cpp)\n";
    else
        o << "  kernel       shade_points<" << label(plan.reflection) << ", ambient=" << plan.ambient
          << ", diffuse=" << plan.diffuse << ", specular=" << plan.specular << ", normalized=" << plan.normalized
          << ">\n";
    for (const std::string& why : plan.skipped) o << "  skipped      " << why << "\n";
    return o.str();
}

}  // namespace shadelab
