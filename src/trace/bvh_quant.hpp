// bvh_quant.hpp — the wide tree's child boxes quantised to 8 bits per plane
// (BvhQuantNode, bvh_quant.cpp). Internal to src/trace.
#pragma once
#include <cmath>
#include <cstdint>

#include "trace/bvh.hpp"

namespace shadelab {

// A quantised plane's value, exactly as the traversal decodes it
// (_mm256_fmadd_ps in simd::hit_quant_boxes, one rounding of origin + q *
// scale): the build rounds each q outward against this very function.
inline float quant_plane(uint8_t q, float scale, float origin) { return std::fma(static_cast<float>(q), scale, origin); }

// Fills bvh.quant from bvh.wide (which it leaves alone): quant[i] holds
// wide[i]'s children, each box rounded outward so that the decoded box
// contains the exact one on every axis. Deterministic, like the build.
void build_quant_bvh(Bvh& bvh);

}  // namespace shadelab
