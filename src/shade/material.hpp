// material.hpp — a material as the shading kernels read it, and what it
// does with rays (mirror, glass, dissolve): both derived once per frame
// from the MTL material.
#pragma once
#include <cstdint>

#include <glm/glm.hpp>

#include "shadelab/mesh.hpp"
#include "shadelab/scene.hpp"

namespace shadelab {

// A material's shading terms only, contiguous: what the gather reads.
struct PackedMaterial {
    glm::vec3 ka, kd, ks;  // ks already times the lobe's normalisation (--normalized)
    float ns;
    // the extended kernel's terms
    glm::vec3 kt, ke;
    float ke_both;
    float alpha_t, alpha_b;           // Ward; 0 = isotropic
    float cos_rot, sin_rot;           // anisor: the tangent turned about the normal
};

// How a material sends rays on.
enum class RayKind : uint8_t { none, mirror, fresnel_mirror, glass };

// What MTL illum says a material does with rays (README, "Materials"):
// 3 is a mirror, 5 a Fresnel mirror, 4, 6 and 7 glass; the rest none.
// The one place the illum numbers are read.
RayKind ray_kind(const Material& mat);

struct SurfaceOptics {
    RayKind kind = RayKind::none;
    glm::vec3 ks{0.0f};   // mirror: the reflected fraction; Fresnel mirror: its normal-incidence value
    float ni = 1.0f;      // glass: index of refraction
    glm::vec3 tf{1.0f};   // glass: transmission filter
    float d = 1.0f;       // dissolve: 1 - d passes straight through
};

// The material's terms within the kernel's bounds (shade.hpp); with
// `normalized`, Ks times the energy normalisation of `reflection`'s lobe.
// A material with a medium: Kd is the medium's total diffuse reflectance
// under `diffuse`, 0 under the probe models (subsurface.hpp adds that term).
PackedMaterial pack_material(const Material& mat, bool normalized, Reflection reflection,
                             SubsurfaceModel subsurface = SubsurfaceModel::diffuse);
SurfaceOptics surface_optics(const Material& mat);

}  // namespace shadelab
