// bssrdf.cpp — the dipole and the normalised diffusion profile (bssrdf.hpp).
#include "shade/bssrdf.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace shadelab {

namespace {

constexpr double pi = std::numbers::pi;

// The coefficients a profile is defined for: finite, σs' > 0 (something
// scatters back), σa ≥ 0. Anything else is a dark channel.
bool scatters(double sigma_a, double sigma_s_prime) {
    return std::isfinite(sigma_a) && std::isfinite(sigma_s_prime) && sigma_a >= 0 && sigma_s_prime > 0;
}

// η outside (0, ∞) or NaN reads as 1 (no interface).
double usable_eta(double eta) { return std::isfinite(eta) && eta > 0 ? eta : 1.0; }

// One pole's part of the dipole at distance d from it:
// z (σtr d + 1) e^{−σtr d} / d³ (the bracket of Jensen et al. 2001's R_d(r)).
double pole(double z, double sigma_tr, double d) { return z * (sigma_tr * d + 1.0) * std::exp(-sigma_tr * d) / (d * d * d); }

// One pole's radial distribution: with d = √(r² + z²), its CDF is
// F(d) = 1 − (z/d) e^{−σtr (d − z)} (the integral of pole() · r dr, in
// closed form). Inverted in x = ln(d/z): h(x) = c − x − k(eˣ − 1) = 0 with
// c = −ln(1 − u), k = σtr z (≤ ~6 for any medium: scale-free). h is concave
// and decreasing, and x₀ = c is its root's right bound, so Newton's steps
// approach the root from the right without overshooting.
double invert_pole(double z, double sigma_tr, double u) {
    const double c = -std::log1p(-std::clamp(u, 0.0, 1.0 - 0x1p-30));
    const double k = sigma_tr * z;
    double x = c;
    for (int it = 0; it < 60; ++it) {
        const double ex = std::exp(x);
        const double step = (c - x - k * (ex - 1.0)) / (1.0 + k * ex);
        x = std::max(x + step, 0.0);
        if (std::abs(step) <= 1e-13 * std::max(1.0, x)) break;
    }
    return z * std::sqrt(std::expm1(2.0 * x));  // r = √(d² − z²)
}

}  // namespace

double diffuse_fresnel_reflectance(double eta) {
    eta = usable_eta(eta);
    // Egan & Hilgeman 1979, as Jensen et al. 2001 quote it.
    return -1.440 / (eta * eta) + 0.710 / eta + 0.668 + 0.0636 * eta;
}

double boundary_term(double eta) {
    const double fdr = diffuse_fresnel_reflectance(eta);
    return (1.0 + fdr) / (1.0 - fdr);
}

double dipole_total_reflectance(double alpha_prime, double eta) {
    if (!(alpha_prime > 0)) return 0.0;
    const double a = std::min(alpha_prime, 1.0);
    const double root = std::sqrt(3.0 * (1.0 - a));
    // Jensen et al. 2001 (the dipole integrated over the plane).
    return 0.5 * a * (1.0 + std::exp(-4.0 / 3.0 * boundary_term(eta) * root)) * std::exp(-root);
}

DipoleChannel make_dipole(double sigma_a, double sigma_s_prime, double eta) {
    DipoleChannel c;
    if (!scatters(sigma_a, sigma_s_prime)) return c;
    const double sigma_t = sigma_a + sigma_s_prime;
    c.alpha_prime = sigma_s_prime / sigma_t;
    c.sigma_tr = std::sqrt(3.0 * sigma_a * sigma_t);
    c.z_r = 1.0 / sigma_t;
    c.z_v = c.z_r * (1.0 + 4.0 / 3.0 * boundary_term(eta));
    c.total = dipole_total_reflectance(c.alpha_prime, eta);
    const double real = std::exp(-c.sigma_tr * c.z_r), virt = std::exp(-c.sigma_tr * c.z_v);
    c.real_share = real / (real + virt);
    return c;
}

double dipole_profile(const DipoleChannel& c, double r) {
    if (c.dark() || !(r >= 0 && r < INFINITY)) return 0.0;  // R(∞) = 0; no ∞·0
    const double r2 = r * r;
    const double d_r = std::sqrt(r2 + c.z_r * c.z_r), d_v = std::sqrt(r2 + c.z_v * c.z_v);
    // Jensen et al. 2001: R_d(r) = α'/(4π) [pole(z_r, d_r) + pole(z_v, d_v)].
    return c.alpha_prime / (4.0 * pi) * (pole(c.z_r, c.sigma_tr, d_r) + pole(c.z_v, c.sigma_tr, d_v));
}

double sample_dipole_radius(const DipoleChannel& c, double u_pole, double u) {
    if (c.dark()) return 0.0;
    return invert_pole(u_pole < c.real_share ? c.z_r : c.z_v, c.sigma_tr, u);
}

double burley_shape(double albedo) {
    const double a = std::clamp(albedo, 0.0, 1.0);
    // Christensen & Burley 2015 (their fit for the searchlight configuration, ℓ = mean free path).
    return 1.85 - a + 7.0 * std::pow(std::abs(a - 0.8), 3.0);
}

BurleyChannel make_burley(double sigma_a, double sigma_s_prime, double eta) {
    BurleyChannel c;
    if (!scatters(sigma_a, sigma_s_prime)) return c;
    const double sigma_t = sigma_a + sigma_s_prime;
    c.albedo = dipole_total_reflectance(sigma_s_prime / sigma_t, eta);
    c.s = burley_shape(c.albedo) * sigma_t;
    return c;
}

double burley_profile(const BurleyChannel& c, double r) {
    if (c.dark() || !(r >= 0 && r < INFINITY)) return 0.0;  // R(∞) = 0; no ∞·0
    const double x = std::max(r, 1e-6 / c.s);
    return c.albedo * c.s * (std::exp(-c.s * x) + std::exp(-c.s * x / 3.0)) / (8.0 * pi * x);
}

double sample_burley_radius(const BurleyChannel& c, double u_lobe, double u) {
    if (c.dark()) return 0.0;
    const double rate = u_lobe < 0.25 ? c.s : c.s / 3.0;
    return -std::log1p(-std::clamp(u, 0.0, 1.0 - 0x1p-30)) / rate;
}

}  // namespace shadelab
