// bvh_lanes.hpp — batched occlusion of rays given as arrays, in packets of 8
// consecutive rays with the 8-ray leaf test (bvh_simd.hpp's lanes_blocked).
// Internal to src/trace; the one loop of bvh_point.cpp's hard-shadow rays
// (every end the light) and bvh_area.cpp's soft-shadow rays (each end its own
// sample on the light).
//
// The loop is shadow6's point-light loop made generic over where a packet's
// origins and directions come from, so that rays which each end at a point
// of their own (area-light samples) get the treatment rays to one point
// light get: the lanes loaded from the arrays, one last-blocker test per
// packet for all 8 rays at once, the node step of bvh_packet.hpp (descend:
// interval cull, then the exact 8-ray box test), and each leaf tested on the
// 8 rays triangle by triangle, each lane computing exactly what hit_packet
// computes for its ray. So blocked[i] is exactly occluded(bvh, ray i).
//
// A LaneSource is a small struct with
//   Ray operator[](size_t i) const  // ray i, as the single query takes it
//   int load(size_t i0, int count, __m256 o[3], __m256 e[3], __m256i& ignore) const
//       // the origins and ends (dir = e - o) of rays i0 .. i0 + count - 1
//       // (count <= 8) into the lanes (other lanes anything: they are never
//       // in a mask); returns the lanes that are wanted (the query's selection)
// and all its rays share one tmax. A source with a static constexpr bool
// exact_on_leaves_only = true goes down with descend_to_leaves (rays to one
// point light, -3 % of the hard row's instructions), others with descend
// (the area-light samples: descend_to_leaves cost the soft row +1.5 %); two
// packets walking together, with descend_to_leaves_pair and descend_pair.
#pragma once
#include "trace/bvh_packet.hpp"

namespace shadelab::lanes {

using namespace packet;

// A packet of up to 8 rays as the box test's lanes (RayPacket, read by
// descend) and the leaf test's (the shear of every lane, or each lane's own
// TriRay when the lanes pick different axes). The leaf test's part is made
// at the packet's first leaf (shear_packet), from the lanes kept here: in
// the soft-shadow row 43 % of the packets that go down the tree reach no
// leaf (counted: 1.08 M of 2.53 M), and the shear is 4 of a packet's 7
// divisions.
struct LanePacket {
    RayPacket p;
    ShearLanes shear;
    bool shared_axes = false;
    bool sheared = false;
    float tmax = 0.0f;
    __m256 dir[3];   // each lane's direction (the spare lanes copy the first live one, as p's)
    __m256i ignore;  // each lane's ignored triangle
    size_t i0 = 0;   // the batch index of lane 0
    int live = 0;    // the lanes that can hit something
};

// The lanes (bits) that watertight::can_hit passes: finite origin and
// direction, a nonzero direction (tmax > 0 is checked once for the batch).
inline int can_hit_lanes(const __m256 o[3], const __m256 d[3]) {
    const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 inf = _mm256_set1_ps(INFINITY);
    __m256 ok = _mm256_castsi256_ps(_mm256_set1_epi32(-1)), largest = _mm256_setzero_ps();
    for (int a = 0; a < 3; ++a) {
        const __m256 ad = _mm256_and_ps(d[a], abs_mask);
        ok = _mm256_and_ps(ok, _mm256_cmp_ps(_mm256_and_ps(o[a], abs_mask), inf, _CMP_LT_OQ));
        ok = _mm256_and_ps(ok, _mm256_cmp_ps(ad, inf, _CMP_LT_OQ));
        largest = _mm256_max_ps(largest, ad);
    }
    ok = _mm256_and_ps(ok, _mm256_cmp_ps(largest, _mm256_setzero_ps(), _CMP_GT_OQ));
    return _mm256_movemask_ps(ok);
}

// The lanes whose selection value is > 0.
inline int want_lanes(__m256i want) {
    return _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(want, _mm256_setzero_si256())));
}

// A LaneSource's common part: the origins, ignored triangles and selection
// (want null: every ray) of rays i0 .. i0 + count - 1 into lanes, spare lanes
// copying ray i0; returns the lanes that are wanted. Eight rays are vector
// loads straight from the arrays.
inline int load_origins(const float* ox, const float* oy, const float* oz, const uint32_t* ignore,
                        const int32_t* want, size_t i0, int count, __m256 o[3], __m256i& ign) {
    if (count == packet_size) {
        o[0] = _mm256_loadu_ps(ox + i0), o[1] = _mm256_loadu_ps(oy + i0), o[2] = _mm256_loadu_ps(oz + i0);
        ign = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ignore + i0));
        return want ? want_lanes(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(want + i0))) : 0xff;
    }
    alignas(32) float org[3][packet_size];
    alignas(32) int32_t ig[packet_size], wanted[packet_size];
    for (int lane = 0; lane < packet_size; ++lane) {
        const size_t i = i0 + static_cast<size_t>(lane < count ? lane : 0);
        org[0][lane] = ox[i], org[1][lane] = oy[i], org[2][lane] = oz[i];
        ig[lane] = static_cast<int32_t>(ignore[i]);
        wanted[lane] = want ? want[i] : 1;
    }
    for (int a = 0; a < 3; ++a) o[a] = _mm256_load_ps(org[a]);
    ign = _mm256_load_si256(reinterpret_cast<const __m256i*>(ig));
    return want_lanes(_mm256_load_si256(reinterpret_cast<const __m256i*>(wanted)));
}

// The cull for a packet that load_intervals leaves without intervals (some
// axis has 1/dir of both signs, or an infinite one: rays from points on both
// sides of a light across that axis, 24 % of the soft-shadow row's
// packets). Axes where 1/dir is finite and of one sign keep their interval
// bounds (packet_children's argument holds axis by axis). On another axis
// the packet is the box of its segments, widened: with M the greatest
// origin or end coordinate of the lanes and A a float above M + 2^-60, a
// child with lo > A is missed by every lane's own test (hit_child):
// - dir > 0: lo > M >= e > o, so by monotonic rounding fl(lo - o) >=
//   fl(e - o) = dir, and the near distance fl(fl(lo - o) * fl(1 / dir)) >=
//   fl(dir * fl(1 / dir)) >= 1 - 2^-24 is above the limit
//   fl(tmax * box_slack), which is below 1 - 2^-24 for tmax < 1 - 2^-19
//   (a shadow ray to a sample stops short of it; other tmax: no cull);
// - dir < 0: fl(lo - o) >= 2^-60 and |1/dir| >= 2^-60 (checked, else no
//   cull on the axis), so the far distance is negative, at most -2^-120 (no
//   underflow to -0, which t0 = +0 would meet), and t1 < t0;
// - dir = 0: lo > o makes the near distance +inf (dir = +0) or the far one
//   -inf (dir = -0).
// A child with hi < B, B below m - 2^-60 for the least coordinate m, the
// same way round. packet_children computes exactly this test from the lo
// plane as the near one, near_org = A, far_org = B and 1/dir bounds +inf: lo - A > 0 gives
// t0 = +inf, hi - B < 0 gives t1 = -inf, and any other difference gives
// -inf, +inf or (for 0) NaN, which its max and min leave out (they keep the
// other operand, the operand order of hit_child). So this leans on
// packet_children's formula; tests/test_bvh_area.cpp would catch a change.
// An axis that fails the 1/dir check is left out (bounds -inf and +inf:
// products -inf, +inf or NaN, so t0 and t1 are what the other axes make).
inline void segment_box_intervals(RayPacket& p, const __m256 end[3], float tmax) {
    const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 inf = _mm256_set1_ps(INFINITY);
    const bool short_of_end = tmax < 1.0f - 0x1p-19f;
    for (int a = 0; a < 3; ++a) {
        const __m256 abs_inv = _mm256_and_ps(p.inv_dir[a], abs_mask);
        const int finite = _mm256_movemask_ps(_mm256_cmp_ps(abs_inv, inf, _CMP_LT_OQ));
        const int negative = _mm256_movemask_ps(p.inv_dir[a]);
        if (finite == 0xff && (negative == 0 || negative == 0xff)) continue;
        if (!short_of_end || !(lane_min(abs_inv) >= 0x1p-60f)) {
            p.inv_lo[a] = _mm256_set1_ps(-INFINITY), p.inv_hi[a] = inf;
            continue;
        }
        // nextafter of the rounded sum lies beyond the exact sum.
        const float hi = lane_max(_mm256_max_ps(p.org[a], end[a])), lo = lane_min(_mm256_min_ps(p.org[a], end[a]));
        p.near_plane[a] = slab_table[0].near[a], p.far_plane[a] = slab_table[0].far[a];  // the lo side near
        p.near_org[a] = _mm256_set1_ps(next_float_above(hi + 0x1p-60f));
        p.far_org[a] = _mm256_set1_ps(next_float_below(lo - 0x1p-60f));
        p.inv_lo[a] = inf, p.inv_hi[a] = inf;
    }
    p.intervals = true;
}

// Rays i0 .. i0 + count - 1 into g; returns the lanes that are wanted and
// can hit something (0: nothing to trace, g not made). The other lanes copy
// the first of those, so that the packet's intervals and the shared-axes
// test see only rays of the batch. dir = e - o is the IEEE float
// subtraction lane by lane (as glm's, in the single query's Ray), 1/dir is one vector division (the IEEE
// quotient lane by lane, as the scalar 1.0f / dir), neg the sign bit, the
// box limit tmax * box_slack: bvh_packet.cpp's load_lanes for these rays.
template <class LaneSource>
int load_packet(const LaneSource& rays, size_t i0, int count, float tmax, LanePacket& g) {
    __m256 o[3], e[3], d[3];
    __m256i ignore;
    const int valid = rays.load(i0, count, o, e, ignore) & ((1 << count) - 1);
    if (valid == 0) return 0;
    for (int a = 0; a < 3; ++a) d[a] = _mm256_sub_ps(e[a], o[a]);
    const int live = can_hit_lanes(o, d) & valid;
    if (live == 0) return 0;
    const __m256i first = _mm256_set1_epi32(__builtin_ctz(static_cast<unsigned>(live)));
    const __m256i lane_bits = _mm256_and_si256(_mm256_set1_epi32(live), _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128));
    const __m256 keep = _mm256_castsi256_ps(_mm256_cmpgt_epi32(lane_bits, _mm256_setzero_si256()));
    RayPacket& p = g.p;
    for (int a = 0; a < 3; ++a) {
        o[a] = _mm256_blendv_ps(_mm256_permutevar8x32_ps(o[a], first), o[a], keep);
        d[a] = _mm256_blendv_ps(_mm256_permutevar8x32_ps(d[a], first), d[a], keep);
        e[a] = _mm256_blendv_ps(_mm256_permutevar8x32_ps(e[a], first), e[a], keep);
        p.org[a] = o[a];
        p.inv_dir[a] = _mm256_div_ps(_mm256_set1_ps(1.0f), d[a]);
        p.neg[a] = _mm256_castsi256_ps(_mm256_srai_epi32(_mm256_castps_si256(d[a]), 31));
    }
    p.limit_max = tmax * box_slack;
    p.limit = _mm256_set1_ps(p.limit_max);
    load_intervals(p);
    if (!p.intervals) segment_box_intervals(p, e, tmax);
    g.tmax = tmax;
    for (int a = 0; a < 3; ++a) g.dir[a] = d[a];
    g.ignore = ignore, g.i0 = i0, g.live = live, g.sheared = false;
    return live;
}

// The leaf test's part of g (before its first leaf): the 8 rays' sheared
// spaces when they share make_shear's axes, else each live lane's own
// TriRay, from the lanes load_packet made (the same values it had then).
// Out of line: inlined into the traversal loop, the soft row ran 1.05x
// slower (one-thread CPU time, 5 alternated rounds).
template <class LaneSource>
[[gnu::noinline]] void shear_packet(const LaneSource& rays, LanePacket& g) {
    g.sheared = true;
    g.shared_axes = make_shear_lanes(g.p.org, g.dir, g.ignore, g.shear);
    if (!g.shared_axes)
        for (int m = g.live; m; m &= m - 1) {
            const int lane = __builtin_ctz(static_cast<unsigned>(m));
            make_tri_ray(rays[g.i0 + static_cast<size_t>(lane)], g.p.one[lane]);
        }
}

// The lanes of `want` that the leaf blocks: all 8 rays at once when they
// share their axes, else ray by ray (hit_packet, as the single query).
template <class LaneSource>
inline int leaf_blocks(const BvhPacket& leaf, const LaneSource& rays, LanePacket& g, int want) {
    if (!g.sheared) shear_packet(rays, g);
    if (g.shared_axes) return lanes_blocked(leaf, g.shear, g.tmax, want);
    int blocked = 0;
    for (int m = want; m; m &= m - 1) {
        const int lane = __builtin_ctz(static_cast<unsigned>(m));
        if (packet_blocks(leaf, g.p.one[lane], g.tmax)) blocked |= 1 << lane;
    }
    return blocked;
}

inline void mark_blocked(int lanes, uint8_t* blocked) {
    for (; lanes; lanes &= lanes - 1) blocked[__builtin_ctz(static_cast<unsigned>(lanes))] = 1;
}

// The walk of one or several packets down the tree, nearest child first:
// descend_node(ref, mask, stack, top) is the node step (true: it went down
// into ref with mask), test_leaf(leaf, mask) the lanes of mask the leaf
// blocks; it ends when every lane of `live` is blocked or the stack is empty.
template <class Descend, class TestLeaf>
[[gnu::always_inline]] inline void walk_lanes(int live, Descend&& descend_node, TestLeaf&& test_leaf) {
    PacketEntry stack[sorted_stack_size];
    int top = 0;
    uint32_t ref = 0;
    int mask = live;
    for (;;) {
        mask &= live;
        if (mask && !(ref & bvh_leaf_bit)) {
            if (descend_node(ref, mask, stack, top)) continue;
        } else if (mask) {
            const int hit = test_leaf(ref & ~bvh_leaf_bit, mask);
            if (hit) {
                live &= ~hit;
                if (live == 0) return;
            }
        }
        if (top == 0) return;
        --top;
        ref = stack[top].ref, mask = stack[top].mask;
    }
}

// Traces the `live` lanes of the packet down the tree (bvh_packet.hpp's
// trace_packet with the 8-ray leaf test); blocked rays get blocked[lane] = 1
// and `last` = the leaf that blocked them. Always inlined: as a function
// of its own (g++ 12 does not inline an extern inline function of this size
// into its one caller) the hard-shadow row ran 24 M more instructions,
// callgrind, 3.4 % of the query.
template <class LaneSource>
[[gnu::always_inline]] inline void trace_lanes(const Bvh& bvh, const LaneSource& rays, LanePacket& g, int live,
                                               uint8_t* blocked, uint32_t& last) {
    const auto node_step = [&](uint32_t& ref, int& mask, PacketEntry* stack, int& top) __attribute__((always_inline)) {
        if constexpr (requires { requires LaneSource::exact_on_leaves_only; })
            return descend_to_leaves(bvh.wide[ref], g.p, ref, mask, stack, top);
        else
            return descend(bvh.wide[ref], g.p, ref, mask, stack, top);
    };
    const auto leaf_step = [&](uint32_t leaf, int mask) __attribute__((always_inline)) {
        const int hit = leaf_blocks(bvh.packets[leaf], rays, g, mask);
        if (hit) mark_blocked(hit, blocked), last = leaf;
        return hit;
    };
    walk_lanes(live, node_step, leaf_step);
}

// descend for two packets walking together (trace_pair): `mask` holds packet
// 0's lanes in bits 0-7 and packet 1's in bits 8-15. Each packet keeps its
// own interval cull and exact box test, run only while it has lanes in the
// mask, so every lane meets exactly the children descend gives it alone;
// only the loop, the stack and the visiting order (the first hit lane's
// entry t, packet 0's first) are shared, and the order cannot change an
// answer (occlusion takes any hit).
inline bool descend_pair(const BvhWideNode& n, const RayPacket& p0, const RayPacket& p1, uint32_t& ref, int& mask,
                         PacketEntry* stack, int& top) {
    const int m0 = mask & 0xff, m1 = mask >> packet_size;
    const int keep0 = m0 ? packet_children(n, p0) : 0, keep1 = m1 ? packet_children(n, p1) : 0;
    HitChildren h{stack + top};
    for (int candidates = keep0 | keep1; candidates; candidates &= candidates - 1) {
        const int c = __builtin_ctz(static_cast<unsigned>(candidates));
        __m256 t0 = _mm256_setzero_ps(), t1 = _mm256_setzero_ps();
        const int h0 = keep0 >> c & 1 ? hit_child(n, c, p0, t0) & m0 : 0;
        const int h1 = keep1 >> c & 1 ? hit_child(n, c, p1, t1) & m1 : 0;
        if ((h0 | h1) == 0) continue;
        alignas(32) float t[packet_size];
        _mm256_store_ps(t, h0 ? t0 : t1);
        const float key = t[__builtin_ctz(static_cast<unsigned>(h0 ? h0 : h1))];
        add_child(h, PacketEntry{n.child[c], h0 | h1 << packet_size, key});
    }
    return take_nearest(h, top, ref, mask);
}

// The lanes of packet p (mask m, children `keep` from packet_children) that
// go on to child c in descend_to_leaves: all of m into an interior child,
// those that pass hit_child into a leaf.
inline int lanes_to_child(const BvhWideNode& n, int c, const RayPacket& p, int m, int keep) {
    if (!(keep >> c & 1)) return 0;
    if (!(n.child[c] & bvh_leaf_bit)) return m;
    __m256 tnear;
    return hit_child(n, c, p, tnear) & m;
}

// descend_to_leaves for two packets walking together (trace_pair, rays to
// one point light), the mask as descend_pair's. Each packet with lanes keeps
// its own interval cull and gets exactly the children descend_to_leaves
// gives it alone; the visiting key is packet 0's interval entry t where it
// goes on, else packet 1's (the order cannot change an answer). A packet with
// lanes but no intervals: descend_pair. Always inlined: out of line (g++
// 12's choice) the hard row's query ran 625 M instructions against 611 M.
[[gnu::always_inline]] inline bool descend_to_leaves_pair(const BvhWideNode& n, const RayPacket& p0,
                                                          const RayPacket& p1, uint32_t& ref, int& mask,
                                                          PacketEntry* stack, int& top) {
    const int m0 = mask & 0xff, m1 = mask >> packet_size;
    if ((m0 && !p0.intervals) || (m1 && !p1.intervals)) return descend_pair(n, p0, p1, ref, mask, stack, top);
    __m256 e0 = _mm256_setzero_ps(), e1 = _mm256_setzero_ps();
    const int keep0 = m0 ? packet_children(n, p0, e0) : 0, keep1 = m1 ? packet_children(n, p1, e1) : 0;
    alignas(32) float key0[packet_size], key1[packet_size];
    _mm256_store_ps(key0, e0), _mm256_store_ps(key1, e1);
    HitChildren h{stack + top};
    for (int candidates = keep0 | keep1; candidates; candidates &= candidates - 1) {
        const int c = __builtin_ctz(static_cast<unsigned>(candidates));
        const int h0 = lanes_to_child(n, c, p0, m0, keep0), h1 = lanes_to_child(n, c, p1, m1, keep1);
        if ((h0 | h1) == 0) continue;
        add_child(h, PacketEntry{n.child[c], h0 | h1 << packet_size, h0 ? key0[c] : key1[c]});
    }
    return take_nearest(h, top, ref, mask);
}

// trace_lanes for two packets at once (area-light sample rays of 16
// neighbouring points): one walk with a 16-lane mask (descend_pair), each
// leaf tested on each packet that has lanes there. A packet's lanes meet
// the boxes and leaves they meet alone, so blocked[] is what two calls of
// trace_lanes give. blocked is the batch's (packet k's lanes at g[k].i0).
template <class LaneSource>
[[gnu::always_inline]] inline void trace_pair(const Bvh& bvh, const LaneSource& rays, LanePacket* g, int live,
                                              uint8_t* blocked, uint32_t& last) {
    const auto node_step = [&](uint32_t& ref, int& mask, PacketEntry* stack, int& top) __attribute__((always_inline)) {
        if constexpr (requires { requires LaneSource::exact_on_leaves_only; })
            return descend_to_leaves_pair(bvh.wide[ref], g[0].p, g[1].p, ref, mask, stack, top);
        else
            return descend_pair(bvh.wide[ref], g[0].p, g[1].p, ref, mask, stack, top);
    };
    const auto leaf_step = [&](uint32_t leaf, int mask) __attribute__((always_inline)) {
        int blocked_lanes = 0;
        for (int k = 0; k < 2; ++k) {
            const int want = mask >> (packet_size * k) & 0xff;
            const int hit = want ? leaf_blocks(bvh.packets[leaf], rays, g[k], want) : 0;
            if (hit == 0) continue;
            mark_blocked(hit, blocked + g[k].i0);
            blocked_lanes |= hit << (packet_size * k);
            last = leaf;
        }
        return blocked_lanes;
    };
    walk_lanes(live, node_step, leaf_step);
}

// The lanes of g that the last blocker (leaf `last`) leaves to the tree:
// those that miss its box (hit_child on the box of its triangles) or that it
// does not block. `last` is turned off when it blocks none.
template <class LaneSource>
inline int try_last_blocker(const Bvh& bvh, const LaneSource& rays, LanePacket& g, int live, uint32_t& last,
                            uint32_t& boxed, BvhWideNode& last_box, uint8_t* blocked) {
    if (last == no_packet) return live;
    if (last != boxed) box_of_leaf(bvh.packets[last], last_box), boxed = last;
    __m256 tnear;
    const int reach = hit_child(last_box, 0, g.p, tnear) & live;
    const int hit = reach ? leaf_blocks(bvh.packets[last], rays, g, reach) : 0;
    mark_blocked(hit, blocked + g.i0);
    if (hit == 0) last = no_packet;  // out of that shadow: stop paying for the test
    return live & ~hit;
}

// The batch in packets of 8 consecutive rays; blocked[i] for every i < n (0
// for rays not wanted or that can hit nothing). A packet first tries the
// leaf that blocked the last blocked ray (neighbouring points in a shadow
// are mostly blocked by the same triangles), all 8 rays at once; the rays
// it does not block go down the tree. A packet of which that leaf blocks
// none stops the test until another leaf blocks a ray.
//
// Only the lanes that pass hit_child on the box of that leaf's triangles
// try it: the triangle test alone can find a hit at t < tmax that the
// single query never tests, its box being culled (a short ray ending on a
// triangle: t's rounding error is relative to the triangle's coordinates,
// not to the ray's length; tests/test_bvh_point.cpp's mixed-sign test has
// such rays). A lane that passes that box passes every box on the path to
// the leaf (each contains it, and hit_child is monotonic in the bounds: the
// rounding of P - o, of the products and of the slack is monotonic, and a
// NaN, 0 * inf, leaves the interval as it is, a weaker constraint than
// any number), so the single query reaches the leaf and gets the same
// triangle answers. So the answers do not depend on which leaf blocks a ray
// first.
//
// The packets the last blocker leaves go down the tree two at a time
// (trace_pair: the packet waits for the next one that has rays left, a last
// packet goes alone): the two packets of 16 neighbouring points mostly walk
// the same nodes, and the walk's loop, stack and branches are then paid once
// for both (soft row 0.94 in one-thread CPU time; hard row 0.96-0.97, though
// its query runs 2.7 % more instructions, callgrind). Each lane still meets
// exactly the boxes and leaves it meets alone.
template <class LaneSource>
void occluded_lanes(const Bvh& bvh, const LaneSource& rays, float tmax, size_t n, uint8_t* blocked) {
    std::fill(blocked, blocked + n, uint8_t{0});
    if (bvh.wide.empty() || !(tmax > 0.0f)) return;  // can_hit's tmax > 0, the same for every ray
    uint32_t last = no_packet, boxed = no_packet;
    BvhWideNode last_box{};  // child 0: the box of leaf `boxed`'s triangles
    LanePacket g[2]{};  // zeroed once per batch: g++ 12 cannot see that lanes a packet leaves unloaded are never read
    int waiting = 0;  // the lanes of g[0] that wait for a second packet
    for (size_t i0 = 0; i0 < n; i0 += packet_size) {
        LanePacket& p = g[waiting ? 1 : 0];
        const int live = load_packet(rays, i0, static_cast<int>(std::min<size_t>(packet_size, n - i0)), tmax, p);
        const int rest = live ? try_last_blocker(bvh, rays, p, live, last, boxed, last_box, blocked) : 0;
        if (rest == 0) continue;
        if (waiting == 0) {
            waiting = rest;
        } else {
            trace_pair(bvh, rays, g, waiting | rest << packet_size, blocked, last);
            waiting = 0;
        }
    }
    if (waiting) trace_lanes(bvh, rays, g[0], waiting, blocked + g[0].i0, last);
}

}  // namespace shadelab::lanes
