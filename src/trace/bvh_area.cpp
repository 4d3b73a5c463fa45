// bvh_area.cpp — batched occlusion of the shadow rays of area-light samples,
// origins and end points given as arrays.
//
// A soft shadow sends, for sample j of a block, one ray from each point to
// its own sample on the light (shade/direct_light.cpp). The rays of
// neighbouring points end at different points of one small light, so they
// run nearly side by side: a packet of 8 of them goes down the tree as the
// hard-shadow rays to a point light do (bvh_lanes.hpp, after bvh_point.cpp):
// the lanes loaded from the arrays (dir = end - origin one vector
// subtraction, the IEEE float subtraction lane by lane, as glm's), the
// last blocker tried once per packet for all 8 rays, and each leaf tested on
// the 8 rays at once. Before that, the rays went through bvh_packet.hpp's
// occluded_batch, which made a sheared ray (3 divisions) per ray for the
// last-blocker test and per ray and leaf reached, and read each end point
// through the ray's slot.
//
// Two sources: the block's own arrays, ray k from origin k to sample k with
// a selection (the common case: no gathering at all), and gathered origins
// with the slot of the sample each ray ends at (the few rays that leave
// from the other side of the surface, and the earlier interface).
#include "trace/bvh_area.hpp"
#include "trace/bvh_lanes.hpp"

namespace shadelab {

namespace {

using namespace lanes;

// Ray i is Ray{origin, end - origin, tmax, ignore[i]}, origin i and end
// k = slot ? slot[i] : i; only the rays with want[i] > 0 (want null: all).
struct SampleRays {
    const float *ox, *oy, *oz;
    const int* slot;
    const float *ex, *ey, *ez;
    float tmax;
    const uint32_t* ignore;
    const int32_t* want;

    size_t end_of(size_t i) const { return slot ? static_cast<size_t>(slot[i]) : i; }

    // Ray i exactly as the caller's own loop would build it.
    Ray operator[](size_t i) const {
        const size_t k = end_of(i);
        Ray r;
        r.origin = glm::vec3(ox[i], oy[i], oz[i]);
        r.dir = glm::vec3(ex[k], ey[k], ez[k]) - r.origin;
        r.tmax = tmax;
        r.ignore = ignore[i];
        return r;
    }

    // Rays i0 .. i0 + count - 1 into lanes (spare lanes copy ray i0); the
    // ends of eight consecutive rays without slots straight from the arrays.
    int load(size_t i0, int count, __m256 o[3], __m256 e[3], __m256i& ign) const {
        if (count == packet_size && !slot) {
            e[0] = _mm256_loadu_ps(ex + i0), e[1] = _mm256_loadu_ps(ey + i0), e[2] = _mm256_loadu_ps(ez + i0);
        } else {
            alignas(32) float end[3][packet_size];
            for (int lane = 0; lane < packet_size; ++lane) {
                const size_t k = end_of(i0 + static_cast<size_t>(lane < count ? lane : 0));
                end[0][lane] = ex[k], end[1][lane] = ey[k], end[2][lane] = ez[k];
            }
            for (int a = 0; a < 3; ++a) e[a] = _mm256_load_ps(end[a]);
        }
        return load_origins(ox, oy, oz, ignore, want, i0, count, o, ign);
    }
};

}  // namespace

void occluded_to_samples(const Bvh& bvh, const float* ox, const float* oy, const float* oz, const int* slot,
                         const float* ex, const float* ey, const float* ez, float tmax, const uint32_t* ignore, int n,
                         uint8_t* blocked) {
    if (n <= 0) return;
    occluded_lanes(bvh, SampleRays{ox, oy, oz, slot, ex, ey, ez, tmax, ignore, nullptr}, tmax,
                   static_cast<size_t>(n), blocked);
}

void occluded_to_samples(const Bvh& bvh, const float* ox, const float* oy, const float* oz, const float* ex,
                         const float* ey, const float* ez, float tmax, const uint32_t* ignore, const int32_t* want,
                         int n, uint8_t* blocked) {
    if (n <= 0) return;
    occluded_lanes(bvh, SampleRays{ox, oy, oz, nullptr, ex, ey, ez, tmax, ignore, want}, tmax,
                   static_cast<size_t>(n), blocked);
}

}  // namespace shadelab
