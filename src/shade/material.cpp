// material.cpp — MTL material -> kernel terms and ray behaviour (material.hpp).
#include "shade/material.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "shade/medium.hpp"
#include "shade/shade.hpp"

namespace shadelab {

RayKind ray_kind(const Material& mat) {
    switch (mat.illum) {
        case 3: return RayKind::mirror;
        case 5: return RayKind::fresnel_mirror;
        case 4: case 6: case 7: return RayKind::glass;
        default: return RayKind::none;
    }
}

PackedMaterial pack_material(const Material& mat, bool normalized, Reflection reflection, SubsurfaceModel subsurface) {
    const glm::vec3 cap(max_kernel_reflectance);
    PackedMaterial m{};
    const glm::vec3 kd = !mat.subsurface.present                  ? mat.kd
                         : subsurface == SubsurfaceModel::diffuse ? medium_albedo(mat.subsurface)
                                                                  : glm::vec3(0.0f);
    m.ka = glm::min(mat.ka, cap), m.kd = glm::min(kd, cap), m.ks = glm::min(mat.ks, cap), m.ns = mat.ns;
    if (normalized)
        m.ks = glm::min(m.ks * (reflection == Reflection::phong ? phong_normalization(mat.ns)
                                                                : blinn_phong_normalization(mat.ns)),
                        cap);
    m.kt = glm::min(mat.kt, cap);
    m.ke = glm::min(mat.ke, glm::vec3(max_light));
    m.ke_both = mat.emits_both_sides ? 1.0f : 0.0f;
    if (mat.aniso > 0.0f) {
        const WardAlphas a = ward_alphas(mat.ns, mat.aniso);
        m.alpha_t = a.along, m.alpha_b = a.across;
        // anisor in [0,1] turns the brushing direction by up to a full turn.
        const double turn = 2.0 * std::numbers::pi * static_cast<double>(mat.anisor);
        m.cos_rot = static_cast<float>(std::cos(turn)), m.sin_rot = static_cast<float>(std::sin(turn));
    } else {
        m.cos_rot = 1.0f;
    }
    return m;
}

// d < 1 lets 1 - d through (dissolve).
SurfaceOptics surface_optics(const Material& mat) {
    SurfaceOptics o;
    o.kind = ray_kind(mat);
    o.ks = glm::clamp(mat.ks, 0.0f, 1.0f);
    o.ni = std::isfinite(mat.ni) && mat.ni > 0.0f ? mat.ni : 1.0f;
    o.tf = glm::clamp(mat.tf, 0.0f, 1.0f);
    o.d = std::isfinite(mat.d) ? std::clamp(mat.d, 0.0f, 1.0f) : 1.0f;
    return o;
}

}  // namespace shadelab
