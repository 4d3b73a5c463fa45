// random_walk.hpp — the `walk` subsurface model: a volumetric random walk
// inside the medium, the reference the diffusion profiles approximate.
#pragma once
#include <cstdint>

#include <glm/glm.hpp>

#include "shade/medium.hpp"
#include "shade/shade_rows.hpp"

namespace shadelab {

// The shaded point as the walk starts from it.
struct WalkStart {
    glm::vec3 p, n, g, eye;  // position, shading normal, geometric normal, eye
    uint32_t material, seed;
};

// Radiance leaving p towards the eye (renderer units: the Lambert term is
// Kd·E, so the physical radiance times π) from `paths` walks in a medium
// of isotropic scattering (σs', σt' per channel): analog scattering with
// hero-channel free flights (balance over the three channels), and at
// every collision the direct light of each point and directional light
// reaching it through the boundary in a straight line (exact for η = 1;
// at η ≠ 1 the Fresnel transmittances apply but refraction's bending does
// not). A walk stops when it leaves the medium or after max_walk_bounces.
glm::dvec3 random_walk(const ShadeFrame& job, const MediumProfile& m, const WalkStart& s, int paths, uint64_t& rays);

}  // namespace shadelab
