// phase_function.hpp — the Henyey–Greenstein phase function (Henyey &
// Greenstein 1941, "Diffuse radiation in the galaxy"): the angular
// distribution of light scattered in a medium, one parameter g, the mean
// cosine of the scattering angle (g > 0 forward, g < 0 backward, 0 isotropic).
#pragma once
#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/glm.hpp>

#include "base/orthonormal_basis.hpp"

namespace shadelab {

// Below this |g| the sampler uses the isotropic inversion: the exact one
// divides by g (and is isotropic to within ~|g| there anyway).
inline constexpr double hg_isotropic_below = 1e-3;

// Henyey & Greenstein 1941: p(cos θ) = (1 − g²) / (4π (1 + g² − 2g cos θ)^{3/2}),
// per steradian, θ the angle between the propagation directions before and
// after scattering. Normalised over the sphere for every g in (-1, 1).
inline double henyey_greenstein(double g, double cos_theta) {
    const double c = std::clamp(cos_theta, -1.0, 1.0);
    const double denom = std::max(1.0 + g * g - 2.0 * g * c, 1e-300);
    return (1.0 - g * g) / (4.0 * std::numbers::pi * denom * std::sqrt(denom));
}

// cos θ distributed as the phase function from u in [0, 1): its CDF
// inverted in closed form (Henyey & Greenstein 1941; as in Pharr, Jakob &
// Humphreys 2016, "Physically Based Rendering", 11.3.1). For |g| < 1 the
// term 1 − g + 2gu stays ≥ 1 − |g| > 0.
inline double sample_hg_cosine(double g, double u) {
    if (std::abs(g) < hg_isotropic_below) return std::clamp(1.0 - 2.0 * u, -1.0, 1.0);
    const double s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
    return std::clamp((1.0 + g * g - s * s) / (2.0 * g), -1.0, 1.0);
}

// A direction scattered from unit direction d: cos θ from u1 (sample_hg_cosine),
// azimuth 2π·u2 about d.
inline glm::dvec3 sample_hg_direction(glm::dvec3 d, double g, double u1, double u2) {
    const double c = sample_hg_cosine(g, u1), s = std::sqrt(std::max(0.0, 1.0 - c * c));
    const double phi = 2.0 * std::numbers::pi * u2;
    glm::dvec3 t, b;
    orthonormal_basis(d, t, b);
    return c * d + s * (std::cos(phi) * t + std::sin(phi) * b);
}

}  // namespace shadelab
