// random_walk.cpp — the volumetric random walk (random_walk.hpp).
//
// Per channel k, a collision at distance s along a flight contributes the
// path weight β_k ← β_k · σs_k e^{−σt_k s} / pdf(s), with the flight drawn
// from one channel's e^{−σt s} (the hero, picked uniformly per walk) and
// pdf(s) = (1/3) Σ_c σt_c e^{−σt_c s}: the balance heuristic over the three
// channels, so one walk serves all of them. At a collision v the light
// scattered towards the eye is β_k · (1/4π) · L_k · e^{−σt_k t_b} · Ft, t_b
// the distance from v to the boundary towards the light.
#include "shade/random_walk.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "scene/area_light.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/optics.hpp"

namespace shadelab {

namespace {

constexpr double pi = std::numbers::pi;

double unit(uint32_t h) { return double(h >> 8) * 0x1p-24; }

double transmitted(double cos, double eta) {
    if (!(cos > 0)) return 0.0;
    return eta == 1.0 ? 1.0 : fresnel_exact(std::min(cos, 1.0), 1.0, eta).t;
}

// Light reaching collision v from the lights of `l` through the boundary,
// per channel, before the 1/(4π) and β.
glm::dvec3 light_at(const ShadeFrame& job, const MediumProfile& m, const LightArrays& l, bool shadowed, glm::vec3 v,
                    uint32_t material, uint64_t& rays) {
    glm::dvec3 sum(0.0);
    const int count = l.point_count + l.directional_count;
    for (int i = 0; i < count; ++i) {
        const bool point = i < l.point_count;
        const int j = point ? i : i - l.point_count;
        const glm::vec3 at = point ? glm::vec3(l.pos_x[j], l.pos_y[j], l.pos_z[j]) : glm::vec3(l.dir_x[j], l.dir_y[j], l.dir_z[j]);
        const glm::vec3 to = point ? at - v : at;
        const float len2 = glm::dot(to, to);
        if (!(len2 > tiny_length2)) continue;
        Ray ray;
        ray.origin = v, ray.dir = to * inverse_length(len2), ray.tmax = point ? std::sqrt(len2) : INFINITY;
        RayHit hit;
        ++rays;
        if (!intersect_closest(*job.bvh, ray, hit)) continue;  // the light is inside the medium: not lit this way
        if (job.mesh.material_of[hit.triangle] != material) continue;  // another surface: opaque
        const glm::uvec3 t = job.mesh.triangles[hit.triangle];
        const glm::vec3 g = unit_face_normal(job.mesh.positions[t.x], job.mesh.positions[t.y], job.mesh.positions[t.z]);
        const double cos_b = std::abs(glm::dot(g, ray.dir));
        const glm::vec3 xb = ray.origin + hit.t * ray.dir;
        if (shadowed) {
            Ray out;
            out.origin = offset_ray_origin(xb, glm::dot(g, ray.dir) > 0.0f ? g : -g);
            out.dir = point ? at - out.origin : at, out.tmax = point ? 1.0f : INFINITY, out.ignore = hit.triangle;
            ++rays;
            if (occluded(*job.bvh, out)) continue;
        }
        const double w = transmitted(cos_b, m.eta) * (point ? inverse_square_falloff(len2) : 1.0);
        const glm::dvec3 le = point ? glm::dvec3(l.int_r[j], l.int_g[j], l.int_b[j]) : glm::dvec3(l.rad_r[j], l.rad_g[j], l.rad_b[j]);
        for (int k = 0; k < 3; ++k) sum[k] += w * le[k] * std::exp(-m.sigma_t[k] * hit.t);
    }
    return sum;
}

// One walk from `x` along unit `d`; returns its contribution per channel.
glm::dvec3 walk(const ShadeFrame& job, const MediumProfile& m, const WalkStart& s, glm::vec3 x, glm::vec3 d, int path,
                uint64_t& rays) {
    glm::dvec3 beta(1.0), sum(0.0);
    const int hero = m.live[std::min(int(unit(hash_seed(s.seed, path, 0x3a1u)) * m.live_count), m.live_count - 1)];
    for (int bounce = 0; bounce < max_walk_bounces; ++bounce) {
        const uint32_t key = uint32_t(path) * 4096u + uint32_t(bounce);
        const double dist = -std::log1p(-unit(hash_seed(s.seed, key, 0x3a2u))) / m.sigma_t[hero];
        Ray ray;
        ray.origin = x, ray.dir = d, ray.tmax = float(dist);
        RayHit hit;
        ++rays;
        if (intersect_closest(*job.bvh, ray, hit)) break;  // left the medium before colliding
        double pdf = 0.0;
        for (int c = 0; c < 3; ++c) pdf += m.sigma_t[c] * std::exp(-m.sigma_t[c] * dist) / 3.0;
        for (int c = 0; c < 3; ++c) beta[c] *= pdf > 0 ? m.sigma_s[c] * std::exp(-m.sigma_t[c] * dist) / pdf : 0.0;
        if (!(std::max({beta.x, beta.y, beta.z}) > 1e-30)) break;
        x = x + float(dist) * d;
        const glm::dvec3 l = light_at(job, m, job.lights, false, x, s.material, rays) +
                             light_at(job, m, job.shadowed, true, x, s.material, rays);
        sum += beta * l / (4.0 * pi);
        // Isotropic scattering: a uniform direction on the sphere.
        const double z = 1.0 - 2.0 * unit(hash_seed(s.seed, key, 0x3a3u)), phi = 2.0 * pi * unit(hash_seed(s.seed, key, 0x3a4u));
        const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
        d = glm::vec3(float(r * std::cos(phi)), float(r * std::sin(phi)), float(z));
    }
    return sum;
}

}  // namespace

glm::dvec3 random_walk(const ShadeFrame& job, const MediumProfile& m, const WalkStart& s, int paths, uint64_t& rays) {
    const glm::vec3 view = s.eye - s.p;
    const float view2 = glm::dot(view, view);
    if (!(view2 > tiny_length2) || m.live_count == 0) return glm::dvec3(0.0);
    const glm::vec3 wo = view * inverse_length(view2);
    const double cos_o = glm::dot(s.n, wo);
    const double ft_o = transmitted(cos_o, m.eta);
    if (!(ft_o > 0)) return glm::dvec3(0.0);
    // Into the medium: the view ray refracted at the shading normal, from
    // just inside the geometric surface.
    glm::vec3 d;
    if (!refract_dir(-wo, s.n, 1.0f, m.eta, d)) return glm::dvec3(0.0);
    const glm::vec3 x = offset_ray_origin(s.p, glm::dot(s.g, wo) > 0.0f ? -s.g : s.g);
    glm::dvec3 sum(0.0);
    for (int path = 0; path < paths; ++path) sum += walk(job, m, s, x, d, path, rays);
    return sum * (pi * ft_o / paths);
}

}  // namespace shadelab
