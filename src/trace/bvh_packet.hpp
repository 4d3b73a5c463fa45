// bvh_packet.hpp — the packet traversal of the batched occlusion query
// (bvh_packet.cpp: rays given as Ray), and the node step (descend) that the
// batched closest hit and bvh_point.cpp's 8-ray traversal (rays to one
// point, given as origin arrays, with a leaf test of its own) use too. Internal to src/trace. How a packet walks the tree, and why its
// answers are the single query's, is explained at the top of bvh_packet.cpp.
//
// A ray source (RaySource below) is a small struct with
//   Ray operator[](size_t i) const  // ray i of the batch, as the single query takes it
//   void load(RayPacket& p) const   // p's lanes (org, inv_dir, neg, limit) from its rays' index
// The templates are instantiated once per source, inside the query's file.
// A source is a few pointers and is passed by value: held by reference, its
// pointers are reloaded after every blocked[] store (a char store may alias
// anything), which made the span query's trace_packet longer.
#pragma once
#include "trace/bvh.hpp"
#include "trace/bvh_simd.hpp"

#include <algorithm>
#include <cmath>
#include <span>

namespace shadelab::packet {

using namespace simd;

inline constexpr int packet_size = 8;

struct RayPacket {
    __m256 org[3], inv_dir[3], neg[3];  // neg: all ones where the ray's dir < 0
    __m256 limit;                       // tmax * box_slack (the scalar test's t1)
    float limit_max;                    // the greatest lane of limit
    // The packet as intervals (see packet_children), when every ray's 1/dir
    // is finite and of one sign per axis: per axis the origin bound the near
    // and the far slab distance is taken from, 1/dir's least and greatest
    // value, and the near and far planes as byte offsets in a BvhWideNode
    // (slab_table's: the hi side is near where dir < 0), made once per
    // packet rather than indexed from a side number at every node.
    bool intervals = false;
    __m256 near_org[3], far_org[3], inv_lo[3], inv_hi[3];
    uint32_t near_plane[3], far_plane[3];
    TriRay one[packet_size];            // each ray alone, for the leaf tests
    float tmax[packet_size];
    size_t index[packet_size];          // the ray's index in the batch
    int count = 0;
    int sheared = 0;                    // lanes whose `one` is made (occlusion makes it at the first leaf)
};

// The least and the greatest of 8 lanes (no NaN among them).
inline float lane_min(__m256 v) {
    __m128 m = _mm_min_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    m = _mm_min_ps(m, _mm_movehl_ps(m, m));
    return _mm_cvtss_f32(_mm_min_ss(m, _mm_movehdup_ps(m)));
}
inline float lane_max(__m256 v) {
    __m128 m = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    m = _mm_max_ps(m, _mm_movehl_ps(m, m));
    return _mm_cvtss_f32(_mm_max_ss(m, _mm_movehdup_ps(m)));
}

// The least and the greatest of 8 lanes in every lane, for the packet's
// broadcast bounds without a scalar round trip.
inline __m256 all_lanes_min(__m256 v) {
    v = _mm256_min_ps(v, _mm256_permute2f128_ps(v, v, 1));
    v = _mm256_min_ps(v, _mm256_permute_ps(v, 0x4E));
    return _mm256_min_ps(v, _mm256_permute_ps(v, 0xB1));
}
inline __m256 all_lanes_max(__m256 v) {
    v = _mm256_max_ps(v, _mm256_permute2f128_ps(v, v, 1));
    v = _mm256_max_ps(v, _mm256_permute_ps(v, 0x4E));
    return _mm256_max_ps(v, _mm256_permute_ps(v, 0xB1));
}

// RayPacket's intervals from its lanes (org and inv_dir made). Off when
// some 1/dir is infinite or NaN or the signs differ on an axis: a slab
// distance could then be NaN, which the lane test reads as "no narrowing".
// Origins are finite (watertight::can_hit).
inline void load_intervals(RayPacket& p) {
    const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 inf = _mm256_set1_ps(INFINITY);
    bool ok = true;
    int hi_first = 0;  // bit a: dir_a < 0 (lane 0's sign; every lane's when ok)
    for (int a = 0; a < 3; ++a) {
        const __m256 inv = p.inv_dir[a];
        const int finite = _mm256_movemask_ps(_mm256_cmp_ps(_mm256_and_ps(inv, abs_mask), inf, _CMP_LT_OQ));
        const int negative = _mm256_movemask_ps(inv);
        ok = ok && finite == 0xff && (negative == 0 || negative == 0xff);
        hi_first |= (negative & 1) << a;
        // dir > 0: near side lo - (greatest origin) is the least lo - o, far
        // side hi - (least origin) the greatest; dir < 0 the other way round.
        // The order of the min and max trees can only pick another zero of
        // ±0, which compares as equal: the cull is the same.
        const __m256 org_lo = all_lanes_min(p.org[a]), org_hi = all_lanes_max(p.org[a]);
        p.near_org[a] = negative & 1 ? org_lo : org_hi;
        p.far_org[a] = negative & 1 ? org_hi : org_lo;
        p.inv_lo[a] = all_lanes_min(inv), p.inv_hi[a] = all_lanes_max(inv);
    }
    const SlabPlanes& planes = slab_table[static_cast<size_t>(hi_first)];
    for (int a = 0; a < 3; ++a) p.near_plane[a] = planes.near[a], p.far_plane[a] = planes.far[a];
    p.intervals = ok;
}

// The rays (lane mask) that meet child c's box, and their entry t. Lane for
// lane simd::hit_boxes' test: tnear = neg ? thi : tlo, tfar likewise, max and
// min in the same operand order (so NaN keeps the interval). As there, the
// far side's slack is one product after the minimum: the least far distance
// that is not NaN (+inf if none), times the slack, is the least of the
// products by monotonic rounding, and then the lane's limit (already
// scaled) caps it, as it capped the products.
inline int hit_child(const BvhWideNode& n, int c, const RayPacket& p, __m256& tnear) {
    __m256 t0 = _mm256_setzero_ps(), t1 = _mm256_set1_ps(INFINITY);
    for (int a = 0; a < 3; ++a) {
        const __m256 tlo = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(n.bounds[0][a][c]), p.org[a]), p.inv_dir[a]);
        const __m256 thi = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(n.bounds[1][a][c]), p.org[a]), p.inv_dir[a]);
        const __m256 tn = _mm256_blendv_ps(tlo, thi, p.neg[a]);
        const __m256 tf = _mm256_blendv_ps(thi, tlo, p.neg[a]);
        t0 = _mm256_max_ps(tn, t0);
        t1 = _mm256_min_ps(tf, t1);
    }
    tnear = t0;
    t1 = _mm256_min_ps(_mm256_mul_ps(t1, _mm256_set1_ps(box_slack)), p.limit);
    return _mm256_movemask_ps(_mm256_cmp_ps(t0, t1, _CMP_LE_OQ));
}

// The children of n that some ray of the packet may meet: one 8-lane pass
// over the children with the packet as intervals (interval arithmetic on
// boxes, Boulos et al. 2006; Wald et al. 2006's frustum test is its cousin),
// so that the exact 8-ray test of hit_child runs only for those. Per axis,
// every lane's near slab distance fl(fl(P - o) * inv) is at least
// min(fl(x * inv_lo), fl(x * inv_hi)) with x the least P - o (rounding is
// monotonic, and x * inv is monotonic in inv for a fixed x), and every far
// one at most the max with the greatest P - o; the slack product and the
// limit likewise. A child whose bounds say t0 > t1 for the whole packet is
// missed by every lane's own test, so leaving it out changes nothing.
// `entry` gets each child's t0, the least entry distance of any lane (for
// the visiting order); with no intervals it is left as it was.
inline int packet_children(const BvhWideNode& n, const RayPacket& p, __m256& entry) {
    if (!p.intervals) return (1 << n.count) - 1;
    __m256 t0 = _mm256_setzero_ps(), t1 = _mm256_set1_ps(INFINITY);
    for (int a = 0; a < 3; ++a) {
        const __m256 xn = _mm256_sub_ps(load_planes(n, p.near_plane[a]), p.near_org[a]);
        const __m256 xf = _mm256_sub_ps(load_planes(n, p.far_plane[a]), p.far_org[a]);
        const __m256 tn = _mm256_min_ps(_mm256_mul_ps(xn, p.inv_lo[a]), _mm256_mul_ps(xn, p.inv_hi[a]));
        const __m256 tf = _mm256_max_ps(_mm256_mul_ps(xf, p.inv_lo[a]), _mm256_mul_ps(xf, p.inv_hi[a]));
        t0 = _mm256_max_ps(tn, t0);
        t1 = _mm256_min_ps(tf, t1);
    }
    // The slack once, after the minimum (hit_child says why that is the
    // same bound), then the packet's greatest limit.
    t1 = _mm256_min_ps(_mm256_mul_ps(t1, _mm256_set1_ps(box_slack)), _mm256_set1_ps(p.limit_max));
    entry = t0;
    return _mm256_movemask_ps(_mm256_cmp_ps(t0, t1, _CMP_LE_OQ));
}
inline int packet_children(const BvhWideNode& n, const RayPacket& p) {
    __m256 entry;
    return packet_children(n, p, entry);
}

struct PacketEntry {
    uint32_t ref;
    int mask;
    float key;  // entry t of the child's first ray: the visiting order
};

// Inserts e into hit[0, count), kept far to near by key (the nearest last;
// of equal keys the one inserted later is the nearer).
inline void insert_by_key(PacketEntry* hit, int& count, const PacketEntry& e) {
    int i = count++;
    for (; i > 0 && hit[i - 1].key < e.key; --i) hit[i] = hit[i - 1];
    hit[i] = e;
}

// A node's hit children as the node step finds them: the nearest so far in
// registers, the others insertion-sorted far to near in place above the top
// of the stack (`hit`, which is stack + top). The order is that of
// insert_by_key over all of them: the nearest is the least key, of equal keys
// the latest (a later child of equal key replaces it), and the one it
// replaces is inserted then, nearer than the equal keys already there (those
// came before it). The nearest is never stored: the next node's address
// comes from a register, not from a store forwarded to a load.
struct HitChildren {
    PacketEntry* hit;
    int count = 0;  // entries in hit
    bool any = false;
    PacketEntry nearest{};
};
inline void add_child(HitChildren& h, const PacketEntry& e) {
    if (!h.any) {
        h.nearest = e, h.any = true;
    } else if (e.key <= h.nearest.key) {
        insert_by_key(h.hit, h.count, h.nearest);
        h.nearest = e;
    } else {
        insert_by_key(h.hit, h.count, e);
    }
}

// Pushes the others (they are in place) and pops the nearest into ref/mask;
// false when no child was hit.
inline bool take_nearest(const HitChildren& h, int& top, uint32_t& ref, int& mask) {
    if (!h.any) return false;
    top += h.count;
    ref = h.nearest.ref, mask = h.nearest.mask;
    return true;
}

// Pushes the node's children that some ray in `mask` meets, far to near by
// their first ray's entry t, and pops the nearest into ref/mask. False when
// no ray meets any child. The children are insertion-sorted in place above
// the top of the stack (HitChildren): sorting in a local array and pushing
// count - 1 of them compiled to a memcpy call, which spilled and reloaded
// the packet's ymm registers around it, and a fixed 8-entry copy reads the
// narrow stores back as wide loads (a stalled store forward).
inline bool descend(const BvhWideNode& n, const RayPacket& p, uint32_t& ref, int& mask, PacketEntry* stack, int& top) {
    HitChildren h{stack + top};
    for (int candidates = packet_children(n, p); candidates; candidates &= candidates - 1) {
        const int c = __builtin_ctz(static_cast<unsigned>(candidates));
        __m256 tnear;
        const int m = hit_child(n, c, p, tnear) & mask;
        if (m == 0) continue;
        alignas(32) float t[packet_size];
        _mm256_store_ps(t, tnear);
        add_child(h, PacketEntry{n.child[c], m, t[__builtin_ctz(static_cast<unsigned>(m))]});
    }
    return take_nearest(h, top, ref, mask);
}

// Lane `lane`'s triangle ray, made the first time a leaf needs it: most
// shadow rays are culled by the boxes alone and never need theirs. The
// ray passed watertight::can_hit, so make_tri_ray succeeds.
template <class RaySource>
inline const TriRay& lane_ray(RayPacket& p, const RaySource rays, int lane) {
    if (!(p.sheared >> lane & 1)) {
        make_tri_ray(rays[p.index[lane]], p.one[lane]);
        p.sheared |= 1 << lane;
    }
    return p.one[lane];
}

// Traces the packet; blocked rays get blocked[index] = 1 and `last` = the
// leaf that blocked them.
template <class RaySource>
void trace_packet(const Bvh& bvh, const RaySource rays, RayPacket& p, uint8_t* blocked, uint32_t& last) {
    rays.load(p);
    PacketEntry stack[sorted_stack_size];
    int top = 0;
    int live = (1 << p.count) - 1;
    uint32_t ref = 0;
    int mask = live;
    for (;;) {
        mask &= live;
        if (mask && !(ref & bvh_leaf_bit)) {
            if (descend(bvh.wide[ref], p, ref, mask, stack, top)) continue;
        } else if (mask) {
            const uint32_t leaf = ref & ~bvh_leaf_bit;
            for (int m = mask; m; m &= m - 1) {
                const int lane = __builtin_ctz(static_cast<unsigned>(m));
                if (!packet_blocks(bvh.packets[leaf], lane_ray(p, rays, lane), p.tmax[lane])) continue;
                blocked[p.index[lane]] = 1;
                live &= ~(1 << lane);
                last = leaf;
            }
            if (live == 0) return;
        }
        if (top == 0) return;
        --top;
        ref = stack[top].ref, mask = stack[top].mask;
    }
}

// The box of a leaf's triangles (min and max of their vertices; a packet's
// spare lanes repeat its last triangle) as child 0 of n, for hit_child and
// hit_boxes. Every box on the path to the leaf contains it.
inline void box_of_leaf(const BvhPacket& leaf, BvhWideNode& n) {
    for (int a = 0; a < 3; ++a) {
        float lo = leaf.v[0][a][0], hi = lo;
        for (int k = 0; k < 3; ++k)
            for (int j = 0; j < 4; ++j) lo = std::min(lo, leaf.v[k][a][j]), hi = std::max(hi, leaf.v[k][a][j]);
        n.bounds[0][a][0] = lo, n.bounds[1][a][0] = hi;
    }
}

// descend for an occlusion query that tests each lane exactly only on the
// boxes of leaves: an interior child that packet_children keeps gets the
// whole mask, its exact 8-ray test (hit_child) left out. The answers stay
// those of the single query: a lane tries a leaf only when it passes
// hit_child on that leaf's box, and then it passes every box on the path
// (each contains the leaf's box, and hit_child is monotonic in the bounds:
// occluded_lanes' argument in bvh_lanes.hpp), so the single query reaches
// the leaf too; and no lane loses a leaf it would reach, as packet_children
// only leaves out children that no lane meets. The children are visited
// near to far by the packet's interval entry t (packet_children's t0)
// instead of the first ray's own. Without intervals, descend.
inline bool descend_to_leaves(const BvhWideNode& n, const RayPacket& p, uint32_t& ref, int& mask,
                              PacketEntry* stack, int& top) {
    if (!p.intervals) return descend(n, p, ref, mask, stack, top);
    __m256 entry;
    const int candidates = packet_children(n, p, entry);
    alignas(32) float key[packet_size];
    _mm256_store_ps(key, entry);
    HitChildren h{stack + top};
    for (int left = candidates; left; left &= left - 1) {
        const int c = __builtin_ctz(static_cast<unsigned>(left));
        int m = mask;
        if (n.child[c] & bvh_leaf_bit) {
            __m256 tnear;
            m &= hit_child(n, c, p, tnear);
            if (m == 0) continue;
        }
        add_child(h, PacketEntry{n.child[c], m, key[c]});
    }
    return take_nearest(h, top, ref, mask);
}

// Each ray first tries the leaf that blocked the last blocked ray (shadow
// rays of neighbouring points are mostly blocked by the same triangles) until
// one ray gets past it; the rest go into packets. Only a ray that passes the
// single query's box test (hit_boxes) on the box of that leaf's triangles
// tries it: the single query reaches the leaf exactly then (the argument is
// bvh_lanes.hpp's occluded_lanes'), and the triangle test alone can find a
// hit the single query never tests (a short ray ending on a triangle whose
// box it misses by rounding).
template <class RaySource>
void occluded_batch(const Bvh& bvh, const RaySource rays, size_t n, uint8_t* blocked) {
    std::fill(blocked, blocked + n, uint8_t{0});
    if (bvh.wide.empty()) return;
    uint32_t last = no_packet, boxed = no_packet;
    BvhWideNode last_box{};
    RayPacket p;
    for (size_t i = 0; i < n; ++i) {
        const auto& ray = rays[i];  // a reference, or the ray made from the source's arrays
        if (!watertight::can_hit(ray)) continue;
        if (last != no_packet) {
            WideRay w;
            if (!make_wide_ray(ray, w)) continue;  // as the single query: a ray that cannot hit is not blocked
            if (last != boxed) box_of_leaf(bvh.packets[last], last_box), boxed = last;
            __m256 tnear;
            const bool reaches = hit_boxes(last_box, w, _mm256_set1_ps(ray.tmax), tnear) & 1;
            TriRay& r = p.one[p.count];
            r = w.tri;
            if (reaches && packet_blocks(bvh.packets[last], r, ray.tmax)) {
                blocked[i] = 1;
                continue;
            }
            last = no_packet;  // out of that shadow: stop paying for the test
            p.sheared |= 1 << p.count;
        }
        p.tmax[p.count] = ray.tmax;
        p.index[p.count++] = i;
        if (p.count < packet_size) continue;
        trace_packet(bvh, rays, p, blocked, last);
        p.count = 0, p.sheared = 0;
    }
    if (p.count > 0) trace_packet(bvh, rays, p, blocked, last);
}

}  // namespace shadelab::packet
