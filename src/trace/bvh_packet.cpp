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
#include <cstddef>

namespace shadelab {

namespace {

using namespace packet;

// Eight rays as lanes, one vector per field. A Ray is 32 bytes (origin,
// dir, tmax, ignore), so 8 of them are 8 rows of 8 floats, and the lanes are
// their transpose: 24 shuffles, where copying the fields one by one into
// lane arrays took about 40 % of the packet's set-up. Bits are only moved.
struct RayLanes {
    __m256 org[3], dir[3], tmax;
    __m256i ignore;
};
static_assert(sizeof(Ray) == 32 && offsetof(Ray, ignore) == 28, "Ray is 8 floats: origin, dir, tmax, ignore");
inline __m256 ray_row(const Ray& r) { return _mm256_loadu_ps(&r.origin.x); }

// The 8 x 8 transpose of the rows (Intel's unpack, shuffle, permute2f128 form).
RayLanes transpose_rays(const __m256 row[packet_size]) {
    __m256 t[8], u[8];
    for (int k = 0; k < 8; k += 2) t[k] = _mm256_unpacklo_ps(row[k], row[k + 1]), t[k + 1] = _mm256_unpackhi_ps(row[k], row[k + 1]);
    for (int k = 0; k < 8; k += 4) {
        u[k] = _mm256_shuffle_ps(t[k], t[k + 2], 0x44), u[k + 1] = _mm256_shuffle_ps(t[k], t[k + 2], 0xEE);
        u[k + 2] = _mm256_shuffle_ps(t[k + 1], t[k + 3], 0x44), u[k + 3] = _mm256_shuffle_ps(t[k + 1], t[k + 3], 0xEE);
    }
    // u[k] (k < 4) holds field k of rays 0-3 in its low half and field k + 4 in its high half; u[k + 4] rays 4-7.
    RayLanes l;
    __m256 field[8];
    for (int k = 0; k < 4; ++k)
        field[k] = _mm256_permute2f128_ps(u[k], u[k + 4], 0x20), field[k + 4] = _mm256_permute2f128_ps(u[k], u[k + 4], 0x31);
    for (int a = 0; a < 3; ++a) l.org[a] = field[a], l.dir[a] = field[3 + a];
    l.tmax = field[6], l.ignore = _mm256_castps_si256(field[7]);
    return l;
}

// The packet's rays (p.index) as lanes; spare lanes copy lane 0 (they are
// never in a mask).
RayLanes gather_lanes(const RayPacket& p, std::span<const Ray> rays) {
    __m256 row[packet_size];
    for (int lane = 0; lane < packet_size; ++lane) row[lane] = ray_row(rays[p.index[lane < p.count ? lane : 0]]);
    return transpose_rays(row);
}

// watertight::can_hit (can_hit_lanes' rule) on 8 rays at once: the lanes
// with origin and dir finite, some |dir| > 0 and tmax > 0.
int can_hit_mask(const RayLanes& l) {
    const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 inf = _mm256_set1_ps(INFINITY), zero = _mm256_setzero_ps();
    __m256 ok = _mm256_cmp_ps(l.tmax, zero, _CMP_GT_OQ), moving = zero;
    for (int a = 0; a < 3; ++a) {
        const __m256 ad = _mm256_and_ps(l.dir[a], abs_mask);
        ok = _mm256_and_ps(ok, _mm256_and_ps(_mm256_cmp_ps(_mm256_and_ps(l.org[a], abs_mask), inf, _CMP_LT_OQ),
                                             _mm256_cmp_ps(ad, inf, _CMP_LT_OQ)));
        moving = _mm256_or_ps(moving, _mm256_cmp_ps(ad, zero, _CMP_GT_OQ));
    }
    return _mm256_movemask_ps(_mm256_and_ps(ok, moving));
}

// The packet's box lanes from its rays' lanes, 8 at a time: 1/dir is one
// vector division (the IEEE quotient of each lane, as the scalar 1.0f /
// dir), neg the sign bit spread over the lane (std::signbit), the limit one
// float product per lane; p.tmax gets the rays' tmax.
void set_lanes(RayPacket& p, const RayLanes& l) {
    const __m256 one = _mm256_set1_ps(1.0f);
    for (int a = 0; a < 3; ++a) {
        p.org[a] = l.org[a];
        p.inv_dir[a] = _mm256_div_ps(one, l.dir[a]);
        p.neg[a] = _mm256_castsi256_ps(_mm256_srai_epi32(_mm256_castps_si256(l.dir[a]), 31));
    }
    _mm256_storeu_ps(p.tmax, l.tmax);
    p.limit = _mm256_mul_ps(l.tmax, _mm256_set1_ps(box_slack));
    p.limit_max = lane_max(p.limit);
    load_intervals(p);
}

void load_lanes(RayPacket& p, std::span<const Ray> rays) { set_lanes(p, gather_lanes(p, rays)); }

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
// query's), so the boxes behind it drop out for that ray. `limits(changed)`
// gives the lanes' new limits after a leaf changed the best hits of the
// lanes `changed`. The packet has intervals (trace_closest_packet).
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
template <class LeafTest, class Limits>
void walk_closest(const Bvh& bvh, RayPacket& p, LeafTest&& leaf_test, Limits&& limits) {
    PacketEntry stack[sorted_stack_size];
    int top = 0;
    uint32_t ref = 0;
    int mask = (1 << p.count) - 1;
    for (;;) {
        if (!(ref & bvh_leaf_bit)) {
            if (descend_to_leaves(bvh.wide[ref], p, ref, mask, stack, top)) continue;
        } else if (const int changed = leaf_test(bvh.packets[ref & ~bvh_leaf_bit], mask)) {
            p.limit = limits(changed);
            p.limit_max = lane_max(p.limit);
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
    alignas(32) float limit[packet_size];
    _mm256_store_ps(limit, p.limit);
    const auto limits = [&](int changed) {
        for (int m = changed; m; m &= m - 1) {
            const int lane = __builtin_ctz(static_cast<unsigned>(m));
            limit[lane] = best[lane].best.t * box_slack;
        }
        return _mm256_load_ps(limit);
    };
    walk_closest(bvh, p, leaf_test, limits);
    for (int lane = 0; lane < p.count; ++lane)
        if (best[lane].found) hits[p.index[lane]] = best[lane].best;
}

// The same for rays that share the axes: each leaf tests the 8 rays at once,
// triangle by triangle (closest_in_lanes, bvh_simd.hpp), with the same
// answers lane for lane.
void closest_lanes_together(const Bvh& bvh, RayPacket& p, const ShearLanes& lanes, __m256 tmax, std::span<RayHit> hits) {
    LaneClosest c{tmax, _mm256_setzero_ps(), _mm256_setzero_ps(),
                  _mm256_set1_epi32(static_cast<int>(no_triangle)), _mm256_setzero_si256()};
    const auto leaf_test = [&](const BvhPacket& leaf, int mask) { return closest_in_lanes(leaf, lanes, mask, c); };
    // Every lane's limit is its c.t times the slack: a lane's best t once
    // it has a hit, its tmax before (and a spare lane's is lane 0's tmax, as
    // set_lanes made it), so one product makes them all.
    const auto limits = [&](int) { return _mm256_mul_ps(c.t, _mm256_set1_ps(box_slack)); };
    walk_closest(bvh, p, leaf_test, limits);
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
void trace_closest_packet(const Bvh& bvh, std::span<const Ray> rays, RayPacket& p, const RayLanes& l,
                          std::span<RayHit> hits) {
    set_lanes(p, l);
    if (!p.intervals) {
        for (int lane = 0; lane < p.count; ++lane) intersect_closest(bvh, rays[p.index[lane]], hits[p.index[lane]]);
        return;
    }
    ShearLanes lanes;
    if (make_shear_lanes(p.org, l.dir, l.ignore, lanes))
        closest_lanes_together(bvh, p, lanes, l.tmax, hits);
    else
        closest_lane_by_lane(bvh, rays, p, hits);
}

}  // namespace

// Rays that can hit nothing are left out; the rest go into packets in order.
// Eight rays in a row that can all hit are a packet as they are, tested and
// set up in lanes (most batches: the renderer's rays can all hit); after a
// ray that cannot, the rays are taken one by one until the packet is full.
void intersect_closest(const Bvh& bvh, std::span<const Ray> rays, std::span<RayHit> hits) {
    const size_t n = std::min(rays.size(), hits.size());
    std::fill(hits.begin(), hits.begin() + static_cast<std::ptrdiff_t>(n), RayHit{});
    if (bvh.wide.empty()) return;
    RayPacket p;
    for (size_t i = 0; i < n;) {
        if (p.count == 0 && n - i >= packet_size) {
            __m256 row[packet_size];
            for (int lane = 0; lane < packet_size; ++lane) row[lane] = ray_row(rays[i + static_cast<size_t>(lane)]);
            const RayLanes l = transpose_rays(row);
            if (can_hit_mask(l) == 0xff) {
                for (int lane = 0; lane < packet_size; ++lane) p.index[lane] = i + static_cast<size_t>(lane);
                p.count = packet_size;
                trace_closest_packet(bvh, rays, p, l, hits);
                p.count = 0, i += packet_size;
                continue;
            }
        }
        // make_tri_ray's rule; the lanes' TriRays are made only where a
        // packet's leaf test needs them (closest_lane_by_lane).
        if (can_hit_lanes(load_origin(rays[i]), load_dir(rays[i]), rays[i].tmax)) p.index[p.count++] = i;
        ++i;
        if (p.count < packet_size) continue;
        trace_closest_packet(bvh, rays, p, gather_lanes(p, rays), hits);
        p.count = 0;
    }
    if (p.count > 0) trace_closest_packet(bvh, rays, p, gather_lanes(p, rays), hits);
}

// Each ray first tries the leaf that blocked the last blocked ray (shadow
// rays of neighbouring points are mostly blocked by the same triangles) until
// one ray gets past it; the rest go into packets (bvh_packet.hpp).
void occluded(const Bvh& bvh, std::span<const Ray> rays, std::span<uint8_t> blocked) {
    occluded_batch(bvh, SpanRays{rays}, std::min(rays.size(), blocked.size()), blocked.data());
}

}  // namespace shadelab
