// bvh_area.hpp — batched occlusion of shadow rays that each end at a point
// of their own (area-light samples), given as arrays (bvh_area.cpp).
// Internal to the trace and shade stages.
#pragma once
#include <cstdint>

#include "trace/bvh.hpp"

namespace shadelab {

// Ray i (i < n; n <= 0: nothing) is Ray{origin, end - origin, tmax,
// ignore[i]} with origin = (ox[i], oy[i], oz[i]) and end = (ex[k], ey[k],
// ez[k]) for k = slot[i]: the origins and ignored triangles gathered per ray,
// the end points read in place from the block's sample arrays. blocked[i] is
// exactly occluded(bvh, ray i), bit for bit. No Ray is stored: the query
// makes each packet's lanes from the arrays. The rays share one tmax.
void occluded_to_samples(const Bvh& bvh, const float* ox, const float* oy, const float* oz, const int* slot,
                         const float* ex, const float* ey, const float* ez, float tmax, const uint32_t* ignore, int n,
                         uint8_t* blocked);

// The same for ray k from (ox, oy, oz)[k] to its own end (ex, ey, ez)[k],
// no slots, for the rays with want[k] > 0 only (want null: every ray);
// blocked[k] = 0 for the others. A ray's answer does not depend on the
// other rays of the batch, so blocked[k] is occluded(bvh, ray k) bit for
// bit. The shade stage passes a block's origin and sample arrays whole.
void occluded_to_samples(const Bvh& bvh, const float* ox, const float* oy, const float* oz, const float* ex,
                         const float* ey, const float* ez, float tmax, const uint32_t* ignore, const int32_t* want,
                         int n, uint8_t* blocked);

}  // namespace shadelab
