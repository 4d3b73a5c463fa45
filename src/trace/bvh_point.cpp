// bvh_point.cpp — batched occlusion of shadow rays that all end at one
// point (a point light), their origins given as x, y, z arrays.
//
// The hard-shadow rays of a block are the batched occlusion query's rays
// with one end point in common: ray i runs from origin i along
// dir = light - origin i to tmax. Given the origins as arrays (the shade
// stage has them so, from offset_ray_origins), the query builds each packet
// of 8 consecutive rays from vector loads and one vector subtraction, tmax
// (and so the box limit) one value for all, instead of reading 32-byte Rays
// the caller wrote. The node step is bvh_packet.hpp's (interval cull, 8-ray
// box test: descend), the one occluded(bvh, rays, blocked) runs; the leaf
// test takes the 8 rays at once (bvh_simd.hpp's lanes_blocked), each lane
// computing exactly what hit_packet computes for its ray. So blocked[i] is
// exactly what occluded(bvh, ray i) answers: the rays are bit for bit the
// same (a vector subtraction is the IEEE float subtraction lane by lane),
// they enter every box the single query would, and each triangle test gives
// the one-ray test's answer.
//
// A packet's rays lie in the convex hull of their origins and the light, and
// a node box missing that hull is missed by every ray. For a packet whose
// directions keep one sign per axis, packet_children's interval cull (t in
// [0, tmax] over the packet's origin and 1/dir bounds) already leaves out
// the child boxes beyond the light or behind every origin on some axis,
// which is what a test against the hull's bounding box would add; packets
// with mixed signs (origins on both sides of the light on an axis) get no
// cull before the lane test. A hull cull for those is not made (not measured).
#include "trace/bvh_packet.hpp"
#include "trace/bvh_point.hpp"

namespace shadelab {

namespace {

using namespace packet;

// The query's inputs: ray i runs from (ox, oy, oz)[i] along light - origin
// to tmax, ignoring triangle ignore[i].
struct PointRays {
    const float *ox, *oy, *oz;
    glm::vec3 light;
    float tmax;
    const uint32_t* ignore;
    const int32_t* want;  // null: every ray; else ray i only where want[i] > 0

    // Ray i exactly as the caller's own loop would build it.
    Ray operator[](size_t i) const {
        Ray r;
        r.origin = glm::vec3(ox[i], oy[i], oz[i]);
        r.dir = light - r.origin;
        r.tmax = tmax;
        r.ignore = ignore[i];
        return r;
    }
};

// Eight consecutive rays of the batch, first .. first + 7, as the lanes of
// one packet: the box test's lanes (RayPacket, bvh_packet.hpp's descend
// reads them) and the leaf test's (the shear of every lane, or each lane's
// own TriRay when the lanes pick different axes).
struct PointPacket {
    RayPacket p;
    ShearLanes shear;
    bool shared_axes = false;
    float tmax = 0.0f;
};

// The lanes (bits) that watertight::can_hit passes: finite origin and direction, a nonzero direction (tmax > 0 is
// checked once for the batch). One 8-lane test instead of one per Ray.
int can_hit_lanes(const __m256 o[3], const __m256 d[3]) {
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

// The lanes whose want is > 0.
int want_lanes(__m256i want) {
    return _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(want, _mm256_setzero_si256())));
}

// Loads rays i0 .. i0 + count - 1 (count <= 8) into g and returns the lanes
// that are wanted and can hit something. Other lanes copy the first of those, so that the
// packet's intervals and the shared-axes test see only rays of the batch;
// they are in no mask. The lanes are PointRays[i]'s numbers (dir = light -
// origin is the IEEE subtraction lane by lane, 1/dir one vector division,
// neg the sign bit), as bvh_packet.cpp's load_lanes makes them from Rays.
int load_packet(const PointRays& rays, size_t i0, int count, PointPacket& g) {
    __m256 o[3], d[3];
    __m256i ignore;
    int selected = (1 << count) - 1;
    if (count == packet_size) {  // the common case: 8 rays straight from the arrays
        o[0] = _mm256_loadu_ps(rays.ox + i0), o[1] = _mm256_loadu_ps(rays.oy + i0), o[2] = _mm256_loadu_ps(rays.oz + i0);
        ignore = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rays.ignore + i0));
        if (rays.want) selected = want_lanes(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(rays.want + i0)));
    } else {
        alignas(32) float org[3][packet_size];
        alignas(32) int32_t ign[packet_size], want[packet_size];
        for (int lane = 0; lane < packet_size; ++lane) {
            const size_t i = i0 + static_cast<size_t>(lane < count ? lane : 0);
            org[0][lane] = rays.ox[i], org[1][lane] = rays.oy[i], org[2][lane] = rays.oz[i];
            ign[lane] = static_cast<int32_t>(rays.ignore[i]);
            want[lane] = rays.want ? rays.want[i] : 1;
        }
        for (int a = 0; a < 3; ++a) o[a] = _mm256_load_ps(org[a]);
        ignore = _mm256_load_si256(reinterpret_cast<const __m256i*>(ign));
        selected &= want_lanes(_mm256_load_si256(reinterpret_cast<const __m256i*>(want)));
    }
    for (int a = 0; a < 3; ++a) d[a] = _mm256_sub_ps(_mm256_set1_ps(rays.light[a]), o[a]);
    const int valid = can_hit_lanes(o, d) & selected;
    if (valid == 0) return 0;
    const __m256i first = _mm256_set1_epi32(__builtin_ctz(static_cast<unsigned>(valid)));
    const __m256i lane_bits = _mm256_and_si256(_mm256_set1_epi32(valid), _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128));
    const __m256 keep = _mm256_castsi256_ps(_mm256_cmpgt_epi32(lane_bits, _mm256_setzero_si256()));
    RayPacket& p = g.p;
    for (int a = 0; a < 3; ++a) {
        o[a] = _mm256_blendv_ps(_mm256_permutevar8x32_ps(o[a], first), o[a], keep);
        d[a] = _mm256_blendv_ps(_mm256_permutevar8x32_ps(d[a], first), d[a], keep);
        p.org[a] = o[a];
        p.inv_dir[a] = _mm256_div_ps(_mm256_set1_ps(1.0f), d[a]);
        p.neg[a] = _mm256_castsi256_ps(_mm256_srai_epi32(_mm256_castps_si256(d[a]), 31));
    }
    p.limit_max = rays.tmax * box_slack;
    p.limit = _mm256_set1_ps(p.limit_max);
    load_intervals(p);
    g.tmax = rays.tmax;
    g.shared_axes = make_shear_lanes(o, d, ignore, g.shear);
    if (!g.shared_axes)
        for (int m = valid; m; m &= m - 1) {
            const int lane = __builtin_ctz(static_cast<unsigned>(m));
            make_tri_ray(rays[i0 + static_cast<size_t>(lane)], p.one[lane]);
        }
    return valid;
}

// The lanes of `want` that the leaf blocks: all 8 rays at once when they
// share their axes, else ray by ray (hit_packet, as the single query).
int leaf_blocks(const BvhPacket& leaf, const PointPacket& g, int want) {
    if (g.shared_axes) return lanes_blocked(leaf, g.shear, g.tmax, want);
    int blocked = 0;
    for (int m = want; m; m &= m - 1) {
        const int lane = __builtin_ctz(static_cast<unsigned>(m));
        if (packet_blocks(leaf, g.p.one[lane], g.tmax)) blocked |= 1 << lane;
    }
    return blocked;
}

void mark_blocked(int lanes, uint8_t* blocked) {
    for (; lanes; lanes &= lanes - 1) blocked[__builtin_ctz(static_cast<unsigned>(lanes))] = 1;
}

// Traces the `live` lanes of the packet down the tree (bvh_packet.hpp's
// trace_packet with the 8-ray leaf test); blocked rays get blocked[lane] = 1
// and `last` = the leaf that blocked them.
void trace_lanes(const Bvh& bvh, const PointPacket& g, int live, uint8_t* blocked, uint32_t& last) {
    PacketEntry stack[stack_size];
    int top = 0;
    uint32_t ref = 0;
    int mask = live;
    for (;;) {
        mask &= live;
        if (mask && !(ref & bvh_leaf_bit)) {
            if (descend(bvh.wide[ref], g.p, ref, mask, stack, top)) continue;
        } else if (mask) {
            const uint32_t leaf = ref & ~bvh_leaf_bit;
            const int hit = leaf_blocks(bvh.packets[leaf], g, mask);
            if (hit) {
                mark_blocked(hit, blocked);
                live &= ~hit;
                last = leaf;
                if (live == 0) return;
            }
        }
        if (top == 0) return;
        --top;
        ref = stack[top].ref, mask = stack[top].mask;
    }
}

}  // namespace

// The batch in packets of 8 consecutive rays. A packet first tries the
// leaf that blocked the last blocked ray (neighbouring points in a shadow
// are mostly blocked by the same triangles), all 8 rays at once; the rays
// it does not block go down the tree. A packet of which that leaf blocks
// none stops the test until another leaf blocks a ray. The answers do not
// depend on which leaf blocks a ray first.
void occluded_to_point(const Bvh& bvh, const float* ox, const float* oy, const float* oz, glm::vec3 light, float tmax,
                       const uint32_t* ignore, const int32_t* want, int n, uint8_t* blocked) {
    if (n <= 0) return;
    const auto count = static_cast<size_t>(n);
    std::fill(blocked, blocked + count, uint8_t{0});
    if (bvh.wide.empty() || !(tmax > 0.0f)) return;  // can_hit's tmax > 0, the same for every ray
    const PointRays rays{ox, oy, oz, light, tmax, ignore, want};
    uint32_t last = no_packet;
    PointPacket g;
    for (size_t i0 = 0; i0 < count; i0 += packet_size) {
        const int live = load_packet(rays, i0, static_cast<int>(std::min<size_t>(packet_size, count - i0)), g);
        if (live == 0) continue;
        int rest = live;
        if (last != no_packet) {
            const int hit = leaf_blocks(bvh.packets[last], g, live);
            mark_blocked(hit, blocked + i0);
            rest &= ~hit;
            if (hit == 0) last = no_packet;  // out of that shadow: stop paying for the test
        }
        if (rest) trace_lanes(bvh, g, rest, blocked + i0, last);
    }
}

void occluded_to_point(const Bvh& bvh, const float* ox, const float* oy, const float* oz, glm::vec3 light, float tmax,
                       const uint32_t* ignore, int n, uint8_t* blocked) {
    occluded_to_point(bvh, ox, oy, oz, light, tmax, ignore, nullptr, n, blocked);
}

}  // namespace shadelab
