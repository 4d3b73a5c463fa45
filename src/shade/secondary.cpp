// secondary.cpp — mirror, glass and dissolve rays (Whitted-style), traced
// from the rasterised primary hits against the BVH.
//
// A row's rays are traced one depth at a time: all rays of depth d are
// intersected, their hits gathered into a SoA block and lit by the same
// traced lighting as the primary span (direct_light.cpp), then the hits
// that are mirrors or glass spawn the rays of depth d + 1. Each ray carries
// the share of its pixel's radiance it stands for (its weight), so a hit
// adds weight × radiance to its pixel, and an escaping ray weight ×
// background. The order of the work depends on the row alone, never on
// the threads, so images are the same for any thread count.
//
//   mirror (illum 3):          reflect, weight Ks
//   Fresnel mirror (illum 5):  reflect, weight F(θ) with F(0) = Ks per channel
//   glass (illum 4, 6, 7):     reflect with F(θ), refract (Snell) with (1 - F)·Tf
//   dissolve d < 1:            the surface counts d, a straight ray carries 1 - d
// F is --fresnel: exact, Schlick, or none (the normal-incidence value at
// every angle); total internal reflection always reflects everything.
#include <algorithm>
#include <bit>
#include <cmath>
#include <span>

#include "shade/secondary.hpp"

#include "shade/direct_light.hpp"
#include "shade/shade_inputs.hpp"
#include "shade/texture_inputs.hpp"
#include "scene/area_light.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/optics.hpp"

namespace shadelab {

namespace {

// Rays carrying less than this of their pixel are not traced: below a
// quarter of an 8-bit step for any radiance up to 1.
constexpr float min_ray_weight = 1e-3f;

float max3(glm::vec3 v) { return std::max(v.x, std::max(v.y, v.z)); }

// The reflected fraction at incidence cos_i from n_i into n_t, by the
// model the user picked (a template, so a loop over rays picks it once).
template <FresnelModel model>
float fresnel_of(float cos_i, float n_i, float n_t) {
    if constexpr (model == FresnelModel::exact) return fresnel_exact_r(cos_i, n_i, n_t);
    if constexpr (model == FresnelModel::schlick) return fresnel_schlick(cos_i, n_i, n_t);
    return fresnel_exact_r(1.0f, n_i, n_t);  // none: R0, angle independent
}

float fresnel_weight(FresnelModel model, float cos_i, float n_i, float n_t) {
    switch (model) {
        case FresnelModel::exact: return fresnel_of<FresnelModel::exact>(cos_i, n_i, n_t);
        case FresnelModel::schlick: return fresnel_of<FresnelModel::schlick>(cos_i, n_i, n_t);
        case FresnelModel::none: break;
    }
    return fresnel_of<FresnelModel::none>(cos_i, n_i, n_t);
}

// A Fresnel mirror's reflectance per channel: the dielectric whose
// normal-incidence reflectance is Ks, R0 = ((n-1)/(n+1))², n = (1+√R0)/(1-√R0).
glm::vec3 fresnel_mirror_weight(FresnelModel model, float cos_i, glm::vec3 r0) {
    glm::vec3 out;
    for (int c = 0; c < 3; ++c) {
        const float s = std::sqrt(std::clamp(r0[c], 0.0f, 0.998f));
        out[c] = r0[c] >= 0.998f ? 1.0f : fresnel_weight(model, cos_i, 1.0f, (1.0f + s) / (1.0f - s));
    }
    return out;
}

// One lane of bend_rays (secondary.hpp), all but the refraction: selects
// only, so the loop vectorises.
template <FresnelModel model>
[[gnu::always_inline]] inline void bend_lane(float* const* s, int k) {
    const glm::vec3 d(s[BEND_DX][k], s[BEND_DY][k], s[BEND_DZ][k]);
    const glm::vec3 n(s[BEND_NX][k], s[BEND_NY][k], s[BEND_NZ][k]);
    const glm::vec3 g(s[BEND_GX][k], s[BEND_GY][k], s[BEND_GZ][k]);
    // Both normals turned to face the incoming ray.
    // (Selects on values: optics_detail::select; std::clamp's comparisons.)
    const bool entering = glm::dot(d, g) < 0.0f;
    const glm::vec3 gf = optics_detail::select(entering, g, -g);
    const glm::vec3 ns = optics_detail::select(glm::dot(d, n) < 0.0f, n, -n);
    // An interpolated normal past the surface: the face stands in.
    const glm::vec3 nf = optics_detail::select(glm::dot(ns, gf) <= 0.0f, gf, ns);
    const float cos_d = -glm::dot(d, nf);
    const float cos_i = cos_d < 0.0f ? 0.0f : (1.0f < cos_d ? 1.0f : cos_d);  // std::clamp(cos_d, 0, 1)
    // d and nf made unit once, here in the vectorised loop, for the reflection
    // and for refract_lane (reflect_dir's and refract_dir_select's first step).
    bool ok_d, ok_n;
    const glm::vec3 du = unit_vector_select(d, ok_d), nu = unit_vector_select(nf, ok_n);
    const bool units_ok = ok_d & ok_n;
    // The law of reflection, kept on the side the ray came from (else redone about gf).
    const glm::vec3 r = optics_detail::reflect_units(du, nu, units_ok);
    // Glass in air: entering through the front face, leaving through the back.
    const float ni = s[BEND_NI][k];  // read on every lane: a read under a select is a gather to g++
    const float n_i = entering ? 1.0f : ni, n_t = entering ? ni : 1.0f;
    const optics_detail::Interface<float> f = optics_detail::make_interface(n_i, n_t);
    s[BEND_GFX][k] = gf.x, s[BEND_GFY][k] = gf.y, s[BEND_GFZ][k] = gf.z;
    s[BEND_BACK_X][k] = -gf.x, s[BEND_BACK_Y][k] = -gf.y, s[BEND_BACK_Z][k] = -gf.z;
    s[BEND_DUX][k] = du.x, s[BEND_DUY][k] = du.y, s[BEND_DUZ][k] = du.z;
    s[BEND_NUX][k] = nu.x, s[BEND_NUY][k] = nu.y, s[BEND_NUZ][k] = nu.z;
    s[BEND_UNITS_OK][k] = units_ok ? 1.0f : 0.0f;
    s[BEND_PRESENT][k] = f.present != 0 ? 1.0f : 0.0f;
    s[BEND_SI][k] = f.si, s[BEND_ST][k] = f.st, s[BEND_ETA][k] = f.eta;
    s[BEND_COS][k] = cos_i;
    s[BEND_RX][k] = r.x, s[BEND_RY][k] = r.y, s[BEND_RZ][k] = r.z;
    s[BEND_REDO][k] = glm::dot(r, gf) <= 0.0f ? 1.0f : 0.0f;
    s[BEND_F][k] = fresnel_of<model>(cos_i, n_i, n_t);
}

// The refraction of lane k (bend_lane first): refract_units' direction and
// whether it bent, into BEND_TX.. and BEND_REFRACTS (refract_finish turns
// them into the ray). g++ 12 does not vectorise a loop of refract_units (its
// jump threading and PRE turn the selects into masks chosen by masks), so
// this loop stays scalar, inlined, and holds only what must be scalar. It
// starts from bend_lane's unit d and nf and interface (refract_dir_select's
// first steps, the same bits), so one unit vector is made here, not three.
inline void refract_lane(float* const* s, int k) {
    const optics_detail::Interface<float> f{s[BEND_PRESENT][k] != 0.0f ? 1 : 0, s[BEND_SI][k], s[BEND_ST][k],
                                            s[BEND_ETA][k]};
    bool bent;
    const glm::vec3 bent_dir = optics_detail::refract_units(load3(s, BEND_DUX, k), load3(s, BEND_NUX, k),
                                                            s[BEND_UNITS_OK][k] != 0.0f, f, bent);
    s[BEND_TX][k] = bent_dir.x, s[BEND_TY][k] = bent_dir.y, s[BEND_TZ][k] = bent_dir.z;
    s[BEND_REFRACTS][k] = bent ? 1.0f : 0.0f;
}

// The rest of lane k's refraction, in a loop of its own, which g++
// vectorises (in refract_lane's loop it ran scalar): the direction kept
// only where it bent, refracting only through the face (else the ray is not
// sent), and the reflected fraction 1 under total internal reflection.
inline void refract_finish(float* const* s, int k) {
    const glm::vec3 gf(s[BEND_GFX][k], s[BEND_GFY][k], s[BEND_GFZ][k]);
    const bool bent = s[BEND_REFRACTS][k] != 0.0f;
    const glm::vec3 t = optics_detail::select(bent, load3(s, BEND_TX, k), glm::vec3(0.0f));
    const bool refracts = bent & (glm::dot(t, gf) < 0.0f);
    s[BEND_TX][k] = t.x, s[BEND_TY][k] = t.y, s[BEND_TZ][k] = t.z;
    s[BEND_REFRACTS][k] = refracts ? 1.0f : 0.0f;
    s[BEND_F][k] = refracts ? s[BEND_F][k] : 1.0f;  // total internal reflection: all reflects
}

// The slots are distinct arrays: no lane reads what another writes.
template <FresnelModel model>
[[gnu::flatten]] void bend_all(int m, float* const* s) {
#ifndef __clang__
#pragma GCC ivdep
#endif
    for (int k = 0; k < m; ++k) bend_lane<model>(s, k);
#ifndef __clang__
#pragma GCC ivdep
#endif
    for (int k = 0; k < m; ++k) refract_lane(s, k);
#ifndef __clang__
#pragma GCC ivdep
#endif
    for (int k = 0; k < m; ++k) refract_finish(s, k);
}

// The spawn scratch: bend_rays' slots, then the points and both ray origins.
enum SpawnSlot { SPAWN_PX = BEND_SLOTS, SPAWN_PY, SPAWN_PZ, SPAWN_ROX, SPAWN_ROY, SPAWN_ROZ, SPAWN_TOX, SPAWN_TOY,
                 SPAWN_TOZ, SPAWN_SLOTS };

using Surface = RaySurface;

// Where the next depth's rays go: storage grown once per block of surfaces
// for the most they can send (3 each), and the count written so far. No
// push_back per ray: its capacity check and end-pointer store cost more
// than the ray (profile).
struct RayOut {
    PendingRay* at;
    size_t n;
};

// seed: hash_seed(s.seed, depth, 0x51ed), the same for every ray of s, so
// made once per surface (spawn_rays: for all senders in one loop).
inline void push_ray(RayOut& out, glm::vec3 origin, glm::vec3 dir, glm::vec3 weight, const Surface& s,
                     uint32_t seed) {
    if (max3(weight) < min_ray_weight) return;
    out.at[out.n++] = {origin, dir, weight, s.pixel, s.triangle, seed};
}

// Whether a surface of these optics sends any ray on: false for an opaque
// surface reached by a mirror or glass ray (neither a ray straight on nor a
// reflected or refracted one).
inline bool sends_rays(const SurfaceOptics& o) { return o.kind != RayKind::none || o.d < 1.0f; }

// The rays surface k of the block sends on (sends_rays), pushed in the
// surface's order: straight through (dissolve), reflected, refracted.
// seed: the rays' seed (push_ray).
void push_rays(const ShadeFrame& job, RayOut& out, const Surface& su, float* const* s, int k, uint32_t seed) {
    const SurfaceOptics& o = job.optics[su.material];
    // Origins off the surface on the side the ray came from and beyond it.
    const glm::vec3 r_origin = load3(s, SPAWN_ROX, k), t_origin = load3(s, SPAWN_TOX, k);
    if (o.d < 1.0f)  // dissolve: straight on through
        push_ray(out, t_origin, su.dir, su.weight * (1.0f - o.d), su, seed);
    if (o.kind == RayKind::none) return;
    const glm::vec3 w = su.weight * o.d;
    const glm::vec3 r = s[BEND_REDO][k] != 0.0f ? reflect_dir(su.dir, load3(s, BEND_GFX, k)) : load3(s, BEND_RX, k);
    if (o.kind == RayKind::mirror) {
        push_ray(out, r_origin, r, w * o.ks, su, seed);
    } else if (o.kind == RayKind::fresnel_mirror) {
        push_ray(out, r_origin, r, w * fresnel_mirror_weight(job.opt.fresnel, s[BEND_COS][k], o.ks), su, seed);
    } else {
        const float f = s[BEND_F][k];
        push_ray(out, r_origin, r, w * f, su, seed);
        if (s[BEND_REFRACTS][k] != 0.0f) push_ray(out, t_origin, load3(s, BEND_TX, k), w * (1.0f - f) * o.tf, su, seed);
    }
}

// The rays m surfaces send on (depth `depth`), in the surfaces' order, as
// arrays: directions and weights by bend_rays, origins by the vectorised
// offset_ray_origins (with gf and with -gf: the same bits as
// offset_ray_origin_pair), then pushed one surface after the other after the
// first `pushed` rays of sc.next_rays. Returns the new count. Only the
// surfaces that send rays on take a lane (a glass ray's hit on the opaque
// floor sends none: it would cost a scalar refraction for nothing); each
// lane's values depend on that lane alone, so the rays keep their bits and
// their order.
size_t spawn_rays(const ShadeFrame& job, RowScratch& sc, const Surface* found, int m, uint32_t depth,
                  size_t pushed) {
    if (m == 0 || depth > static_cast<uint32_t>(job.opt.max_depth)) return pushed;
    int* const sender = grown(sc.senders, static_cast<size_t>(m));
    int lanes = 0;
    for (int k = 0; k < m; ++k) {
        sender[lanes] = k;
        lanes += sends_rays(job.optics[found[k].material]) ? 1 : 0;
    }
    if (lanes == 0) return pushed;
    const size_t stride = static_cast<size_t>(lanes);
    float* const base = grown(sc.spawn, SPAWN_SLOTS * stride);
    float* s[SPAWN_SLOTS];
    for (int k = 0; k < SPAWN_SLOTS; ++k) s[k] = base + static_cast<size_t>(k) * stride;
    uint32_t* const seed = grown(sc.spawn_seeds, stride);
    for (int k = 0; k < lanes; ++k) {
        const Surface& su = found[sender[k]];
        seed[k] = su.seed;
        s[BEND_DX][k] = su.dir.x, s[BEND_DY][k] = su.dir.y, s[BEND_DZ][k] = su.dir.z;
        s[BEND_NX][k] = su.n.x, s[BEND_NY][k] = su.n.y, s[BEND_NZ][k] = su.n.z;
        s[BEND_GX][k] = su.g.x, s[BEND_GY][k] = su.g.y, s[BEND_GZ][k] = su.g.z;
        s[BEND_NI][k] = job.optics[su.material].ni;
        s[SPAWN_PX][k] = su.p.x, s[SPAWN_PY][k] = su.p.y, s[SPAWN_PZ][k] = su.p.z;
    }
    // The rays' seeds, hashed in one loop (g++ vectorises it; one surface at
    // a time the hash was a scalar chain of 13 integer operations a surface).
    for (int k = 0; k < lanes; ++k) seed[k] = hash_seed(seed[k], depth, 0x51ed);
    bend_rays(job.opt.fresnel, lanes, s);
    offset_ray_origins(lanes, s[SPAWN_PX], s[SPAWN_PY], s[SPAWN_PZ], s[BEND_GFX], s[BEND_GFY], s[BEND_GFZ],
                       s[SPAWN_ROX], s[SPAWN_ROY], s[SPAWN_ROZ]);
    offset_ray_origins(lanes, s[SPAWN_PX], s[SPAWN_PY], s[SPAWN_PZ], s[BEND_BACK_X], s[BEND_BACK_Y], s[BEND_BACK_Z],
                       s[SPAWN_TOX], s[SPAWN_TOY], s[SPAWN_TOZ]);
    // At most 3 rays a surface: straight on, reflected, refracted.
    RayOut out{grown(sc.next_rays, pushed + 3 * stride), pushed};
    for (int k = 0; k < lanes; ++k) push_rays(job, out, found[sender[k]], s, k, seed[k]);
    return out.n;
}

// Fills slot k of the hit block with the surface the ray found. Untextured,
// the material slots are left to put_base_materials (and, extended,
// put_extended_materials), after the chunk's hits
// (textured, texture_hit overrides some of them, so they are put first).
// Without `extended` (untextured, and no material of the frame anisotropic,
// translucent or emissive: ShadeOptions::extended) the tangent is not put:
// the kernel that lights those hits reads no extended slot (direct_light.cpp's
// Extended = false), and nothing else reads the hit block's.
template <bool textured, bool extended>
void put_hit(const ShadeFrame& job, float* const* h, uint32_t* const* hid, int k, const PendingRay& ray,
             const RayHit& hit, Surface& s) {
    const Mesh& mesh = job.mesh;
    const glm::uvec3 tri = mesh.triangles[hit.triangle];
    const float b1 = hit.b1, b2 = hit.b2, b0 = 1.0f - b1 - b2;
    const glm::vec3 p0 = mesh.positions[tri.x], p1 = mesh.positions[tri.y], p2 = mesh.positions[tri.z];
    s.p = b0 * p0 + b1 * p1 + b2 * p2;
    s.g = face_normal(*job.bvh, hit.triangle);
    glm::vec3 n = b0 * mesh.normals[tri.x] + b1 * mesh.normals[tri.y] + b2 * mesh.normals[tri.z];
    const float len2 = glm::dot(n, n);
    n = len2 > tiny_length2 ? n * inverse_length(len2) : s.g;
    s.n = n;
    s.dir = ray.dir;
    s.triangle = hit.triangle;
    s.material = mesh.material_of[hit.triangle];
    s.pixel = ray.pixel;
    s.seed = ray.seed;
    s.weight = ray.weight;
    // Lit as seen from the ray: back faces lit from behind when the scene is
    // two-sided, and always for glass (its inside is seen through it).
    const bool back = glm::dot(ray.dir, s.g) > 0.0f;
    const bool flip = back && (job.opt.two_sided || job.optics[s.material].kind == RayKind::glass);
    const glm::vec3 ln = flip ? -n : n, lg = flip ? -s.g : s.g;
    const PackedMaterial& m = job.materials[s.material];
    h[PX][k] = s.p.x, h[PY][k] = s.p.y, h[PZ][k] = s.p.z;
    h[NX][k] = ln.x, h[NY][k] = ln.y, h[NZ][k] = ln.z;
    h[GX][k] = lg.x, h[GY][k] = lg.y, h[GZ][k] = lg.z;
    h[EX][k] = ray.origin.x, h[EY][k] = ray.origin.y, h[EZ][k] = ray.origin.z;
    if constexpr (textured) {
        put_material(h, k, m);
        put_extended(h, hid, k, m, s.material, s.triangle, s.seed);
        texture_hit(job, hit.triangle, b1, b2, h, k);
    } else {
        put_ids(hid, k, s.material, s.triangle, s.seed);
    }
    if constexpr (textured || extended) {
        const glm::vec3 t = tangent_at(mesh, tri, b0, b1, b2, ln, m);
        h[TX][k] = t.x, h[TY][k] = t.y, h[TZ][k] = t.z;
    }
}

// The octant of a direction: one bit per axis, set where the component's
// sign bit is (so -0 counts as negative, as 1/dir's sign does).
// (The sign bits shifted into place: the same as std::signbit's tests, in
// fewer instructions.)
inline unsigned octant(glm::vec3 d) {
    const uint32_t x = std::bit_cast<uint32_t>(d.x), y = std::bit_cast<uint32_t>(d.y),
                   z = std::bit_cast<uint32_t>(d.z);
    return (x >> 31) | ((y >> 30) & 2u) | ((z >> 29) & 4u);
}

// The closest hits of rays [base, end) of sc.rays, as one batched query
// (bvh.hpp); a miss has triangle no_triangle. The batch is traced sorted by
// direction octant (stable, so neighbours stay neighbours): the batched
// query traces 8 consecutive rays as one packet only when their directions
// share signs, and a glass surface's reflected and refracted rays, pushed
// one after the other, never do. Each ray's answer is the single query's
// whatever batch it is in (bvh.hpp), and ray i's hit is hits[slot[i - base]]
// (read in ray order, so the image's bits do not depend on the sorting; no
// copy back into ray order). The buffers only grow, so nothing is allocated
// after the first chunk.
struct ChunkHits {
    const RayHit* hits;  // in sorted order
    const int* slot;     // ray i - base's place in hits
};
ChunkHits trace_chunk(const Bvh& bvh, RowScratch& sc, size_t base, size_t end) {
    const size_t m = end - base;
    grown(sc.query_rays, m);
    grown(sc.query_hits, m);
    grown(sc.query_point, m);
    uint8_t* const oct = grown(sc.query_blocked, m);  // each ray's octant, here only
    size_t start[9] = {};
    for (size_t i = 0; i < m; ++i) {
        oct[i] = static_cast<uint8_t>(octant(sc.rays[base + i].dir));
        ++start[oct[i] + 1];
    }
    for (int o = 1; o < 9; ++o) start[o] += start[o - 1];
    for (size_t i = base; i < end; ++i) {
        const PendingRay& ray = sc.rays[i];
        const size_t j = start[oct[i - base]]++;
        Ray& r = sc.query_rays[j];
        r = Ray{};
        r.origin = ray.origin, r.dir = ray.dir, r.ignore = ray.ignore;
        sc.query_point[i - base] = static_cast<int>(j);
    }
    intersect_closest(bvh, std::span<const Ray>(sc.query_rays.data(), m), std::span<RayHit>(sc.query_hits.data(), m));
    return {sc.query_hits.data(), sc.query_point.data()};
}

// The hits of rays [base, end) of sc.rays, in ray order, into the hit
// block and `found`; the misses add the background to their pixels.
// Returns the number of hits. `extended`: put_hit's.
template <bool textured, bool extended>
int put_hits(const ShadeFrame& job, const RowScratch& sc, ChunkHits hits, size_t base, size_t end, float* const* a,
             float* const* h, uint32_t* const* hid, Surface* found) {
    const glm::vec3 bg = job.settings.background;
    int m = 0;
    for (size_t i = base; i < end; ++i) {
        const PendingRay& ray = sc.rays[i];
        const RayHit& hit = hits.hits[hits.slot[i - base]];
        if (hit.triangle == no_triangle) {
            // Escaped: the background, as the primary rays see it.
            a[OR][ray.pixel] += ray.weight.r * bg.r;
            a[OG][ray.pixel] += ray.weight.g * bg.g;
            a[OB][ray.pixel] += ray.weight.b * bg.b;
            continue;
        }
        put_hit<textured, extended>(job, h, hid, m, ray, hit, found[m]);
        ++m;
    }
    if constexpr (!textured) put_base_materials(h, hid[MAT], m, job.materials.data());
    if constexpr (!textured && extended) put_extended_materials(h, hid[MAT], m, job.materials.data());
    return m;
}

// put_hits with its template arguments picked once per chunk.
int put_chunk_hits(const ShadeFrame& job, const RowScratch& sc, ChunkHits hits, size_t base, size_t end,
                   float* const* a, float* const* h, uint32_t* const* hid, Surface* found) {
    if (job.opt.textured) return put_hits<true, true>(job, sc, hits, base, end, a, h, hid, found);
    if (job.opt.extended) return put_hits<false, true>(job, sc, hits, base, end, a, h, hid, found);
    return put_hits<false, false>(job, sc, hits, base, end, a, h, hid, found);
}

}  // namespace

void bend_rays(FresnelModel model, int m, float* const* s) {
    switch (model) {
        case FresnelModel::exact: return bend_all<FresnelModel::exact>(m, s);
        case FresnelModel::schlick: return bend_all<FresnelModel::schlick>(m, s);
        case FresnelModel::none: break;
    }
    bend_all<FresnelModel::none>(m, s);
}

void trace_secondary(const ShadeFrame& job, RowScratch& sc, float* const* a, const uint32_t* const* ids, int n,
                     int worker) {
    // The surfaces that send rays on: at most a span's or a chunk's, both at
    // most sc.stride; written in place (no per-surface push_back).
    Surface* const found = grown(sc.surfaces, sc.stride);
    int found_n = 0;
    // Depth 0: the primary points of the span.
    for (int k = 0; k < n; ++k) {
        const uint32_t t = ids[TRI][k];
        if (t == no_triangle) continue;
        const uint32_t m = ids[MAT][k];
        const SurfaceOptics& o = job.optics[m];
        if (o.kind == RayKind::none && o.d >= 1.0f) continue;
        Surface& s = found[found_n];
        s.p = glm::vec3(a[PX][k], a[PY][k], a[PZ][k]);
        s.n = glm::vec3(a[NX][k], a[NY][k], a[NZ][k]);
        s.g = face_normal(*job.bvh, t);
        const glm::vec3 eye(a[EX][k], a[EY][k], a[EZ][k]);
        const glm::vec3 view = s.p - eye;
        const float vlen2 = glm::dot(view, view);
        if (!(vlen2 > tiny_length2)) continue;
        s.dir = view * inverse_length(vlen2);
        s.triangle = t, s.material = m, s.pixel = static_cast<uint32_t>(k), s.seed = ids[SEED][k];
        s.weight = glm::vec3(1.0f);
        ++found_n;
        // The surface's own radiance keeps the factor d (its rays carry the rest).
        a[OR][k] *= o.d, a[OG][k] *= o.d, a[OB][k] *= o.d;
    }
    // The rays of the next depth are the first next_n of sc.next_rays (its
    // size is only its storage).
    size_t next_n = spawn_rays(job, sc, found, found_n, 1, 0);
    const size_t chunk = sc.stride;
    float* h[SLOTS];
    for (int k = 0; k < SLOTS; ++k) h[k] = sc.hit_soa.data() + static_cast<size_t>(k) * chunk;
    uint32_t* hid[ID_SLOTS];
    for (int k = 0; k < ID_SLOTS; ++k) hid[k] = sc.hit_ids.data() + static_cast<size_t>(k) * chunk;
    for (uint32_t depth = 1; next_n != 0; ++depth) {
        std::swap(sc.rays, sc.next_rays);
        const size_t rays_n = next_n;
        next_n = 0;
        job.counters[worker].rays_by_depth[depth] += rays_n;
        job.counters[worker].secondary_rays += rays_n;
        for (size_t base = 0; base < rays_n; base += chunk) {
            const size_t end = std::min(rays_n, base + chunk);
            const ChunkHits hits = trace_chunk(*job.bvh, sc, base, end);
            const int m = put_chunk_hits(job, sc, hits, base, end, a, h, hid, found);
            if (m == 0) continue;
            traced_lighting(job, h, hid, m, worker);
            next_n = spawn_rays(job, sc, found, m, depth + 1, next_n);
            for (int k = 0; k < m; ++k) {
                const Surface& s = found[k];
                const glm::vec3 w = s.weight * job.optics[s.material].d;  // the factor its own radiance keeps
                a[OR][s.pixel] = std::min(a[OR][s.pixel] + w.r * h[OR][k], max_radiance);
                a[OG][s.pixel] = std::min(a[OG][s.pixel] + w.g * h[OG][k], max_radiance);
                a[OB][s.pixel] = std::min(a[OB][s.pixel] + w.b * h[OB][k], max_radiance);
            }
        }
    }
}

}  // namespace shadelab
