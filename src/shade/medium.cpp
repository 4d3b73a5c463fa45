// medium.cpp — a material's medium prepared for a frame (medium.hpp).
#include "shade/medium.hpp"

#include <algorithm>
#include <cmath>

namespace shadelab {

glm::vec3 medium_albedo(const Subsurface& s) {
    glm::vec3 albedo(0.0f);
    if (!s.present) return albedo;
    for (int c = 0; c < 3; ++c) albedo[c] = static_cast<float>(make_dipole(s.sigma_a[c], s.sigma_s_prime[c], s.eta).total);
    return albedo;
}

MediumProfile prepare_medium(const Subsurface& s, SubsurfaceModel model) {
    MediumProfile m;
    if (!s.present || model == SubsurfaceModel::diffuse) return m;
    m.eta = s.eta;
    // The loader keeps g in (-1, 1); a Subsurface made through the API may not.
    m.g = std::isfinite(s.g) ? std::clamp(double(s.g), -max_walk_asymmetry, max_walk_asymmetry) : 0.0;
    for (int c = 0; c < 3; ++c) {
        m.dipole[c] = make_dipole(s.sigma_a[c], s.sigma_s_prime[c], s.eta);
        m.burley[c] = make_burley(s.sigma_a[c], s.sigma_s_prime[c], s.eta);
        m.total[c] = model == SubsurfaceModel::burley ? m.burley[c].albedo : m.dipole[c].total;
        // σs from σs' when only σs' was set (through the API): g = 0 or as given.
        const double sigma_s = s.sigma_s[c] > 0.0f ? double(s.sigma_s[c]) : s.sigma_s_prime[c] / (1.0 - m.g);
        m.sigma_s[c] = m.dipole[c].dark() || !std::isfinite(sigma_s) ? 0.0 : sigma_s;
        m.sigma_t[c] = m.sigma_s[c] > 0.0 ? sigma_s + double(s.sigma_a[c]) : 0.0;
        if (!(m.total[c] > 0)) continue;
        m.live[m.live_count++] = c;
        // Both of each channel's pieces (pole or lobe) at the quantile: the
        // sphere holds at least probe_quantile of every one.
        for (const double pick : {0.0, 1.0 - 1e-9}) {
            const double r = model == SubsurfaceModel::burley ? sample_burley_radius(m.burley[c], pick, probe_quantile)
                                                              : sample_dipole_radius(m.dipole[c], pick, probe_quantile);
            m.r_max = std::max(m.r_max, r);
        }
    }
    m.active = m.live_count > 0 && m.r_max > 0;
    return m;
}

}  // namespace shadelab
