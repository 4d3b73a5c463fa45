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
// Kd·E, so the physical radiance times π) from `paths` walks inside the
// closed mesh around p (random_walk.cpp): free flights with σt, hero-channel
// sampling balanced over the channels, Henyey–Greenstein scattering with the
// medium's g, exact Fresnel reflection or exit at the boundary, Russian
// roulette; at every collision the light of every point, directional and
// area light that refracts in through the boundary and reaches it.
// max_walk_bounces is only a safety net (medium.hpp).
glm::dvec3 random_walk(const ShadeFrame& job, const MediumProfile& m, const WalkStart& s, int paths, uint64_t& rays);

}  // namespace shadelab
