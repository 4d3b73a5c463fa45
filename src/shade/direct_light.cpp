// direct_light.cpp — direct lighting with visibility, the traced path.
//
//   L_r = Σ_k f_r(ω_o, ω_k) · v(p, ω_k) · L_k · cosθ_k
//
// v is the visibility from the shaded point to light k: one shadow ray
// against the BVH per point and light (hard shadows), or per area-light
// sample (soft shadows), a block's rays traced as one batched query. An area light is an integral over its surface,
// estimated with N stratified samples per point (area_light.hpp gives the
// samples and their geometric term). The rays are the scalar part; the
// reflection itself is the same vectorised kernel as the plain path
// (shade.hpp), fed the visibility and the sample positions as arrays.
#include <algorithm>
#include <chrono>
#include <span>

#include "shade/direct_light.hpp"
#include "shade/sampled_light.hpp"
#include "shade/shadowed_lanes.hpp"
#include "shade/subsurface.hpp"
#include "trace/bvh_area.hpp"
#include "trace/bvh_point.hpp"

#include "scene/area_light.hpp"
#include "base/basics.hpp"

namespace shadelab {

namespace {

// Shadow rays stop this fraction short of the light: a sample on an area
// light lies on the light's own triangles, which must not block it.
constexpr float shadow_ray_end = 1.0f - 1e-4f;

ShadePoints extended_view(float* const* a) {
    ShadePoints s{a[PX],  a[PY],  a[PZ],  a[NX],  a[NY],  a[NZ],  a[KAR], a[KAG],
                  a[KAB], a[KDR], a[KDG], a[KDB], a[KSR], a[KSG], a[KSB], a[NS]};
    s.tx = a[TX], s.ty = a[TY], s.tz = a[TZ];
    s.alpha_t = a[ALT], s.alpha_b = a[ALB];
    s.kt_r = a[KTR], s.kt_g = a[KTG], s.kt_b = a[KTB];
    s.ke_r = a[KER], s.ke_g = a[KEG], s.ke_b = a[KEB];
    s.ke_both = a[KEBOTH];
    s.ex = a[EX], s.ey = a[EY], s.ez = a[EZ];
    return s;
}

// Whether point k needs light from direction `l` at all: lit from the
// front, or translucent (lit from behind too). Other points skip the ray.
template <bool Extended>
bool wants_light(float* const* a, int k, glm::vec3 l) {
    const float n_dot_l = glm::dot(load3(a, NX, k), l);
    if constexpr (Extended) return n_dot_l > 0.0f || a[KTR][k] + a[KTG][k] + a[KTB][k] > 0.0f;
    return n_dot_l > 0.0f;
}

// The block's shadow-ray origins on the geometric normal's side (x, y, z
// arrays in the worker's scratch), made once for all its lights and samples
// by offset_origins.
struct Origins {
    const float *x, *y, *z;
};

// A block's shadow rays, gathered in the worker's scratch and traced in one
// batched query (bvh.hpp): coherent neighbours share the tree's hot path and
// the batch tries the last blocker first. The vectors only ever grow, so
// after the first block nothing is allocated.
struct ShadowBatch {
    Ray* rays;
    uint8_t* blocked;
    int* point;  // the block slot each ray belongs to
    Origins origin;
    int count = 0;
};

ShadowBatch shadow_batch(RowScratch& sc, int n) {
    const auto need = static_cast<size_t>(n);
    const float* o = sc.ray_origins.data();
    return {grown(sc.query_rays, need), grown(sc.query_blocked, need), grown(sc.query_point, need),
            {o, o + n, o + 2 * n}};
}

// Fills the worker's origins for the block (before its first shadow_batch):
// offset_ray_origin of every point along its geometric normal.
void offset_origins(RowScratch& sc, float* const* a, int n) {
    float* o = grown(sc.ray_origins, 3 * static_cast<size_t>(n));
    offset_ray_origins(n, a[PX], a[PY], a[PZ], a[GX], a[GY], a[GZ], o, o + n, o + 2 * n);
}

// A shadow ray from point k to `target` (tmax = 1 reaches it) or, when
// `to_infinity`, along `target` as a direction. It leaves the surface on
// the side it travels to (offset along the geometric normal, Wächter-Binder):
// the block's origins on the normal's side (offset_origins) serve every light
// and sample on that side; the other side (rare: a shading normal that faces
// the light on a face that does not) is offset here, and only for a wanted
// ray (gather_ray writes an unwanted one's slot too). Inline: it runs once
// per point and light or sample, in the gathering loops below.
[[gnu::always_inline]] inline Ray shadow_ray(float* const* a, const uint32_t* const* ids, const Origins& o, int k,
                                             glm::vec3 target, bool to_infinity, bool wanted) {
    const glm::vec3 p = load3(a, PX, k);
    const glm::vec3 g = load3(a, GX, k);
    const glm::vec3 towards = to_infinity ? target : target - p;
    Ray ray;
    ray.origin = glm::vec3(o.x[k], o.y[k], o.z[k]);
    if (wanted && glm::dot(g, towards) < 0.0f) [[unlikely]]
        ray.origin = offset_ray_origin(p, -g);
    ray.dir = to_infinity ? target : target - ray.origin;
    ray.tmax = to_infinity ? INFINITY : shadow_ray_end;
    ray.ignore = ids[TRI][k];
    return ray;
}

// Appends point k's shadow ray to the batch when `wanted`, without a branch
// on it: the ray is written to the next free slot either way and the count
// moves on only for a wanted one (the batch has a slot per point). Wanted
// and unwanted points alternate irregularly near a terminator, where a
// branch would be mispredicted.
[[gnu::always_inline]] inline void gather_ray(ShadowBatch& b, float* const* a, const uint32_t* const* ids, int k,
                                              glm::vec3 target, bool to_infinity, bool wanted) {
    b.rays[b.count] = shadow_ray(a, ids, b.origin, k, target, to_infinity, wanted);
    b.point[b.count] = k;
    b.count += wanted ? 1 : 0;
}

void trace_batch(const Bvh& bvh, ShadowBatch& b) {
    const auto m = static_cast<size_t>(b.count);
    occluded(bvh, std::span<const Ray>(b.rays, m), std::span<uint8_t>(b.blocked, m));
}

// What point k needs from the light at `light` (point_light_visibility's
// first pass): 0 no ray (it does not face the light), 1 a ray from the
// block's origin on the normal's side, -1 a ray from the other side (rare: a
// shading normal that faces the light on a face that does not). The tests
// of shadow_ray and gather_ray, written so that g++ vectorises the pass.
template <bool Extended>
[[gnu::always_inline]] inline int32_t point_ray_kind(float* const* a, int k, glm::vec3 light) {
    const glm::vec3 towards = light - load3(a, PX, k);
    const bool wanted = wants_light<Extended>(a, k, towards);
    const bool back = glm::dot(load3(a, GX, k), towards) < 0.0f;
    return wanted ? (back ? -1 : 1) : 0;
}

// The shadow rays from the other side of the surface (kind -1): few, so
// gathered into arrays of their own (the origin offset against the normal,
// as shadow_ray makes it, and the point's triangle to ignore) and traced as
// a second batch. `kind` is overwritten with the gathered points' slots
// (slot r <= k is written after slot k is read). Ray i's answer is the same
// in either batch.
struct BackSideRays {
    float* origin;  // x, y, z arrays of n floats each
    uint32_t* ignore;
    int count;
};
BackSideRays gather_back_side_rays(RowScratch& sc, float* const* a, const uint32_t* const* ids, int n, int32_t* kind) {
    float* q = grown(sc.query_origins, 3 * static_cast<size_t>(n));
    uint32_t* ignore = grown(sc.query_ignore, static_cast<size_t>(n));
    int m = 0;
    for (int k = 0; k < n; ++k) {
        if (kind[k] >= 0) [[likely]]
            continue;
        const glm::vec3 origin = offset_ray_origin(load3(a, PX, k), -load3(a, GX, k));
        q[m] = origin.x, q[n + m] = origin.y, q[2 * n + m] = origin.z;
        ignore[m] = ids[TRI][k];
        kind[m++] = k;
    }
    return {q, ignore, m};
}

// The back-side rays to a point light at `at`; their visibility into vis.
void back_side_visibility(const ShadeFrame& job, float* const* a, const uint32_t* const* ids, int n, glm::vec3 at,
                          int worker, int32_t* kind, float* vis) {
    RowScratch& sc = job.scratch[worker];
    const BackSideRays b = gather_back_side_rays(sc, a, ids, n, kind);
    const float* q = b.origin;
    uint8_t* blocked = grown(sc.query_blocked, static_cast<size_t>(n));
    occluded_to_point(*job.bvh, q, q + n, q + 2 * n, at, shadow_ray_end, b.ignore, b.count, blocked);
    for (int r = 0; r < b.count; ++r) vis[kind[r]] = blocked[r] ? 0.0f : 1.0f;
}

// The visibility (0 or 1) of the point light at `at` for every point of the
// block into vis, one shadow ray per point that faces it. The ray kinds
// (point_ray_kind) in a vectorised pass; the rays from the block's origins
// on the normal's side are traced straight from those arrays (the query
// takes the kinds as its selection, want > 0), the few from the other side
// as a second batch. Returns the rays traced.
template <bool Extended>
uint64_t point_light_visibility(const ShadeFrame& job, float* const* a, const uint32_t* const* ids, int n,
                                glm::vec3 at, int worker, float* vis) {
    RowScratch& sc = job.scratch[worker];
    int32_t* kind = grown(sc.query_point, static_cast<size_t>(n));
    int front = 0, back = 0;
    for (int k = 0; k < n; ++k) {
        kind[k] = point_ray_kind<Extended>(a, k, at);
        front += kind[k] > 0 ? 1 : 0;
        back += kind[k] < 0 ? 1 : 0;
    }
    const float* o = sc.ray_origins.data();
    uint8_t* blocked = grown(sc.query_blocked, static_cast<size_t>(n));
    occluded_to_point(*job.bvh, o, o + n, o + 2 * n, at, shadow_ray_end, ids[TRI], kind, n, blocked);
    for (int k = 0; k < n; ++k) vis[k] = static_cast<float>(static_cast<int32_t>(kind[k] > 0) & static_cast<int32_t>(blocked[k] == 0));
    if (back > 0) back_side_visibility(job, a, ids, n, at, worker, kind, vis);
    return static_cast<uint64_t>(front + back);
}

// The same for the directional light towards `dir`: rays to infinity,
// gathered as Rays for the batched occlusion query.
template <bool Extended>
uint64_t directional_light_visibility(const ShadeFrame& job, float* const* a, const uint32_t* const* ids, int n,
                                      glm::vec3 dir, int worker, float* vis) {
    ShadowBatch batch = shadow_batch(job.scratch[worker], n);
    for (int k = 0; k < n; ++k) {
        vis[k] = 0.0f;
        gather_ray(batch, a, ids, k, dir, true, wants_light<Extended>(a, k, dir));
    }
    trace_batch(*job.bvh, batch);
    for (int r = 0; r < batch.count; ++r) vis[batch.point[r]] = batch.blocked[r] ? 0.0f : 1.0f;
    return static_cast<uint64_t>(batch.count);
}

// The visibility (0 or 1) of shadowed light l of frame.shadowed at the
// block's points into vis: one shadow ray per point that faces it.
// Returns the rays traced.
template <bool Extended>
uint64_t shadowed_visibility(const ShadeFrame& job, float* const* a, const uint32_t* const* ids, int n, int l,
                             int worker, float* vis) {
    const LightSource src = shadowed_source(job.shadowed, l);
    const glm::vec3 at(src.lx, src.ly, src.lz);
    return l < job.shadowed.point_count ? point_light_visibility<Extended>(job, a, ids, n, at, worker, vis)
                                        : directional_light_visibility<Extended>(job, a, ids, n, at, worker, vis);
}

// Every shadowed point and directional light over the block: first each
// light's visibility (its per-point weights in the kernel), into an array
// per light in the worker's scratch, then the lights added in that order:
// the plain materials' in one pass (add_shadowed_lanes), the extended
// ones' one add_light pass per light. Each light is counted its rays and
// the time of its visibility plus an equal share of the lights' pass.
template <Reflection R, bool Normalized, bool Extended>
void add_shadowed_lights(const ShadeFrame& job, const ShadePoints& s, float* const* a, const uint32_t* const* ids,
                         int n, int hard, int worker) {
    ShadeCounters& count = job.counters[worker];
    const auto stride = static_cast<size_t>(n);
    float* vis = grown(job.scratch[worker].shadow_vis, static_cast<size_t>(hard) * stride);
    for (int l = 0; l < hard; ++l) {
        const auto t0 = Clock::now();
        const uint64_t rays = shadowed_visibility<Extended>(job, a, ids, n, l, worker, vis + static_cast<size_t>(l) * stride);
        count.light_rays[l] += rays, count.shadow_rays += rays;
        count.light_ms[l] += ms_since(t0);
    }
    const auto t0 = Clock::now();
    if constexpr (Extended) {
        for (int l = 0; l < hard; ++l)
            add_shadowed_pass<R, Normalized, true>(s, n, job.shadowed, l, vis + static_cast<size_t>(l) * stride,
                                                   job.lights, a[OR], a[OG], a[OB]);
    } else {
        add_shadowed_lanes<R, Normalized>(s, n, job.shadowed, vis, job.lights, a[OR], a[OG], a[OB]);
    }
    const double share = ms_since(t0) / hard;
    for (int l = 0; l < hard; ++l) count.light_ms[l] += share;
}

// What each point needs for its sample at (LPX, LPY, LPZ) (shadow_samples'
// first pass), as point_ray_kind for a point light: 0 no ray (the sample
// weighs 0, or the point does not face it: its weight LW becomes 0), 1 a ray
// from the block's origin on the normal's side, -1 a ray from the other side.
// wants_light and shadow_ray's side test, as selects over __restrict arrays
// (the weight is written, so g++ needs to see it alias no input), so that
// g++ vectorises the pass. Not inlined: inlined into the caller, the
// parameters' __restrict was lost and the loop stayed scalar.
template <bool Extended>
[[gnu::noinline]] void sample_ray_kinds(int n, const float* __restrict px, const float* __restrict py, const float* __restrict pz,
                      const float* __restrict sx, const float* __restrict sy, const float* __restrict sz,
                      const float* __restrict nx, const float* __restrict ny, const float* __restrict nz,
                      const float* __restrict gx, const float* __restrict gy, const float* __restrict gz,
                      const float* __restrict kt_r, const float* __restrict kt_g, const float* __restrict kt_b,
                      float* __restrict w, int32_t* __restrict kind) {
    for (int k = 0; k < n; ++k) {
        const glm::vec3 towards = glm::vec3(sx[k], sy[k], sz[k]) - glm::vec3(px[k], py[k], pz[k]);
        bool faces = glm::dot(glm::vec3(nx[k], ny[k], nz[k]), towards) > 0.0f;
        if constexpr (Extended) faces = faces | (kt_r[k] + kt_g[k] + kt_b[k] > 0.0f);
        const float weight = w[k];
        const bool weighs = weight > 0.0f;
        const bool wanted = weighs & faces;
        const bool back = glm::dot(glm::vec3(gx[k], gy[k], gz[k]), towards) < 0.0f;
        w[k] = (wanted | !weighs) ? weight : 0.0f;
        kind[k] = wanted ? (back ? -1 : 1) : 0;
    }
}

// The back-side rays to each point's sample (the query reads the ray's end
// at the point's slot); a blocked one's weight becomes 0.
void back_side_samples(const ShadeFrame& job, float* const* a, const uint32_t* const* ids, int n, int worker,
                       int32_t* kind) {
    RowScratch& sc = job.scratch[worker];
    const BackSideRays b = gather_back_side_rays(sc, a, ids, n, kind);
    const float* q = b.origin;
    uint8_t* blocked = grown(sc.query_blocked, static_cast<size_t>(n));
    occluded_to_samples(*job.bvh, q, q + n, q + 2 * n, kind, a[LPX], a[LPY], a[LPZ], shadow_ray_end, b.ignore,
                        b.count, blocked);
    float* w = a[LW];
    for (int r = 0; r < b.count; ++r)
        if (blocked[r]) w[kind[r]] = 0.0f;
}

// With shadows, each sample's shadow ray (for the points that want it),
// traced as one batch; a blocked or unwanted sample gets weight 0. The ray
// kinds in a vectorised pass; the rays from the block's origins on the
// normal's side are traced straight from those arrays to the block's
// sample arrays (the kinds are the query's selection, want > 0), so nothing
// is gathered for them; the few from the other side as a second batch.
// Returns the rays traced.
template <bool Extended>
uint64_t shadow_samples(const ShadeFrame& job, float* const* a, const uint32_t* const* ids, int n, int worker) {
    RowScratch& sc = job.scratch[worker];
    int32_t* kind = grown(sc.query_point, static_cast<size_t>(n));
    sample_ray_kinds<Extended>(n, a[PX], a[PY], a[PZ], a[LPX], a[LPY], a[LPZ], a[NX], a[NY], a[NZ], a[GX], a[GY], a[GZ],
                               a[KTR], a[KTG], a[KTB], a[LW], kind);
    int front = 0, back = 0;
    for (int k = 0; k < n; ++k) front += kind[k] > 0 ? 1 : 0, back += kind[k] < 0 ? 1 : 0;
    const float* o = sc.ray_origins.data();
    uint8_t* blocked = grown(sc.query_blocked, static_cast<size_t>(n));
    occluded_to_samples(*job.bvh, o, o + n, o + 2 * n, a[LPX], a[LPY], a[LPZ], shadow_ray_end, ids[TRI], kind, n,
                        blocked);
    float* w = a[LW];
    for (int k = 0; k < n; ++k) w[k] = blocked[k] ? 0.0f : w[k];
    if (back > 0) back_side_samples(job, a, ids, n, worker, kind);
    return static_cast<uint64_t>(front + back);
}

// Area light j of frame.area over the block: N stratified samples per
// point, each a point on the light with its geometric term (and, with
// shadows, its shadow ray). Returns the rays traced.
template <Reflection R, bool Normalized, bool Extended>
uint64_t add_area_light(const ShadeFrame& job, const ShadePoints& s, float* const* a, uint32_t* const* ids, int n,
                        size_t j, int worker) {
    uint64_t rays = 0;
    const uint32_t li = job.area.lights[j];
    const AreaLight& light = job.settings.area_lights[li];
    const int samples = job.area.samples[j];
    const bool shadows = job.area.shadows[j];
    // Once per light and span, not per sample: its shape, its strata, each
    // point's sequence.
    const PreparedLight prepared = prepare_light(light);
    const StrataLayout strata = strata_layout(samples);
    uint32_t* seed = ids[LIGHT_SEED];
    for (int k = 0; k < n; ++k) seed[k] = span_sequence(area_light_sample_seed(ids[SEED][k], li));
    float *sx = a[LPX], *sy = a[LPY], *sz = a[LPZ], *w = a[LW];
    // Unshadowed, plain materials: the weights are made in the kernel
    // (add_weighed_sample_lanes), not stored by the span loop and reloaded.
    const bool weigh_in_kernel = !Extended && !shadows && prepared.ok;
    for (int smp = 0; smp < samples; ++smp) {
        sample_light_span(prepared, strata, smp, n, seed, a[PX], a[PY], a[PZ], sx, sy, sz, weigh_in_kernel ? nullptr : w);
        if (shadows) rays += shadow_samples<Extended>(job, a, ids, n, worker);
        LightSource src;
        src.sx = sx, src.sy = sy, src.sz = sz, src.weight = w;
        const glm::vec3 le = glm::min(light.radiance, glm::vec3(max_light));
        src.er = le.r, src.eg = le.g, src.eb = le.b;
        if constexpr (Extended)
            add_light<R, LightKind::sampled, true, true, Normalized, true, true, true>(s, n, src, job.lights, a[OR],
                                                                                  a[OG], a[OB]);
        else if (weigh_in_kernel)
            add_weighed_sample_lanes<R, Normalized>(s, n, src, prepared, samples, w, job.lights, a[OR], a[OG], a[OB]);
        else add_sample_lanes<R, Normalized>(s, n, src, job.lights, a[OR], a[OG], a[OB]);
    }
    return rays;
}

// The whole block: the unshadowed lights in the vectorised kernel, then
// the shadowed ones, then each area light, timed and counted per light.
template <Reflection R, bool Normalized, bool Extended>
void light_block(const ShadeFrame& job, float* const* a, uint32_t* const* ids, int n, int worker) {
    const ShadePoints s = extended_view(a);
    float *out_r = a[OR], *out_g = a[OG], *out_b = a[OB];
    ambient_and_emission<true, Extended, true>(s, n, job.lights, out_r, out_g, out_b);
    add_lights<R, true, true, Normalized, Extended, true>(s, n, job.lights, out_r, out_g, out_b);
    ShadeCounters& count = job.counters[worker];
    const int hard = job.shadowed.point_count + job.shadowed.directional_count;
    const bool soft = std::any_of(job.area.shadows.begin(), job.area.shadows.end(), [](uint8_t on) { return on != 0; });
    if (hard > 0 || soft) offset_origins(job.scratch[worker], a, n);
    if (hard > 0) add_shadowed_lights<R, Normalized, Extended>(job, s, a, ids, n, hard, worker);
    // The view vectors once for every area-light sample (each sample is a
    // light of its own to the kernel).
    ShadePoints sv = s;
    if (!job.area.lights.empty()) {
        view_vectors<true>(s, n, job.lights, a[VIEW_X], a[VIEW_Y], a[VIEW_Z]);
        sv.vx = a[VIEW_X], sv.vy = a[VIEW_Y], sv.vz = a[VIEW_Z];
    }
    for (size_t j = 0; j < job.area.lights.size(); ++j) {
        const auto t0 = Clock::now();
        const uint64_t rays = add_area_light<R, Normalized, Extended>(job, sv, a, ids, n, j, worker);
        count.light_rays[hard + j] += rays, count.shadow_rays += rays;
        count.light_ms[hard + j] += ms_since(t0);
    }
    if (job.opt.subsurface) count.probe_rays += add_subsurface(job, a, ids, n);  // once per block
    cap_radiance(n, out_r, out_g, out_b);
}

}  // namespace

// The specialisation for the frame's reflection model, lobe normalisation
// and kernel (a switch per block of points, not per point).
void traced_lighting(const ShadeFrame& job, float* const* a, uint32_t* const* ids, int n, int worker) {
    const bool blinn = job.opt.reflection == Reflection::blinn;
    const int variant = (job.opt.normalized ? 2 : 0) + (job.opt.extended ? 1 : 0);
    switch (variant + (blinn ? 4 : 0)) {
        case 0: return light_block<Reflection::phong, false, false>(job, a, ids, n, worker);
        case 1: return light_block<Reflection::phong, false, true>(job, a, ids, n, worker);
        case 2: return light_block<Reflection::phong, true, false>(job, a, ids, n, worker);
        case 3: return light_block<Reflection::phong, true, true>(job, a, ids, n, worker);
        case 4: return light_block<Reflection::blinn, false, false>(job, a, ids, n, worker);
        case 5: return light_block<Reflection::blinn, false, true>(job, a, ids, n, worker);
        case 6: return light_block<Reflection::blinn, true, false>(job, a, ids, n, worker);
        default: return light_block<Reflection::blinn, true, true>(job, a, ids, n, worker);
    }
}

}  // namespace shadelab
