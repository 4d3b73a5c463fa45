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
    std::array<double, 3> sigma_t{}, sigma_s{};  // σt' and σs' per channel (the random walk)
    std::array<int, 3> live{};      // the channels that scatter (total > 0), live_count of them
    int live_count = 0;
    // The probe sphere's radius: the largest radius any live channel's
    // sampler gives at u = probe_quantile (radii beyond it are not probed).
    double r_max = 0.0;
};

// What fraction of each profile's reflectance the probe sphere holds.
inline constexpr double probe_quantile = 0.999;
inline constexpr int max_walk_bounces = 256;  // the random walk's longest path (random_walk.hpp)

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
