// render.cpp — one frame: transform, clip + bin, rasterize, shade, encode.
//
//   vertices ──transform──► clip space + window fixed point (per vertex)
//   triangles ──clip/bin──► per-strip lists, in input order
//   strip by strip (any thread): rasterize into a visibility buffer
//        (depth, triangle id, perspective-correct barycentrics), then
//        shade each row as one span and encode it into the image.
//
// Visibility first, shading second: every pixel is shaded exactly once,
// whatever the overdraw, and shading runs over contiguous arrays (a span)
// so the kernel vectorises. Strips are disjoint, each strip draws its
// triangles in input order with the strict depth test, so the image is
// the same bit for bit whatever the number of threads.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <thread>

#include "clip.hpp"
#include "encode.hpp"
#include "parallel.hpp"
#include "raster.hpp"
#include "shade.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/render.hpp"
#include "shadelab/transform.hpp"

namespace shadelab {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr int strip_rows = 16;
constexpr uint32_t no_triangle = 0xffffffffu;
constexpr uint32_t back_bit = 0x80000000u;     // in the visibility id: drawn back-facing
constexpr uint32_t clipped_bit = 0x80000000u;  // in a bin entry: index into the clipped list
constexpr size_t max_triangles = 0x7fffffffu;

// A triangle that clipping cut: its pieces carry their own corners.
struct ClippedPiece {
    RasterVertex v[3];
    uint32_t parent;
};

// A material's shading terms only, contiguous: what the gather reads.
struct PackedMaterial {
    glm::vec3 ka, kd, ks;
    float ns;
};

// Per-thread scratch for the shading of one row.
struct RowScratch {
    std::vector<int> xs;
    std::vector<float> soa;  // all arrays of ShadePoints and the outputs, one block
    float* arr(int k) { return soa.data() + static_cast<size_t>(k) * xs.size(); }
};
enum SoaSlot { PX, PY, PZ, NX, NY, NZ, KAR, KAG, KAB, KDR, KDG, KDB, KSR, KSG, KSB, NS, OR, OG, OB, B1, B2, SLOTS };

}  // namespace

struct RenderContext {
    // per vertex
    std::vector<glm::dvec4> clip;
    std::vector<RasterVertex> window;
    std::vector<uint8_t> outcodes;
    // per bin thread: strips of triangle entries, and clipped pieces
    std::vector<std::vector<std::vector<uint32_t>>> bins;
    std::vector<std::vector<ClippedPiece>> pieces;
    std::vector<uint64_t> bin_culled, bin_clipped, bin_outside;
    // visibility buffer, window rows (y up)
    std::vector<float> vis_q, vis_u, vis_v;
    std::vector<uint32_t> vis_id;
    // precomputed colours (flat: per triangle; Gouraud: per vertex or per corner)
    std::vector<glm::vec3> face_front, face_back, vertex_front, vertex_back;
    std::vector<uint32_t> face_front_rgb, face_back_rgb;  // flat: encoded bytes, bit 31 = not finite
    bool gouraud_per_corner = false;
    std::vector<uint32_t> vertex_material;
    // lights as arrays
    std::vector<float> light_data;
    std::vector<RowScratch> scratch;
    std::vector<PackedMaterial> materials;
    Image image;
    WorkerPool pool;
    int bin_workers = 1;
    std::vector<double> raster_ms, shade_ms;       // per worker, this frame
    std::vector<uint64_t> covered, nonfinite;      // per worker, this frame
};

void RenderContextDeleter::operator()(RenderContext* c) const { delete c; }

namespace {
// Phases with less work than this run on one thread: waking the pool
// costs more than they take.
constexpr size_t min_parallel_items = 16384;

// Runs fn(worker) on `threads` workers of the context's pool.
template <class Fn>
void run_workers(RenderContext& ctx, int threads, Fn&& fn) {
    ctx.pool.run(threads, std::function<void(int)>(std::ref(fn)));
}
}  // namespace
RenderContextPtr make_render_context() { return RenderContextPtr(new RenderContext()); }

namespace {

LightArrays make_light_arrays(const Scene& scene, const EffectPlan& plan, std::vector<float>& data) {
    const RenderSettings& s = scene.settings;
    const int np = static_cast<int>(plan.active_point_lights.size());
    const int nd = static_cast<int>(plan.active_directional_lights.size());
    data.assign(static_cast<size_t>(6) * (np + nd) + 1, 0.0f);
    float* p = data.data();
    LightArrays l;
    l.point_count = np;
    l.directional_count = nd;
    float* pos[3] = {p, p + np, p + 2 * np};
    float* inten[3] = {p + 3 * np, p + 4 * np, p + 5 * np};
    float* q = p + 6 * np;
    float* dir[3] = {q, q + nd, q + 2 * nd};
    float* rad[3] = {q + 3 * nd, q + 4 * nd, q + 5 * nd};
    for (int i = 0; i < np; ++i) {
        const PointLight& pl = s.point_lights[plan.active_point_lights[i]];
        for (int c = 0; c < 3; ++c) pos[c][i] = pl.position[c], inten[c][i] = pl.intensity[c];
    }
    for (int i = 0; i < nd; ++i) {
        const DirectionalLight& dl = s.directional_lights[plan.active_directional_lights[i]];
        // The kernel wants the unit vector towards the light.
        const glm::dvec3 d = glm::dvec3(dl.direction);
        const double len = glm::length(d);
        const glm::dvec3 to_light = len > 0.0 ? -d / len : glm::dvec3(0.0);
        for (int c = 0; c < 3; ++c) dir[c][i] = static_cast<float>(to_light[c]), rad[c][i] = dl.radiance[c];
    }
    l.pos_x = pos[0], l.pos_y = pos[1], l.pos_z = pos[2];
    l.int_r = inten[0], l.int_g = inten[1], l.int_b = inten[2];
    l.dir_x = dir[0], l.dir_y = dir[1], l.dir_z = dir[2];
    l.rad_r = rad[0], l.rad_g = rad[1], l.rad_b = rad[2];
    l.ambient_r = s.ambient.r, l.ambient_g = s.ambient.g, l.ambient_b = s.ambient.b;
    l.eye_x = static_cast<float>(s.camera.eye.x);
    l.eye_y = static_cast<float>(s.camera.eye.y);
    l.eye_z = static_cast<float>(s.camera.eye.z);
    return l;
}

// Fills the material slots of a SoA block for point k.
inline void put_material(float* const* a, int k, const PackedMaterial& m) {
    a[KAR][k] = m.ka.r, a[KAG][k] = m.ka.g, a[KAB][k] = m.ka.b;
    a[KDR][k] = m.kd.r, a[KDG][k] = m.kd.g, a[KDB][k] = m.kd.b;
    a[KSR][k] = m.ks.r, a[KSG][k] = m.ks.g, a[KSB][k] = m.ks.b;
    a[NS][k] = m.ns;
}

ShadePoints points_view(float* const* a) {
    return ShadePoints{a[PX],  a[PY],  a[PZ],  a[NX],  a[NY],  a[NZ],  a[KAR], a[KAG],
                       a[KAB], a[KDR], a[KDG], a[KDB], a[KSR], a[KSG], a[KSB], a[NS]};
}


// Lights `count` points produced by put(k, arrays) in batches, and hands
// each result colour (clamped to [0,1] when `clamp`) to store(k, colour).
template <class Put, class Store>
void light_batch(ShadeKernel kernel, const LightArrays& lights, RowScratch& sc, bool clamp,
                 size_t begin, size_t end, Put&& put, Store&& store) {
    const int batch = static_cast<int>(sc.xs.size());
    float* a[SLOTS];
    for (int k = 0; k < SLOTS; ++k) a[k] = sc.arr(k);
    for (size_t base = begin; base < end; base += batch) {
        const int n = static_cast<int>(std::min<size_t>(batch, end - base));
        for (int k = 0; k < n; ++k) put(base + k, a, k);
        kernel(points_view(a), n, lights, a[OR], a[OG], a[OB]);
        for (int k = 0; k < n; ++k) {
            glm::vec3 c(a[OR][k], a[OG][k], a[OB][k]);
            if (clamp) c = glm::clamp(c, 0.0f, 1.0f);  // fixed-function OpenGL clamps vertex colours
            store(base + k, c);
        }
    }
}

struct FrameJob {
    const Scene& scene;
    const EffectPlan& plan;
    RenderContext& ctx;
    int W, H, threads;
    ShadeKernel kernel;
    LightArrays lights;
    Image& image;
    std::vector<glm::vec3>* linear;
    uint8_t background[3];
};

// ---- stage: transform ------------------------------------------------------
void transform_vertices(FrameJob& job) {
    RenderContext& c = job.ctx;
    const Mesh& mesh = job.scene.mesh;
    const size_t nv = mesh.positions.size();
    c.clip.resize(nv);
    c.window.resize(nv);
    c.outcodes.resize(nv);
    const glm::dmat4 m = world_to_clip(job.scene.settings.camera, job.W, job.H);
    const ClipVolume volume = make_clip_volume(job.W, job.H);
    const int workers = nv < min_parallel_items ? 1 : job.threads;
    run_workers(c, workers, [&](int t) {
        const size_t b = nv * t / workers, e = nv * (t + 1) / workers;
        for (size_t i = b; i < e; ++i) {
            const glm::dvec4 p = m * glm::dvec4(glm::dvec3(mesh.positions[i]), 1.0);
            c.clip[i] = p;
            const uint32_t oc = outcode(p, volume);
            c.outcodes[i] = static_cast<uint8_t>(oc);
            if (oc == 0) c.window[i] = to_raster_vertex(p, glm::dvec2(0.0), job.W, job.H);
        }
    });
}

// ---- stage: clip and bin ---------------------------------------------------
// Pixel rows whose centres lie within [lo, hi] (window fixed point).
inline void covered_rows(int32_t lo, int32_t hi, int H, int& r0, int& r1) {
    // centre of row r is r*256 + 128; r0 = ceil((lo-128)/256), r1 = floor((hi-128)/256)
    const int64_t half = subpixel_one / 2;
    r0 = static_cast<int>(-((-(static_cast<int64_t>(lo) - half)) >> subpixel_bits));
    r1 = static_cast<int>((static_cast<int64_t>(hi) - half) >> subpixel_bits);
    r0 = std::max(r0, 0);
    r1 = std::min(r1, H - 1);
}

inline void push_to_strips(std::vector<std::vector<uint32_t>>& strips, const RasterVertex& a, const RasterVertex& b,
                           const RasterVertex& c, int W, int H, uint32_t entry) {
    int x0, x1, y0, y1;
    covered_rows(std::min({a.x, b.x, c.x}), std::max({a.x, b.x, c.x}), W, x0, x1);
    if (x0 > x1) return;
    covered_rows(std::min({a.y, b.y, c.y}), std::max({a.y, b.y, c.y}), H, y0, y1);
    for (int s = y0 / strip_rows; s <= y1 / strip_rows && y0 <= y1; ++s) strips[s].push_back(entry);
}

void clip_and_bin(FrameJob& job) {
    RenderContext& c = job.ctx;
    const Mesh& mesh = job.scene.mesh;
    const size_t nt = mesh.triangles.size();
    const int strips = (job.H + strip_rows - 1) / strip_rows;
    // Each bin worker takes a contiguous range of triangles; strips read the
    // workers' lists in worker order, which is input order.
    const int workers = nt < min_parallel_items ? 1 : job.threads;
    c.bin_workers = workers;
    c.bins.resize(workers);
    c.pieces.resize(workers);
    c.bin_culled.assign(workers, 0);
    c.bin_clipped.assign(workers, 0);
    c.bin_outside.assign(workers, 0);
    const ClipVolume volume = make_clip_volume(job.W, job.H);
    const bool cull = job.plan.cull;
    run_workers(c, workers, [&](int t) {
        auto& bins = c.bins[t];
        bins.resize(strips);
        for (auto& b : bins) b.clear();
        auto& pieces = c.pieces[t];
        pieces.clear();
        uint64_t culled = 0, clipped = 0, outside = 0;
        const size_t b = nt * t / workers, e = nt * (t + 1) / workers;
        for (size_t i = b; i < e; ++i) {
            const glm::uvec3 tri = mesh.triangles[i];
            const uint32_t o0 = c.outcodes[tri.x], o1 = c.outcodes[tri.y], o2 = c.outcodes[tri.z];
            if (o0 & o1 & o2) {  // wholly outside one plane
                ++outside;
                continue;
            }
            if ((o0 | o1 | o2) == 0) {
                const RasterVertex &va = c.window[tri.x], &vb = c.window[tri.y], &vc = c.window[tri.z];
                // Twice the signed area in window fixed point: exact in int64.
                const int64_t area = static_cast<int64_t>(vb.x - va.x) * (vc.y - va.y) -
                                     static_cast<int64_t>(vb.y - va.y) * (vc.x - va.x);
                if (area == 0) continue;
                if (cull && area < 0) {
                    ++culled;
                    continue;
                }
                push_to_strips(bins, va, vb, vc, job.W, job.H, static_cast<uint32_t>(i));
                continue;
            }
            ++clipped;
            const ClipVertex in[3] = {{c.clip[tri.x], {0.0, 0.0}}, {c.clip[tri.y], {1.0, 0.0}},
                                      {c.clip[tri.z], {0.0, 1.0}}};
            ClipVertex poly[max_clip_vertices];
            const int n = clip_triangle(in, volume, o0 | o1 | o2, poly);
            if (n < 3) continue;
            RasterVertex rv[max_clip_vertices];
            for (int k = 0; k < n; ++k) rv[k] = to_raster_vertex(poly[k].pos, poly[k].bary, job.W, job.H);
            for (int k = 1; k + 1 < n; ++k) {  // the clipped polygon is convex: a fan
                const uint32_t index = static_cast<uint32_t>(pieces.size());
                pieces.push_back({{rv[0], rv[k], rv[k + 1]}, static_cast<uint32_t>(i)});
                push_to_strips(bins, rv[0], rv[k], rv[k + 1], job.W, job.H, clipped_bit | index);
            }
        }
        c.bin_culled[t] = culled;
        c.bin_clipped[t] = clipped;
        c.bin_outside[t] = outside;
    });
}

// ---- stage: rasterize one strip into the visibility buffer -----------------
void rasterize_strip(FrameJob& job, int y0, int y1) {
    RenderContext& c = job.ctx;
    const int W = job.W;
    const size_t first = static_cast<size_t>(y0) * W, count = static_cast<size_t>(y1 - y0) * W;
    std::fill_n(c.vis_q.data() + first, count, 0.0f);  // q = 1/w > 0 for every fragment
    std::fill_n(c.vis_id.data() + first, count, no_triangle);
    const Mesh& mesh = job.scene.mesh;
    const int strip = y0 / strip_rows;
    const bool cull = job.plan.cull;
    float* __restrict vq = c.vis_q.data();
    float* __restrict vu = c.vis_u.data();
    float* __restrict vv = c.vis_v.data();
    uint32_t* __restrict vid = c.vis_id.data();
    for (int t = 0; t < c.bin_workers; ++t) {
        for (const uint32_t entry : c.bins[t][strip]) {
            RasterVertex a, b, d;
            uint32_t id;
            if (entry & clipped_bit) {
                const ClippedPiece& p = c.pieces[t][entry & ~clipped_bit];
                a = p.v[0], b = p.v[1], d = p.v[2];
                id = p.parent;
            } else {
                const glm::uvec3 tri = mesh.triangles[entry];
                a = c.window[tri.x], b = c.window[tri.y], d = c.window[tri.z];
                a.b1 = 0.0f, a.b2 = 0.0f, b.b1 = 1.0f, b.b2 = 0.0f, d.b1 = 0.0f, d.b2 = 1.0f;
                id = entry;
            }
            TriangleSetup s;
            if (!setup_triangle(a, b, d, W, job.H, cull, s)) continue;
            const uint32_t tag = id | (s.back_facing ? back_bit : 0u);
            raster_spans(s, y0, y1, [&](int y, int x0, int x1) {
                // Depth test "less" on window z is "greater" on q = 1/w: same order.
                const float dy = static_cast<float>(y - s.y_ref);
                const float qr = s.q0 + s.qy * dy, ur = s.u0 + s.uy * dy, vr = s.v0 + s.vy * dy;
                const size_t row = static_cast<size_t>(y) * W;
                for (int x = x0; x < x1; ++x) {
                    const float dx = static_cast<float>(x - s.x_ref);
                    const float q = qr + s.qx * dx;
                    if (q > vq[row + x]) {
                        vq[row + x] = q;
                        vu[row + x] = ur + s.ux * dx;
                        vv[row + x] = vr + s.vx * dx;
                        vid[row + x] = tag;
                    }
                }
            });
        }
    }
}

// ---- stage: shade one row --------------------------------------------------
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

// Renormalises interpolated normals in place; where they cancelled (zero
// length) the face normal stands in.
inline void normalize_run(float* __restrict x, float* __restrict y, float* __restrict z, int k0, int k1,
                          glm::vec3 fallback) {
    for (int k = k0; k < k1; ++k) {
        const float len2 = x[k] * x[k] + y[k] * y[k] + z[k] * z[k];
        const float usable = static_cast<float>(len2 > tiny_length2);  // 1 or 0
        const float inv = inverse_length(len2) * usable;
        x[k] = x[k] * inv + (1.0f - usable) * fallback.x;
        y[k] = y[k] * inv + (1.0f - usable) * fallback.y;
        z[k] = z[k] * inv + (1.0f - usable) * fallback.z;
    }
}

inline void fill_run(float* __restrict dst, int k0, int k1, float value) {
    for (int k = k0; k < k1; ++k) dst[k] = value;
}

// Perspective-correct barycentrics at the covered pixels xs[0..n):
// b = (q*b) / q, from the planes the rasterizer interpolated.
inline void perspective_barycentrics(const int* __restrict xs, int n, const float* __restrict vq,
                                     const float* __restrict vu, const float* __restrict vv, float* __restrict b1,
                                     float* __restrict b2) {
    for (int k = 0; k < n; ++k) {
        const int x = xs[k];
        const float inv_q = 1.0f / vq[x];
        b1[k] = vu[x] * inv_q;
        b2[k] = vv[x] * inv_q;
    }
}

// Interpolates position and normal (Phong) or colour (Gouraud) over one
// run of pixels [k0, k1) that all show triangle t: its data is loaded
// once, the loops are plain arithmetic on arrays.
template <Shading S, bool Back>
inline void interpolate_run(const RenderContext& c, const Mesh& mesh, uint32_t t, int k0, int k1, float* const* a) {
    const glm::uvec3 tri = mesh.triangles[t];
    if constexpr (S == Shading::gouraud) {
        const auto& cols = Back ? c.vertex_back : c.vertex_front;
        const glm::uvec3 ci = c.gouraud_per_corner ? glm::uvec3(3 * t, 3 * t + 1, 3 * t + 2) : tri;
        lerp_run(a[B1], a[B2], k0, k1, cols[ci.x], cols[ci.y], cols[ci.z], a[OR], a[OG], a[OB]);
    } else {
        const glm::vec3 p0 = mesh.positions[tri.x], p1 = mesh.positions[tri.y], p2 = mesh.positions[tri.z];
        const float sign = Back ? -1.0f : 1.0f;
        lerp_run(a[B1], a[B2], k0, k1, p0, p1, p2, a[PX], a[PY], a[PZ]);
        lerp_run(a[B1], a[B2], k0, k1, sign * mesh.normals[tri.x], sign * mesh.normals[tri.y],
                 sign * mesh.normals[tri.z], a[NX], a[NY], a[NZ]);
        normalize_run(a[NX], a[NY], a[NZ], k0, k1, sign * unit_face_normal(p0, p1, p2));
        const PackedMaterial& m = c.materials[mesh.material_of[t]];
        const float values[10] = {m.ka.r, m.ka.g, m.ka.b, m.kd.r, m.kd.g, m.kd.b, m.ks.r, m.ks.g, m.ks.b, m.ns};
        for (int slot = KAR; slot <= NS; ++slot) fill_run(a[slot], k0, k1, values[slot - KAR]);
    }
}

// Flat shading needs no per-pixel arithmetic at all: each covered pixel
// copies its triangle's encoded colour.
template <bool TwoSided>
void flat_row(FrameJob& job, int y, uint64_t& covered, uint64_t& nonfinite) {
    const RenderContext& c = job.ctx;
    const int W = job.W;
    const uint32_t* vid = c.vis_id.data() + static_cast<size_t>(y) * W;
    uint8_t* out = job.image.rgb.data() + static_cast<size_t>(job.H - 1 - y) * W * 3;
    const uint32_t bg = uint32_t{job.background[0]} | uint32_t{job.background[1]} << 8 | uint32_t{job.background[2]} << 16;
    const uint32_t* front = c.face_front_rgb.data();
    const uint32_t* back = TwoSided ? c.face_back_rgb.data() : front;
    uint64_t n = 0, bad = 0;
    for (int x = 0; x < W; ++x) {
        const uint32_t tag = vid[x];
        const bool hit = tag != no_triangle;
        const uint32_t t = tag & ~back_bit;
        const uint32_t v = !hit ? bg : ((tag & back_bit) ? back[t] : front[t]);
        out[3 * x] = static_cast<uint8_t>(v), out[3 * x + 1] = static_cast<uint8_t>(v >> 8),
                out[3 * x + 2] = static_cast<uint8_t>(v >> 16);
        n += hit;
        bad += v >> 31;
    }
    covered += n;
    nonfinite += bad;
}

template <Shading S, bool TwoSided, bool Srgb>
void shade_row(FrameJob& job, RowScratch& sc, int y, uint64_t& covered, uint64_t& nonfinite) {
    RenderContext& c = job.ctx;
    if constexpr (S == Shading::flat) {
        if (!job.linear) return flat_row<TwoSided>(job, y, covered, nonfinite);  // per row, not per pixel
    }
    const Mesh& mesh = job.scene.mesh;
    const int W = job.W;
    const size_t row = static_cast<size_t>(y) * W;
    const uint32_t* vid = c.vis_id.data() + row;
    int* __restrict xs = sc.xs.data();
    // The covered pixels of the row, compacted into one span.
    int n = 0;
    for (int x = 0; x < W; ++x) {
        xs[n] = x;
        n += vid[x] != no_triangle;
    }
    float* a[SLOTS];
    for (int k = 0; k < SLOTS; ++k) a[k] = sc.arr(k);
    if constexpr (S == Shading::flat) {
        for (int k = 0; k < n; ++k) {
            const uint32_t tag = vid[xs[k]];
            const uint32_t t = tag & ~back_bit;
            const glm::vec3 col = TwoSided && (tag & back_bit) ? c.face_back[t] : c.face_front[t];
            a[OR][k] = col.r, a[OG][k] = col.g, a[OB][k] = col.b;
        }
    } else {
        const float* vq = c.vis_q.data() + row;
        const float* vu = c.vis_u.data() + row;
        const float* vv = c.vis_v.data() + row;
        perspective_barycentrics(xs, n, vq, vu, vv, a[B1], a[B2]);
        // Runs of pixels showing the same triangle (and side).
        for (int k0 = 0; k0 < n;) {
            const uint32_t tag = vid[xs[k0]];
            int k1 = k0 + 1;
            while (k1 < n && vid[xs[k1]] == tag) ++k1;
            const uint32_t t = tag & ~back_bit;
            if (TwoSided && (tag & back_bit)) interpolate_run<S, true>(c, mesh, t, k0, k1, a);
            else interpolate_run<S, false>(c, mesh, t, k0, k1, a);
            k0 = k1;
        }
        if constexpr (S == Shading::phong) job.kernel(points_view(a), n, job.lights, a[OR], a[OG], a[OB]);
    }
    covered += n;
    // Encode: background everywhere, then the covered pixels.
    uint8_t* out = job.image.rgb.data() + static_cast<size_t>(job.H - 1 - y) * W * 3;
    for (int x = 0; x < W; ++x) std::memcpy(out + 3 * x, job.background, 3);
    const float *__restrict r = a[OR], *__restrict g = a[OG], *__restrict b = a[OB];
    uint64_t bad = 0;
    for (int k = 0; k < n; ++k) bad += !std::isfinite(r[k] + g[k] + b[k]);
    nonfinite += bad;
    for (int k = 0; k < n; ++k) {
        uint8_t* px = out + 3 * xs[k];
        px[0] = encode_8bit<Srgb>(r[k]), px[1] = encode_8bit<Srgb>(g[k]), px[2] = encode_8bit<Srgb>(b[k]);
    }
    if (job.linear) {
        glm::vec3* lin = job.linear->data() + static_cast<size_t>(job.H - 1 - y) * W;
        const glm::vec3 bg = job.scene.settings.background;
        for (int x = 0; x < W; ++x) lin[x] = bg;
        for (int k = 0; k < n; ++k) lin[xs[k]] = glm::vec3(r[k], g[k], b[k]);
    }
}

using RowShader = void (*)(FrameJob&, RowScratch&, int, uint64_t&, uint64_t&);
template <Shading S>
RowShader pick_row_shader(bool two_sided, bool srgb) {
    static constexpr RowShader table[4] = {shade_row<S, false, false>, shade_row<S, false, true>,
                                           shade_row<S, true, false>, shade_row<S, true, true>};
    return table[(two_sided ? 2 : 0) + (srgb ? 1 : 0)];
}
RowShader select_row_shader(const EffectPlan& p) {
    switch (p.shading) {
        case Shading::flat: return pick_row_shader<Shading::flat>(p.two_sided, p.srgb);
        case Shading::gouraud: return pick_row_shader<Shading::gouraud>(p.two_sided, p.srgb);
        case Shading::phong: break;
    }
    return pick_row_shader<Shading::phong>(p.two_sided, p.srgb);
}

// ---- pre-pass: lighting per triangle (flat) or per vertex (Gouraud) --------
// Lights `count` points on the pool, once with the normals as given and,
// for two-sided lighting, once more with them flipped (sign = -1):
// put(i, arrays, k, sign) fills slot k for point i, store(pass, i, colour)
// keeps the result.
template <class Put, class Store>
void light_points(FrameJob& job, size_t count, bool clamp, Put&& put, Store&& store) {
    RenderContext& c = job.ctx;
    const int workers = count < min_parallel_items ? 1 : job.threads;
    for (int pass = 0; pass < (job.plan.two_sided ? 2 : 1); ++pass) {
        const float sign = pass == 0 ? 1.0f : -1.0f;
        run_workers(c, workers, [&](int t) {
            light_batch(
                job.kernel, job.lights, c.scratch[t], clamp, count * t / workers, count * (t + 1) / workers,
                [&](size_t i, float* const* a, int k) { put(i, a, k, sign); },
                [&](size_t i, glm::vec3 col) { store(pass, i, col); });
        });
    }
}

void light_faces(FrameJob& job) {
    RenderContext& c = job.ctx;
    const Mesh& mesh = job.scene.mesh;
    const size_t nt = mesh.triangles.size();
    c.face_front.resize(nt);
    c.face_front_rgb.resize(nt);
    if (job.plan.two_sided) c.face_back.resize(nt), c.face_back_rgb.resize(nt);
    const bool srgb = job.plan.srgb;
    light_points(
        job, nt, false,
        [&](size_t i, float* const* a, int k, float sign) {
            const glm::uvec3 tri = mesh.triangles[i];
            const glm::vec3 p0 = mesh.positions[tri.x], p1 = mesh.positions[tri.y], p2 = mesh.positions[tri.z];
            const glm::vec3 centroid = (p0 + p1 + p2) / 3.0f;
            const glm::vec3 n = sign * unit_face_normal(p0, p1, p2);
            a[PX][k] = centroid.x, a[PY][k] = centroid.y, a[PZ][k] = centroid.z;
            a[NX][k] = n.x, a[NY][k] = n.y, a[NZ][k] = n.z;
            put_material(a, k, c.materials[mesh.material_of[i]]);
        },
        [&](int pass, size_t i, glm::vec3 col) {
            (pass == 0 ? c.face_front : c.face_back)[i] = col;
            // Encoded once per triangle: the flat row loop only copies bytes.
            (pass == 0 ? c.face_front_rgb : c.face_back_rgb)[i] =
                uint32_t{encode_channel(col.r, srgb)} | uint32_t{encode_channel(col.g, srgb)} << 8 |
                uint32_t{encode_channel(col.b, srgb)} << 16 | uint32_t{!std::isfinite(col.r + col.g + col.b)} << 31;
        });
}

void light_vertices(FrameJob& job) {
    RenderContext& c = job.ctx;
    const Mesh& mesh = job.scene.mesh;
    const size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
    // One material per vertex is the common case; a vertex shared by two
    // materials makes us light every triangle corner instead.
    c.vertex_material.assign(nv, no_triangle);
    c.gouraud_per_corner = false;
    for (size_t t = 0; t < nt && !c.gouraud_per_corner; ++t)
        for (int k = 0; k < 3; ++k) {
            uint32_t& vm = c.vertex_material[mesh.triangles[t][k]];
            if (vm == no_triangle) vm = mesh.material_of[t];
            else if (vm != mesh.material_of[t]) c.gouraud_per_corner = true;
        }
    const size_t count = c.gouraud_per_corner ? 3 * nt : nv;
    c.vertex_front.resize(count);
    if (job.plan.two_sided) c.vertex_back.resize(count);
    light_points(
        job, count, true,
        [&](size_t i, float* const* a, int k, float sign) {
            const uint32_t v = c.gouraud_per_corner ? mesh.triangles[i / 3][i % 3] : static_cast<uint32_t>(i);
            const uint32_t m = c.gouraud_per_corner ? mesh.material_of[i / 3] : c.vertex_material[v];
            const glm::vec3 p = mesh.positions[v], n = sign * mesh.normals[v];
            a[PX][k] = p.x, a[PY][k] = p.y, a[PZ][k] = p.z;
            a[NX][k] = n.x, a[NY][k] = n.y, a[NZ][k] = n.z;
            put_material(a, k, c.materials[m == no_triangle ? 0 : m]);
        },
        [&](int pass, size_t i, glm::vec3 col) { (pass == 0 ? c.vertex_front : c.vertex_back)[i] = col; });
}

}  // namespace

const Image& render_frame(const Scene& scene, const EffectPlan& plan, RenderContext& ctx, RenderStats* stats,
                          std::vector<glm::vec3>* linear) {
    const auto t_frame = Clock::now();
    const RenderSettings& s = scene.settings;
    const int W = s.width, H = s.height;
    Image& image = ctx.image;
    image.width = W;
    image.height = H;
    image.rgb.resize(static_cast<size_t>(W) * H * 3);
    if (linear) linear->resize(static_cast<size_t>(W) * H);
    RenderStats local;
    RenderStats& st = stats ? *stats : local;
    st = RenderStats{};
    st.triangles = scene.mesh.triangles.size();
    if (scene.mesh.triangles.size() > max_triangles) throw std::length_error("too many triangles");

    const int threads = std::max(1, plan.threads);
    FrameJob job{scene, plan, ctx, W, H, threads, nullptr, {}, image, linear, {}};
    job.kernel = select_kernel({plan.reflection, plan.ambient, plan.diffuse, plan.specular});
    job.lights = make_light_arrays(scene, plan, ctx.light_data);
    const auto encode_bg = [&](float x) { return plan.srgb ? encode_8bit<true>(x) : encode_8bit<false>(x); };
    job.background[0] = encode_bg(s.background.r);
    job.background[1] = encode_bg(s.background.g);
    job.background[2] = encode_bg(s.background.b);

    // Scratch for one row (or one batch of 1024 vertices) per thread.
    const size_t row_len = static_cast<size_t>(std::max(W, 1024));
    ctx.scratch.resize(threads);
    for (RowScratch& sc : ctx.scratch) {
        sc.xs.resize(row_len);
        sc.soa.resize(row_len * SLOTS);
    }
    ctx.materials.resize(scene.mesh.materials.size());
    for (size_t m = 0; m < scene.mesh.materials.size(); ++m) {
        const Material& mat = scene.mesh.materials[m];
        ctx.materials[m] = {mat.ka, mat.kd, mat.ks, mat.ns};
    }
    const size_t pixels = static_cast<size_t>(W) * H;
    ctx.vis_q.resize(pixels);
    ctx.vis_u.resize(pixels);
    ctx.vis_v.resize(pixels);
    ctx.vis_id.resize(pixels);

    auto t0 = Clock::now();
    transform_vertices(job);
    st.times.transform = ms_since(t0);

    t0 = Clock::now();
    clip_and_bin(job);
    st.times.clip = ms_since(t0);
    for (int t = 0; t < ctx.bin_workers; ++t) {
        st.triangles_culled += ctx.bin_culled[t];
        st.triangles_clipped += ctx.bin_clipped[t];
        st.triangles_outside += ctx.bin_outside[t];
    }

    t0 = Clock::now();
    if (plan.shading == Shading::flat) light_faces(job);
    if (plan.shading == Shading::gouraud) light_vertices(job);
    const double pre_shade = ms_since(t0);

    // Strips in any order on any thread: each is independent.
    const int strips = (H + strip_rows - 1) / strip_rows;
    std::atomic<int> next{0};
    auto& raster_ms = ctx.raster_ms;
    auto& shade_ms = ctx.shade_ms;
    auto& covered = ctx.covered;
    auto& nonfinite = ctx.nonfinite;
    raster_ms.assign(threads, 0.0), shade_ms.assign(threads, 0.0);
    covered.assign(threads, 0), nonfinite.assign(threads, 0);
    const RowShader shade = select_row_shader(plan);
    run_workers(ctx, threads, [&](int t) {
        for (int strip = next++; strip < strips; strip = next++) {
            const int y0 = strip * strip_rows, y1 = std::min(H, y0 + strip_rows);
            const auto r0 = Clock::now();
            rasterize_strip(job, y0, y1);
            const auto r1 = Clock::now();
            for (int y = y0; y < y1; ++y) shade(job, ctx.scratch[t], y, covered[t], nonfinite[t]);
            raster_ms[t] += std::chrono::duration<double, std::milli>(r1 - r0).count();
            shade_ms[t] += ms_since(r1);
        }
    });
    for (int t = 0; t < threads; ++t) {
        st.times.rasterize += raster_ms[t] / threads;
        st.times.shade += shade_ms[t] / threads;
        st.pixels_covered += covered[t];
        st.nonfinite_pixels += nonfinite[t];
    }
    st.times.shade += pre_shade;
    st.times.frame = ms_since(t_frame);
    return image;
}

TimingSummary summarize_times(std::vector<double> ms) {
    if (ms.empty()) return {};
    std::sort(ms.begin(), ms.end());
    const size_t n = ms.size();
    return {n % 2 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]), ms.front(), ms.back()};
}

Image render(const Scene& scene, RenderStats* stats, std::vector<glm::vec3>* linear) {
    RenderContextPtr ctx = make_render_context();
    render_frame(scene, make_plan(scene), *ctx, stats, linear);
    return std::move(ctx->image);
}

}  // namespace shadelab
