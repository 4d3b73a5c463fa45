// bvh_point.hpp — occluded_to_point (bvh.hpp) for a chosen subset of the
// rays: the shade stage passes a block's origin arrays whole, with a
// per-point choice, instead of gathering the wanted rays into new arrays.
#pragma once
#include <cstdint>

#include "trace/bvh.hpp"

namespace shadelab {

// occluded_to_point(bvh, ox, oy, oz, light, tmax, ignore, n, blocked) for
// the rays i with want[i] > 0 (want null: every ray); blocked[i] = 0 for
// the others. Ray i's answer does not depend on which other rays are
// traced with it, so this is occluded(bvh, ray i) bit for bit as well.
void occluded_to_point(const Bvh& bvh, const float* ox, const float* oy, const float* oz, glm::vec3 light, float tmax,
                       const uint32_t* ignore, const int32_t* want, int n, uint8_t* blocked);

}  // namespace shadelab
