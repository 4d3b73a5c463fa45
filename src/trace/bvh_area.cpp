// bvh_area.cpp — batched occlusion of the shadow rays of area-light samples,
// origins and end points given as arrays.
//
// A soft shadow sends, for sample j of a block, one ray from each point to
// its own sample on the light (shade/direct_light.cpp). Gathered as Ray
// structs for the span query, each ray was written (32 bytes) and then read
// back lane by lane and transposed into the packet (bvh_packet.cpp's
// load_lanes). Here the shade stage gathers only the origin and the ignored
// triangle of each ray (the origin is the block's, or the offset to the
// other side, per ray) and the block slot it belongs to; the end point is
// read from the sample arrays at that slot. A packet's lanes are made from
// the arrays: dir = end - origin one vector subtraction (the IEEE float
// subtraction lane by lane, as glm's), 1/dir one vector division, one tmax
// and one box limit for all. The traversal is bvh_packet.hpp's, the one
// occluded(bvh, rays, blocked) runs, so blocked[i] is exactly what
// occluded(bvh, ray i) answers.
#include "trace/bvh_area.hpp"
#include "trace/bvh_packet.hpp"

namespace shadelab {

namespace {

using namespace packet;

// The rays origin i -> end(slot[i]) (occluded_batch's RaySource).
struct SampleRays {
    const float *ox, *oy, *oz;
    const int* slot;
    const float *ex, *ey, *ez;
    float tmax;
    const uint32_t* ignore;

    // Ray i exactly as the caller's own loop would build it.
    Ray operator[](size_t i) const {
        const auto k = static_cast<size_t>(slot[i]);
        Ray r;
        r.origin = glm::vec3(ox[i], oy[i], oz[i]);
        r.dir = glm::vec3(ex[k], ey[k], ez[k]) - r.origin;
        r.tmax = tmax;
        r.ignore = ignore[i];
        return r;
    }

    // The packet's lanes; spare lanes copy lane 0 (never in a mask). As
    // load_lanes for these rays: dir = end - origin lane by lane, 1/dir one
    // vector division, neg the sign bit of dir, the limit tmax * box_slack.
    void load(RayPacket& p) const {
        alignas(32) float org[3][packet_size], end[3][packet_size];
        for (int lane = 0; lane < packet_size; ++lane) {
            const size_t i = p.index[lane < p.count ? lane : 0];
            const auto k = static_cast<size_t>(slot[i]);
            org[0][lane] = ox[i], org[1][lane] = oy[i], org[2][lane] = oz[i];
            end[0][lane] = ex[k], end[1][lane] = ey[k], end[2][lane] = ez[k];
        }
        const __m256 one = _mm256_set1_ps(1.0f);
        for (int a = 0; a < 3; ++a) {
            p.org[a] = _mm256_load_ps(org[a]);
            const __m256 d = _mm256_sub_ps(_mm256_load_ps(end[a]), p.org[a]);
            p.inv_dir[a] = _mm256_div_ps(one, d);
            p.neg[a] = _mm256_castsi256_ps(_mm256_srai_epi32(_mm256_castps_si256(d), 31));
        }
        p.limit_max = tmax * box_slack;
        p.limit = _mm256_set1_ps(p.limit_max);
        load_intervals(p);
    }
};

}  // namespace

void occluded_to_samples(const Bvh& bvh, const float* ox, const float* oy, const float* oz, const int* slot,
                         const float* ex, const float* ey, const float* ez, float tmax, const uint32_t* ignore, int n,
                         uint8_t* blocked) {
    if (n <= 0) return;
    occluded_batch(bvh, SampleRays{ox, oy, oz, slot, ex, ey, ez, tmax, ignore}, static_cast<size_t>(n), blocked);
}

}  // namespace shadelab
