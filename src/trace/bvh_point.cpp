// bvh_point.cpp — batched occlusion of shadow rays that all end at one
// point (a point light), their origins given as x, y, z arrays.
//
// The hard-shadow rays of a block are the batched occlusion query's rays
// with one end point in common: ray i runs from origin i along
// dir = light - origin i to tmax. Given the origins as arrays (the shade
// stage has them so, from offset_ray_origins), the query builds each ray
// where it needs it, from three loads and three subtractions, instead of
// reading a 32-byte Ray the caller wrote: a packet's lanes are the origins
// gathered lane by lane and dir one vector subtraction, tmax (and so the box
// limit) one value for all. The traversal is bvh_packet.hpp's, the same one
// occluded(bvh, rays, blocked) runs, so blocked[i] is exactly what
// occluded(bvh, ray i) answers: the rays are bit for bit the same (a vector
// subtraction is the IEEE float subtraction lane by lane).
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

namespace shadelab {

namespace {

using namespace packet;

// The rays origin i -> light (occluded_batch's RaySource).
struct PointRays {
    const float *ox, *oy, *oz;
    glm::vec3 light;
    float tmax;
    const uint32_t* ignore;

    // Ray i exactly as the caller's own loop would build it.
    Ray operator[](size_t i) const {
        Ray r;
        r.origin = glm::vec3(ox[i], oy[i], oz[i]);
        r.dir = light - r.origin;
        r.tmax = tmax;
        r.ignore = ignore[i];
        return r;
    }

    // The packet's lanes; spare lanes copy lane 0 (never in a mask). As
    // bvh_packet.cpp's load_lanes for these rays: dir = light - origin lane
    // by lane, 1/dir one vector division, neg the sign bit of dir, the limit
    // tmax * box_slack.
    void load(RayPacket& p) const {
        alignas(32) float org[3][packet_size];
        for (int lane = 0; lane < packet_size; ++lane) {
            const size_t i = p.index[lane < p.count ? lane : 0];
            org[0][lane] = ox[i], org[1][lane] = oy[i], org[2][lane] = oz[i];
        }
        const __m256 one = _mm256_set1_ps(1.0f);
        for (int a = 0; a < 3; ++a) {
            p.org[a] = _mm256_load_ps(org[a]);
            const __m256 d = _mm256_sub_ps(_mm256_set1_ps(light[a]), p.org[a]);
            p.inv_dir[a] = _mm256_div_ps(one, d);
            p.neg[a] = _mm256_castsi256_ps(_mm256_srai_epi32(_mm256_castps_si256(d), 31));
        }
        p.limit_max = tmax * box_slack;
        p.limit = _mm256_set1_ps(p.limit_max);
        load_intervals(p);
    }
};

}  // namespace

void occluded_to_point(const Bvh& bvh, const float* ox, const float* oy, const float* oz, glm::vec3 light, float tmax,
                       const uint32_t* ignore, int n, uint8_t* blocked) {
    if (n <= 0) return;
    occluded_batch(bvh, PointRays{ox, oy, oz, light, tmax, ignore}, static_cast<size_t>(n), blocked);
}

}  // namespace shadelab
