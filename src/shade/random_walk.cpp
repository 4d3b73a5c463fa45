// random_walk.cpp — the volumetric random walk (random_walk.hpp).
//
// The walk is traced from the eye: the view ray refracts into the medium at
// p and flies on. Per channel k a flight of length s to a collision changes
// the path weight β_k ← β_k · σs_k e^{−σt_k s} / pdf_c(s), one to the
// boundary at distance t by β_k ← β_k · e^{−σt_k t} / pdf_b(t), with the
// flight drawn from one channel's e^{−σt s} (the hero, picked uniformly
// among the channels that scatter) and the balance heuristic over them:
// pdf_c(s) = (1/L) Σ σt_c e^{−σt_c s}, pdf_b(t) = (1/L) Σ e^{−σt_c t}. So one
// walk serves every channel.
//
// At the boundary the walk is reflected back inside with the exact Fresnel
// reflectance seen from inside (total internal reflection included) and
// leaves otherwise; choosing by that probability keeps β. At a collision v
// it scatters with the Henyey–Greenstein phase function (phase_function.hpp)
// and, first, adds the light of every emitter (medium_lights.hpp) that
// reaches v through the boundary: the light refracts in at x_b and runs
// straight to v, so
//     β_k · p_HG(t_in · −d) · E_in,k · e^{−σt_k |v − x_b|},
//     E_in = E(x_b) · T(θ_l) · cos θ_l / cos θ_t,
// E the emitter's irradiance on a surface facing it, T the Fresnel
// transmittance into the medium, θ_l and θ_t the angles of the light and
// of its refracted direction t_in to the normal (the beam's flux per area of
// boundary, T E cos θ_l, spread across the refracted beam). x_b is found by a
// few steps of refraction at the face first met (exact at a flat part of
// the boundary; at a curved one, not converged, the light is left out).
// Light that reflects inside before its first collision is not sampled.
// Russian roulette on max_k β_k ends walks whose weight is low (unbiased:
// the survivors are divided by their survival probability).
//
// A medium whose mean free paths float positions cannot resolve is walked
// in the half-space under the tangent plane instead (too_fine below).
//
// Radiance leaving the medium: L_o = T(θ_o) L_i / η² (radiance over n² is
// what crosses an interface unchanged), times π for the renderer's units.
#include "shade/random_walk.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "scene/area_light.hpp"
#include "shade/medium_lights.hpp"
#include "shade/phase_function.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/optics.hpp"

namespace shadelab {

namespace {

constexpr double pi = std::numbers::pi;

// Refraction steps that look for the boundary point x_b a light enters at.
constexpr int max_entry_steps = 3;
// Two faces whose unit normals agree this well are one plane for the entry search.
constexpr float same_plane_cos = 1.0f - 1e-6f;

double unit(uint32_t h) { return double(h >> 8) * 0x1p-24; }

// The fraction of light crossing the surface from outside (index 1) at incidence cos.
double transmitted(double cos, double eta) {
    if (!(cos > 0)) return 0.0;
    return eta == 1.0 ? 1.0 : fresnel_exact(std::min(cos, 1.0), 1.0, eta).t;
}

// Everything one point's walks share.
struct WalkContext {
    const ShadeFrame& job;
    const MediumProfile& m;
    const WalkStart& s;
    uint64_t& rays;
};

// The first surface along a ray from x: the medium's own boundary, another
// surface (opaque: it ends the walk or blocks the light), or nothing (the
// walk is not inside a closed surface: it left through a hole).
struct Boundary {
    enum Kind { none, own, other } kind = none;
    float t = INFINITY;
    uint32_t triangle = no_triangle;
    glm::vec3 n_out{0.0f};  // unit geometric normal on the side the ray crosses to
};

Boundary boundary_along(const WalkContext& w, glm::vec3 x, glm::vec3 d, uint32_t ignore) {
    Boundary b;
    Ray ray;
    ray.origin = x, ray.dir = d, ray.ignore = ignore;
    RayHit hit;
    ++w.rays;
    if (!intersect_closest(*w.job.bvh, ray, hit)) return b;
    b.t = hit.t, b.triangle = hit.triangle;
    b.kind = w.job.mesh.material_of[hit.triangle] == w.s.material ? Boundary::own : Boundary::other;
    const glm::uvec3 tri = w.job.mesh.triangles[hit.triangle];
    const glm::vec3 g =
        unit_face_normal(w.job.mesh.positions[tri.x], w.job.mesh.positions[tri.y], w.job.mesh.positions[tri.z]);
    b.n_out = glm::dot(g, d) >= 0.0f ? g : -g;
    return b;
}

// Where emitter e's light enters on its way to v: the boundary point (in
// `b`) and the refracted direction t_in it travels on to v. False when
// there is none (opaque surface, no boundary, a light below the face, or a
// curved boundary where the steps do not settle).
bool entry_point(const WalkContext& w, const Emitter& e, glm::vec3 v, const Arrival& at_v, Boundary& b,
                 glm::vec3& t_in) {
    glm::vec3 dir = at_v.dir, n_prev(0.0f);
    t_in = -at_v.dir;
    for (int step = 0; step < max_entry_steps; ++step) {
        b = boundary_along(w, v, dir, no_triangle);
        if (b.kind != Boundary::own) return false;
        if (w.m.eta == 1.0f || (step > 0 && glm::dot(b.n_out, n_prev) > same_plane_cos)) return true;
        const Arrival at_b = arrival(e, v + b.t * dir);
        if (!at_b.ok || !refract_dir(-at_b.dir, -b.n_out, 1.0f, w.m.eta, t_in)) return false;
        n_prev = b.n_out, dir = -t_in;
    }
    return false;
}

// The light of emitter e scattered at v towards −d (the walk arrived along d), per channel, before β.
glm::dvec3 in_scattered(const WalkContext& w, const Emitter& e, glm::vec3 v, glm::vec3 d) {
    const Arrival at_v = arrival(e, v);
    Boundary b;
    glm::vec3 t_in;
    if (!at_v.ok || !entry_point(w, e, v, at_v, b, t_in)) return glm::dvec3(0.0);
    const glm::vec3 xb = v + b.t * -t_in;
    // Index 1: the straight line, falloff from v (exact); else the light
    // as it arrives at x_b, bent into the medium there.
    const Arrival a = w.m.eta == 1.0f ? at_v : arrival(e, xb);
    const double cos_l = glm::dot(a.dir, b.n_out), cos_t = -glm::dot(t_in, b.n_out);
    if (!a.ok || !(cos_l > 0) || !(cos_t > 1e-6)) return glm::dvec3(0.0);
    if (e.shadowed && !emitter_visible(*w.job.bvh, e, xb, b.n_out, b.triangle, w.rays)) return glm::dvec3(0.0);
    const double spread = w.m.eta == 1.0f ? 1.0 : transmitted(cos_l, w.m.eta) * cos_l / cos_t;
    const double phase = henyey_greenstein(w.m.g, -glm::dot(glm::dvec3(t_in), glm::dvec3(d)));
    glm::dvec3 l;
    for (int k = 0; k < 3; ++k) l[k] = phase * spread * a.e[k] * std::exp(-w.m.sigma_t[k] * double(b.t));
    return l;
}

// The balance heuristic's densities of a flight (header comment).
double collision_density(const MediumProfile& m, double s) {
    double pdf = 0.0;
    for (int i = 0; i < m.live_count; ++i) pdf += m.sigma_t[m.live[i]] * std::exp(-m.sigma_t[m.live[i]] * s);
    return pdf / m.live_count;
}
double passing_density(const MediumProfile& m, double t) {
    double pdf = 0.0;
    for (int i = 0; i < m.live_count; ++i) pdf += std::exp(-m.sigma_t[m.live[i]] * t);
    return pdf / m.live_count;
}

// A walk's state: where it is, where it goes, what it still carries.
struct WalkState {
    glm::vec3 x, d;
    uint32_t ignore = no_triangle;  // the face it was just reflected at
    glm::dvec3 beta{0.0};
    uint32_t seed;  // this walk's random numbers
};

// A collision at distance s: weight, next-event light, roulette, scattering.
// False: the roulette ended the walk.
bool collide(const WalkContext& w, WalkState& st, double s, int bounce, glm::dvec3& sum) {
    const MediumProfile& m = w.m;
    const double pdf = collision_density(m, s);
    for (int k = 0; k < 3; ++k) st.beta[k] *= pdf > 0 ? m.sigma_s[k] * std::exp(-m.sigma_t[k] * s) / pdf : 0.0;
    st.x = st.x + float(s) * st.d, st.ignore = no_triangle;
    glm::dvec3 light(0.0);
    for_each_emitter(w.job, hash_seed(st.seed, uint32_t(bounce), 0x3a5u),
                     [&](const Emitter& e) { light += in_scattered(w, e, st.x, st.d); });
    sum += st.beta * light;
    const double q = std::min(1.0, std::max({st.beta.x, st.beta.y, st.beta.z}));
    if (!(q > 0) || (q < 1.0 && unit(hash_seed(st.seed, uint32_t(bounce), 0x3a6u)) >= q)) return false;
    st.beta /= q;
    const glm::dvec3 d = sample_hg_direction(glm::dvec3(st.d), m.g, unit(hash_seed(st.seed, uint32_t(bounce), 0x3a3u)),
                                             unit(hash_seed(st.seed, uint32_t(bounce), 0x3a4u)));
    st.d = glm::vec3(glm::normalize(d));
    return true;
}

// The boundary reached at b: weight, then inside again by Fresnel
// reflection (true) or out of the medium (false).
bool meet_boundary(const WalkContext& w, WalkState& st, const Boundary& b, int bounce) {
    const double pdf = passing_density(w.m, b.t);
    for (int k = 0; k < 3; ++k) st.beta[k] *= pdf > 0 ? std::exp(-w.m.sigma_t[k] * double(b.t)) / pdf : 0.0;
    const double cos_i = std::min(1.0, std::abs(double(glm::dot(st.d, b.n_out))));
    const double r = w.m.eta == 1.0f ? 0.0 : fresnel_exact(cos_i, w.m.eta, 1.0).r;
    if (!(unit(hash_seed(st.seed, uint32_t(bounce), 0x3a7u)) < r)) return false;
    const glm::vec3 xb = st.x + b.t * st.d;
    st.d = reflect_dir(st.d, b.n_out);
    st.x = offset_ray_origin(xb, -b.n_out), st.ignore = b.triangle;
    return glm::dot(st.d, st.d) > 0.5f;
}

// One walk from `x` along unit `d`; returns its contribution per channel.
glm::dvec3 walk(const WalkContext& w, glm::vec3 x, glm::vec3 d, int path) {
    const MediumProfile& m = w.m;
    WalkState st{x, d, no_triangle, glm::dvec3(0.0), hash_seed(w.s.seed, uint32_t(path), 0x3a1u)};
    for (int i = 0; i < m.live_count; ++i) st.beta[m.live[i]] = 1.0;
    const int hero = m.live[std::min(int(unit(hash_seed(st.seed, 0, 0x3a0u)) * m.live_count), m.live_count - 1)];
    glm::dvec3 sum(0.0);
    for (int bounce = 0; bounce < max_walk_bounces; ++bounce) {
        const double s = -std::log1p(-unit(hash_seed(st.seed, uint32_t(bounce), 0x3a2u))) / m.sigma_t[hero];
        // The flight ray looks all the way (not only to s): nothing ahead
        // means the walk is outside every closed surface, out through a hole.
        // (Checking only every few flights, with rays of length s, traced
        // 2.2x the rays on the demo bunny: walks out of its open base live on.)
        const Boundary b = boundary_along(w, st.x, st.d, st.ignore);
        if (b.kind == Boundary::none) break;  // an open mesh: the walk left through a hole
        if (s < double(b.t)) {
            if (!collide(w, st, s, bounce, sum)) break;
        } else if (b.kind == Boundary::other || !meet_boundary(w, st, b, bounce)) {
            break;  // out of the medium, or into an opaque surface inside it
        }
        if (!(std::max({st.beta.x, st.beta.y, st.beta.z}) > 1e-30)) break;
    }
    return sum;
}

// ---- the half-space walk, for mean free paths below what float positions resolve

// A mean free path shorter than this (relative to |p|) is below what float
// positions resolve: flights would not move the walk. Such a medium is
// walked in the half-space under p's tangent plane, in double, in p's frame
// (the features it would see are ≥ 10⁴ mean free paths away), lit as at p.
bool too_fine(const MediumProfile& m, glm::vec3 p) {
    const double scale = std::max({1.0f, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    double longest = 0.0;
    for (int i = 0; i < m.live_count; ++i) longest = std::max(longest, 1.0 / m.sigma_t[m.live[i]]);
    return longest < 1e-4 * scale;
}

// The light of emitter e scattered at depth z (walk direction d) under the
// plane of outward normal n through p: as in_scattered, with the boundary
// point straight up the refracted light direction.
glm::dvec3 half_space_light(const WalkContext& w, const Emitter& e, glm::dvec3 n, double z, glm::dvec3 d) {
    const Arrival a = arrival(e, w.s.p);
    const double cos_l = glm::dot(glm::dvec3(a.dir), n);
    if (!a.ok || !(cos_l > 0)) return glm::dvec3(0.0);
    const std::optional<glm::dvec3> t_in = refract_dir(-glm::dvec3(a.dir), n, 1.0, double(w.m.eta));
    const double cos_t = t_in ? -glm::dot(*t_in, n) : 0.0;
    if (!(cos_t > 1e-6)) return glm::dvec3(0.0);
    if (e.shadowed && !emitter_visible(*w.job.bvh, e, w.s.p, glm::vec3(n), no_triangle, w.rays)) return glm::dvec3(0.0);
    const double spread = w.m.eta == 1.0f ? 1.0 : transmitted(cos_l, w.m.eta) * cos_l / cos_t;
    const double phase = henyey_greenstein(w.m.g, -glm::dot(*t_in, d));
    glm::dvec3 l;
    for (int k = 0; k < 3; ++k) l[k] = phase * spread * a.e[k] * std::exp(-w.m.sigma_t[k] * z / cos_t);
    return l;
}

// One walk in that half-space from depth 0 along unit d (d·n < 0).
glm::dvec3 half_space_walk(const WalkContext& w, glm::dvec3 n, glm::dvec3 d, int path) {
    const MediumProfile& m = w.m;
    const uint32_t seed = hash_seed(w.s.seed, uint32_t(path), 0x3a1u);
    glm::dvec3 beta(0.0), sum(0.0);
    for (int i = 0; i < m.live_count; ++i) beta[m.live[i]] = 1.0;
    const int hero = m.live[std::min(int(unit(hash_seed(seed, 0, 0x3a0u)) * m.live_count), m.live_count - 1)];
    double z = 0.0;
    for (int bounce = 0; bounce < max_walk_bounces; ++bounce) {
        const auto u = [&](uint32_t stream) { return unit(hash_seed(seed, uint32_t(bounce), stream)); };
        const double s = -std::log1p(-u(0x3a2u)) / m.sigma_t[hero], up = glm::dot(d, n);
        const double t_b = up > 0 ? z / up : INFINITY;
        if (s < t_b) {
            const double pdf = collision_density(m, s);
            for (int k = 0; k < 3; ++k) beta[k] *= pdf > 0 ? m.sigma_s[k] * std::exp(-m.sigma_t[k] * s) / pdf : 0.0;
            z -= s * up;
            glm::dvec3 light(0.0);
            for_each_emitter(w.job, hash_seed(seed, uint32_t(bounce), 0x3a5u),
                             [&](const Emitter& e) { light += half_space_light(w, e, n, z, d); });
            sum += beta * light;
            const double q = std::min(1.0, std::max({beta.x, beta.y, beta.z}));
            if (!(q > 0) || (q < 1.0 && u(0x3a6u) >= q)) break;
            beta /= q;
            d = glm::normalize(sample_hg_direction(d, m.g, u(0x3a3u), u(0x3a4u)));
        } else {
            const double pdf = passing_density(m, t_b);
            for (int k = 0; k < 3; ++k) beta[k] *= pdf > 0 ? std::exp(-m.sigma_t[k] * t_b) / pdf : 0.0;
            const double r = m.eta == 1.0f ? 0.0 : fresnel_exact(std::min(up, 1.0), m.eta, 1.0).r;
            if (!(u(0x3a7u) < r)) break;  // out of the medium
            z = 0.0, d -= 2.0 * up * n;
        }
        if (!(std::max({beta.x, beta.y, beta.z}) > 1e-30)) break;
    }
    return sum;
}

}  // namespace

glm::dvec3 random_walk(const ShadeFrame& job, const MediumProfile& m, const WalkStart& s, int paths, uint64_t& rays) {
    const glm::vec3 view = s.eye - s.p;
    const float view2 = glm::dot(view, view);
    const int lights = job.lights.point_count + job.lights.directional_count + job.shadowed.point_count +
                       job.shadowed.directional_count + int(job.area.lights.size());
    if (!(view2 > tiny_length2) || m.live_count == 0 || lights == 0) return glm::dvec3(0.0);  // nothing to gather
    for (int i = 0; i < m.live_count; ++i)
        if (!(m.sigma_t[m.live[i]] > 0) || !std::isfinite(m.sigma_t[m.live[i]])) return glm::dvec3(0.0);
    const glm::vec3 wo = view * inverse_length(view2);
    const double cos_o = glm::dot(s.n, wo);
    const double ft_o = transmitted(cos_o, m.eta);
    if (!(ft_o > 0)) return glm::dvec3(0.0);
    // Into the medium: the view ray refracted at the shading normal, from
    // just inside the geometric surface.
    glm::vec3 d;
    if (!refract_dir(-wo, s.n, 1.0f, m.eta, d)) return glm::dvec3(0.0);
    const glm::vec3 outward = glm::dot(s.g, wo) > 0.0f ? s.g : -s.g;
    const glm::vec3 x = offset_ray_origin(s.p, -outward);
    const WalkContext w{job, m, s, rays};
    const bool fine = too_fine(m, s.p);
    // The half-space's plane is the geometric one; the view ray enters it downwards.
    const glm::dvec3 n(outward), d_fine = glm::dot(glm::dvec3(d), n) < 0 ? glm::dvec3(d) : glm::dvec3(-wo);
    glm::dvec3 sum(0.0);
    for (int path = 0; path < paths; ++path) sum += fine ? half_space_walk(w, n, d_fine, path) : walk(w, x, d, path);
    return sum * (pi * ft_o / (double(m.eta) * m.eta * paths));
}

}  // namespace shadelab
