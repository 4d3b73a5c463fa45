// bench_rays.hpp — the BVH's ray throughput table of `shadelab bench`.
#pragma once
#include "shadelab/mesh.hpp"

namespace shadelab::cli {

// Prints million rays per second, one thread, single and batched queries:
// random closest-hit rays on a 100k-triangle sphere, and 1080p shadow rays
// from a floor to a point light around that sphere and the bunny (when given).
void print_ray_table(const Mesh* bunny);

}  // namespace shadelab::cli
