// shade_rows.cpp — deferred shading of the visibility buffer, row by row,
// and the per-triangle (flat) and per-vertex (Gouraud) lighting pre-passes.
//
// A row's covered pixels are packed into one span; runs of pixels showing
// the same triangle are interpolated together; then the kernel chosen by
// the effect plan (shade.hpp) lights the whole span from structure-of-
// arrays scratch, and the span is encoded into the image row.
#include <algorithm>
#include <cmath>
#include <array>
#include <cstring>
#include <immintrin.h>

#include "base/encode.hpp"
#include "shade/shade_rows.hpp"
#include "shade/direct_light.hpp"
#include "shade/secondary.hpp"
#include "shade/shade_inputs.hpp"
#include "shade/tag_runs.hpp"
#include "shade/texture_inputs.hpp"
#include "scene/area_light.hpp"
#include "shadelab/geometry.hpp"

namespace shadelab {

namespace {




inline std::array<uint32_t*, ID_SLOTS> ids_of(RowScratch& sc) {
    std::array<uint32_t*, ID_SLOTS> ids{};
    for (int k = 0; k < ID_SLOTS; ++k) ids[k] = sc.id(k);
    return ids;
}

// The traced path's inputs for a point lit by the flat or Gouraud
// pre-pass: geometric normal = the normal used, seed = the point's index.
inline void put_traced_point(const ShadeFrame& job, float* const* a, uint32_t* const* ids, int k, uint32_t material,
                             uint32_t triangle, uint32_t index, glm::vec3 n, glm::vec3 tangent) {
    const PackedMaterial& m = job.materials[material];
    a[GX][k] = n.x, a[GY][k] = n.y, a[GZ][k] = n.z;
    a[EX][k] = job.lights.eye_x, a[EY][k] = job.lights.eye_y, a[EZ][k] = job.lights.eye_z;
    put_extended(a, ids, k, m, material, triangle, hash_seed(index, 0x9e3779b9u, 1));
    const glm::vec3 t = m.alpha_t > 0.0f ? brushing_tangent(tangent, n, m) : glm::vec3(0.0f);
    a[TX][k] = t.x, a[TY][k] = t.y, a[TZ][k] = t.z;
}

ShadePoints points_view(float* const* a) {
    return ShadePoints{a[PX],  a[PY],  a[PZ],  a[NX],  a[NY],  a[NZ],  a[KAR], a[KAG],
                       a[KAB], a[KDR], a[KDG], a[KDB], a[KSR], a[KSG], a[KSB], a[NS]};
}


// Lights `count` points produced by put(k, arrays) in batches, and hands
// each result colour (clamped to [0,1] when `clamp`) to store(k, colour).

// Points are lit in batches that start at multiples of light_batch_size,
// whatever the number of workers: a point then always sits at the same
// place in its batch (the vectorised body or the scalar tail of the
// kernel's loops), so its colour does not depend on the thread count.
constexpr size_t light_batch_size = 1024;  // <= RowScratch capacity

template <class Put, class Store>
void light_batch(const ShadeFrame& job, RowScratch& sc, int worker, bool clamp, size_t begin, size_t end, Put&& put,
                 Store&& store) {
    const int batch = static_cast<int>(light_batch_size);
    float* a[SLOTS];
    for (int k = 0; k < SLOTS; ++k) a[k] = sc.arr(k);
    uint32_t* ids[ID_SLOTS] = {};
    if (job.opt.traced)
        for (int k = 0; k < ID_SLOTS; ++k) ids[k] = sc.id(k);
    for (size_t base = begin; base < end; base += batch) {
        const int n = static_cast<int>(std::min<size_t>(batch, end - base));
        for (int k = 0; k < n; ++k) put(base + k, a, ids, k);
        if (job.opt.traced) traced_lighting(job, a, ids, n, worker);
        else job.kernel(points_view(a), n, job.lights, a[OR], a[OG], a[OB]);
        for (int k = 0; k < n; ++k) {
            glm::vec3 c(a[OR][k], a[OG][k], a[OB][k]);
            if (clamp) c = glm::clamp(c, 0.0f, 1.0f);  // fixed-function OpenGL clamps vertex colours
            store(base + k, c);
        }
    }
}


// The loops over a run take their arrays as __restrict parameters: g++
// honours restrict on parameters (also once inlined), not on local
// pointers, and without it the many arrays defeat vectorisation.

// Barycentric interpolation b0*v0 + b1*v1 + b2*v2 of a vec3 over [k0, k1).
inline void lerp_run(const float* __restrict b1s, const float* __restrict b2s, int k0, int k1, glm::vec3 v0,
                     glm::vec3 v1, glm::vec3 v2, float* __restrict x, float* __restrict y, float* __restrict z) {
    for (int k = k0; k < k1; ++k) {
        const float b1 = b1s[k], b2 = b2s[k], b0 = 1.0f - b1 - b2;
        x[k] = b0 * v0.x + b1 * v1.x + b2 * v2.x;
        y[k] = b0 * v0.y + b1 * v1.y + b2 * v2.y;
        z[k] = b0 * v0.z + b1 * v1.z + b2 * v2.z;
    }
}

inline void fill_run(float* __restrict dst, int k0, int k1, float value) {
    for (int k = k0; k < k1; ++k) dst[k] = value;
}

// The span over the background: covered pixels take their colour, the
// gaps between them the background.
inline void compose_span(const uint32_t* __restrict ids, int n, const float* __restrict r, const float* __restrict g,
                         const float* __restrict b, glm::vec3 bg, float* __restrict row_r, float* __restrict row_g,
                         float* __restrict row_b) {
    for (int k = 0; k < n; ++k) {
        // Loaded whatever the tag: a load under `hit ? :` is conditional,
        // which g++ vectorises with masked loads (vmaskmovps), not a blend.
        const bool hit = ids[k] != no_triangle;
        const float rk = r[k], gk = g[k], bk = b[k];
        row_r[k] = hit ? rk : bg.r;
        row_g[k] = hit ? gk : bg.g;
        row_b[k] = hit ? bk : bg.b;
    }
}

// compose_span in place, for a row encoded from the span's own arrays.
inline void mask_gaps(const uint32_t* __restrict ids, int n, glm::vec3 bg, float* __restrict r, float* __restrict g,
                      float* __restrict b) {
    for (int k = 0; k < n; ++k) {
        const bool hit = ids[k] != no_triangle;
        const float rk = r[k], gk = g[k], bk = b[k];
        r[k] = hit ? rk : bg.r;
        g[k] = hit ? gk : bg.g;
        b[k] = hit ? bk : bg.b;
    }
}

// How many pixels of the span are covered, and how many of those are not finite.
struct SpanCounts {
    uint64_t covered, nonfinite;
};
inline SpanCounts count_span(const uint32_t* __restrict ids, int n, const float* __restrict r,
                             const float* __restrict g, const float* __restrict b) {
    int hits = 0, bad = 0;
    for (int k = 0; k < n; ++k) {
        const int hit = ids[k] != no_triangle;
        hits += hit;
        const int finite = static_cast<int>(std::isfinite(r[k])) & static_cast<int>(std::isfinite(g[k])) &
                           static_cast<int>(std::isfinite(b[k]));
        bad += hit * (1 - finite);
    }
    return {static_cast<uint64_t>(hits), static_cast<uint64_t>(bad)};
}

// A whole row to 8-bit RGB (encode.hpp), interleaved as the PNG wants it.
// Not inlined: on its own g++ vectorises it (the sRGB search included),
// inlined into shade_row it does not.
template <bool Srgb>
[[gnu::noinline]] void encode_row(const float* __restrict r, const float* __restrict g, const float* __restrict b, int W,
                       uint8_t* __restrict out) {
    if constexpr (!Srgb) return encode_linear_row(r, g, b, W, out);
    for (int x = 0; x < W; ++x) {
        out[3 * x] = encode_8bit<Srgb>(r[x]);
        out[3 * x + 1] = encode_8bit<Srgb>(g[x]);
        out[3 * x + 2] = encode_8bit<Srgb>(b[x]);
    }
}

// Perspective-correct barycentrics over a span: b = (q*b) / q from the
// planes the rasterizer interpolated; 0 where no triangle was drawn (q = 0
// there, and the numerators are stale).
inline void perspective_barycentrics(const uint32_t* __restrict ids, int n, const float* __restrict vq,
                                     const float* __restrict vu, const float* __restrict vv, float* __restrict b1,
                                     float* __restrict b2) {
    for (int k = 0; k < n; ++k) {
        const bool hit = ids[k] != no_triangle;
        const float inv_q = inverse_depth_key(vq[k]);
        b1[k] = hit ? vu[k] * inv_q : 0.0f;
        b2[k] = hit ? vv[k] * inv_q : 0.0f;
    }
}

void perspective_span(const ShadeFrame& job, const uint32_t* ids, int n, size_t first, float* b1, float* b2) {
    perspective_barycentrics(ids, n, job.vis.q.data() + first, job.vis.qb1.data() + first, job.vis.qb2.data() + first, b1, b2);
}

// Affine (screen-space) barycentrics, for teaching. The planes the
// rasterizer interpolated are q·b_i = λ_i·q_i, where λ_i are the pixel's
// barycentrics in the projected (screen-space) triangle and q_i = 1/w_i
// its corners' depth keys; so λ_i = (q·b_i)·w_i, with w_i the clip w of
// the original triangle's corners (one multiply, no division by w ≈ 0).
// A clipped triangle keeps the λ of its original triangle; extrapolation
// beyond a corner behind the eye is clamped so it stays finite.
void affine_span(const ShadeFrame& job, const uint32_t* ids, int n, size_t first, float* __restrict b1,
                 float* __restrict b2) {
    const float* __restrict vu = job.vis.qb1.data() + first;
    const float* __restrict vv = job.vis.qb2.data() + first;
    constexpr double bound = 1e6;
    for (int k0 = 0; k0 < n;) {
        const uint32_t tag = ids[k0];
        const int k1 = tag_run_end(ids, k0, n);
        if (tag == no_triangle) {
            fill_run(b1, k0, k1, 0.0f), fill_run(b2, k0, k1, 0.0f);
        } else {
            const glm::uvec3 tri = corner_triangles(job.vertices, job.mesh.triangles)[tag & ~back_bit];
            const double w1 = std::clamp(job.vertices.clip[tri.y].w, -bound, bound), w2 = std::clamp(job.vertices.clip[tri.z].w, -bound, bound);
            for (int k = k0; k < k1; ++k) {
                b1[k] = static_cast<float>(std::clamp(static_cast<double>(vu[k]) * w1, -bound, bound));
                b2[k] = static_cast<float>(std::clamp(static_cast<double>(vv[k]) * w2, -bound, bound));
            }
        }
        k0 = k1;
    }
}

// The barycentrics of a span, as the frame's interpolation says (a branch
// per span, not per pixel).
inline void barycentrics_of_span(const ShadeFrame& job, const uint32_t* ids, int n, size_t first, float* b1,
                                 float* b2) {
    if (job.opt.interp == Interpolation::affine) affine_span(job, ids, n, first, b1, b2);
    else perspective_span(job, ids, n, first, b1, b2);
}

// An interpolated normal (x, y, z) to unit length into (ux, uy, uz), or to
// zero where it cancels (|n|² <= tiny_length2); returns 1 or 0, which.
// A template over one point (float) or eight (Lanes), the same operations.
template <LaneFloat F>
[[gnu::always_inline]] inline F renormalise(F x, F y, F z, F& ux, F& uy, F& uz) {
    const F len2 = x * x + y * y + z * z;
    const F usable = one_if(len2 > tiny_length2);  // 1 or 0
    const F inv = inverse_length(len2) * usable;
    ux = x * inv, uy = y * inv, uz = z * inv;
    return usable;
}

// phong_run's renormalisation over points [k0, k1) of a span at once (gaps
// have zero normals and keep them); returns how many covered points'
// normals cancelled. On a dense mesh, whose runs are one to three pixels,
// this is the difference between a scalar square root and divide a pixel
// (phong_run's epilogue) and one of each per eight pixels.
inline int normalise_span(const uint32_t* __restrict ids, int k0, int k1, float* __restrict nx, float* __restrict ny,
                          float* __restrict nz) {
    int cancelled = 0;
    for (int k = k0; k < k1; ++k) {
        const float usable = renormalise(nx[k], ny[k], nz[k], nx[k], ny[k], nz[k]);
        cancelled += static_cast<int>(ids[k] != no_triangle) & static_cast<int>(1.0f - usable);
    }
    return cancelled;
}

// The corners of a run's triangle that phong_run interpolates.
struct RunCorners {
    glm::vec3 p0, p1, p2, n0, n1, n2;
};

// The inputs phong_run makes for one point (F = float) or eight (Lanes).
template <LaneFloat F>
struct RunPoint {
    F px, py, pz, nx, ny, nz, usable;
};

// One point's or eight points' position and normal at barycentrics (b1,
// b2) of the run's triangle: the same operations for float and Lanes, so
// the same bits wherever a point falls.
template <bool Normalise, LaneFloat F>
[[gnu::always_inline]] inline RunPoint<F> phong_point(F b1, F b2, const RunCorners& c) {
    const F b0 = 1.0f - b1 - b2;
    RunPoint<F> q;
    q.px = b0 * c.p0.x + b1 * c.p1.x + b2 * c.p2.x;
    q.py = b0 * c.p0.y + b1 * c.p1.y + b2 * c.p2.y;
    q.pz = b0 * c.p0.z + b1 * c.p1.z + b2 * c.p2.z;
    const F x = b0 * c.n0.x + b1 * c.n1.x + b2 * c.n2.x;
    const F y = b0 * c.n0.y + b1 * c.n1.y + b2 * c.n2.y;
    const F z = b0 * c.n0.z + b1 * c.n1.z + b2 * c.n2.z;
    if constexpr (Normalise) {
        q.usable = renormalise(x, y, z, q.nx, q.ny, q.nz);
    } else {
        q.nx = x, q.ny = y, q.nz = z, q.usable = splat<F>(1.0f);
    }
    return q;
}

// Phong's inputs over one run of one triangle (one loop is what keeps
// runs of one or two pixels, the common case on dense meshes, cheap):
// position and normal by barycentric interpolation, the normal
// renormalised (left zero where it cancels; the result is not 0 when some
// point's did, which the caller fixes), and
// the material broadcast (WithMaterial; a span of one material reads it
// from uniform_slots instead, see one_material_inputs). Without Normalise
// the normal is stored as interpolated, and normalise_span renormalises the
// whole span afterwards, eight pixels at a time.
//
// Eight points per step, and the run's last step is a whole one too while
// it stays below `limit` (the span's length): its points past k1 belong to
// the runs after this one, which write them again (every run and gap of a
// span writes every slot written here, in order). A run of any length then
// costs one loop and one exit, not an auto-vectorised loop with scalar and
// partial epilogues, whose exits mispredicted at every run of a new length
// (on the 2k sphere about a quarter of the frame's mispredicted branches). Only
// the span's last points, past the last whole step, go one by one. The
// arrays are read at most 7 points past k1 (the barycentrics of those
// later runs), never past `limit`.
template <bool WithMaterial = true, bool Normalise = true>
inline int phong_run(const float* __restrict b1s, const float* __restrict b2s, int k0, int k1, int limit,
                     const RunCorners& c, const PackedMaterial& m, float* __restrict px, float* __restrict py,
                     float* __restrict pz, float* __restrict nx, float* __restrict ny, float* __restrict nz,
                     float* __restrict ka_r, float* __restrict ka_g, float* __restrict ka_b, float* __restrict kd_r,
                     float* __restrict kd_g, float* __restrict kd_b, float* __restrict ks_r, float* __restrict ks_g,
                     float* __restrict ks_b, float* __restrict ns) {
    const PackedMaterial mat = m;
    const RunCorners corners = c;
    const auto store = [&]<LaneFloat F>(int k, const RunPoint<F>& q) {
        const auto put = [k](float* dst, F v) {
            if constexpr (std::same_as<F, float>) dst[k] = v;
            else store_lanes(dst + k, v);
        };
        put(px, q.px), put(py, q.py), put(pz, q.pz), put(nx, q.nx), put(ny, q.ny), put(nz, q.nz);
        if constexpr (WithMaterial) {
            put(ka_r, splat<F>(mat.ka.r)), put(ka_g, splat<F>(mat.ka.g)), put(ka_b, splat<F>(mat.ka.b));
            put(kd_r, splat<F>(mat.kd.r)), put(kd_g, splat<F>(mat.kd.g)), put(kd_b, splat<F>(mat.kd.b));
            put(ks_r, splat<F>(mat.ks.r)), put(ks_g, splat<F>(mat.ks.g)), put(ks_b, splat<F>(mat.ks.b));
            put(ns, splat<F>(mat.ns));
        }
    };
    IntLanes cancelled_lanes{};  // -1 in a lane where some point of the run cancelled
    int cancelled = 0, k = k0;
    for (; k < k1 && k + lane_count <= limit; k += lane_count) {
        const RunPoint<Lanes> q = phong_point<Normalise>(load_lanes(b1s + k), load_lanes(b2s + k), corners);
        store(k, q);
        if constexpr (Normalise) cancelled_lanes |= first_lanes(k1 - k) & (q.usable == 0.0f);
    }
    for (; k < k1; ++k) {
        const RunPoint<float> q = phong_point<Normalise>(b1s[k], b2s[k], corners);
        store(k, q);
        cancelled += static_cast<int>(1.0f - q.usable);
    }
    return cancelled + std::popcount(static_cast<uint32_t>(_mm256_movemask_ps(std::bit_cast<Lanes>(cancelled_lanes))));
}

// Zero inputs for a gap of the span (no triangle there): finite, and masked
// out when the span is laid over the background.
template <Shading S>
inline void clear_run(float* const* a, int k0, int k1) {
    if constexpr (S == Shading::gouraud) {
        for (int slot : {OR, OG, OB}) fill_run(a[slot], k0, k1, 0.0f);
    } else {
        for (int slot = PX; slot <= NS; ++slot) fill_run(a[slot], k0, k1, 0.0f);
    }
}
inline void clear_traced_run(float* const* a, uint32_t* const* ids, int k0, int k1) {
    for (int slot = TX; slot <= KEBOTH; ++slot) fill_run(a[slot], k0, k1, 0.0f);
    for (int slot : {GX, GY, GZ, EX, EY, EZ}) fill_run(a[slot], k0, k1, 0.0f);
    for (int k = k0; k < k1; ++k) ids[SEED][k] = 0, ids[TRI][k] = no_triangle, ids[MAT][k] = 0;
}

// The slots that hold one value for a whole span of one material, in the
// order of span_constants: the ten material terms (the plain path's), then
// the traced path's extended terms, eye and (isotropic) zero tangent.
constexpr int plain_constants = 10, traced_constants = 25;
constexpr int constant_slot[traced_constants] = {KAR, KAG, KAB, KDR, KDG, KDB, KSR, KSG, KSB, NS,
                                                 ALT, ALB, KTR, KTG, KTB, KER, KEG, KEB, KEBOTH,
                                                 EX,  EY,  EZ,  TX,  TY,  TZ};

// The values of constant_slot for material m (the first 10, or all 25 on
// the traced path): the numbers put_material, put_extended and a zero
// tangent_at store per pixel. Returns how many.
inline int span_constants(const PackedMaterial& m, const LightArrays& l, bool traced, float* v) {
    const float all[traced_constants] = {m.ka.r,   m.ka.g,   m.ka.b,   m.kd.r,  m.kd.g,   m.kd.b,   m.ks.r,
                                         m.ks.g,   m.ks.b,   m.ns,     m.alpha_t, m.alpha_b, m.kt.r, m.kt.g,
                                         m.kt.b,   m.ke.r,   m.ke.g,   m.ke.b,  m.ke_both, l.eye_x,  l.eye_y,
                                         l.eye_z,  0.0f,     0.0f,     0.0f};
    const int count = traced ? traced_constants : plain_constants;
    std::copy(all, all + count, v);
    return count;
}

// Constants [j0, j1) of v into their slots for points [k0, k1).
inline void fill_constants(float* const* a, int k0, int k1, const float* v, int j0, int j1) {
    for (int j = j0; j < j1; ++j) fill_run(a[constant_slot[j]], k0, k1, v[j]);
}

// What the traced path stores per pixel even for a span of one material,
// over a run of triangle t: the geometric normal (one per triangle, as a
// broadcast), the seed, the triangle and the material.
template <bool Back>
void traced_run_ids(const ShadeFrame& job, uint32_t t, int k0, int k1, int x0, int y, float* const* a,
                    uint32_t* const* ids) {
    const Mesh& mesh = job.mesh;
    const glm::uvec3 tri = mesh.triangles[t];
    const float sign = Back ? -1.0f : 1.0f;
    const glm::vec3 g = sign * unit_face_normal(mesh.positions[tri.x], mesh.positions[tri.y], mesh.positions[tri.z]);
    fill_run(a[GX], k0, k1, g.x), fill_run(a[GY], k0, k1, g.y), fill_run(a[GZ], k0, k1, g.z);
    const uint32_t material = mesh.material_of[t];
    uint32_t *const seed = ids[SEED], *const tris = ids[TRI], *const mats = ids[MAT];
    for (int k = k0; k < k1; ++k)
        seed[k] = hash_seed(static_cast<uint32_t>(x0 + k), static_cast<uint32_t>(y), 0), tris[k] = t, mats[k] = material;
}

// The traced path's extra inputs over a run of triangle t, per pixel:
// traced_run_ids, the extended material terms and the eye, and the
// brushing tangent (zero for an isotropic material, as tangent_at).
template <bool Back>
void traced_inputs(const ShadeFrame& job, uint32_t t, int k0, int k1, int x0, int y, float* const* a,
                   uint32_t* const* ids) {
    traced_run_ids<Back>(job, t, k0, k1, x0, y, a, ids);
    const Mesh& mesh = job.mesh;
    const PackedMaterial& m = job.materials[mesh.material_of[t]];
    float v[traced_constants];
    span_constants(m, job.lights, true, v);
    fill_constants(a, k0, k1, v, plain_constants, traced_constants);
    if (!(m.alpha_t > 0.0f)) return;
    const glm::uvec3 tri = mesh.triangles[t];
    for (int k = k0; k < k1; ++k) {
        const float b1 = a[B1][k], b2 = a[B2][k];
        const glm::vec3 tangent = tangent_at(mesh, tri, 1.0f - b1 - b2, b1, b2, glm::vec3(a[NX][k], a[NY][k], a[NZ][k]), m);
        a[TX][k] = tangent.x, a[TY][k] = tangent.y, a[TZ][k] = tangent.z;
    }
}

// Interpolated normals that cancel over [k0, k1) of triangle t (zero
// after renormalising): the face normal stands in.
template <bool Back>
void face_normal_where_cancelled(const ShadeFrame& job, uint32_t t, int k0, int k1, float* const* a) {
    const glm::uvec3 tri = job.mesh.triangles[t];
    const auto& pos = job.mesh.positions;
    const glm::vec3 fn = (Back ? -1.0f : 1.0f) * unit_face_normal(pos[tri.x], pos[tri.y], pos[tri.z]);
    for (int k = k0; k < k1; ++k)
        if (a[NX][k] == 0.0f && a[NY][k] == 0.0f && a[NZ][k] == 0.0f) a[NX][k] = fn.x, a[NY][k] = fn.y, a[NZ][k] = fn.z;
}

// Interpolates position and normal (Phong) or colour (Gouraud) over one
// run of pixels [k0, k1) that all show triangle t: its data is loaded
// once, the loops are plain arithmetic on arrays.
template <Shading S, bool Back, bool Textured, bool WithMaterial = true, bool Normalise = true>
inline void interpolate_run(const ShadeFrame& job, uint32_t t, int k0, int k1, int limit, float* const* a) {
    const Mesh& mesh = job.mesh;
    const glm::uvec3 tri = mesh.triangles[t];
    if constexpr (S == Shading::gouraud) {
        const auto& cols = Back ? job.lit.vertex_back : job.lit.vertex_front;
        const glm::uvec3 ci = job.opt.gouraud_per_corner ? glm::uvec3(3 * t, 3 * t + 1, 3 * t + 2) : tri;
        lerp_run(a[B1], a[B2], k0, k1, cols[ci.x], cols[ci.y], cols[ci.z], a[OR], a[OG], a[OB]);
        if constexpr (Textured) {
            const auto& spec = Back ? job.lit.vertex_spec_back : job.lit.vertex_spec_front;
            lerp_run(a[B1], a[B2], k0, k1, spec[ci.x], spec[ci.y], spec[ci.z], a[KSR], a[KSG], a[KSB]);
        }
    } else {
        const glm::vec3 p0 = mesh.positions[tri.x], p1 = mesh.positions[tri.y], p2 = mesh.positions[tri.z];
        const float sign = Back ? -1.0f : 1.0f;
        const PackedMaterial& m = job.materials[mesh.material_of[t]];
        const RunCorners c{p0, p1, p2, sign * mesh.normals[tri.x], sign * mesh.normals[tri.y], sign * mesh.normals[tri.z]};
        const int cancelled = phong_run<WithMaterial, Normalise>(a[B1], a[B2], k0, k1, limit, c, m, a[PX], a[PY], a[PZ],
                                                                 a[NX], a[NY], a[NZ], a[KAR], a[KAG], a[KAB], a[KDR],
                                                                 a[KDG], a[KDB], a[KSR], a[KSG], a[KSB], a[NS]);
        if (cancelled > 0) face_normal_where_cancelled<Back>(job, t, k0, k1, a);
    }
}

// 16 pixels of one colour (rgb's low three bytes, r lowest) stored at
// `out`: 48 bytes, three 16-byte vectors shuffled from the colour (byte k
// of the run is byte k mod 3 of the pixel).
inline void store_sixteen_rgb(uint8_t* out, uint32_t rgb) {
    const __m128i c = _mm_cvtsi32_si128(static_cast<int32_t>(rgb));
    const __m128i a = _mm_shuffle_epi8(c, _mm_setr_epi8(0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0));
    const __m128i b = _mm_shuffle_epi8(c, _mm_setr_epi8(1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1));
    const __m128i d = _mm_shuffle_epi8(c, _mm_setr_epi8(2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out), a);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 16), b);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 32), d);
}

// What flat_row writes: the row's bytes, its triangles' encoded colours
// (bit 31: not finite) and the background's, and its counts.
struct FlatRow {
    const uint32_t* vid;
    uint8_t* out;
    const uint32_t *front, *back;
    uint32_t bg;
    uint64_t n = 0, bad = 0;
};

// The encoded colour of a tag (the background's where nothing was drawn).
inline uint32_t flat_colour(const FlatRow& r, uint32_t tag) {
    if (tag == no_triangle) return r.bg;
    return (tag & back_bit) ? r.back[tag & ~back_bit] : r.front[tag];
}

// Pixels [x0, x1) one by one: one 4-byte store each, whose fourth byte the
// next pixel overwrites; the row's last pixel (x1 == W) byte by byte, so
// nothing spills past the row.
inline void flat_pixels(FlatRow& r, int x0, int x1, int W) {
    for (int x = x0; x < x1; ++x) {
        const uint32_t tag = r.vid[x], v = flat_colour(r, tag);
        const bool hit = tag != no_triangle;
        r.n += hit, r.bad += hit && (v >> 31);
        if (x + 1 < W) std::memcpy(r.out + 3 * x, &v, 4);
        else r.out[3 * x] = static_cast<uint8_t>(v), r.out[3 * x + 1] = static_cast<uint8_t>(v >> 8), r.out[3 * x + 2] = static_cast<uint8_t>(v >> 16);
    }
}

// Flat shading needs no per-pixel arithmetic at all: each covered pixel
// copies its triangle's encoded colour. The row goes in blocks of 16
// pixels: a block of one tag (every block inside a big triangle) is one
// compare and three 16-byte stores, a mixed one (at edges, on a dense
// mesh) pixel by pixel. This replaced runs found by tag_run_end and filled
// by fill_rgb_run: the run search (a scalar xor/or chain, not vectorised)
// and the run loop were ~half of the full-image flat frame's shading. The
// blocks end before the row's last pixel, so a mixed block's 4-byte
// stores never spill past the row. TwoSided: back-facing tags take the
// back colours (one-sided, back = front).
template <bool TwoSided>
void flat_row(const ShadeFrame& job, int y, uint64_t& covered, uint64_t& nonfinite) {
    const int W = job.W;
    const uint32_t* front = job.lit.face_front_rgb.data();
    FlatRow r{job.vis.tag.data() + job.vis.row_offset(y), job.image.rgb.data() + static_cast<size_t>(job.H - 1 - y) * W * 3,
              front, TwoSided ? job.lit.face_back_rgb.data() : front, packed_rgb(job.background)};
    const int blocks_end = (W - 1) / 16 * 16;
    int x = 0;
    for (; x < blocks_end; x += 16) {
        const uint32_t tag = r.vid[x];
        if (!sixteen_equal(r.vid + x, tag)) {
            flat_pixels(r, x, x + 16, W);
            continue;
        }
        const uint32_t v = flat_colour(r, tag);
        store_sixteen_rgb(r.out + 3 * x, v);
        const bool hit = tag != no_triangle;
        r.n += hit ? 16 : 0, r.bad += hit && (v >> 31) ? 16 : 0;
    }
    flat_pixels(r, x, W, W);
    covered += r.n;
    nonfinite += r.bad;
}

// Flat shading of a textured frame: each run takes its triangle's diffuse
// and specular colours, the diffuse modulated per pixel by map_Kd.
template <bool TwoSided>
void flat_textured_run(const ShadeFrame& job, uint32_t tag, int k0, int k1, size_t first, float* const* a) {
    const uint32_t t = tag & ~back_bit;
    const bool back = TwoSided && (tag & back_bit);
    const glm::vec3 d = back ? job.lit.face_back[t] : job.lit.face_front[t];
    const glm::vec3 sp = back ? job.lit.face_spec_back[t] : job.lit.face_spec_front[t];
    fill_run(a[OR], k0, k1, d.r), fill_run(a[OG], k0, k1, d.g), fill_run(a[OB], k0, k1, d.b);
    fill_run(a[KSR], k0, k1, sp.r), fill_run(a[KSG], k0, k1, sp.g), fill_run(a[KSB], k0, k1, sp.b);
    modulate_run(job, t, k0, k1, first, a);
}

// Flat shading: each pixel its triangle's colour (lit once per triangle).
template <bool TwoSided, bool Textured>
void flat_span(const ShadeFrame& job, float* const* a, const uint32_t* ids, int n, size_t first) {
    if constexpr (Textured) barycentrics_of_span(job, ids, n, first, a[B1], a[B2]);
    for (int k0 = 0; k0 < n;) {
        const uint32_t tag = ids[k0];
        const int k1 = tag_run_end(ids, k0, n);
        const uint32_t t = tag & ~back_bit;
        if (Textured && tag != no_triangle) {
            flat_textured_run<TwoSided>(job, tag, k0, k1, first, a);
        } else {
            const glm::vec3 col = tag == no_triangle             ? glm::vec3(0.0f)
                                  : TwoSided && (tag & back_bit) ? job.lit.face_back[t]
                                                                 : job.lit.face_front[t];
            fill_run(a[OR], k0, k1, col.r), fill_run(a[OG], k0, k1, col.g), fill_run(a[OB], k0, k1, col.b);
        }
        k0 = k1;
    }
}

// One run [k0, k1) of triangle t (seen from the back when Back): the
// interpolated inputs, then what the texture maps change.
template <Shading S, bool Back, bool Textured>
inline void run_inputs(const ShadeFrame& job, uint32_t t, int k0, int k1, int limit, size_t first, float* const* a) {
    interpolate_run<S, Back, Textured>(job, t, k0, k1, limit, a);
    if constexpr (Textured && S == Shading::gouraud) modulate_run(job, t, k0, k1, first, a);
    if constexpr (Textured && S == Shading::phong) texture_phong_run(job, t, k0, k1, first, a, job.opt.extended);
}

// The inputs of the span's n pixels, run by run (a, ids, first and x0
// all point at the span's first pixel): barycentrics, then per run of one
// triangle (and side) its interpolated inputs, or zeros where none shows.
template <Shading S, bool TwoSided, bool Traced, bool Textured>
void span_inputs(const ShadeFrame& job, float* const* a, uint32_t* const* id, const uint32_t* ids, int n,
                 size_t first, int x0, int y) {
    barycentrics_of_span(job, ids, n, first, a[B1], a[B2]);
    for (int k0 = 0; k0 < n;) {
        const uint32_t tag = ids[k0];
        const int k1 = tag_run_end(ids, k0, n);
        const uint32_t t = tag & ~back_bit;
        const bool back = TwoSided && (tag & back_bit);
        if (tag == no_triangle) clear_run<S>(a, k0, k1);
        else if (back) run_inputs<S, true, Textured>(job, t, k0, k1, n, first, a);
        else run_inputs<S, false, Textured>(job, t, k0, k1, n, first, a);
        if constexpr (Traced) {
            if (tag == no_triangle) clear_traced_run(a, id, k0, k1);
            else if (back) traced_inputs<true>(job, t, k0, k1, x0, y, a, id);
            else traced_inputs<false>(job, t, k0, k1, x0, y, a, id);
        }
        k0 = k1;
    }
}

// The worker's arrays (RowScratch::uniform) holding the `count` values v
// for at least n points; `length` gets their stride. Refilled only when
// the values (bit for bit) differ from what they hold, or they are too
// short: a frame of one material fills them once per worker.
float* uniform_slots(RowScratch& sc, const float* v, int count, int n, size_t& length) {
    const size_t need = std::max(sc.stride, static_cast<size_t>(n));
    const size_t bytes = sizeof(float) * static_cast<size_t>(count);
    if (sc.uniform_length < need || sc.uniform_count != count || std::memcmp(v, sc.uniform_values, bytes) != 0) {
        const size_t len = std::max(sc.uniform_length, need);
        float* u = grown(sc.uniform, static_cast<size_t>(count) * len);
        for (int j = 0; j < count; ++j) std::fill(u + j * len, u + (j + 1) * len, v[j]);
        sc.uniform_length = len, sc.uniform_count = count;
        std::memcpy(sc.uniform_values, v, bytes);
    }
    length = sc.uniform_length;
    return sc.uniform.data();
}

// The normals of span points [k0, k1), interpolated but not renormalised
// (phong_run without Normalise), to unit length; the face normal where
// they cancel, as interpolate_run does it run by run.
template <bool TwoSided>
void unit_normals(const ShadeFrame& job, const uint32_t* ids, int k0, int k1, float* const* a) {
    if (normalise_span(ids, k0, k1, a[NX], a[NY], a[NZ]) == 0) return;
    for (int r0 = k0; r0 < k1;) {
        const uint32_t tag = ids[r0];
        const int r1 = tag_run_end(ids, r0, k1);
        if (tag != no_triangle) {
            if (TwoSided && (tag & back_bit)) face_normal_where_cancelled<true>(job, tag & ~back_bit, r0, r1, a);
            else face_normal_where_cancelled<false>(job, tag & ~back_bit, r0, r1, a);
        }
        r0 = r1;
    }
}

// A span's inputs while it may show one material (one_material_inputs):
// the first material, whether the span went per pixel, whether its normals
// wait for unit_normals.
struct SpanMaterial {
    static constexpr uint32_t none = ~0u;
    uint32_t material = none;
    bool mixed = false, deferred = true;
};

// The span turns per pixel at k0: the runs so far get the first
// material's constants broadcast and their normals renormalised, as
// span_inputs would have made them.
template <bool TwoSided, bool Traced>
void go_per_pixel(const ShadeFrame& job, SpanMaterial& sm, float* const* a, const uint32_t* ids, int k0) {
    sm.mixed = true;
    if (sm.material == SpanMaterial::none) return;
    float v[traced_constants];
    fill_constants(a, 0, k0, v, 0, span_constants(job.materials[sm.material], job.lights, Traced, v));
    if (sm.deferred) unit_normals<TwoSided>(job, ids, 0, k0, a);
}

// Run [k0, k1) of triangle t (seen from the back when Back) in a span of
// one material: geometry only (and the traced path's per-pixel ids), the
// normals renormalised here unless deferred; per pixel once mixed.
template <bool TwoSided, bool Traced, bool Back>
void one_material_run(const ShadeFrame& job, const SpanMaterial& sm, uint32_t t, int k0, int k1, int limit,
                      size_t first, int x0, int y, float* const* a, uint32_t* const* id) {
    constexpr Shading P = Shading::phong;
    if (sm.mixed) run_inputs<P, Back, false>(job, t, k0, k1, limit, first, a);
    else if (sm.deferred) interpolate_run<P, Back, false, false, false>(job, t, k0, k1, limit, a);
    else interpolate_run<P, Back, false, false>(job, t, k0, k1, limit, a);
    if constexpr (Traced) sm.mixed ? traced_inputs<Back>(job, t, k0, k1, x0, y, a, id) : traced_run_ids<Back>(job, t, k0, k1, x0, y, a, id);
}

// The Phong path's inputs without maps (plain, or traced: `id` its integer
// slots). Position and normal are interpolated per pixel as always. While
// the span shows one material, the terms that are the same at each of its
// pixels (constant_slot: the ten material terms; traced, also the extended
// terms, the eye and the zero tangent: ten or 25 of a pixel's 16 or 37
// stores) are not stored per pixel: a's slots are pointed at
// uniform_slots' arrays. Unless its first run is long, the normals are
// renormalised for the whole span at the end (unit_normals), not run by
// run. The span goes per pixel (go_per_pixel: the rest as span_inputs
// makes it) when a second material shows; traced, also at a gap (which
// the traced kernels must see with zero terms: no shadow ray from it) or
// for an anisotropic material (its tangents need the unit normals). The
// kernels read the same numbers either way, so the same bits; on the
// plain path gaps then have material terms but zero geometry: finite, and
// masked out.
template <bool TwoSided, bool Traced>
void one_material_inputs(const ShadeFrame& job, RowScratch& sc, float** a, uint32_t* const* id, const uint32_t* ids,
                         int n, size_t first, int x0, int y) {
    barycentrics_of_span(job, ids, n, first, a[B1], a[B2]);
    SpanMaterial sm;
    // Renormalised at the end unless the first run is long: on a large
    // triangle's row phong_run's own loop is vectorised already, and a
    // second pass over the normals would only add loads and stores.
    constexpr int long_run = 16;
    for (int k0 = 0; k0 < n;) {
        const uint32_t tag = ids[k0];
        const int k1 = tag_run_end(ids, k0, n);
        const uint32_t t = tag & ~back_bit;
        if (tag == no_triangle) {
            if (Traced && !sm.mixed) go_per_pixel<TwoSided, Traced>(job, sm, a, ids, k0);
            if (!sm.mixed) for (int slot = PX; slot <= NZ; ++slot) fill_run(a[slot], k0, k1, 0.0f);
            else clear_run<Shading::phong>(a, k0, k1);
            if constexpr (Traced) clear_traced_run(a, id, k0, k1);
        } else {
            const uint32_t m = job.mesh.material_of[t];
            if (sm.material == SpanMaterial::none) sm.material = m, sm.deferred = k1 - k0 < long_run;
            const bool anisotropic = Traced && job.materials[m].alpha_t > 0.0f;
            if (!sm.mixed && (m != sm.material || anisotropic)) go_per_pixel<TwoSided, Traced>(job, sm, a, ids, k0);
            if (TwoSided && (tag & back_bit)) one_material_run<TwoSided, Traced, true>(job, sm, t, k0, k1, n, first, x0, y, a, id);
            else one_material_run<TwoSided, Traced, false>(job, sm, t, k0, k1, n, first, x0, y, a, id);
        }
        k0 = k1;
    }
    if (sm.mixed) return;
    if (sm.deferred) unit_normals<TwoSided>(job, ids, 0, n, a);
    if (sm.material == SpanMaterial::none) return;
    float v[traced_constants];
    const int count = span_constants(job.materials[sm.material], job.lights, Traced, v);
    size_t len = 0;
    float* const u = uniform_slots(sc, v, count, n, len);
    for (int j = 0; j < count; ++j) a[constant_slot[j]] = u + j * len;
}

// Lights the span's n pixels into its OR, OG, OB slots: flat copies each
// triangle's colour, Gouraud interpolates the vertex colours, Phong
// interpolates position and normal and runs the kernel; the traced path
// adds its inputs, lights with rays and traces mirror/glass rays.
template <Shading S, bool TwoSided, bool Traced, bool Textured>
void light_span(const ShadeFrame& job, RowScratch& sc, const uint32_t* ids, int n, int x0, int y, int worker) {
    float* a[SLOTS];
    for (int k = 0; k < SLOTS; ++k) a[k] = sc.arr(k);
    const size_t first = job.vis.row_offset(y) + x0;  // in the visibility buffer
    if constexpr (S == Shading::flat) return flat_span<TwoSided, Textured>(job, a, ids, n, first);
    std::array<uint32_t*, ID_SLOTS> id{};  // the integer slots: the traced path only has them
    if constexpr (Traced) id = ids_of(sc);
    if constexpr (S == Shading::phong && !Textured) one_material_inputs<TwoSided, Traced>(job, sc, a, id.data(), ids, n, first, x0, y);
    else span_inputs<S, TwoSided, Traced, Textured>(job, a, id.data(), ids, n, first, x0, y);
    // Phong without rays, textured or not: the plan's kernel lights the points.
    if constexpr (S == Shading::phong && !Traced) job.kernel(points_view(a), n, job.lights, a[OR], a[OG], a[OB]);
    if constexpr (Traced) {
        traced_lighting(job, a, id.data(), n, worker);
        if (job.opt.secondary) trace_secondary(job, sc, a, id.data(), n, worker);
    }
}

// Counts the covered pixels and those not finite (the invariant: must stay
// 0), lays the span [x0, x1) over the background, encodes the row.
template <bool Srgb>
void finish_row(const ShadeFrame& job, RowScratch& sc, const uint32_t* ids, int x0, int x1, int y,
                ShadeCounters& count) {
    const int W = job.W, n = x1 - x0;
    float* const out_r = sc.arr(OR);
    float* const out_g = sc.arr(OG);
    float* const out_b = sc.arr(OB);
    const auto [hits, bad] = count_span(ids, n, out_r, out_g, out_b);
    count.covered += hits;
    count.nonfinite += bad;
    const glm::vec3 bg = job.settings.background;
    // The span's colours laid over the background: in place unless the
    // whole linear row is wanted, and not at all when the span has no gap
    // (a whole triangle's row, a convex mesh's): the same numbers encoded.
    const float *enc_r = out_r, *enc_g = out_g, *enc_b = out_b;
    uint8_t* const out = job.image.rgb.data() + static_cast<size_t>(job.H - 1 - y) * W * 3;
    if (job.linear) {
        float *row_r = sc.arr(ROW_R), *row_g = sc.arr(ROW_G), *row_b = sc.arr(ROW_B);
        compose_span(ids, n, out_r, out_g, out_b, bg, row_r + x0, row_g + x0, row_b + x0);
        fill_run(row_r, 0, x0, bg.r), fill_run(row_g, 0, x0, bg.g), fill_run(row_b, 0, x0, bg.b);
        fill_run(row_r, x1, W, bg.r), fill_run(row_g, x1, W, bg.g), fill_run(row_b, x1, W, bg.b);
        glm::vec3* lin = job.linear->data() + static_cast<size_t>(job.H - 1 - y) * W;
        for (int x = 0; x < W; ++x) lin[x] = glm::vec3(row_r[x], row_g[x], row_b[x]);
        enc_r = row_r + x0, enc_g = row_g + x0, enc_b = row_b + x0;
    } else if (hits < static_cast<uint64_t>(n)) {
        mask_gaps(ids, n, bg, out_r, out_g, out_b);
    }
    // Only the span is encoded: around it the row is background, whose
    // bytes the frame encoded once (the same encode_8bit).
    const uint32_t bg_bytes = packed_rgb(job.background);
    fill_rgb_run(out, 0, x0, bg_bytes, x0 == W);  // a spill into pixel x0 is overwritten next
    encode_row<Srgb>(enc_r, enc_g, enc_b, n, out + 3 * x0);
    fill_rgb_run(out, x1, W, bg_bytes, true);
}

template <Shading S, bool TwoSided, bool Srgb, bool Traced, bool Textured>
void shade_row(const ShadeFrame& job, RowScratch& sc, int y, ShadeCounters& count, int worker) {
    if constexpr (S == Shading::flat && !Textured) {
        if (!job.linear) return flat_row<TwoSided>(job, y, count.covered, count.nonfinite);  // per row, not per pixel
    }
    const int W = job.W;
    const uint32_t* vid = job.vis.tag.data() + job.vis.row_offset(y);
    // The span: from the first to the last covered pixel of the row. Gaps
    // inside it are shaded too, from zero inputs, and masked out at the end:
    // that costs less than packing the covered pixels together, and every
    // array below is then read and written contiguously.
    // The background runs at either end, 16 pixels at a time (tag_runs.hpp).
    const int x0 = W > 0 && vid[0] == no_triangle ? tag_run_end(vid, 0, W) : 0;
    const int x1 = tag_run_begin(vid, x0, W, no_triangle);
    light_span<S, TwoSided, Traced, Textured>(job, sc, vid + x0, x1 - x0, x0, y, worker);
    finish_row<Srgb>(job, sc, vid + x0, x0, x1, y, count);
}

template <Shading S, bool TwoSided, bool Srgb, bool Traced, bool Textured>
void shade_rows_as(const ShadeFrame& job, int y0, int y1, int worker) {
    for (int y = y0; y < y1; ++y)
        shade_row<S, TwoSided, Srgb, Traced, Textured>(job, job.scratch[worker], y, job.counters[worker], worker);
}

// The frame's options as template arguments: one specialised row shader
// per shading mode, sidedness, encoding, path (traced is Phong only) and
// texturing.
template <Shading S, bool Traced, bool Textured>
void shade_rows_in(const ShadeFrame& job, int y0, int y1, int worker) {
    const bool two = job.opt.two_sided, srgb = job.opt.srgb;
    if (two && srgb) shade_rows_as<S, true, true, Traced, Textured>(job, y0, y1, worker);
    else if (two) shade_rows_as<S, true, false, Traced, Textured>(job, y0, y1, worker);
    else if (srgb) shade_rows_as<S, false, true, Traced, Textured>(job, y0, y1, worker);
    else shade_rows_as<S, false, false, Traced, Textured>(job, y0, y1, worker);
}

template <bool Textured>
void shade_rows_textured(const ShadeFrame& job, int y0, int y1, int worker) {
    switch (job.opt.shading) {
        case Shading::flat: return shade_rows_in<Shading::flat, false, Textured>(job, y0, y1, worker);
        case Shading::gouraud: return shade_rows_in<Shading::gouraud, false, Textured>(job, y0, y1, worker);
        case Shading::phong: break;
    }
    if (job.opt.traced) shade_rows_in<Shading::phong, true, Textured>(job, y0, y1, worker);
    else shade_rows_in<Shading::phong, false, Textured>(job, y0, y1, worker);
}

}  // namespace

void shade_rows(const ShadeFrame& job, int y0, int y1, int worker) {
    if (job.opt.textured) shade_rows_textured<true>(job, y0, y1, worker);
    else shade_rows_textured<false>(job, y0, y1, worker);
}

// ---- pre-pass: lighting per triangle (flat) or per vertex (Gouraud) --------
// Lights `count` points on the pool, once with the normals as given and,
// for two-sided lighting, once more with them flipped (sign = -1):
// put(i, arrays, k, sign) fills slot k for point i, store(pass, i, colour)
// keeps the result.
namespace {
template <class Put, class Store>
void light_points(const ShadeFrame& job, size_t count, bool clamp, Put&& put, Store&& store) {
    const int workers = count < min_parallel_items ? 1 : job.threads;
    const size_t batches = (count + light_batch_size - 1) / light_batch_size;
    for (int pass = 0; pass < (job.opt.two_sided ? 2 : 1); ++pass) {
        const float sign = pass == 0 ? 1.0f : -1.0f;
        run_workers(job.pool, workers, [&](int t) {
            // Whole batches per worker (see light_batch_size).
            const size_t begin = batches * t / workers * light_batch_size;
            const size_t end = std::min(count, batches * (t + 1) / workers * light_batch_size);
            light_batch(
                job, job.scratch[t], t, clamp, begin, end,
                [&](size_t i, float* const* a, uint32_t* const* ids, int k) { put(i, a, ids, k, sign); },
                [&](size_t i, glm::vec3 col) { store(pass, i, col); });
        });
    }
}

// Which part of the light a pre-pass computes: all of it, or (textured
// frames, OpenGL's separate specular colour) the ambient + diffuse part
// and the specular part apart.
enum class LightPart { all, diffuse, specular };

// Zeroes, in slot k, the terms that do not belong to `part`.
void keep_part(float* const* a, int k, LightPart part, bool traced) {
    if (part == LightPart::diffuse) a[KSR][k] = a[KSG][k] = a[KSB][k] = 0.0f;
    if (part != LightPart::specular) return;
    a[KAR][k] = a[KAG][k] = a[KAB][k] = 0.0f;
    a[KDR][k] = a[KDG][k] = a[KDB][k] = 0.0f;
    if (traced) a[KTR][k] = a[KTG][k] = a[KTB][k] = a[KER][k] = a[KEG][k] = a[KEB][k] = 0.0f;
}

void light_face_part(const ShadeFrame& job, LightPart part) {
    const Mesh& mesh = job.mesh;
    const bool srgb = job.opt.srgb;
    auto& front = part == LightPart::specular ? job.lit.face_spec_front : job.lit.face_front;
    auto& back = part == LightPart::specular ? job.lit.face_spec_back : job.lit.face_back;
    light_points(
        job, job.lit.to_light.size(), false,
        [&](size_t i, float* const* a, uint32_t* const* ids, int k, float sign) {
            const uint32_t t = job.lit.to_light[i];
            const glm::uvec3 tri = mesh.triangles[t];
            const glm::vec3 p0 = mesh.positions[tri.x], p1 = mesh.positions[tri.y], p2 = mesh.positions[tri.z];
            const glm::vec3 centroid = (p0 + p1 + p2) / 3.0f;
            const glm::vec3 n = sign * unit_face_normal(p0, p1, p2);
            a[PX][k] = centroid.x, a[PY][k] = centroid.y, a[PZ][k] = centroid.z;
            a[NX][k] = n.x, a[NY][k] = n.y, a[NZ][k] = n.z;
            const uint32_t m = mesh.material_of[t];
            put_material(a, k, job.materials[m]);
            if (job.opt.traced) put_traced_point(job, a, ids, k, m, t, t, n, mesh.tangents.empty() ? glm::vec3(0.0f) : mesh.tangents[tri.x]);
            keep_part(a, k, part, job.opt.traced);
        },
        [&](int pass, size_t i, glm::vec3 col) {
            const uint32_t t = job.lit.to_light[i];
            (pass == 0 ? front : back)[t] = col;
            // Encoded once per triangle: the flat row loop only copies bytes.
            (pass == 0 ? job.lit.face_front_rgb : job.lit.face_back_rgb)[t] =
                uint32_t{encode_channel(col.r, srgb)} | uint32_t{encode_channel(col.g, srgb)} << 8 |
                uint32_t{encode_channel(col.b, srgb)} << 16 |
                uint32_t{!(std::isfinite(col.r) && std::isfinite(col.g) && std::isfinite(col.b))} << 31;
        });
}

}  // namespace

void light_faces(const ShadeFrame& job) {
    const size_t nt = job.mesh.triangles.size();
    job.lit.face_front.resize(nt);
    job.lit.face_front_rgb.resize(nt);
    if (job.opt.two_sided) job.lit.face_back.resize(nt), job.lit.face_back_rgb.resize(nt);
    if (job.opt.textured) {
        job.lit.face_spec_front.resize(nt);
        if (job.opt.two_sided) job.lit.face_spec_back.resize(nt);
    }
    // Only triangles that show somewhere are lit (in index order).
    job.lit.to_light.clear();
    for (uint32_t t = 0; t < nt; ++t)
        if (job.lit.seen[t]) job.lit.to_light.push_back(t);
    if (!job.opt.textured) return light_face_part(job, LightPart::all);
    light_face_part(job, LightPart::diffuse);
    light_face_part(job, LightPart::specular);
}

namespace {

void light_vertex_part(const ShadeFrame& job, LightPart part) {
    const Mesh& mesh = job.mesh;
    const bool per_corner = job.opt.gouraud_per_corner;
    auto& front = part == LightPart::specular ? job.lit.vertex_spec_front : job.lit.vertex_front;
    auto& back = part == LightPart::specular ? job.lit.vertex_spec_back : job.lit.vertex_back;
    light_points(
        job, job.lit.to_light.size(), true,
        [&](size_t i, float* const* a, uint32_t* const* ids, int k, float sign) {
            const uint32_t item = job.lit.to_light[i];
            const uint32_t v = per_corner ? mesh.triangles[item / 3][item % 3] : item;
            const uint32_t m = per_corner ? mesh.material_of[item / 3] : job.vertex_material[v];
            const glm::vec3 p = mesh.positions[v], n = sign * mesh.normals[v];
            a[PX][k] = p.x, a[PY][k] = p.y, a[PZ][k] = p.z;
            a[NX][k] = n.x, a[NY][k] = n.y, a[NZ][k] = n.z;
            put_material(a, k, job.materials[m]);
            // A vertex has no one triangle: its shadow rays leave along its
            // normal (the offset alone keeps them off the surface).
            if (job.opt.traced)
                put_traced_point(job, a, ids, k, m, per_corner ? item / 3 : no_triangle, item, n,
                                 mesh.tangents.empty() ? glm::vec3(0.0f) : mesh.tangents[v]);
            keep_part(a, k, part, job.opt.traced);
        },
        [&](int pass, size_t i, glm::vec3 col) { (pass == 0 ? front : back)[job.lit.to_light[i]] = col; });
}

// The vertices (or corners) of the triangles that show, into lit.to_light.
void list_vertices_to_light(const ShadeFrame& job) {
    const Mesh& mesh = job.mesh;
    const size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
    job.lit.to_light.clear();
    if (job.opt.gouraud_per_corner) {
        for (uint32_t t = 0; t < nt; ++t)
            if (job.lit.seen[t]) job.lit.to_light.insert(job.lit.to_light.end(), {3 * t, 3 * t + 1, 3 * t + 2});
        return;
    }
    job.lit.seen_vertex.assign(nv, 0);
    for (uint32_t t = 0; t < nt; ++t)
        if (job.lit.seen[t])
            for (int k = 0; k < 3; ++k) job.lit.seen_vertex[mesh.triangles[t][k]] = 1;
    for (uint32_t v = 0; v < nv; ++v)
        if (job.lit.seen_vertex[v]) job.lit.to_light.push_back(v);
}

}  // namespace

void light_vertices(const ShadeFrame& job) {
    // Per vertex, or per triangle corner when some vertex is shared by two
    // materials (the plan decided, see make_plan).
    const size_t count = job.opt.gouraud_per_corner ? 3 * job.mesh.triangles.size() : job.mesh.positions.size();
    job.lit.vertex_front.resize(count);
    if (job.opt.two_sided) job.lit.vertex_back.resize(count);
    if (job.opt.textured) {
        job.lit.vertex_spec_front.resize(count);
        if (job.opt.two_sided) job.lit.vertex_spec_back.resize(count);
    }
    list_vertices_to_light(job);
    if (!job.opt.textured) return light_vertex_part(job, LightPart::all);
    light_vertex_part(job, LightPart::diffuse);
    light_vertex_part(job, LightPart::specular);
}

}  // namespace shadelab
