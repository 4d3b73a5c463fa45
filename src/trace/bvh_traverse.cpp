// bvh_traverse.cpp — the single-ray queries over the 8-wide tree, closest
// hit and occlusion (the batched queries are bvh_packet.cpp).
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

// P: what each visited node prefetches before its box test (child_prefetch,
// by the tree's size). A template argument, so that no loop carries a
// branch on it: the query picks one once per ray.
template <ChildPrefetch P>
[[gnu::always_inline]] inline bool closest_wide(const Bvh& bvh, const WideRay& r, float tmax, RayHit& hit) {
    StackEntry stack[sorted_stack_size];
    int top = 0;
    Closest c;
    c.best.t = tmax;
    __m256 limit = _mm256_set1_ps(tmax);  // c.best.t in every lane
    uint32_t ref = 0;
    for (;;) {
        if (ref & bvh_leaf_bit) {
            closest_in_packet(bvh.packets[ref & ~bvh_leaf_bit], r.tri, tmax, c);
            limit = _mm256_set1_ps(c.best.t);
        } else {
            const BvhWideNode& n = bvh.wide[ref];
            if constexpr (P == ChildPrefetch::all) prefetch_children(bvh, n);
            if constexpr (P == ChildPrefetch::leaves) prefetch_leaf_children(bvh, n);
            __m256 tnear;
            const int mask = hit_boxes(n, r, limit, tnear);
            if (mask) {
                // A single hit child (the common case deep in the tree) is
                // followed at once. Of several, the later ones load while
                // the nearest is worked on, and the sort has no branch. The
                // nearest is not prefetched: its box test, next, asks for
                // all four of its lines at once anyway.
                if ((mask & (mask - 1)) == 0) {
                    ref = n.child[__builtin_ctz(static_cast<unsigned>(mask))];
                    continue;
                }
                int nearest;
                ref = push_sorted_children(n, mask, tnear, stack, top, nearest);
                if constexpr (P != ChildPrefetch::all)  // else already on the way
                    for (int m = mask & ~(1 << nearest); m; m &= m - 1)
                        prefetch_ref(bvh, n.child[__builtin_ctz(static_cast<unsigned>(m))]);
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
    const __m256 limit = _mm256_set1_ps(tmax);
    uint32_t ref = 0;
    for (;;) {
        if (ref & bvh_leaf_bit) {
            if (packet_blocks(bvh.packets[ref & ~bvh_leaf_bit], r.tri, tmax)) {
                blocker = ref & ~bvh_leaf_bit;
                return true;
            }
        } else {
            const BvhWideNode& n = bvh.wide[ref];
            __m256 tnear;
            const int mask = hit_boxes(n, r, limit, tnear);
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
    switch (child_prefetch(bvh)) {
        case ChildPrefetch::all: return closest_wide<ChildPrefetch::all>(bvh, r, ray.tmax, hit);
        case ChildPrefetch::leaves: return closest_wide<ChildPrefetch::leaves>(bvh, r, ray.tmax, hit);
        case ChildPrefetch::none: break;
    }
    return closest_wide<ChildPrefetch::none>(bvh, r, ray.tmax, hit);
}

bool occluded(const Bvh& bvh, const Ray& ray) {
    WideRay r;
    uint32_t blocker;
    if (bvh.wide.empty() || !make_wide_ray(ray, r)) return false;
    return occluded_wide(bvh, r, ray.tmax, blocker);
}

}  // namespace shadelab
