// bvh_wide.hpp — collapsing the binary BVH into the 8-wide tree the queries
// traverse (bvh_wide.cpp). Internal to src/trace.
#pragma once
#include "trace/bvh.hpp"

namespace shadelab {

// Fills bvh.wide and bvh.packets from bvh.nodes and bvh.triangles (which it
// leaves alone). Deterministic, like the build.
void build_wide_bvh(Bvh& bvh);

}  // namespace shadelab
