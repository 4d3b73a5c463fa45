// medium.hpp — a material's medium as the shade stage reads it, prepared
// once per frame: the profile of each colour channel (bssrdf.hpp), the
// channels that scatter at all, and the radius the probe rays reach.
#pragma once
#include <array>

#include <glm/glm.hpp>

#include "shade/bssrdf.hpp"
#include "shadelab/mesh.hpp"
#include "shadelab/scene.hpp"

namespace shadelab {

struct MediumProfile {
    bool active = false;   // rays run for this material (dipole, burley or walk; some channel scatters)
    float eta = 1.0f;
    std::array<DipoleChannel, 3> dipole{};
    std::array<BurleyChannel, 3> burley{};
    std::array<double, 3> total{};  // each channel's profile integrated over the plane
    // The random walk's medium per channel: scattering σs and extinction
    // σt = σs + σa (not the reduced ones: the walk scatters with the phase
    // function of asymmetry g); 0 for a channel that does not scatter.
    std::array<double, 3> sigma_t{}, sigma_s{};
    double g = 0.0;
    std::array<int, 3> live{};      // the channels that scatter (total > 0), live_count of them
    int live_count = 0;
    // The probe sphere's radius: the largest radius any live channel's
    // sampler gives at u = probe_quantile (radii beyond it are not probed).
    double r_max = 0.0;
};

// What fraction of each profile's reflectance the probe sphere holds.
inline constexpr double probe_quantile = 0.999;
// The random walk's safety net, not its end: walks end by leaving the
// medium or by Russian roulette (random_walk.hpp), which is unbiased; this
// cap only stops a walk in a medium that absorbs nothing (σa = 0) and is far
// thicker than a mean free path, where a walk can wander ~(depth in mean
// free paths)² steps. In a half-space of σa = 0 a walk is still inside after
// n steps with probability ~ 1.7·√(3/(π n)): about 0.6 % at 2¹⁶, and those
// walks are deep, so what is cut is their share of the light that returns.
inline constexpr int max_walk_bounces = 1 << 16;
// |g| the walk uses at most (the loader already keeps g in (-1, 1)).
inline constexpr double max_walk_asymmetry = 0.999;

MediumProfile prepare_medium(const Subsurface& s, SubsurfaceModel model);

// The medium's total diffuse reflectance R_d(α') per channel (bssrdf.hpp):
// the albedo of the `diffuse` model, and what dipole and burley integrate to.
glm::vec3 medium_albedo(const Subsurface& s);

// The profile and radius sampler of model M for channel c.
template <SubsurfaceModel M>
inline double profile_at(const MediumProfile& m, int c, double r) {
    if constexpr (M == SubsurfaceModel::burley) return burley_profile(m.burley[c], r);
    else return dipole_profile(m.dipole[c], r);
}
template <SubsurfaceModel M>
inline double sample_radius(const MediumProfile& m, int c, double u_pick, double u) {
    if constexpr (M == SubsurfaceModel::burley) return sample_burley_radius(m.burley[c], u_pick, u);
    else return sample_dipole_radius(m.dipole[c], u_pick, u);
}

}  // namespace shadelab
