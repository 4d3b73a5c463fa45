// bvh_simd.hpp — the lane primitives of the wide traversal: a ray
// broadcast into lanes, the slab test of a node's eight boxes, and the
// watertight test of a leaf's four triangles. Internal to src/trace.
//
// Every number that decides an answer is computed exactly as the scalar code
// computes it (watertight.hpp for triangles, the binary traversal's slab test
// for boxes), only 4 or 8 lanes at a time with explicit AVX2 intrinsics.
// Each intrinsic is the IEEE operation the scalar line performs (a float
// sub, an fma, a product of two floats in double, a double division, a
// round-to-nearest double -> float), so a lane's t and barycentrics are bit
// for bit those of watertight::hit_sheared. g++ does not reassociate
// intrinsics, but under -ffp-contract=fast it does fuse an intrinsic product
// into a following add or sub: the edge functions' a*b - c*d compile to one
// vfnmadd. That changes no bit there, since both products (two floats in
// double) are exact; a new line that adds to a rounded product must use an
// explicit fma, as the scalar code does.
#pragma once
#include <immintrin.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "trace/bvh.hpp"
#include "trace/watertight.hpp"

namespace shadelab::simd {

// Relative slack on the far end of a box's t interval, and on the t limit a
// box is culled at. It covers the rounding of the slab distances (pbrt-v4
// uses 1 + 2 gamma(3), gamma(n) = n eps / (1 - n eps), eps = 2^-24) and of
// the triangle test's t (a few ulps in all but grazing hits): a box is never
// culled when a triangle in it has a computed t at or below the limit. 2^-20
// is 16 float ulps, at negligible cost in extra boxes visited.
inline constexpr float box_slack = 1.0f + 0x1p-20f;

// A tree of depth < bvh_max_depth pushes at most bvh_width - 1 children per level.
inline constexpr int stack_size = (bvh_width - 1) * bvh_max_depth + 1;

// One ray, broadcast into lanes, for the triangle test.
struct TriRay {
    int kx, ky, kz;             // watertight::make_shear's permuted axes
    __m128 tri_org[3];          // origin's kx, ky, kz coordinates
    __m128 neg_sx, neg_sy;      // -sx, -sy
    __m256d sz;
    __m128i ignore;
};

// ... and for the box test as well.
struct WideRay {
    TriRay tri;
    __m256 org[3], inv_dir[3];
    uint32_t near_plane[3], far_plane[3];  // byte offsets in a BvhWideNode of each axis' near and far planes
};

// The ray's origin and direction as vectors: lanes x, y, z, then the next
// field (dir.x for the origin, tmax for dir), which no lane test reads.
static_assert(offsetof(Ray, dir) == offsetof(Ray, origin) + 12 && offsetof(Ray, tmax) == offsetof(Ray, dir) + 12,
              "Ray is origin, dir, tmax in a row");
inline __m128 load_origin(const Ray& ray) { return _mm_loadu_ps(&ray.origin.x); }
inline __m128 load_dir(const Ray& ray) { return _mm_loadu_ps(&ray.dir.x); }

// watertight::can_hit on the loaded vectors: origin and dir finite (|v| <
// inf is false for NaN), some |dir| > 0, tmax > 0. One compare per rule on
// all three lanes at once, where can_hit tests six values one by one.
inline bool can_hit_lanes(__m128 o, __m128 d, float tmax) {
    const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    const __m128 inf = _mm_set1_ps(INFINITY);
    const __m128 ad = _mm_and_ps(d, abs_mask);
    const int finite = _mm_movemask_ps(_mm_and_ps(_mm_cmplt_ps(_mm_and_ps(o, abs_mask), inf), _mm_cmplt_ps(ad, inf)));
    const int moving = _mm_movemask_ps(_mm_cmpgt_ps(ad, _mm_setzero_ps()));
    return (finite & 7) == 7 && (moving & 7) != 0 && tmax > 0.0f;
}

// make_shear's axes as a table row: lanes kx, ky, kz, kz (a permute
// index). The row's number holds the three comparisons make_shear decides
// kz by and the signs of dir: bit 0 |dx| >= |dy|, bit 1 |dy| >= |dz|, bit 2
// |dz| > |dx|, bits 3-5 dir < 0 per axis (sign bits; dir_kz is not ±0, being
// the largest |dir| of a ray that can hit).
struct ShearAxes {
    int32_t axis[4];
};
constexpr ShearAxes shear_axes_of(int row) {
    const bool x_ge_y = row & 1, y_ge_z = row >> 1 & 1, z_gt_x = row >> 2 & 1;
    // make_shear's rule: x if >= y and z, else y if > x and >= z, else z.
    const int kz = x_ge_y && !z_gt_x ? 0 : !x_ge_y && y_ge_z ? 1 : 2;
    const bool flip = row >> (3 + kz) & 1;
    const int next = kz == 2 ? 0 : kz + 1, after = next == 2 ? 0 : next + 1;
    return {{flip ? after : next, flip ? next : after, kz, kz}};
}
constexpr std::array<ShearAxes, 64> make_shear_table() {
    std::array<ShearAxes, 64> t{};
    for (int row = 0; row < 64; ++row) t[static_cast<size_t>(row)] = shear_axes_of(row);
    return t;
}
alignas(16) inline constexpr std::array<ShearAxes, 64> shear_table = make_shear_table();

// The near and far planes of each axis for each sign mask of dir (bit a:
// dir_a < 0, the hi side entered first), as byte offsets in a BvhWideNode.
struct SlabPlanes {
    uint32_t near[3], far[3];
};
constexpr std::array<SlabPlanes, 8> make_slab_table() {
    std::array<SlabPlanes, 8> t{};
    constexpr uint32_t side = sizeof(float) * 3 * bvh_width, axis = sizeof(float) * bvh_width;
    for (uint32_t m = 0; m < 8; ++m)
        for (uint32_t a = 0; a < 3; ++a) {
            const uint32_t hi_first = m >> a & 1;
            t[m].near[a] = hi_first * side + a * axis;
            t[m].far[a] = (1 - hi_first) * side + a * axis;
        }
    return t;
}
inline constexpr std::array<SlabPlanes, 8> slab_table = make_slab_table();
static_assert(offsetof(BvhWideNode, bounds) == 0 && sizeof(BvhWideNode::bounds) == 2 * 3 * bvh_width * sizeof(float));

// make_shear's numbers without its scalar steps: its three comparisons of
// |dir| at once (the same ties), and with the signs of dir they name a row
// of shear_table, whose permute index gives the origin and dir in kx, ky,
// kz order in one shuffle each, where make_shear indexes vec3s by run-time
// axes (a switch each in glm). sx and sy are one vector division, lane by
// lane the IEEE quotients make_shear takes, and sz the same double division.
// `sign` is the movemask of d.
inline void shear_lanes(__m128 o, __m128 d, int sign, TriRay& r) {
    const __m128 ad = _mm_and_ps(d, _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff)));
    const __m128 next = _mm_permute_ps(ad, _MM_SHUFFLE(3, 0, 2, 1));  // |dy|, |dz|, |dx|
    const int ge = _mm_movemask_ps(_mm_cmpge_ps(ad, next)), gt = _mm_movemask_ps(_mm_cmpgt_ps(ad, next));
    const ShearAxes& axes = shear_table[static_cast<size_t>((ge & 3) | (gt & 4) | (sign & 7) << 3)];
    const __m128i perm = _mm_load_si128(reinterpret_cast<const __m128i*>(axes.axis));
    r.kx = axes.axis[0], r.ky = axes.axis[1], r.kz = axes.axis[2];
    const __m128 po = _mm_permutevar_ps(o, perm), pd = _mm_permutevar_ps(d, perm);
    r.tri_org[0] = _mm_permute_ps(po, 0x00);
    r.tri_org[1] = _mm_permute_ps(po, 0x55);
    r.tri_org[2] = _mm_permute_ps(po, 0xAA);
    const __m128 dz = _mm_permute_ps(pd, 0xAA);
    const __m128 neg_s = _mm_xor_ps(_mm_div_ps(pd, dz), _mm_set1_ps(-0.0f));
    r.neg_sx = _mm_permute_ps(neg_s, 0x00);
    r.neg_sy = _mm_permute_ps(neg_s, 0x55);
    r.sz = _mm256_set1_pd(1.0 / static_cast<double>(_mm_cvtss_f32(dz)));
}

// False for a ray that can hit nothing (watertight::make_shear's rule).
inline bool make_tri_ray(const Ray& ray, TriRay& r) {
    const __m128 o = load_origin(ray), d = load_dir(ray);
    if (!can_hit_lanes(o, d, ray.tmax)) return false;
    shear_lanes(o, d, _mm_movemask_ps(d), r);
    r.ignore = _mm_set1_epi32(static_cast<int>(ray.ignore));
    return true;
}

// The box part of a WideRay, for a ray that can hit.
inline void box_lanes(__m128 o, __m128 d, int sign, WideRay& r) {
    // 1/±0 = ±inf: the slabs of an axis the ray runs parallel to are then
    // at ±inf (outside) or NaN (origin exactly on the plane, see hit_boxes).
    const __m256 o8 = _mm256_set_m128(o, o);
    const __m256 inv8 = _mm256_div_ps(_mm256_set1_ps(1.0f), _mm256_set_m128(d, d));
    r.org[0] = _mm256_permute_ps(o8, 0x00), r.inv_dir[0] = _mm256_permute_ps(inv8, 0x00);
    r.org[1] = _mm256_permute_ps(o8, 0x55), r.inv_dir[1] = _mm256_permute_ps(inv8, 0x55);
    r.org[2] = _mm256_permute_ps(o8, 0xAA), r.inv_dir[2] = _mm256_permute_ps(inv8, 0xAA);
    const SlabPlanes& planes = slab_table[static_cast<size_t>(sign & 7)];  // std::signbit lane by lane
    for (int a = 0; a < 3; ++a) r.near_plane[a] = planes.near[a], r.far_plane[a] = planes.far[a];
}

inline bool make_wide_ray(const Ray& ray, WideRay& r) {
    const __m128 o = load_origin(ray), d = load_dir(ray);
    if (!can_hit_lanes(o, d, ray.tmax)) return false;
    const int sign = _mm_movemask_ps(d);
    shear_lanes(o, d, sign, r.tri);
    r.tri.ignore = _mm_set1_epi32(static_cast<int>(ray.ignore));
    box_lanes(o, d, sign, r);
    return true;
}

// One axis' plane array of a node's children (a byte offset of slab_table).
inline __m256 load_planes(const BvhWideNode& n, uint32_t offset) {
    return _mm256_load_ps(reinterpret_cast<const float*>(reinterpret_cast<const char*>(n.bounds) + offset));
}

// Kay & Kajiya's slab test on the node's eight boxes: the mask of the children
// the ray meets at some t in [0, limit], and their entry t. Per lane exactly
// the binary traversal's scalar test: t0 = tnear > t0 ? tnear : t0 is maxps
// (which returns its second operand when either is NaN), t1 likewise minps.
// So a NaN slab distance (0 * inf: the origin on the slab plane of an axis
// the ray is parallel to, the ray on the closed box's boundary) does not
// narrow the interval.
//
// The far side's slack is one product after the minimum, not one per axis:
// rounding is monotonic, so fl(min(a, b) * slack) = min(fl(a * slack),
// fl(b * slack)) for slack > 0, and the NaN distances are skipped by minps
// either way, so t1 is bit for bit min(tf_x * slack, tf_y * slack, tf_z *
// slack, limit * slack). `limit` is broadcast by the caller, once per new
// limit rather than once per node.
//
// The node's child indices are in its fourth cache line, which the box test
// does not read: it is fetched here, with the boxes, not only once the mask
// says which child to follow (a second wait on memory per node otherwise).
inline int hit_boxes(const BvhWideNode& n, const WideRay& r, __m256 limit, __m256& tnear) {
    _mm_prefetch(reinterpret_cast<const char*>(n.child), _MM_HINT_T0);
    __m256 t0 = _mm256_setzero_ps();
    __m256 t1 = limit;
    for (int a = 0; a < 3; ++a) {
        const __m256 tn = _mm256_mul_ps(_mm256_sub_ps(load_planes(n, r.near_plane[a]), r.org[a]), r.inv_dir[a]);
        const __m256 tf = _mm256_mul_ps(_mm256_sub_ps(load_planes(n, r.far_plane[a]), r.org[a]), r.inv_dir[a]);
        t0 = _mm256_max_ps(tn, t0);
        t1 = _mm256_min_ps(tf, t1);
    }
    tnear = t0;
    return _mm256_movemask_ps(_mm256_cmp_ps(t0, _mm256_mul_ps(t1, _mm256_set1_ps(box_slack)), _CMP_LE_OQ));
}

// The watertight test's edge functions on four lanes of sheared vertices
// (x, y) in double: U: B->C, V: C->A, W: A->B (edge_function(p, q) =
// q.x p.y - q.y p.x, differences of exact products), det = U + V + W, and
// the lanes inside: no two edge values of opposite signs, and det != 0.
struct LaneEdges {
    __m256d u, v, w, det;
    int inside;  // lane bits
};
inline LaneEdges lane_edges(const __m256d x[3], const __m256d y[3]) {
    const __m256d u = _mm256_sub_pd(_mm256_mul_pd(x[2], y[1]), _mm256_mul_pd(y[2], x[1]));
    const __m256d v = _mm256_sub_pd(_mm256_mul_pd(x[0], y[2]), _mm256_mul_pd(y[0], x[2]));
    const __m256d w = _mm256_sub_pd(_mm256_mul_pd(x[1], y[0]), _mm256_mul_pd(y[1], x[0]));
    const __m256d zero = _mm256_setzero_pd();
    const __m256d neg = _mm256_or_pd(_mm256_or_pd(_mm256_cmp_pd(u, zero, _CMP_LT_OQ), _mm256_cmp_pd(v, zero, _CMP_LT_OQ)),
                                     _mm256_cmp_pd(w, zero, _CMP_LT_OQ));
    const __m256d pos = _mm256_or_pd(_mm256_or_pd(_mm256_cmp_pd(u, zero, _CMP_GT_OQ), _mm256_cmp_pd(v, zero, _CMP_GT_OQ)),
                                     _mm256_cmp_pd(w, zero, _CMP_GT_OQ));
    const __m256d det = _mm256_add_pd(_mm256_add_pd(u, v), w);
    const __m256d abs_det = _mm256_andnot_pd(_mm256_set1_pd(-0.0), det);
    const __m256d inside = _mm256_andnot_pd(_mm256_and_pd(neg, pos), _mm256_cmp_pd(abs_det, zero, _CMP_GT_OQ));
    return {u, v, w, det, _mm256_movemask_pd(inside)};
}

// The four lanes' results of watertight::hit_sheared.
struct PacketHits {
    int mask;  // lanes hit with 0 < t < tmax and not ray.ignore
    __m256d v, w, inv_det;
    __m128 t;
};

// watertight::hit_sheared on four triangles, line for line (see there for
// why each step is exact): the shear in float with explicit fmas, the edge
// functions as differences of exact double products, the sign test, det,
// T by explicit fmas, t = float(T / det) tested against (0, tmax).
inline PacketHits hit_packet(const BvhPacket& p, const TriRay& r, float tmax) {
    // The rows of axes kx, ky, kz as byte offsets, vertex k's at k * 48 more
    // (the displacement of the load). The empty asm makes the offsets opaque
    // here: without it g++ hoists all nine sums out of the traversal loop
    // into the ray set-up and spills them, 25 instructions a ray more.
    size_t row[3] = {static_cast<size_t>(r.kx) * sizeof p.v[0][0], static_cast<size_t>(r.ky) * sizeof p.v[0][0],
                     static_cast<size_t>(r.kz) * sizeof p.v[0][0]};
    asm("" : "+r"(row[0]), "+r"(row[1]), "+r"(row[2]));
    const char* base = reinterpret_cast<const char*>(p.v);
    __m256d x[3], y[3], z[3];
    for (int k = 0; k < 3; ++k) {
        const char* vk = base + k * sizeof p.v[0];
        const __m128 qx = _mm_sub_ps(_mm_load_ps(reinterpret_cast<const float*>(vk + row[0])), r.tri_org[0]);
        const __m128 qy = _mm_sub_ps(_mm_load_ps(reinterpret_cast<const float*>(vk + row[1])), r.tri_org[1]);
        const __m128 qz = _mm_sub_ps(_mm_load_ps(reinterpret_cast<const float*>(vk + row[2])), r.tri_org[2]);
        x[k] = _mm256_cvtps_pd(_mm_fmadd_ps(r.neg_sx, qz, qx));
        y[k] = _mm256_cvtps_pd(_mm_fmadd_ps(r.neg_sy, qz, qy));
        z[k] = _mm256_cvtps_pd(qz);
    }
    const LaneEdges e = lane_edges(x, y);
    const __m256d u = e.u, v = e.v, w = e.w, det = e.det;
    PacketHits h;
    h.mask = e.inside;
    const __m128i ignored = _mm_cmpeq_epi32(_mm_load_si128(reinterpret_cast<const __m128i*>(p.id)), r.ignore);
    h.mask &= ~_mm_movemask_ps(_mm_castsi128_ps(ignored));
    if (h.mask == 0) return h;
    const __m256d za = _mm256_mul_pd(r.sz, z[0]), zb = _mm256_mul_pd(r.sz, z[1]), zc = _mm256_mul_pd(r.sz, z[2]);
    const __m256d tt = _mm256_fmadd_pd(u, za, _mm256_fmadd_pd(v, zb, _mm256_mul_pd(w, zc)));
    h.inv_det = _mm256_div_pd(_mm256_set1_pd(1.0), det);
    h.t = _mm256_cvtpd_ps(_mm256_mul_pd(tt, h.inv_det));
    const __m128 in_range = _mm_and_ps(_mm_cmpgt_ps(h.t, _mm_setzero_ps()), _mm_cmplt_ps(h.t, _mm_set1_ps(tmax)));
    h.mask &= _mm_movemask_ps(in_range);
    h.v = v, h.w = w;
    return h;
}

inline bool packet_blocks(const BvhPacket& p, const TriRay& r, float tmax) {
    return hit_packet(p, r, tmax).mask != 0;
}

// std::nextafter(t, +inf) for a positive finite t (a hit's t, 0 < t <
// tmax): the next float up is the next bit pattern (FLT_MAX's is +inf's).
// Inline, where g++ calls libm's nextafterf once per leaf with a hit.
inline float next_float_up(float t) { return std::bit_cast<float>(std::bit_cast<uint32_t>(t) + 1u); }

// std::nextafter(x, +inf) and std::nextafter(x, -inf) for a finite x of
// either sign, inline: bvh_lanes.hpp's segment-box cull makes two per axis
// and packet, and libm's nextafterf call (with the vzeroupper and ymm
// spills around it) was 0.6 % of the soft-shadow row (perf). Away from 0
// the next float outward is the next bit pattern, inward the previous one;
// from ±0 it is the least subnormal of that side.
inline float next_float_above(float x) {
    if (x == 0.0f) return std::numeric_limits<float>::denorm_min();
    const uint32_t b = std::bit_cast<uint32_t>(x);
    return std::bit_cast<float>(x > 0.0f ? b + 1u : b - 1u);
}
inline float next_float_below(float x) { return -next_float_above(-x); }

// The best hit so far of a closest-hit query.
struct Closest {
    bool found = false;
    RayHit best;
};

inline constexpr uint32_t no_packet = ~0u;

struct StackEntry {
    uint32_t ref;
    float tnear;
};

// Pushes the hit children of a node far to near and returns the nearest
// (which the caller visits next, without a push). `mask` is not 0. A single
// hit child (the common case deep in the tree) is returned at once.
inline uint32_t push_hit_children(const BvhWideNode& n, int mask, __m256 tnear, StackEntry* stack, int& top) {
    if ((mask & (mask - 1)) == 0) return n.child[__builtin_ctz(static_cast<unsigned>(mask))];
    alignas(32) float t[bvh_width];
    _mm256_store_ps(t, tnear);
    StackEntry hit[bvh_width];
    int count = 0;
    for (; mask; mask &= mask - 1) {
        const int c = __builtin_ctz(static_cast<unsigned>(mask));
        StackEntry e{n.child[c], t[c]};
        int i = count++;
        for (; i > 0 && hit[i - 1].tnear < e.tnear; --i) hit[i] = hit[i - 1];  // far first
        hit[i] = e;
    }
    for (int i = 0; i + 1 < count; ++i) stack[top++] = hit[i];
    return hit[count - 1].ref;
}

// Starts fetching the node or leaf `ref` names, every cache line of it (a
// node is 4 lines, a leaf 3). A query calls it for each child it will visit
// as soon as the box test says so: on a tree larger than the caches the
// traversal's time goes mostly to waiting for these loads, and the children
// pushed for later are then in flight while the nearest one is worked on.
// Always inlined: g++ 12 finds a function of nothing but prefetches to be
// `const` (the prefetch builtin has no side effect it tracks) and deletes
// its calls, so an out-of-line prefetch_ref fetched nothing (it never did
// before this attribute; no prefetch was in the compiled traversal).
[[gnu::always_inline]] inline void prefetch_packet(const Bvh& bvh, uint32_t packet) {
    const char* p = reinterpret_cast<const char*>(bvh.packets.data() + packet);
    _mm_prefetch(p, _MM_HINT_T0), _mm_prefetch(p + 64, _MM_HINT_T0), _mm_prefetch(p + 128, _MM_HINT_T0);
}
[[gnu::always_inline]] inline void prefetch_ref(const Bvh& bvh, uint32_t ref) {
    if (ref & bvh_leaf_bit) {
        prefetch_packet(bvh, ref & ~bvh_leaf_bit);
    } else {
        const char* p = reinterpret_cast<const char*>(bvh.wide.data() + ref);
        _mm_prefetch(p, _MM_HINT_T0), _mm_prefetch(p + 64, _MM_HINT_T0);
        _mm_prefetch(p + 128, _MM_HINT_T0), _mm_prefetch(p + 192, _MM_HINT_T0);
    }
}

// Starts fetching every leaf child of node n, before the box test says
// which of them the ray meets. On a tree larger than the L2 the leaf is the
// traversal's slowest load (a quarter of the single closest hit's samples
// sat on it): fetched only once the mask names it, the ray waits for the box
// test, the branch and then the whole miss. Issued as soon as the child
// line arrives, the miss overlaps the box test instead. The leaf slots are
// the sign bits of the child refs (bvh_leaf_bit); empty slots, which also
// carry it, are cut by the node's count. Always inlined, as prefetch_ref.
[[gnu::always_inline]] inline void prefetch_leaf_children(const Bvh& bvh, const BvhWideNode& n) {
    const __m256i refs = _mm256_load_si256(reinterpret_cast<const __m256i*>(n.child));
    unsigned leaves = static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(refs))) & ((1u << n.count) - 1u);
    for (; leaves; leaves &= leaves - 1) prefetch_packet(bvh, n.child[__builtin_ctz(leaves)] & ~bvh_leaf_bit);
}

// Starts fetching every child of node n, interior or leaf, before the box
// test: prefetch_leaf_children for the nodes too, for a tree whose nodes
// alone no longer fit in the L2.
[[gnu::always_inline]] inline void prefetch_children(const Bvh& bvh, const BvhWideNode& n) {
    for (uint32_t k = 0; k < n.count; ++k) prefetch_ref(bvh, n.child[k]);
}

// What the single closest hit prefetches at each node it visits, by where
// the tree's levels stop fitting in the L2 of this machine's cores (AMD
// EPYC, 1 MiB): nothing while the whole tree fits (the prefetch loop then
// costs only its instructions and branches: 0.86x on a 1k sphere), the leaf
// children once the tree does not (1.09x on a 30k sphere, 1.25x on 100k),
// every child once the nodes alone do not (another 1.11x on 100k, but 0.97x
// on 30k, whose nodes fit). See README, "Closest hit: the children
// prefetched before the box test".
inline constexpr size_t child_prefetch_l2_bytes = size_t{1} << 20;
enum class ChildPrefetch { none, leaves, all };
inline ChildPrefetch child_prefetch(const Bvh& bvh) {
    const size_t nodes = bvh.wide.size() * sizeof(BvhWideNode), leaves = bvh.packets.size() * sizeof(BvhPacket);
    if (nodes > child_prefetch_l2_bytes) return ChildPrefetch::all;
    return nodes + leaves > child_prefetch_l2_bytes ? ChildPrefetch::leaves : ChildPrefetch::none;
}

// --- Branch-free helpers of the single-ray closest hit (bvh_traverse.cpp) ---

// A stack that push_sorted_children (or the packet step, packet::descend)
// writes into needs this many entries: it stores all bvh_width lanes at
// once, the unused ones past the top.
inline constexpr int sorted_stack_size = stack_size + bvh_width;

// One compare-exchange stage of the sorting network below: each lane meets
// the lane `partner` names; the lanes in `Hi` keep the larger key.
template <int Hi>
inline __m256i exchange_stage(__m256i k, __m256i partner_keys) {
    return _mm256_blend_epi32(_mm256_min_epi32(k, partner_keys), _mm256_max_epi32(k, partner_keys), Hi);
}

// Batcher's bitonic sorting network (Batcher 1968) on eight int32 keys,
// largest first, every comparator pointing the same way (the mirrored first
// stage of each merge): 6 stages, 24 instructions, no branch.
inline __m256i sort_keys_descending(__m256i k) {
    k = exchange_stage<0x55>(k, _mm256_shuffle_epi32(k, 0xB1));  // pairs (0,1)
    k = exchange_stage<0x33>(k, _mm256_shuffle_epi32(k, 0x1B));  // mirrored in 4: (0,3) (1,2)
    k = exchange_stage<0x55>(k, _mm256_shuffle_epi32(k, 0xB1));
    k = exchange_stage<0x0F>(k, _mm256_permutevar8x32_epi32(k, _mm256_setr_epi32(7, 6, 5, 4, 3, 2, 1, 0)));  // mirrored in 8
    k = exchange_stage<0x33>(k, _mm256_shuffle_epi32(k, 0x4E));  // distance 2
    k = exchange_stage<0x55>(k, _mm256_shuffle_epi32(k, 0xB1));  // distance 1
    return k;
}

// push_hit_children without its branches: pushes the hit children of a node
// far to near and returns the nearest, which is not pushed. Each hit lane's
// key is its entry t's bits (t >= +0, so the bits order as the floats do)
// with the low 3 bits replaced by the lane; a missed lane's key is INT_MIN.
// Sorted largest first, all eight entries are stored at stack + top: the
// first popcount - 1 are the pushed ones, then the nearest. The stored entry
// t is the key's t with those 3 bits cleared: at most 7 ulps below the entry
// t, so the pop's cull against the best hit stays conservative (it may
// visit a box the exact t would cull, never the reverse), and no answer
// changes. `stack` holds sorted_stack_size entries; `mask` is not 0.
// `nearest` is the returned child's slot.
inline uint32_t push_sorted_children(const BvhWideNode& n, int mask, __m256 tnear, StackEntry* stack, int& top,
                                     int& nearest) {
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    const __m256i low = _mm256_set1_epi32(bvh_width - 1);
    const __m256i lane_bits = _mm256_and_si256(_mm256_set1_epi32(mask), _mm256_sllv_epi32(_mm256_set1_epi32(1), lane));
    const __m256i hit = _mm256_cmpgt_epi32(lane_bits, _mm256_setzero_si256());
    const __m256i keys = _mm256_or_si256(_mm256_andnot_si256(low, _mm256_castps_si256(tnear)), lane);
    const __m256i sorted = sort_keys_descending(_mm256_blendv_epi8(_mm256_set1_epi32(INT32_MIN), keys, hit));
    const __m256i slots = _mm256_and_si256(sorted, low);
    const __m256i refs = _mm256_permutevar8x32_epi32(_mm256_load_si256(reinterpret_cast<const __m256i*>(n.child)), slots);
    const __m256i t = _mm256_andnot_si256(low, sorted);
    const __m256i lo = _mm256_unpacklo_epi32(refs, t), hi = _mm256_unpackhi_epi32(refs, t);  // {ref, t} pairs
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(stack + top), _mm256_permute2x128_si256(lo, hi, 0x20));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(stack + top + 4), _mm256_permute2x128_si256(lo, hi, 0x31));
    // The nearest from the register, not read back from the stores (a narrow
    // load inside a wide store that is still in flight waits for it).
    const int pushed = std::popcount(static_cast<unsigned>(mask)) - 1;
    top += pushed;
    const __m256i at = _mm256_set1_epi32(pushed);
    nearest = _mm256_cvtsi256_si32(_mm256_permutevar8x32_epi32(slots, at));
    return static_cast<uint32_t>(_mm256_cvtsi256_si32(_mm256_permutevar8x32_epi32(refs, at)));
}
inline uint32_t push_sorted_children(const BvhWideNode& n, int mask, __m256 tnear, StackEntry* stack, int& top) {
    int nearest;
    return push_sorted_children(n, mask, tnear, stack, top, nearest);
}

// Folds a packet's lanes into `c`: the least (t, triangle index) wins, so the
// order of lanes and leaves does not matter. A lane with t == best.t is still
// tested (the tie rule), so the limit after a hit is the next float up. The
// winning lane is chosen in registers: the least t of the hit lanes, of
// those the least triangle index; only that lane is then compared with the
// best so far (test BvhSortedPush.LaneSelectInRegistersIsTheLaneByLaneFold
// holds it to the lane-by-lane fold it replaced).
inline void closest_in_packet(const BvhPacket& p, const TriRay& r, float tmax, Closest& c) {
    const float limit = c.found ? next_float_up(c.best.t) : tmax;
    const PacketHits h = hit_packet(p, r, limit);
    if (h.mask == 0) return;
    const __m128i lane_bits = _mm_and_si128(_mm_set1_epi32(h.mask), _mm_setr_epi32(1, 2, 4, 8));
    const __m128 hit = _mm_castsi128_ps(_mm_cmpgt_epi32(lane_bits, _mm_setzero_si128()));
    const __m128 t = _mm_blendv_ps(_mm_set1_ps(INFINITY), h.t, hit);
    __m128 least = _mm_min_ps(t, _mm_shuffle_ps(t, t, 0xB1));
    least = _mm_min_ps(least, _mm_shuffle_ps(least, least, 0x4E));  // every lane: the least t
    const __m128i at_least = _mm_castps_si128(_mm_cmpeq_ps(t, least));
    const __m128i ids = _mm_load_si128(reinterpret_cast<const __m128i*>(p.id));
    const __m128i id = _mm_blendv_epi8(_mm_set1_epi32(-1), ids, at_least);
    __m128i least_id = _mm_min_epu32(id, _mm_shuffle_epi32(id, 0xB1));
    least_id = _mm_min_epu32(least_id, _mm_shuffle_epi32(least_id, 0x4E));
    const float best_t = _mm_cvtss_f32(least);
    const uint32_t best_id = static_cast<uint32_t>(_mm_cvtsi128_si32(least_id));
    if (c.found && !(best_t < c.best.t || (best_t == c.best.t && best_id < c.best.triangle))) return;
    const int winner = __builtin_ctz(static_cast<unsigned>(_mm_movemask_ps(_mm_castsi128_ps(_mm_and_si128(at_least, _mm_cmpeq_epi32(id, least_id))))));
    // float(v * inv_det), as the scalar fold rounds it (cvtpd_ps rounds to nearest).
    const __m128i pick = _mm_set1_epi32(winner);
    const __m128 bv = _mm_permutevar_ps(_mm256_cvtpd_ps(_mm256_mul_pd(h.v, h.inv_det)), pick);
    const __m128 bw = _mm_permutevar_ps(_mm256_cvtpd_ps(_mm256_mul_pd(h.w, h.inv_det)), pick);
    c.best = {best_t, best_id, _mm_cvtss_f32(bv), _mm_cvtss_f32(bw)};
    c.found = true;
}


// --- Eight rays against one leaf, triangle by triangle (bvh_point.cpp) ---
//
// hit_packet tests one ray on a leaf's 4 triangles; a packet of 8 shadow
// rays would then make 8 scalar shears and run 8 such tests per leaf. The
// functions below turn the test around: the 8 rays are the lanes, and a
// leaf's triangles are tested one after another, each vertex broadcast. A
// lane computes exactly watertight::hit_sheared's operations for its own ray
// (the same float subtractions and fmas, the same exact double products, the
// same det, T and t), so its answer is the single query's bit for bit. The
// permuted axes are then one triple for the 8 rays: packets whose rays pick
// different axes (make_shear's rule) are tested ray by ray instead.

// The sheared spaces of 8 rays that share make_shear's axes kx, ky, kz.
struct ShearLanes {
    int kx, ky, kz;
    __m256 org[3];      // each lane's origin: its kx, ky, kz coordinates
    __m256 neg_sx, neg_sy;
    __m256d sz[2];      // lanes 0-3 and 4-7: 1 / dir_kz in double
    __m256i ignore;     // each lane's ignored triangle
    __m256 kz_sign;     // the sign bit of dir_kz (the same in every lane)
};

// make_shear for the 8 rays (origin o, direction d per axis, every lane
// can_hit): false when the lanes disagree on kx, ky or kz. Lane by lane
// make_shear's lines: the largest |d| component with its ties, the swap
// where dir_kz < 0, sx and sy one float division each, sz one double one.
inline bool make_shear_lanes(const __m256 o[3], const __m256 d[3], __m256i ignore, ShearLanes& r) {
    const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 ax = _mm256_and_ps(d[0], abs_mask), ay = _mm256_and_ps(d[1], abs_mask),
                 az = _mm256_and_ps(d[2], abs_mask);
    const int x_wins = _mm256_movemask_ps(
        _mm256_and_ps(_mm256_cmp_ps(ax, ay, _CMP_GE_OQ), _mm256_cmp_ps(ax, az, _CMP_GE_OQ)));
    const int y_wins = _mm256_movemask_ps(
        _mm256_and_ps(_mm256_cmp_ps(ax, ay, _CMP_LT_OQ), _mm256_cmp_ps(ay, az, _CMP_GE_OQ)));
    if ((x_wins != 0 && x_wins != 0xff) || (y_wins != 0 && y_wins != 0xff)) return false;
    r.kz = 2 - 2 * (x_wins & 1) - (y_wins & 1);
    const int flip = _mm256_movemask_ps(_mm256_cmp_ps(d[r.kz], _mm256_setzero_ps(), _CMP_LT_OQ));
    if (flip != 0 && flip != 0xff) return false;
    const int next = r.kz == 2 ? 0 : r.kz + 1, after = next == 2 ? 0 : next + 1;
    r.kx = flip ? after : next;
    r.ky = flip ? next : after;
    r.org[0] = o[r.kx], r.org[1] = o[r.ky], r.org[2] = o[r.kz];
    const __m256 sign = _mm256_set1_ps(-0.0f);
    r.neg_sx = _mm256_xor_ps(_mm256_div_ps(d[r.kx], d[r.kz]), sign);
    r.neg_sy = _mm256_xor_ps(_mm256_div_ps(d[r.ky], d[r.kz]), sign);
    const __m256d one = _mm256_set1_pd(1.0);
    r.sz[0] = _mm256_div_pd(one, _mm256_cvtps_pd(_mm256_castps256_ps128(d[r.kz])));
    r.sz[1] = _mm256_div_pd(one, _mm256_cvtps_pd(_mm256_extractf128_ps(d[r.kz], 1)));
    r.ignore = ignore;
    r.kz_sign = _mm256_and_ps(d[r.kz], sign);
    return true;
}

// hit_packet's double part for 4 ray lanes and one triangle (sheared
// vertices x, y, z in double): the lanes (bits) whose ray hits it with
// 0 < t < tmax, of those in `want`.
inline int hit_lanes_double(const __m256d x[3], const __m256d y[3], const __m256d z[3], __m256d sz, float tmax,
                            int want) {
    const LaneEdges e = lane_edges(x, y);
    const __m256d u = e.u, v = e.v, w = e.w, det = e.det;
    const int mask = e.inside & want;
    if (mask == 0) return 0;
    const __m256d za = _mm256_mul_pd(sz, z[0]), zb = _mm256_mul_pd(sz, z[1]), zc = _mm256_mul_pd(sz, z[2]);
    const __m256d tt = _mm256_fmadd_pd(u, za, _mm256_fmadd_pd(v, zb, _mm256_mul_pd(w, zc)));
    const __m128 t = _mm256_cvtpd_ps(_mm256_mul_pd(tt, _mm256_div_pd(_mm256_set1_pd(1.0), det)));
    const __m128 in_range = _mm_and_ps(_mm_cmpgt_ps(t, _mm_setzero_ps()), _mm_cmplt_ps(t, _mm_set1_ps(tmax)));
    return mask & _mm_movemask_ps(in_range);
}

// The lanes whose ray certainly misses the triangle with sheared vertices
// (sx, sy) and translated kz coordinates qz, by two exact arguments on
// hit_sheared's numbers, so that the double part can be skipped for them:
// - All three sx > 0 (or all < 0, or the same for sy): the edge functions
//   U, V, W have their exact signs, and if they agreed (not all 0) the
//   identity U A + V B + W C = (U + V + W) * origin = 0 would fail on that
//   coordinate, so the sign test fails or det = 0.
// - All three qz on the far side of the origin from dir_kz (qz * dir_kz <= 0,
//   so z' = sz * qz <= 0): t = T / det with T = U z'_a + V z'_b + W z'_c, the
//   weights of one sign, is then <= 0 or NaN after any rounding (a sum of
//   terms of one sign keeps it), and t > 0 fails.
// A NaN anywhere makes det NaN in hit_sheared (no hit), so what min and max
// make of it here does not matter.
inline int cannot_hit_lanes(const __m256 sx[3], const __m256 sy[3], const __m256 qz[3], __m256 kz_sign) {
    const __m256 zero = _mm256_setzero_ps();
    const __m256 lo_x = _mm256_min_ps(_mm256_min_ps(sx[0], sx[1]), sx[2]);
    const __m256 hi_x = _mm256_max_ps(_mm256_max_ps(sx[0], sx[1]), sx[2]);
    const __m256 lo_y = _mm256_min_ps(_mm256_min_ps(sy[0], sy[1]), sy[2]);
    const __m256 hi_y = _mm256_max_ps(_mm256_max_ps(sy[0], sy[1]), sy[2]);
    // qz with the sign of dir_kz folded in: the far side is <= 0.
    const __m256 ahead = _mm256_max_ps(_mm256_max_ps(_mm256_xor_ps(qz[0], kz_sign), _mm256_xor_ps(qz[1], kz_sign)),
                                       _mm256_xor_ps(qz[2], kz_sign));
    const __m256 out = _mm256_or_ps(_mm256_or_ps(_mm256_cmp_ps(lo_x, zero, _CMP_GT_OQ), _mm256_cmp_ps(hi_x, zero, _CMP_LT_OQ)),
                                    _mm256_or_ps(_mm256_cmp_ps(lo_y, zero, _CMP_GT_OQ), _mm256_cmp_ps(hi_y, zero, _CMP_LT_OQ)));
    return _mm256_movemask_ps(_mm256_or_ps(out, _mm256_cmp_ps(ahead, zero, _CMP_LE_OQ)));
}

// Triangle j of leaf p's corners relative to 8 rays' origins, sheared
// (Woop et al. 2013's watertight test, its first step), in float, for the
// lanes of `want` that are not the triangle's ignored one and that
// cannot_hit_lanes keeps. Returns those lanes (0: no lane left, and the
// corners are not all made).
struct ShearedFloats {
    __m256 x[3], y[3], z[3];  // [corner]: sx, sy and the translated kz coordinate qz
};
[[gnu::always_inline]] inline int sheared_floats(const BvhPacket& p, int j, const ShearLanes& r, int want,
                                                 ShearedFloats& f) {
    const int ax[3] = {r.kx, r.ky, r.kz};
    const __m256i id = _mm256_set1_epi32(static_cast<int>(p.id[j]));
    want &= ~_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(r.ignore, id)));
    if (want == 0) return 0;
    for (int k = 0; k < 3; ++k) {
        const __m256 qx = _mm256_sub_ps(_mm256_set1_ps(p.v[k][ax[0]][j]), r.org[0]);
        const __m256 qy = _mm256_sub_ps(_mm256_set1_ps(p.v[k][ax[1]][j]), r.org[1]);
        f.z[k] = _mm256_sub_ps(_mm256_set1_ps(p.v[k][ax[2]][j]), r.org[2]);
        f.x[k] = _mm256_fmadd_ps(r.neg_sx, f.z[k], qx), f.y[k] = _mm256_fmadd_ps(r.neg_sy, f.z[k], qy);
    }
    return want & ~cannot_hit_lanes(f.x, f.y, f.z, r.kz_sign);
}

// Half h (lanes 4h .. 4h + 3) of the sheared corners, widened to double
// (exactly) for the double part.
struct ShearedHalf {
    __m256d x[3], y[3], z[3];  // [corner]
};
inline __m128 half_of(__m256 v, int h) { return h ? _mm256_extractf128_ps(v, 1) : _mm256_castps256_ps128(v); }
[[gnu::always_inline]] inline void widen_half(const ShearedFloats& f, int h, ShearedHalf& s) {
    for (int k = 0; k < 3; ++k) {
        s.x[k] = _mm256_cvtps_pd(half_of(f.x[k], h));
        s.y[k] = _mm256_cvtps_pd(half_of(f.y[k], h));
        s.z[k] = _mm256_cvtps_pd(half_of(f.z[k], h));
    }
}

// The lanes whose exact edge functions (lane_edges' U, V, W, each a
// difference of two exact double products, so of exact sign) certainly have
// one value > 0 and one < 0, decided in float: then hit_sheared's sign test
// fails, and the double part is skipped for them. An edge a*b - c*d is
// E = fmsub(a, b, q) with q = fl(c*d): |q - c*d| <= |q| 2^-23 + 2^-149, E's
// own rounding moves it by at most |E| 2^-24 + 2^-150, and E != 0 has the
// sign of a*b - q (rounding is monotonic). So |E| > |q| 2^-22 + 2^-147 makes
// the exact a*b - c*d have E's sign; the bound is taken as
// fl(|q| 2^-21 + 2^-140), which is above that (a filtered predicate,
// Shewchuk 1997). NaN or an infinite q leaves an edge undecided, and an
// infinite E with a finite q has the sign the double part's value has (an
// exact value beyond the float range, or an infinite corner, which makes
// the double value infinite of the same sign).
inline int certainly_outside_lanes(const __m256 x[3], const __m256 y[3]) {
    const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 sign = _mm256_set1_ps(-0.0f);
    const __m256 scale = _mm256_set1_ps(0x1p-21f), floor = _mm256_set1_ps(0x1p-140f);
    __m256 pos = _mm256_setzero_ps(), neg = _mm256_setzero_ps();
    // U = x2 y1 - y2 x1, V = x0 y2 - y0 x2, W = x1 y0 - y1 x0 (lane_edges' order).
    constexpr int edge[3][2] = {{2, 1}, {0, 2}, {1, 0}};
    for (const auto& e : edge) {
        const __m256 q = _mm256_mul_ps(y[e[0]], x[e[1]]);
        const __m256 v = _mm256_fmsub_ps(x[e[0]], y[e[1]], q);
        const __m256 bound = _mm256_fmadd_ps(_mm256_and_ps(q, abs_mask), scale, floor);
        pos = _mm256_or_ps(pos, _mm256_cmp_ps(v, bound, _CMP_GT_OQ));
        neg = _mm256_or_ps(neg, _mm256_cmp_ps(v, _mm256_xor_ps(bound, sign), _CMP_LT_OQ));
    }
    return _mm256_movemask_ps(_mm256_and_ps(pos, neg));
}

// sheared_floats' corners widened to double in both halves of 4 lanes,
// for the lanes certainly_outside_lanes leaves (the closest-hit leaf test;
// in the glass frame it let 1.66 M of 6.70 M 4-lane halves through, 1.657 M
// of them with a lane inside). Returns those lanes (0: none, and the
// corners are not all made).
struct ShearedCorners {
    __m256d x[2][3], y[2][3], z[2][3];  // [half][corner]
};
[[gnu::always_inline]] inline int sheared_corners(const BvhPacket& p, int j, const ShearLanes& r, int want,
                                                  ShearedCorners& s) {
    ShearedFloats f;
    want = sheared_floats(p, j, r, want, f);
    if (want == 0) return 0;
    want &= ~certainly_outside_lanes(f.x, f.y);
    if (want == 0) return 0;
    for (int h = 0; h < 2; ++h) {
        ShearedHalf w;
        widen_half(f, h, w);
        for (int k = 0; k < 3; ++k) s.x[h][k] = w.x[k], s.y[h][k] = w.y[k], s.z[h][k] = w.z[k];
    }
    return want;
}

// The lanes of `want` whose ray hits triangle j of leaf p (not its ignored
// one) with 0 < t < tmax: hit_packet's lane j, for 8 rays at once. The
// double part runs only for the lanes that certainly_outside_lanes leaves,
// and only in a half that has some.
inline int lanes_hit_triangle(const BvhPacket& p, int j, const ShearLanes& r, float tmax, int want) {
    ShearedFloats f;
    want = sheared_floats(p, j, r, want, f);
    if (want == 0) return 0;
    want &= ~certainly_outside_lanes(f.x, f.y);
    int hit = 0;
    for (int h = 0; h < 2; ++h) {
        const int half = want >> (4 * h) & 0xf;
        if (half == 0) continue;
        ShearedHalf s;
        widen_half(f, h, s);
        hit |= hit_lanes_double(s.x, s.y, s.z, r.sz[h], tmax, half) << (4 * h);
    }
    return hit;
}

// The lanes of `want` that leaf p blocks: any of its triangles hit with
// 0 < t < tmax. Spare lanes of a leaf repeat its last triangle (bvh_wide.cpp's
// add_packet), so the test stops at the first repeat; and once every lane
// of `want` is blocked.
inline int lanes_blocked(const BvhPacket& p, const ShearLanes& r, float tmax, int want) {
    int blocked = 0;
    for (int j = 0; j < 4 && blocked != want; ++j) {
        if (j > 0 && p.id[j] == p.id[j - 1]) break;
        blocked |= lanes_hit_triangle(p, j, r, tmax, want & ~blocked);
    }
    return blocked;
}


// --- Eight rays' closest hits on one leaf (bvh_packet.cpp's batched closest hit) ---
//
// closest_in_packet, turned around as lanes_hit_triangle turns hit_packet:
// the packet's 8 rays are the lanes, the leaf's triangles are tested one
// after another. Each lane folds each triangle into its own best hit by the
// same rule, the least (t, triangle index), so after the leaf it holds the
// fold of closest_in_packet over the leaf's 4 lanes: that fold is the
// lexicographic least of the 4 candidates and the best so far, and a least
// is the same taken all at once or one candidate at a time. The limit a
// triangle is tested against narrows within the leaf as a lane's best does;
// a triangle it now rejects (t above the new best) would have lost the
// comparison anyway, and a tie (t equal to the new best) is still tested.

// Each lane's best hit so far. A lane's t starts at its ray's tmax, and
// every hit has t < tmax, so "nearer than the best" needs no found flag; the
// flag gives the limit: the next float up of the best t (ties are tested),
// or tmax itself before the first hit, as in closest_in_packet.
struct LaneClosest {
    __m256 t, b1, b2;
    __m256i id;     // the best hit's triangle (no_triangle before the first)
    __m256i found;  // all ones in a lane with a hit
};

// The vector of the lane bits of an 8-bit mask (lane i all ones where bit i is set).
inline __m256i lane_mask_vector(int mask) {
    const __m256i bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    return _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(mask), bits), bits);
}

// hit_packet's double part for 4 ray lanes and one triangle, with each
// lane's own limit, giving t and the barycentrics as hit_sheared rounds
// them: float(T * inv_det), float(V * inv_det), float(W * inv_det).
struct LaneHits4 {
    int mask;
    __m128 t, b1, b2;
};
inline LaneHits4 closest_lanes_double(const __m256d x[3], const __m256d y[3], const __m256d z[3], __m256d sz,
                                      __m128 limit, int want) {
    const LaneEdges e = lane_edges(x, y);
    LaneHits4 h{e.inside & want, _mm_setzero_ps(), _mm_setzero_ps(), _mm_setzero_ps()};
    if (h.mask == 0) return h;
    const __m256d za = _mm256_mul_pd(sz, z[0]), zb = _mm256_mul_pd(sz, z[1]), zc = _mm256_mul_pd(sz, z[2]);
    const __m256d tt = _mm256_fmadd_pd(e.u, za, _mm256_fmadd_pd(e.v, zb, _mm256_mul_pd(e.w, zc)));
    const __m256d inv_det = _mm256_div_pd(_mm256_set1_pd(1.0), e.det);
    h.t = _mm256_cvtpd_ps(_mm256_mul_pd(tt, inv_det));
    const __m128 in_range = _mm_and_ps(_mm_cmpgt_ps(h.t, _mm_setzero_ps()), _mm_cmplt_ps(h.t, limit));
    h.mask &= _mm_movemask_ps(in_range);
    h.b1 = _mm256_cvtpd_ps(_mm256_mul_pd(e.v, inv_det));
    h.b2 = _mm256_cvtpd_ps(_mm256_mul_pd(e.w, inv_det));
    return h;
}

// Folds triangle j of leaf p into the best hits of the lanes in `want`;
// returns the lanes whose best changed.
[[gnu::always_inline]] inline int closest_on_triangle(const BvhPacket& p, int j, const ShearLanes& r, int want, LaneClosest& c) {
    ShearedCorners s;
    want = sheared_corners(p, j, r, want, s);
    if (want == 0) return 0;
    const __m256i id = _mm256_set1_epi32(static_cast<int>(p.id[j]));
    // next_float_up(best t) where a lane has a hit, else its tmax (= its t).
    const __m256 limit = _mm256_castsi256_ps(
        _mm256_sub_epi32(_mm256_castps_si256(c.t), c.found));  // found lanes are -1: the bits + 1
    const LaneHits4 lo = closest_lanes_double(s.x[0], s.y[0], s.z[0], r.sz[0], _mm256_castps256_ps128(limit), want & 0xf);
    const LaneHits4 hi = closest_lanes_double(s.x[1], s.y[1], s.z[1], r.sz[1], _mm256_extractf128_ps(limit, 1), want >> 4);
    const int hit = lo.mask | hi.mask << 4;
    if (hit == 0) return 0;
    const __m256 t = _mm256_set_m128(hi.t, lo.t);
    // Nearer: t < best t, or the same t and a lower index (unsigned, as closest_in_packet compares).
    const __m256i flip = _mm256_set1_epi32(INT32_MIN);
    const __m256i lower_id = _mm256_cmpgt_epi32(_mm256_xor_si256(c.id, flip), _mm256_xor_si256(id, flip));
    const __m256 nearer = _mm256_or_ps(_mm256_cmp_ps(t, c.t, _CMP_LT_OQ),
                                       _mm256_and_ps(_mm256_cmp_ps(t, c.t, _CMP_EQ_OQ), _mm256_castsi256_ps(lower_id)));
    const __m256 take = _mm256_and_ps(nearer, _mm256_castsi256_ps(lane_mask_vector(hit)));
    c.t = _mm256_blendv_ps(c.t, t, take);
    c.b1 = _mm256_blendv_ps(c.b1, _mm256_set_m128(hi.b1, lo.b1), take);
    c.b2 = _mm256_blendv_ps(c.b2, _mm256_set_m128(hi.b2, lo.b2), take);
    c.id = _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(c.id), _mm256_castsi256_ps(id), take));
    c.found = _mm256_or_si256(c.found, _mm256_castps_si256(take));
    return _mm256_movemask_ps(take);
}

// Folds leaf p into the best hits of the lanes in `want`; returns the lanes
// whose best changed. A leaf's spare lanes repeat its last triangle
// (bvh_wide.cpp's add_packet), which changes no best: the test stops there.
inline int closest_in_lanes(const BvhPacket& p, const ShearLanes& r, int want, LaneClosest& c) {
    int changed = closest_on_triangle(p, 0, r, want, c);
    for (int j = 1; j < 4 && p.id[j] != p.id[j - 1]; ++j) changed |= closest_on_triangle(p, j, r, want, c);
    return changed;
}

}  // namespace shadelab::simd
