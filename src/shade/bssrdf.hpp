// bssrdf.hpp — diffusion profiles of a semi-infinite medium, per colour
// channel: Jensen et al. 2001's classical dipole and Christensen & Burley
// 2015's normalised diffusion, each with its total diffuse reflectance and
// an exact sampler of its radius (for probe rays, subsurface.hpp).
//
// Units: r and the coefficients in scene units (σ per unit); a profile
// R(r) is reflected exitance per unit incident flux per unit area, so
// 2π ∫ R(r) r dr over [0, ∞) is the total diffuse reflectance.
// Evaluated in double: σt up to float's max keeps z_r² and 1/z_r² finite.
#pragma once

namespace shadelab {

// Egan & Hilgeman 1979's polynomial fit of the diffuse Fresnel reflectance
// Fdr(η) (η = n_medium / n_outside), as Jensen et al. 2001 use it.
double diffuse_fresnel_reflectance(double eta);

// Jensen et al. 2001: the boundary term A = (1 + Fdr) / (1 − Fdr).
double boundary_term(double eta);

// Jensen et al. 2001: the dipole's total diffuse reflectance
// R_d(α') = (α'/2)(1 + e^{−(4/3)A√(3(1−α'))}) e^{−√(3(1−α'))}.
double dipole_total_reflectance(double alpha_prime, double eta);

// One channel of the dipole: a real source at depth z_r = 1/σt' and a
// virtual one at height z_v = z_r(1 + 4A/3). A medium that cannot scatter
// (σs' = 0, or σt' not positive) is "dark": every value 0.
struct DipoleChannel {
    double alpha_prime = 0, sigma_tr = 0, z_r = 0, z_v = 0;
    double total = 0;       // R_d(α'): the profile's integral over the plane
    double real_share = 0;  // the real pole's part of `total` (sampling picks it with this probability)
    bool dark() const { return !(total > 0); }
};
DipoleChannel make_dipole(double sigma_a, double sigma_s_prime, double eta);

// Jensen et al. 2001's R_d(r); finite at r = 0 (d_r ≥ z_r > 0).
double dipole_profile(const DipoleChannel& c, double r);

// A radius distributed as 2πr R_d(r) / R_d (exactly): pole by `u_pole`,
// then its radial CDF inverted at u (see bssrdf.cpp).
double sample_dipole_radius(const DipoleChannel& c, double u_pole, double u);

// One channel of Christensen & Burley 2015's profile with surface albedo A
// (here the dipole's R_d(α'), so both models reflect the same total) and
// shape s = fit(A)/ℓ, ℓ = 1/σt' (their searchlight fit).
struct BurleyChannel {
    double albedo = 0, s = 0;
    bool dark() const { return !(albedo > 0) || !(s > 0); }
};
BurleyChannel make_burley(double sigma_a, double sigma_s_prime, double eta);

// Christensen & Burley 2015's searchlight fit s·ℓ = 1.85 − A + 7|A − 0.8|³.
double burley_shape(double albedo);

// Christensen & Burley 2015: R(r) = A s (e^{−sr} + e^{−sr/3}) / (8π r).
// Singular (∝ 1/r) at 0 but integrable: evaluated at max(r, 1e-6/s).
double burley_profile(const BurleyChannel& c, double r);

// A radius distributed as 2πr R(r) / A (exactly): e^{−sr} with
// probability 1/4, e^{−sr/3} with 3/4, picked by `u_lobe`.
double sample_burley_radius(const BurleyChannel& c, double u_lobe, double u);

}  // namespace shadelab
