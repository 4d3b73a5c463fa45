// bvh_point.cpp — batched occlusion of shadow rays that all end at one
// point (a point light), their origins given as x, y, z arrays.
//
// The hard-shadow rays of a block are the batched occlusion query's rays
// with one end point in common: ray i runs from origin i along
// dir = light - origin i to tmax. Given the origins as arrays (the shade
// stage has them so, from offset_ray_origins), the query builds each packet
// of 8 consecutive rays from vector loads and one vector subtraction, tmax
// (and so the box limit) one value for all, instead of reading 32-byte Rays
// the caller wrote. The loop is bvh_lanes.hpp's, shared with the soft-shadow
// rays of bvh_area.cpp: PointRays is its LaneSource, every lane's end the
// light. So blocked[i] is exactly what occluded(bvh, ray i) answers (the
// proof is bvh_lanes.hpp's): dir = light - origin is the IEEE float
// subtraction lane by lane, as glm's in the single query's Ray.
//
// A packet's rays lie in the convex hull of their origins and the light.
// For a packet whose directions keep one sign per axis, packet_children's
// interval cull already leaves out the child boxes beyond the light or
// behind every origin on some axis. A packet with mixed signs on an axis
// (origins on both sides of the light) is culled on that axis by the box of
// its segments (bvh_lanes.hpp's segment_box_intervals), which here is the
// box of its origins and the light: the hull's bounding box.
#include "trace/bvh_lanes.hpp"
#include "trace/bvh_point.hpp"

namespace shadelab {

namespace {

using namespace lanes;

// The query's inputs: ray i runs from (ox, oy, oz)[i] along light - origin
// to tmax, ignoring triangle ignore[i]; only the rays with want[i] > 0
// (want null: all).
struct PointRays {
    // Coherent: the packet's intervals pass few interior children its lanes
    // miss, so each lane is tested exactly only on leaf boxes.
    static constexpr bool exact_on_leaves_only = true;
    const float *ox, *oy, *oz;
    glm::vec3 light;
    float tmax;
    const uint32_t* ignore;
    const int32_t* want;

    // Ray i exactly as the caller's own loop would build it.
    Ray operator[](size_t i) const {
        Ray r;
        r.origin = glm::vec3(ox[i], oy[i], oz[i]);
        r.dir = light - r.origin;
        r.tmax = tmax;
        r.ignore = ignore[i];
        return r;
    }

    // Rays i0 .. i0 + count - 1 into lanes (spare lanes copy ray i0), every
    // end the light.
    int load(size_t i0, int count, __m256 o[3], __m256 e[3], __m256i& ign) const {
        for (int a = 0; a < 3; ++a) e[a] = _mm256_set1_ps(light[a]);
        return load_origins(ox, oy, oz, ignore, want, i0, count, o, ign);
    }
};

}  // namespace

void occluded_to_point(const Bvh& bvh, const float* ox, const float* oy, const float* oz, glm::vec3 light, float tmax,
                       const uint32_t* ignore, const int32_t* want, int n, uint8_t* blocked) {
    if (n <= 0) return;
    occluded_lanes(bvh, PointRays{ox, oy, oz, light, tmax, ignore, want}, tmax, static_cast<size_t>(n), blocked);
}

void occluded_to_point(const Bvh& bvh, const float* ox, const float* oy, const float* oz, glm::vec3 light, float tmax,
                       const uint32_t* ignore, int n, uint8_t* blocked) {
    occluded_to_point(bvh, ox, oy, oz, light, tmax, ignore, nullptr, n, blocked);
}

}  // namespace shadelab
