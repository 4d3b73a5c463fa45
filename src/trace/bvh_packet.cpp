// bvh_packet.cpp — the batched queries: shadow rays (occlusion) and
// closest-hit rays traced 8 at a time.
//
// The rays of a batch are cut, in order, into packets of 8. A packet walks
// the wide tree once for all its rays (Wald, Slusallek, Benthin & Wagner
// 2001, "Interactive rendering with coherent ray tracing"): at a node each
// child box that the packet as a whole may meet (packet_children, one
// interval pass over the node's 8 children) is slab-tested against all 8
// rays in one AVX2 pass, and a child is entered with the mask of the rays
// that meet it; at a leaf each of those
// rays is tested on the leaf's 4 triangles (bvh_simd.hpp's hit_packet). A
// blocked ray drops out of every mask. Shadow rays of neighbouring points to
// one light go down nearly the same paths, so one node fetch and one branch
// serve up to 8 rays.
//
// Identical answers: a ray's box test is the scalar slab test lane by lane
// (per ray the near slab is picked by the sign of its own direction, with a
// blend), so a ray enters every box its single query would, maybe a few
// more (the union over the packet); and "blocked" means some triangle hit
// with 0 < t < tmax, whichever leaf finds it first. Closest hit: each lane
// keeps its own best hit and its own box limit (best t times the slack, as
// the single query's), and the least (t, triangle index) wins whatever the
// order leaves are visited in, so the extra boxes change no answer.
//
// The packet, its node step and the occlusion traversal are in
// bvh_packet.hpp, shared with occluded_to_point (bvh_point.cpp, rays to one
// point from origin arrays); this file holds the Ray-span sources.
#include "trace/bvh_packet.hpp"

#include <algorithm>
#include <cmath>

namespace shadelab {

namespace {

using namespace packet;

// The lane arrays of the packet's rays; spare lanes copy lane 0 (they are
// never in a mask). The rays are copied into lanes first and the lane
// arithmetic done 8 at a time: 1/dir is one vector division (the IEEE
// quotient of each lane, as the scalar 1.0f / dir), neg the sign bit spread
// over the lane (std::signbit), the limit one float product per lane.
// `dirs`, when given, receives the directions lane by lane.
void load_lanes(RayPacket& p, std::span<const Ray> rays, __m256* dirs = nullptr) {
    alignas(32) float org[3][packet_size], dir[3][packet_size], tmax[packet_size];
    for (int lane = 0; lane < packet_size; ++lane) {
        const Ray& r = rays[p.index[lane < p.count ? lane : 0]];
        for (int a = 0; a < 3; ++a) org[a][lane] = r.origin[a], dir[a][lane] = r.dir[a];
        tmax[lane] = r.tmax;
    }
    const __m256 one = _mm256_set1_ps(1.0f);
    for (int a = 0; a < 3; ++a) {
        const __m256 d = _mm256_load_ps(dir[a]);
        if (dirs) dirs[a] = d;
        p.org[a] = _mm256_load_ps(org[a]);
        p.inv_dir[a] = _mm256_div_ps(one, d);
        p.neg[a] = _mm256_castsi256_ps(_mm256_srai_epi32(_mm256_castps_si256(d), 31));
    }
    p.limit = _mm256_mul_ps(_mm256_load_ps(tmax), _mm256_set1_ps(box_slack));
    p.limit_max = lane_max(p.limit);
    load_intervals(p);
}

// The batch's rays as Ray structs (occluded_batch's RaySource).
struct SpanRays {
    std::span<const Ray> rays;
    const Ray& operator[](size_t i) const { return rays[i]; }
    void load(RayPacket& p) const { load_lanes(p, rays); }
};

// The packet's walk down the tree for closest hits: every lane in the mask
// is tested on each leaf reached (leaf_test(leaf, mask) returns the lanes
// whose best hit changed), and a lane that finds a nearer hit narrows its
// own box limit (lane `limit`, best t times the slack, as the single
// query's), so the boxes behind it drop out for that ray. `best_t` gives a
// lane's best t. The packet has intervals (trace_closest_packet).
//
// The node step is descend_to_leaves: the exact 8-ray box test only on
// leaves' boxes. In the glass frame 93 % of the interior children it was run
// on kept every lane of the mask (and only 3.4 % of the lanes dropped out),
// so it was mostly paid for nothing. A lane still tests a leaf only when its
// own hit_child passes on that leaf's box with its current limit, which
// means it passes every box on the path (each contains the leaf's box;
// hit_child is monotonic in the bounds): the lanes reach no leaf the
// per-node exact test would not let them reach at that limit, and the
// least (t, triangle index) is the same whatever the order.
//
// A popped entry keeps only the lanes whose limit its key reaches. The key
// is packet_children's interval entry t, a lower bound of every lane's own
// entry t on that box, and on every box inside it (the near planes are
// further on): a lane whose limit is below it would fail its own box test
// there and below (the single query's cull on pop, e.tnear <= best t *
// slack), so dropping it changes nothing. An entry with no lane left is
// skipped (8 % of the pops in the glass frame, a fifth of them leaves).
template <class LeafTest, class BestT>
void walk_closest(const Bvh& bvh, RayPacket& p, LeafTest&& leaf_test, BestT&& best_t) {
    alignas(32) float limit[packet_size];
    _mm256_store_ps(limit, p.limit);
    PacketEntry stack[sorted_stack_size];
    int top = 0;
    uint32_t ref = 0;
    int mask = (1 << p.count) - 1;
    for (;;) {
        if (!(ref & bvh_leaf_bit)) {
            if (descend_to_leaves(bvh.wide[ref], p, ref, mask, stack, top)) continue;
        } else if (const int changed = leaf_test(bvh.packets[ref & ~bvh_leaf_bit], mask)) {
            for (int m = changed; m; m &= m - 1) {
                const int lane = __builtin_ctz(static_cast<unsigned>(m));
                limit[lane] = best_t(lane) * box_slack;
            }
            p.limit = _mm256_load_ps(limit);
            p.limit_max = *std::max_element(limit, limit + packet_size);
        }
        do {
            if (top == 0) return;
            --top;
            ref = stack[top].ref;
            mask = stack[top].mask & _mm256_movemask_ps(_mm256_cmp_ps(_mm256_set1_ps(stack[top].key), p.limit, _CMP_LE_OQ));
        } while (mask == 0);
    }
}

// The packet's closest hits into hits[index], each lane's leaf test on its
// own (closest_in_packet with the lane's TriRay): for rays that do not
// share make_shear's axes.
void closest_lane_by_lane(const Bvh& bvh, std::span<const Ray> rays, RayPacket& p, std::span<RayHit> hits) {
    for (int lane = 0; lane < p.count; ++lane) make_tri_ray(rays[p.index[lane]], p.one[lane]);  // they can hit
    Closest best[packet_size];
    const auto leaf_test = [&](const BvhPacket& leaf, int mask) {
        int changed = 0;
        for (int m = mask; m; m &= m - 1) {
            const int lane = __builtin_ctz(static_cast<unsigned>(m));
            const RayHit before = best[lane].best;
            closest_in_packet(leaf, p.one[lane], p.tmax[lane], best[lane]);
            if (best[lane].found && (before.t != best[lane].best.t || before.triangle != best[lane].best.triangle))
                changed |= 1 << lane;
        }
        return changed;
    };
    walk_closest(bvh, p, leaf_test, [&](int lane) { return best[lane].best.t; });
    for (int lane = 0; lane < p.count; ++lane)
        if (best[lane].found) hits[p.index[lane]] = best[lane].best;
}

// The same for rays that share the axes: each leaf tests the 8 rays at once,
// triangle by triangle (closest_in_lanes, bvh_simd.hpp), with the same
// answers lane for lane.
void closest_lanes_together(const Bvh& bvh, RayPacket& p, const ShearLanes& lanes, std::span<RayHit> hits) {
    alignas(32) float tmax[packet_size];
    std::copy(p.tmax, p.tmax + p.count, tmax);
    std::fill(tmax + p.count, tmax + packet_size, p.tmax[0]);
    LaneClosest c{_mm256_load_ps(tmax), _mm256_setzero_ps(), _mm256_setzero_ps(),
                  _mm256_set1_epi32(static_cast<int>(no_triangle)), _mm256_setzero_si256()};
    alignas(32) float best_t[packet_size];
    const auto leaf_test = [&](const BvhPacket& leaf, int mask) {
        const int changed = closest_in_lanes(leaf, lanes, mask, c);
        if (changed) _mm256_store_ps(best_t, c.t);
        return changed;
    };
    walk_closest(bvh, p, leaf_test, [&](int lane) { return best_t[lane]; });
    alignas(32) float t[packet_size], b1[packet_size], b2[packet_size];
    alignas(32) uint32_t id[packet_size];
    _mm256_store_ps(t, c.t), _mm256_store_ps(b1, c.b1), _mm256_store_ps(b2, c.b2);
    _mm256_store_si256(reinterpret_cast<__m256i*>(id), c.id);
    const int found = _mm256_movemask_ps(_mm256_castsi256_ps(c.found));
    for (int lane = 0; lane < p.count; ++lane)
        if (found >> lane & 1) hits[p.index[lane]] = RayHit{t[lane], id[lane], b1[lane], b2[lane]};
}

// Rays that go different ways (directions of different signs on an axis:
// no intervals) share few boxes, and a packet of them costs more than its
// rays do one by one; they are traced by the single query, which gives the
// same answers by definition (and is the one the batch must equal).
void trace_closest_packet(const Bvh& bvh, std::span<const Ray> rays, RayPacket& p, std::span<RayHit> hits) {
    __m256 dir[3];
    load_lanes(p, rays, dir);
    if (!p.intervals) {
        for (int lane = 0; lane < p.count; ++lane) intersect_closest(bvh, rays[p.index[lane]], hits[p.index[lane]]);
        return;
    }
    alignas(32) uint32_t ignore[packet_size];
    for (int lane = 0; lane < packet_size; ++lane) ignore[lane] = rays[p.index[lane < p.count ? lane : 0]].ignore;
    ShearLanes lanes;
    if (make_shear_lanes(p.org, dir, _mm256_load_si256(reinterpret_cast<const __m256i*>(ignore)), lanes))
        closest_lanes_together(bvh, p, lanes, hits);
    else
        closest_lane_by_lane(bvh, rays, p, hits);
}

}  // namespace

// Rays that can hit nothing are left out; the rest go into packets in order.
void intersect_closest(const Bvh& bvh, std::span<const Ray> rays, std::span<RayHit> hits) {
    const size_t n = std::min(rays.size(), hits.size());
    std::fill(hits.begin(), hits.begin() + static_cast<std::ptrdiff_t>(n), RayHit{});
    if (bvh.wide.empty()) return;
    RayPacket p;
    for (size_t i = 0; i < n; ++i) {
        // make_tri_ray's rule; the lanes' TriRays are made only where a
        // packet's leaf test needs them (closest_lane_by_lane).
        if (!can_hit_lanes(load_origin(rays[i]), load_dir(rays[i]), rays[i].tmax)) continue;
        p.tmax[p.count] = rays[i].tmax;
        p.index[p.count++] = i;
        if (p.count < packet_size) continue;
        trace_closest_packet(bvh, rays, p, hits);
        p.count = 0;
    }
    if (p.count > 0) trace_closest_packet(bvh, rays, p, hits);
}

// Each ray first tries the leaf that blocked the last blocked ray (shadow
// rays of neighbouring points are mostly blocked by the same triangles) until
// one ray gets past it; the rest go into packets (bvh_packet.hpp).
void occluded(const Bvh& bvh, std::span<const Ray> rays, std::span<uint8_t> blocked) {
    occluded_batch(bvh, SpanRays{rays}, std::min(rays.size(), blocked.size()), blocked.data());
}

}  // namespace shadelab
