// subsurface.cpp — probe-ray sampling of a diffusion profile (subsurface.hpp).
//
// King, Kulla, Conty & Fajardo 2013: around the shaded point p with frame
// (n, t, b), each probe picks an axis (n for half the probes, t and b a
// quarter each), a radius r from the profile of a channel that scatters
// (medium.hpp: each sampler is exact for its channel), an angle φ, and
// shoots a segment along the axis through the point at (r, φ) of the disk
// perpendicular to it, inside the probe sphere of radius r_max. Every hit
// on the same material is a point x_i where light enters; its density on
// the surface under all the strategies together (multi-sample MIS, balance
// heuristic) is
//     pdf(x_i) = Σ_axes (N_a / N) · pdf_disk(r_a) · |g_i · axis|,
//     pdf_disk(r) = (1/L) Σ_live R_c(r) / total_c,
// with r_a the distance of x_i from p across the axis and g_i the hit's
// geometric normal. Units are the renderer's (the Lambert term is Kd·E, no
// 1/π): a flat, uniformly lit medium of index 1 shows total·E, as `diffuse`.
#include "shade/subsurface.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "base/orthonormal_basis.hpp"
#include "scene/area_light.hpp"
#include "shade/medium.hpp"
#include "shade/medium_lights.hpp"
#include "shade/random_walk.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/optics.hpp"

namespace shadelab {

namespace {

// A probe passes through at most this many surfaces of its material.
constexpr int max_probe_hits = 4;

double unit(uint32_t h) { return double(h >> 8) * 0x1p-24; }

// The fraction of light crossing the surface at incidence cos (exact Fresnel, outside index 1).
double transmitted(double cos, double eta) {
    if (!(cos > 0)) return 0.0;
    return eta == 1.0 ? 1.0 : fresnel_exact(std::min(cos, 1.0), 1.0, eta).t;
}

// Probe j's axis: 0 (the normal) for j % 4 in {0, 1}, 1 and 2 (the
// tangents) for 2 and 3; so N_a / N are exactly 1/2, 1/4, 1/4 when N is a
// multiple of 4, and the counts below otherwise.
int axis_of(int j) { return j % 4 < 2 ? 0 : j % 4 - 1; }
int index_on_axis(int j) { return axis_of(j) == 0 ? j / 4 * 2 + j % 4 : j / 4; }

// The probes of one frame: how many on each axis and their strata.
struct ProbeLayout {
    int samples = 0;
    std::array<int, 3> count{};
    std::array<StrataLayout, 3> strata{};
};
ProbeLayout probe_layout(int samples) {
    ProbeLayout p;
    p.samples = std::max(samples, 1);  // settings made through the API are not range-checked
    for (int j = 0; j < p.samples; ++j) ++p.count[axis_of(j)];
    for (int a = 0; a < 3; ++a) p.strata[a] = strata_layout(std::max(p.count[a], 1));
    return p;
}

// The shadow ray from probe hit x (geometric normal g, triangle tri) to a
// light: towards `target` (a position) or along it (`to_infinity`, a
// direction), leaving on the side of g that faces `towards`.
Ray shadow_ray(glm::vec3 x, glm::vec3 g, uint32_t tri, glm::vec3 towards, bool to_infinity, glm::vec3 target) {
    Ray ray;
    ray.origin = offset_ray_origin(x, glm::dot(g, towards) < 0.0f ? -g : g);
    ray.dir = to_infinity ? target : target - ray.origin;
    ray.tmax = to_infinity ? INFINITY : 1.0f;
    ray.ignore = tri;
    return ray;
}

// Direct light at a probe hit x (shading normal ns) from the point and
// directional lights of `l`, each times the transmission into the medium;
// visible(towards, to_infinity, target) says whether a light that faces x
// reaches it (shadow_ray's arguments), asked in light order: points, then
// directions.
template <class Visible>
glm::dvec3 light_entering(const LightArrays& l, glm::vec3 x, glm::vec3 ns, double eta, Visible&& visible) {
    glm::dvec3 e(0.0);
    for (int i = 0; i < l.point_count; ++i) {
        const glm::vec3 pos(l.pos_x[i], l.pos_y[i], l.pos_z[i]);
        const glm::vec3 d = pos - x;
        const float r2 = glm::dot(d, d);
        const double cos = glm::dot(ns, d) * inverse_length(r2);
        if (!(cos > 0) || !visible(d, false, pos)) continue;
        const double w = cos * inverse_square_falloff(r2) * transmitted(cos, eta);
        e += w * glm::dvec3(l.int_r[i], l.int_g[i], l.int_b[i]);
    }
    for (int i = 0; i < l.directional_count; ++i) {
        const glm::vec3 dir(l.dir_x[i], l.dir_y[i], l.dir_z[i]);
        const double cos = glm::dot(ns, dir);
        if (!(cos > 0) || !visible(dir, true, dir)) continue;
        e += cos * transmitted(cos, eta) * glm::dvec3(l.rad_r[i], l.rad_g[i], l.rad_b[i]);
    }
    return e;
}

constexpr auto always_visible = [](glm::vec3, bool, glm::vec3) { return true; };

// The area lights' share of the above: the renderer's samples of each
// (medium_lights.hpp), seeded by `seed`, times the transmission.
glm::dvec3 area_light_entering(const ShadeFrame& job, glm::vec3 x, glm::vec3 ns, glm::vec3 g, uint32_t tri,
                               double eta, uint32_t seed, uint64_t& rays) {
    glm::dvec3 e(0.0);
    for_each_area_sample(job, seed, [&](const Emitter& em) {
        const Arrival a = arrival(em, x);
        const double cos = glm::dot(ns, a.dir);
        if (!a.ok || !(cos > 0)) return;
        if (em.shadowed && !emitter_visible(*job.bvh, em, x, glm::dot(g, a.dir) < 0.0f ? -g : g, tri, rays)) return;
        e += cos * transmitted(cos, eta) * a.e;
    });
    return e;
}

// e plus the area lights' share at x (none: e as it is).
glm::dvec3 with_area_lights(const ShadeFrame& job, glm::dvec3 e, glm::vec3 x, glm::vec3 ns, glm::vec3 g, uint32_t tri,
                            double eta, uint32_t seed, uint64_t& rays) {
    return job.area.lights.empty() ? e : e + area_light_entering(job, x, ns, g, tri, eta, seed, rays);
}

// All the light entering at x, one shadow ray at a time; `seed` draws the
// area-light samples.
glm::dvec3 light_entering(const ShadeFrame& job, glm::vec3 x, glm::vec3 ns, glm::vec3 g, uint32_t tri, double eta,
                          uint32_t seed, uint64_t& rays) {
    const auto unblocked = [&](glm::vec3 towards, bool to_infinity, glm::vec3 target) {
        if (!job.bvh) return true;
        ++rays;
        return !occluded(*job.bvh, shadow_ray(x, g, tri, towards, to_infinity, target));
    };
    const glm::dvec3 e = light_entering(job.lights, x, ns, eta, always_visible) +
                         light_entering(job.shadowed, x, ns, eta, unblocked);
    return with_area_lights(job, e, x, ns, g, tri, eta, seed, rays);
}

// The shaded point and what every probe around it shares.
struct ProbeCentre {
    glm::dvec3 p;
    std::array<glm::dvec3, 3> axis;  // n, t, b
    uint32_t material;
};

// pdf(x) of the header comment, for x at offset d from p with geometric normal g.
double hit_density(const MediumProfile& m, const ProbeLayout& layout, const ProbeCentre& c, glm::dvec3 d,
                   glm::dvec3 g, double (*disk)(const MediumProfile&, double)) {
    double pdf = 0.0;
    const double d2 = glm::dot(d, d);
    for (int a = 0; a < 3; ++a) {
        if (layout.count[a] == 0) continue;
        const double along = glm::dot(d, c.axis[a]);
        const double r = std::sqrt(std::max(d2 - along * along, 0.0));
        pdf += double(layout.count[a]) / layout.samples * disk(m, r) * std::abs(glm::dot(g, c.axis[a]));
    }
    return pdf;
}

template <SubsurfaceModel M>
double disk_density(const MediumProfile& m, double r) {
    if (!(r < m.r_max)) return 0.0;
    double sum = 0.0;
    for (int i = 0; i < m.live_count; ++i) sum += profile_at<M>(m, m.live[i], r) / m.total[m.live[i]];
    return sum / m.live_count;
}

// Adds term s into point k's OR, OG, OB slots (clamped: no infinity).
void add_term(float* const* a, int k, glm::dvec3 s) {
    a[OR][k] += float(std::min(s.x, 1e30)), a[OG][k] += float(std::min(s.y, 1e30)), a[OB][k] += float(std::min(s.z, 1e30));
}

// One probe in flight: the segment from q + h·axis to q − h·axis (q the
// disk point, at offset `across` from p), marched through up to
// max_probe_hits surfaces, one segment per round of the batch below. Its
// sum collects, hit after hit, R(|x − p|) E(x) / pdf(x) for each hit on
// the centre's material. Offsets are kept in double from p, so a profile
// far narrower than float's resolution at p still sees its radii.
struct Probe {
    Ray ray;               // the next segment
    glm::dvec3 across;
    glm::dvec3 sum{0.0};
    double h = 0.0, t_total = 0.0;
    uint32_t seed = 0;     // its hits' area-light samples
    int point = 0;         // its centre, a ProbePoint of the batch
    int axis = 0;
    bool live = true;
};

// A point of the batch whose probes are being traced.
struct ProbePoint {
    int k = 0;  // in the SoA block
    const MediumProfile* m = nullptr;
    ProbeCentre c{};
    double ft_o = 0.0;
    glm::dvec3 sum{0.0};
    bool complete = false;  // all its probes are in the batch (or were in earlier ones)
};

// Probes traced together: the batched closest-hit query wants many rays at
// once, so the probes of successive points go into one fixed-size batch
// (no allocation; a point with more probes than fit spans batches).
constexpr int probe_batch = 256;
constexpr int shadow_batch = 1024;  // shadow rays of the point and directional lights at once

// A probe hit on the centre's material, waiting for its light.
struct LitHit {
    int probe = 0;
    glm::vec3 x, ns, g;  // position, shading and geometric normals
    uint32_t tri = 0;
    double dist = 0.0, pdf = 0.0;  // |x − p| and pdf(x)
};

struct ProbeBatch {
    std::array<Probe, probe_batch> probes;
    std::array<ProbePoint, probe_batch> points;
    std::array<Ray, probe_batch> rays;
    std::array<RayHit, probe_batch> hits;
    std::array<int, probe_batch> in_flight;  // the probe of each ray
    std::array<LitHit, probe_batch> lit;     // this round's hits to light
    std::array<Ray, shadow_batch> shadow;
    std::array<uint8_t, shadow_batch> blocked;
    int probe_count = 0, point_count = 0, lit_count = 0;
};

// Probe `pr`'s segment found `hit`: the probe moves on to its next segment
// (or stops), and a hit on the centre's material that the profile reaches
// goes into `out` (true) to be lit with the round's others.
template <SubsurfaceModel M>
bool probe_hit(const ShadeFrame& job, const ProbeLayout& layout, const ProbePoint& pt, Probe& pr, const RayHit& hit,
               LitHit& out) {
    const MediumProfile& m = *pt.m;
    const ProbeCentre& c = pt.c;
    const int a = pr.axis;
    pr.t_total += hit.t;
    const glm::vec3 x = pr.ray.origin + hit.t * pr.ray.dir;
    pr.ray.origin = x, pr.ray.ignore = hit.triangle, pr.ray.tmax = float(1.0 - pr.t_total);
    if (!(pr.ray.tmax > 0.0f)) {
        pr.live = false;
        return false;
    }
    if (job.mesh.material_of[hit.triangle] != c.material) return false;
    const glm::uvec3 tri = job.mesh.triangles[hit.triangle];
    const glm::vec3 g = unit_face_normal(job.mesh.positions[tri.x], job.mesh.positions[tri.y], job.mesh.positions[tri.z]);
    const float b0 = 1.0f - hit.b1 - hit.b2;
    glm::vec3 ns = b0 * job.mesh.normals[tri.x] + hit.b1 * job.mesh.normals[tri.y] + hit.b2 * job.mesh.normals[tri.z];
    ns *= inverse_length(glm::dot(ns, ns));
    const glm::dvec3 d = pr.across + (pr.h - 2.0 * pr.h * pr.t_total) * c.axis[a];
    const double pdf = hit_density(m, layout, c, d, glm::dvec3(g), disk_density<M>);
    if (!(pdf > 0)) return false;
    out.x = x, out.ns = ns, out.g = g, out.tri = hit.triangle, out.dist = glm::length(d), out.pdf = pdf;
    return true;
}

// Adds hit h's R(|x − p|) E(x) / pdf(x) to its probe's sum.
template <SubsurfaceModel M>
void add_hit(const ProbeBatch& b, const LitHit& h, glm::dvec3 e, Probe& pr) {
    const MediumProfile& m = *b.points[pr.point].m;
    for (int ch = 0; ch < 3; ++ch) pr.sum[ch] += profile_at<M>(m, ch, h.dist) * e[ch] / h.pdf;
}

// Lights hits first .. last − 1 of the round: their shadow rays (point and
// directional lights) in one batched query, then each hit's light (the
// area lights' shadow rays one at a time, medium_lights.hpp).
template <SubsurfaceModel M>
void light_hits(const ShadeFrame& job, ProbeBatch& b, int first, int last, int hit_no, uint64_t& rays) {
    int count = 0;
    for (int i = first; i < last; ++i) {
        const LitHit& h = b.lit[i];
        light_entering(job.shadowed, h.x, h.ns, b.points[b.probes[h.probe].point].m->eta,
                       [&](glm::vec3 towards, bool to_infinity, glm::vec3 target) {
                           b.shadow[count++] = shadow_ray(h.x, h.g, h.tri, towards, to_infinity, target);
                           return false;
                       });
    }
    rays += uint64_t(count);
    occluded(*job.bvh, std::span<const Ray>(b.shadow.data(), count), std::span<uint8_t>(b.blocked.data(), count));
    int next = 0;
    const auto unblocked = [&](glm::vec3, bool, glm::vec3) { return next < count && !b.blocked[next++]; };
    for (int i = first; i < last; ++i) {
        const LitHit& h = b.lit[i];
        Probe& pr = b.probes[h.probe];
        const double eta = b.points[pr.point].m->eta;
        const glm::dvec3 e = light_entering(job.lights, h.x, h.ns, eta, always_visible) +
                             light_entering(job.shadowed, h.x, h.ns, eta, unblocked);
        add_hit<M>(b, h, with_area_lights(job, e, h.x, h.ns, h.g, h.tri, eta, hash_seed(pr.seed, hit_no, 0x5b5u), rays), pr);
    }
}

// Lights the round's hits, as many at a time as their shadow rays fit in
// the batch (all of them at once unless there are many lights); with more
// lights than that, one shadow ray at a time.
template <SubsurfaceModel M>
void light_round(const ShadeFrame& job, ProbeBatch& b, int hit_no, uint64_t& rays) {
    const int per_hit = job.shadowed.point_count + job.shadowed.directional_count;
    if (per_hit > shadow_batch) {
        for (int i = 0; i < b.lit_count; ++i) {
            const LitHit& h = b.lit[i];
            Probe& pr = b.probes[h.probe];
            const double eta = b.points[pr.point].m->eta;
            add_hit<M>(b, h, light_entering(job, h.x, h.ns, h.g, h.tri, eta, hash_seed(pr.seed, hit_no, 0x5b5u), rays), pr);
        }
        return;
    }
    const int hits_at_once = per_hit == 0 ? probe_batch : shadow_batch / per_hit;
    for (int first = 0; first < b.lit_count; first += hits_at_once)
        light_hits<M>(job, b, first, std::min(first + hits_at_once, b.lit_count), hit_no, rays);
}

// Traces every probe of the batch, segment by segment: round i sends the
// i-th segment of each probe still going in one batched query.
template <SubsurfaceModel M>
void trace_probes(const ShadeFrame& job, const ProbeLayout& layout, ProbeBatch& b, uint64_t& rays) {
    for (int hit_no = 0; hit_no < max_probe_hits; ++hit_no) {
        // Grouped by axis: the segments of neighbouring points along the
        // same axis are near-parallel, so the query's 8-ray packets stay
        // together down the tree (each answer is the single query's anyway).
        int count = 0;
        for (int axis = 0; axis < 3; ++axis)
            for (int i = 0; i < b.probe_count; ++i) {
                if (!b.probes[i].live || b.probes[i].axis != axis) continue;
                b.rays[count] = b.probes[i].ray, b.in_flight[count] = i;
                ++count;
            }
        if (count == 0) return;
        rays += uint64_t(count);
        intersect_closest(*job.bvh, std::span<const Ray>(b.rays.data(), count), std::span<RayHit>(b.hits.data(), count));
        b.lit_count = 0;
        for (int r = 0; r < count; ++r) {
            Probe& pr = b.probes[b.in_flight[r]];
            if (b.hits[r].triangle == no_triangle) {
                pr.live = false;
                continue;
            }
            LitHit& h = b.lit[b.lit_count];
            h.probe = b.in_flight[r];
            if (probe_hit<M>(job, layout, b.points[pr.point], pr, b.hits[r], h)) ++b.lit_count;
        }
        light_round<M>(job, b, hit_no, rays);
    }
}

// Traces the batch, adds each probe's sum to its point's in probe order,
// writes the complete points' terms into the OR, OG, OB slots and keeps
// the incomplete last point (if any) as the next batch's first.
template <SubsurfaceModel M>
void flush_probes(const ShadeFrame& job, const ProbeLayout& layout, ProbeBatch& b, float* const* a, uint64_t& rays) {
    trace_probes<M>(job, layout, b, rays);
    for (int i = 0; i < b.probe_count; ++i) b.points[b.probes[i].point].sum += b.probes[i].sum;
    for (int p = 0; p < b.point_count; ++p) {
        const ProbePoint& pt = b.points[p];
        if (!pt.complete) continue;
        add_term(a, pt.k, pt.sum * (pt.ft_o / layout.samples));
    }
    const bool carry = b.point_count > 0 && !b.points[b.point_count - 1].complete;
    if (carry) b.points[0] = b.points[b.point_count - 1];
    b.point_count = carry ? 1 : 0;
    b.probe_count = 0;
}

// Adds point k's probes (King et al. 2013's disk sampling) to the batch,
// tracing it whenever it is full; false when the point is seen from below
// its surface (its term is 0 and no probe is sent).
template <SubsurfaceModel M>
bool queue_probes(const ShadeFrame& job, const MediumProfile& m, const ProbeLayout& layout, float* const* a,
                  const uint32_t* const* ids, int k, ProbeBatch& b, uint64_t& rays) {
    const glm::vec3 pf = load3(a, PX, k), nf = load3(a, NX, k);
    const glm::dvec3 view = glm::dvec3(load3(a, EX, k)) - glm::dvec3(pf);
    const double cos_o = glm::dot(glm::dvec3(nf), view) / std::max(glm::length(view), 1e-300);
    const double ft_o = transmitted(cos_o, m.eta);
    if (!(ft_o > 0)) return false;
    ProbePoint& pt = b.points[b.point_count++];
    pt = ProbePoint{k, &m, ProbeCentre{glm::dvec3(pf), {glm::normalize(glm::dvec3(nf)), {}, {}}, ids[MAT][k]}, ft_o};
    orthonormal_basis(pt.c.axis[0], pt.c.axis[1], pt.c.axis[2]);
    const uint32_t seed = ids[SEED][k];
    for (int j = 0; j < layout.samples; ++j) {
        const int ax = axis_of(j);
        const glm::vec2 u = stratified_sample(layout.strata[ax], index_on_axis(j), hash_seed(seed, 0x55u + ax, 0x5b1u));
        const double u_channel = unit(hash_seed(seed, j, 0x5b2u)), u_pick = unit(hash_seed(seed, j, 0x5b3u));
        const int ch = m.live[std::min(int(u_channel * m.live_count), m.live_count - 1)];
        const double r = sample_radius<M>(m, ch, u_pick, u.x);
        if (!(r < m.r_max)) continue;
        if (b.probe_count == probe_batch) flush_probes<M>(job, layout, b, a, rays);
        const ProbeCentre& c = b.points[b.point_count - 1].c;
        const double phi = 2.0 * std::numbers::pi * u.y;
        Probe& pr = b.probes[b.probe_count++];
        pr = Probe{};
        pr.across = r * (std::cos(phi) * c.axis[(ax + 1) % 3] + std::sin(phi) * c.axis[(ax + 2) % 3]);
        pr.h = std::sqrt(m.r_max * m.r_max - r * r);
        pr.seed = hash_seed(seed, j, 0x5b4u), pr.point = b.point_count - 1, pr.axis = ax;
        pr.ray.origin = glm::vec3(c.p + pr.across + pr.h * c.axis[ax]);
        pr.ray.dir = glm::vec3(-2.0 * pr.h * c.axis[ax]);
        pr.ray.tmax = 1.0f;
    }
    b.points[b.point_count - 1].complete = true;
    return true;
}

// A profile narrower than this (relative to |p|) is below what float
// positions resolve: the probes could not find their own surface, so the
// point is lit as the profile's limit, total · Ft · E at p (`diffuse`).
bool too_narrow(const MediumProfile& m, glm::vec3 p) {
    const float scale = std::max({1.0f, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    return m.r_max < 1e-4 * scale;
}

glm::dvec3 narrow_limit(const ShadeFrame& job, const MediumProfile& m, float* const* a, const uint32_t* const* ids,
                        int k, uint64_t& rays) {
    const glm::vec3 p = load3(a, PX, k), n = load3(a, NX, k);
    const glm::dvec3 view = glm::dvec3(load3(a, EX, k)) - glm::dvec3(p);
    const double ft_o = transmitted(glm::dot(glm::dvec3(n), view) / std::max(glm::length(view), 1e-300), m.eta);
    const glm::dvec3 e = light_entering(job, p, n, load3(a, GX, k), ids[TRI][k], m.eta, ids[SEED][k], rays);
    return ft_o * glm::dvec3(m.total[0], m.total[1], m.total[2]) * e;
}

template <SubsurfaceModel M>
uint64_t subsurface_block(const ShadeFrame& job, float* const* a, const uint32_t* const* ids, int n) {
    const ProbeLayout layout = probe_layout(job.subsurface_samples);
    uint64_t rays = 0;
    ProbeBatch batch;
    for (int k = 0; k < n; ++k) {
        const uint32_t mat = ids[MAT][k];
        if (mat >= job.media.size() || !job.media[mat].active) continue;
        const glm::vec3 normal = load3(a, NX, k);
        if (!(glm::dot(normal, normal) > 0.5f)) continue;  // a gap of the span (zero inputs)
        const MediumProfile& m = job.media[mat];
        if (!too_narrow(m, load3(a, PX, k))) {
            if (batch.point_count == probe_batch) flush_probes<M>(job, layout, batch, a, rays);
            if (!queue_probes<M>(job, m, layout, a, ids, k, batch, rays)) add_term(a, k, glm::dvec3(0.0));
            continue;
        }
        add_term(a, k, narrow_limit(job, m, a, ids, k, rays));
    }
    if (batch.point_count > 0) flush_probes<M>(job, layout, batch, a, rays);
    return rays;
}

// `walk`: the random walk from every point with a medium (random_walk.hpp).
uint64_t walk_block(const ShadeFrame& job, float* const* a, const uint32_t* const* ids, int n) {
    uint64_t rays = 0;
    for (int k = 0; k < n; ++k) {
        const uint32_t mat = ids[MAT][k];
        if (mat >= job.media.size() || !job.media[mat].active) continue;
        const WalkStart s{load3(a, PX, k), load3(a, NX, k), load3(a, GX, k), load3(a, EX, k), mat, ids[SEED][k]};
        if (!(glm::dot(s.n, s.n) > 0.5f)) continue;  // a gap of the span (zero inputs)
        const glm::dvec3 l = random_walk(job, job.media[mat], s, std::max(job.subsurface_samples, 1), rays);
        a[OR][k] += float(std::min(l.x, 1e30)), a[OG][k] += float(std::min(l.y, 1e30)), a[OB][k] += float(std::min(l.z, 1e30));
    }
    return rays;
}

}  // namespace

uint64_t add_subsurface(const ShadeFrame& job, float* const* a, const uint32_t* const* ids, int n) {
    if (!job.bvh || job.bvh->empty()) return 0;
    if (job.opt.subsurface_model == SubsurfaceModel::burley)
        return subsurface_block<SubsurfaceModel::burley>(job, a, ids, n);
    if (job.opt.subsurface_model == SubsurfaceModel::walk) return walk_block(job, a, ids, n);
    return subsurface_block<SubsurfaceModel::dipole>(job, a, ids, n);
}

}  // namespace shadelab
