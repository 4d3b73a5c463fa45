// mesh.hpp — the geometry and materials every stage reads.
// Plain data: an indexed triangle mesh in world space, one material per
// triangle. Loaders and generators fill it; the renderer only reads it.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/texture.hpp"

namespace shadelab {

// "No triangle": what a pixel that shows nothing, a ray that hits nothing
// and a point on no triangle carry instead of a triangle index.
inline constexpr uint32_t no_triangle = 0xffffffffu;

// A scattering medium under a surface (README, "Subsurface scattering"):
// what the MTL keys `subsurface NAME` (Jensen et al. 2001's measured media)
// or `subsurface_sigma_a`/`subsurface_sigma_s`/`subsurface_g` give, per
// scene unit. The diffusion profiles see only the reduced scattering
// σs' = σs(1 − g); the random walk scatters with σs and the Henyey–Greenstein
// phase function of asymmetry g. A named medium has only σs' measured: it
// takes g = 0, σs = σs' (the usual choice), or, with `subsurface_g`,
// σs = σs'/(1 − g), so that its σs' stays the measured one.
struct Subsurface {
    bool present = false;
    glm::vec3 sigma_a{0.0f};        // absorption, per scene unit
    glm::vec3 sigma_s_prime{0.0f};  // reduced scattering, per scene unit
    glm::vec3 sigma_s{0.0f};        // scattering, per scene unit (σs' / (1 − g))
    float g = 0.0f;                 // Henyey–Greenstein mean cosine, in (-1, 1)
    float eta = 1.0f;               // relative index of refraction (Ni, or the medium's own)
    std::string medium;             // the measured medium's name; empty for explicit coefficients
};

// An MTL material. `illum` picks the effects (README, "Materials"):
// 0-1 diffuse, 2 glossy, 3 mirror, 5 Fresnel mirror, 4/6/7 glass (Ni, Tf);
// Ke emits (a mesh light), aniso/anisor make the highlight anisotropic,
// kt (MTL `translucency`, shadelab's own key) lets light through a thin
// surface. Tf never sets kt: exporters write `Tf 1 1 1` on opaque materials.
struct Material {
    std::string name = "default";
    glm::vec3 ka{0.8f};   // ambient reflectance (default: = kd)
    glm::vec3 kd{0.8f};   // diffuse reflectance (Lambert)
    glm::vec3 ks{0.5f};   // specular reflectance
    float ns = 32.0f;     // specular exponent (Phong / Blinn-Phong)
    float ni = 1.0f;      // index of refraction
    float d = 1.0f;       // dissolve (opacity)
    glm::vec3 tf{1.0f};   // transmission filter of glass (refraction only)
    glm::vec3 ke{0.0f};   // emission
    int illum = 2;        // MTL illumination model
    float aniso = 0.0f;   // anisotropy (MTL PBR extension)
    float anisor = 0.0f;  // anisotropy rotation
    glm::vec3 kt{0.0f};   // diffuse transmittance of a thin translucent surface
    bool emits_both_sides = false;  // Ke shows from behind too (two-sided area lights)
    Subsurface subsurface;          // a scattering medium under the surface (none by default)
    // Texture maps (README, "Textures"): each multiplies its constant (map_Kd
    // times Kd, ...); map_d is a cut-out (alpha below alpha_cutoff is a hole);
    // bump is a height map, norm a tangent-space normal map.
    TextureMap map_ka, map_kd, map_ks, map_ns, map_d, map_ke, bump, norm;
    bool textured() const {
        return map_ka.present() || map_kd.present() || map_ks.present() || map_ns.present() || map_d.present() ||
               map_ke.present() || bump.present() || norm.present();
    }
};

// map_d: a fragment whose alpha is below this is not drawn (a cut-out).
inline constexpr float alpha_cutoff = 0.5f;

// The default material where an OBJ names none (or names a missing one).
inline Material default_material() { return Material{}; }

struct Mesh {
    std::vector<glm::vec3> positions;     // per vertex, world space
    std::vector<glm::vec3> normals;       // per vertex, unit length
    std::vector<glm::vec2> texcoords;     // per vertex; empty when the mesh has none
    std::vector<glm::vec3> tangents;      // per vertex unit tangent; filled by load_scene only
                                          // when some material is anisotropic (append_mesh drops it)
    std::vector<glm::vec4> tangent_frames;  // per vertex: unit tangent (xyz) and handedness (w = ±1) for
                                          // normal maps; filled by load_scene only when a material has one
    std::vector<glm::uvec3> triangles;    // counter-clockwise = front (right-hand rule)
    std::vector<uint32_t> material_of;    // per triangle, index into materials
    std::vector<Material> materials;      // never empty once a mesh has triangles
    std::vector<SharedTexture> textures;  // what the materials' maps index (decoded once, shared)
};

// Appends src to dst, renumbering vertex and material indices.
void append_mesh(Mesh& dst, const Mesh& src);

// Axis-aligned bounds of a mesh's positions (min > max when empty).
struct Bounds {
    glm::dvec3 min{1e300}, max{-1e300};
    bool empty() const { return min.x > max.x; }
};
Bounds mesh_bounds(const Mesh& mesh);

}  // namespace shadelab
