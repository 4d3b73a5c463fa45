// optics.hpp — reflection, refraction and Fresnel reflectance at a smooth
// interface between two lossless dielectrics.
//
// Conventions shared by every function here:
// - d is the incident direction, pointing TOWARDS the surface; n is the
//   surface normal on either side (it is flipped internally to face d's
//   side where that matters). Neither needs unit length: vectors are scaled
//   by their largest |component| before normalising (unit_vector,
//   vector_math.hpp), so any finite
//   magnitude (1e-300 .. 1e300, subnormal components, signed zeros) gives
//   the same unit result.
// - n_i is the refractive index on d's side, n_t the one across.
// - cos_i is cos θi in [0, 1]; values outside are clamped, NaN counts as 0.
// - "No interface": an index that is not finite and > 0 (NaN, ±inf, 0,
//   negative), or n_i == n_t, means there is no optical boundary: nothing
//   is reflected (R = 0, T = 1, Schlick 0) and refraction passes d straight
//   through. reflect_dir does not look at indices.
// - Directions that are zero or non-finite: reflect_dir returns the zero
//   vector, refract_dir returns nullopt / false.
// - NaN is never returned.
//
// Each formula lives once, as a template in optics_detail below, shared by
// the double API (src/base/optics.cpp) and the float overloads for hot loops
// (inline here: no allocation, no virtual calls, no std::optional).
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <glm/glm.hpp>

#include "shadelab/vector_math.hpp"

namespace shadelab {

// Fresnel reflectances (R) and transmittances (T) as fractions of power,
// for light polarised parallel (∥, p) and perpendicular (⊥, s) to the plane
// of incidence, and unpolarised (r = (r_par + r_perp)/2). t_* = 1 − r_*.
struct Fresnel {
    double r_par, r_perp, t_par, t_perp, r, t;
};

// cos²θt for the transmitted ray, from cos θi and eta = n_i / n_t.
// Negative means total internal reflection. Exact (bit for bit cos_i²) when
// eta = 1; exactly 1 at normal incidence for any eta (also 0 and +inf).
// cos_i is clamped to [0, 1]; a NaN or negative eta is treated as 1.
double cos2_transmitted(double cos_i, double eta);

// Mirror direction of d about n (unit), or the zero vector if d or n is
// zero or non-finite.
glm::dvec3 reflect_dir(glm::dvec3 d, glm::dvec3 n);

// Refracted direction (unit) of d through the interface with normal n,
// or nullopt on total internal reflection or a zero / non-finite d or n.
// No interface (see above): d normalised. Exactly grazing d (d·n = 0) has
// no "d's side": the transmitted ray then leaves on the side opposite n as given.
std::optional<glm::dvec3> refract_dir(glm::dvec3 d, glm::dvec3 n, double n_i, double n_t);

// Exact Fresnel reflectance/transmittance at incidence cos_i. Total
// internal reflection: every r = 1, every t = 0.
Fresnel fresnel_exact(double cos_i, double n_i, double n_t);

// Schlick's approximation of the unpolarised reflectance. Leaving the
// denser medium (n_i > n_t) it is evaluated at cos θt, as the curve is only
// valid in the angle on the rarer side; 1 under total internal reflection.
double fresnel_schlick(double cos_i, double n_i, double n_t);

namespace optics_detail {

template <class T>
using Vec3 = glm::vec<3, T, glm::defaultp>;

// c ? a : b per component (on values, so that loops of these vectorise).
template <class T>
Vec3<T> select(bool c, Vec3<T> a, Vec3<T> b) {
    return Vec3<T>(c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z);
}

// An index usable for an interface: finite and > 0 (NaN fails both tests).
template <class T>
bool valid_index(T n) {
    return (n > T(0)) & (n <= std::numeric_limits<T>::max());
}

// cos in [0, 1]; NaN goes to 0.
template <class T>
T clamp_cos(T c) {
    return c > T(0) ? (c < T(1) ? c : T(1)) : T(0);
}

// Snell's law (Snell 1621): n_i sin θi = n_t sin θt  ⇒  cos²θt = 1 − η² sin²θi (η = n_i/n_t).
// Written as cos²θi + (1 − η²) sin²θi: for η = 1 the factor (1 − η²) is
// exactly 0, so the result is cos²θi bit for bit (the textbook form rounds
// 1 − sin²θi and does not give it back). (1 − η)(1 + η) is accurate near
// η = 1 (1 − η is exact there, Sterbenz) and (1 − c)(1 + c) near normal
// incidence. s² = 0 returns 1 directly so that η = +inf never meets 0·inf.
template <class T>
T cos2_transmitted(T cos_i, T eta) {
    const T c = clamp_cos(cos_i);
    eta = eta >= T(0) ? eta : T(1);
    const T s2 = (T(1) - c) * (T(1) + c);  // sin²θi
    const T cos2_t = c * c + (T(1) - eta) * (T(1) + eta) * s2;
    return s2 == T(0) ? T(1) : cos2_t;
}

// The two indices of an interface, divided by the larger so that products
// with them cannot overflow (the smaller may underflow to 0: a ratio beyond
// the range of T, handled as its limit).
template <class T>
struct Interface {
    int present;  // 0: no interface (invalid index or n_i == n_t); an int, not a bool: g++ keeps a bool member in memory, and then cannot vectorise a loop over it
    T si, st;      // n_i / max, n_t / max, in [0, 1]
    T eta;         // n_i / n_t; 0 or +inf only for ratios beyond the range of T
};

template <class T>
Interface<T> make_interface(T n_i, T n_t) {
    const T eta = n_i / n_t;
    const bool valid_i = valid_index(n_i), valid_t = valid_index(n_t);
    const bool present = valid_i & valid_t & (n_i != n_t) & (eta != T(1));
    const T m = n_i < n_t ? n_t : n_i;  // std::max, on values
    const T si = n_i / m, st = n_t / m;
    return {present, present ? si : T(1), present ? st : T(1), present ? eta : T(1)};
}

// Fresnel equations (Fresnel 1823; one polarisation, lossless dielectric): R = ((a − b)/(a + b))²
// with (a, b) = (n_i cos θi, n_t cos θt) for ⊥ and (n_t cos θi, n_i cos θt) for ∥.
// These cosine forms have no 0/0 at normal incidence (unlike the sin/tan
// forms). a = b = 0 only at grazing incidence with a vanishing scaled
// index: its limit, R = 1.
template <class T>
T fresnel_reflectance(T a, T b) {
    const T sum = a + b;
    const T r = (a - b) / sum;
    return sum > T(0) ? r * r : T(1);
}

template <class T>
struct Polarised {
    T par, perp;  // R∥, R⊥
};

template <class T>
Polarised<T> fresnel_polarised(T cos_i, Interface<T> f) {
    const T c = clamp_cos(cos_i);
    const T cos2_t = cos2_transmitted(c, f.eta);
    const bool tir = cos2_t < T(0);  // total internal reflection: everything reflects
    const T ct = std::sqrt(tir ? T(0) : cos2_t);
    const T par = fresnel_reflectance(f.st * c, f.si * ct), perp = fresnel_reflectance(f.si * c, f.st * ct);
    return {f.present ? (tir ? T(1) : par) : T(0), f.present ? (tir ? T(1) : perp) : T(0)};
}

template <class T>
T schlick(T cos_i, Interface<T> f) {
    const T ci = clamp_cos(cos_i);
    // Leaving the denser medium: use the angle on the rarer side.
    const bool leaving = f.eta > T(1);
    const T cos2_t = cos2_transmitted(ci, f.eta);
    // Leaving and below 0: total internal reflection. (Nested selects rather
    // than a bool `leaving & below`, which g++ 12 does not vectorise.)
    const bool below = cos2_t < T(0);
    const T c = leaving ? std::sqrt(below ? T(0) : cos2_t) : ci;
    const T r0 = fresnel_reflectance(f.si, f.st);  // Fresnel at normal incidence
    const T m = T(1) - c;
    const T m2 = m * m;
    // Schlick's approximation (Schlick 1994): R ≈ R0 + (1 − R0)(1 − cos θ)^5
    const T r = r0 + (T(1) - r0) * (m2 * m2 * m);
    return f.present ? (leaving ? (below ? T(1) : r) : r) : T(0);
}

// reflect_units and refract_units start from du = unit_vector_select(d),
// nu = unit_vector_select(n) and units_ok = both ok: a loop that reflects
// and refracts the same rays (secondary.cpp) makes them once, in its
// vectorised part. Separate arguments, not a struct: with one, g++ 12 stops
// vectorising that loop. always_inline: inlined, reflect and refract_select
// below are the same code as before the split, so their FMA contraction (and
// their bits) cannot depend on g++'s inlining choice.
template <class T>
[[gnu::always_inline]] inline Vec3<T> reflect_units(Vec3<T> du, Vec3<T> nu, bool units_ok) {
    bool ok_r;
    // Law of reflection: r = d − 2 (d·n) n (angle of reflection = angle of incidence)
    const Vec3<T> r = du - (T(2) * glm::dot(du, nu)) * nu;
    const Vec3<T> ru = unit_vector_select(r, ok_r);  // |r| = 1 up to rounding; this removes the rounding
    return select(units_ok & ok_r, ru, Vec3<T>(T(0)));
}

template <class T>
Vec3<T> reflect(Vec3<T> d, Vec3<T> n) {
    bool ok_d, ok_n;
    const Vec3<T> du = unit_vector_select(d, ok_d), nu = unit_vector_select(n, ok_n);
    return reflect_units(du, nu, ok_d & ok_n);
}

// Branch-free (selects), so that a loop of them vectorises: the renderer
// refracts a block of glass rays at once (secondary.cpp), with the same bits
// as one call here.
// ok false: total internal reflection or a zero / non-finite d or n, and the
// result is then meaningless (refract below leaves `out` untouched).
// refract_units: refract_select from du, nu_given and units_ok as for
// reflect_units, and f = make_interface(n_i, n_t).
template <class T>
[[gnu::always_inline]] inline Vec3<T> refract_units(Vec3<T> du, Vec3<T> nu_given, bool units_ok, Interface<T> f,
                                                    bool& ok) {
    bool ok_t;
    const T dn_given = glm::dot(du, nu_given);
    // No interface / normal incidence: undeviated.
    const bool straight = !f.present | (std::abs(dn_given) >= T(1));
    const bool flip = dn_given > T(0);  // face the normal towards d's side
    const Vec3<T> nu = select(flip, -nu_given, nu_given);
    const T dn = flip ? -dn_given : dn_given;
    const T c = clamp_cos(-dn);
    const T cos2_t = cos2_transmitted(c, f.eta);
    const bool tir = !straight & (cos2_t < T(0));  // total internal reflection
    // d = −cos θi n + tangential part (length sin θi). The transmitted ray is
    // −cos θt n + η · tangential part (Snell); multiplied through by n_t/max
    // so that no factor can overflow: t ∝ n_i (d + cos θi n) − n_t cos θt n.
    const Vec3<T> t = f.si * (du + c * nu) - (f.st * std::sqrt(tir ? T(0) : cos2_t)) * nu;
    const Vec3<T> tu = unit_vector_select(t, ok_t);  // t = 0 cannot happen for a present interface
    ok = units_ok & !tir;
    return select(straight | !ok_t, du, tu);
}

template <class T>
Vec3<T> refract_select(Vec3<T> d, Vec3<T> n, T n_i, T n_t, bool& ok) {
    bool ok_d, ok_n;
    const Vec3<T> du = unit_vector_select(d, ok_d), nu = unit_vector_select(n, ok_n);
    return refract_units(du, nu, ok_d & ok_n, make_interface(n_i, n_t), ok);
}

template <class T>
bool refract(Vec3<T> d, Vec3<T> n, T n_i, T n_t, Vec3<T>& out) {
    bool ok;
    const Vec3<T> t = refract_select(d, n, n_i, n_t, ok);
    if (ok) out = t;
    return ok;
}

}  // namespace optics_detail

// Float overloads for the renderer's hot loops: the same formulas in float.
// refract_dir_select: refract_dir without a branch (ok as refract_dir's
// result; the direction is meaningless where ok is false), for loops that
// g++ should vectorise.
inline glm::vec3 refract_dir_select(glm::vec3 d, glm::vec3 n, float n_i, float n_t, bool& ok) {
    return optics_detail::refract_select(d, n, n_i, n_t, ok);
}
inline glm::vec3 reflect_dir(glm::vec3 d, glm::vec3 n) { return optics_detail::reflect(d, n); }

// True and `out` = unit refracted direction, or false (out untouched) on
// total internal reflection or a zero / non-finite d or n.
inline bool refract_dir(glm::vec3 d, glm::vec3 n, float n_i, float n_t, glm::vec3& out) {
    return optics_detail::refract(d, n, n_i, n_t, out);
}

// Unpolarised exact Fresnel reflectance R = (R∥ + R⊥)/2.
inline float fresnel_exact_r(float cos_i, float n_i, float n_t) {
    const auto p = optics_detail::fresnel_polarised(cos_i, optics_detail::make_interface(n_i, n_t));
    return 0.5f * (p.par + p.perp);
}

inline float fresnel_schlick(float cos_i, float n_i, float n_t) {
    return optics_detail::schlick(cos_i, optics_detail::make_interface(n_i, n_t));
}

}  // namespace shadelab
