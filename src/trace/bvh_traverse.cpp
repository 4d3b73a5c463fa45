// bvh_traverse.cpp — the ray queries over the 4-wide tree: single rays
// and batches of closest-hit rays, single occlusion rays (batched occlusion
// is bvh_packet.cpp).
//
// The box and triangle tests (bvh_simd.hpp) compute, lane by lane, the bits
// the scalar tests compute. The answers then do not depend on the order
// leaves are visited in: closest hit takes the least (t, triangle index),
// occlusion any hit. That is why the wide tree, the near-first child order
// and the batches all give the very answers of the binary traversal.
#include "trace/bvh.hpp"
#include "trace/bvh_simd.hpp"

#include <algorithm>
#include <cmath>

namespace shadelab {

namespace {

using namespace simd;

// The best hit so far of a closest-hit query.
struct Closest {
    bool found = false;
    RayHit best;
};

// Folds a packet's lanes into `c`: the least (t, triangle index) wins, so the
// order of lanes and leaves does not matter. A lane with t == best.t is still
// tested (the tie rule), so the limit after a hit is the next float up.
inline void closest_in_packet(const BvhPacket& p, const WideRay& r, float tmax, Closest& c) {
    const float limit = c.found ? std::nextafter(c.best.t, INFINITY) : tmax;
    const PacketHits h = hit_packet(p, r.tri, limit);
    if (h.mask == 0) return;
    alignas(16) float t[4];
    alignas(32) double v[4], w[4], inv[4];
    _mm_store_ps(t, h.t);
    _mm256_store_pd(v, h.v), _mm256_store_pd(w, h.w), _mm256_store_pd(inv, h.inv_det);
    for (int mask = h.mask; mask; mask &= mask - 1) {
        const int lane = __builtin_ctz(static_cast<unsigned>(mask));
        const uint32_t id = p.id[lane];
        if (c.found && !(t[lane] < c.best.t || (t[lane] == c.best.t && id < c.best.triangle))) continue;
        c.best = {t[lane], id, static_cast<float>(v[lane] * inv[lane]), static_cast<float>(w[lane] * inv[lane])};
        c.found = true;
    }
}

bool closest_wide(const Bvh& bvh, const WideRay& r, float tmax, RayHit& hit) {
    StackEntry stack[stack_size];
    int top = 0;
    Closest c;
    c.best.t = tmax;
    uint32_t ref = 0;
    for (;;) {
        if (ref & bvh_leaf_bit) {
            closest_in_packet(bvh.packets[ref & ~bvh_leaf_bit], r, tmax, c);
        } else {
            const BvhWideNode& n = bvh.wide[ref];
            __m128 tnear;
            const int mask = hit_boxes(n, r, c.best.t, tnear);
            if (mask) {
                ref = push_hit_children(n, mask, tnear, stack, top);
                continue;
            }
        }
        // Entries pushed before a nearer hit was found: the box test against
        // the new limit (its far side already passed).
        for (;;) {
            if (top == 0) {
                if (c.found) hit = c.best;
                return c.found;
            }
            const StackEntry e = stack[--top];
            if (e.tnear <= c.best.t * box_slack) {
                ref = e.ref;
                break;
            }
        }
    }
}

// Occlusion; on a hit, `blocker` is the packet that blocked.
bool occluded_wide(const Bvh& bvh, const WideRay& r, float tmax, uint32_t& blocker) {
    StackEntry stack[stack_size];
    int top = 0;
    uint32_t ref = 0;
    for (;;) {
        if (ref & bvh_leaf_bit) {
            if (packet_blocks(bvh.packets[ref & ~bvh_leaf_bit], r.tri, tmax)) {
                blocker = ref & ~bvh_leaf_bit;
                return true;
            }
        } else {
            const BvhWideNode& n = bvh.wide[ref];
            __m128 tnear;
            const int mask = hit_boxes(n, r, tmax, tnear);
            if (mask) {
                ref = push_hit_children(n, mask, tnear, stack, top);
                continue;
            }
        }
        if (top == 0) return false;
        ref = stack[--top].ref;
    }
}

}  // namespace

bool intersect_closest(const Bvh& bvh, const Ray& ray, RayHit& hit) {
    WideRay r;
    if (bvh.wide.empty() || !make_wide_ray(ray, r)) return false;
    return closest_wide(bvh, r, ray.tmax, hit);
}

bool occluded(const Bvh& bvh, const Ray& ray) {
    WideRay r;
    uint32_t blocker;
    if (bvh.wide.empty() || !make_wide_ray(ray, r)) return false;
    return occluded_wide(bvh, r, ray.tmax, blocker);
}

void intersect_closest(const Bvh& bvh, std::span<const Ray> rays, std::span<RayHit> hits) {
    const size_t n = std::min(rays.size(), hits.size());
    for (size_t i = 0; i < n; ++i) {
        hits[i] = RayHit{};
        WideRay r;
        if (!bvh.wide.empty() && make_wide_ray(rays[i], r)) closest_wide(bvh, r, rays[i].tmax, hits[i]);
    }
}

}  // namespace shadelab
