// bvh_quant.cpp — the wide tree with 8-bit child boxes (Ylitie, Karras &
// Laine 2017, "Efficient incoherent ray traversal on GPUs using compressed
// wide BVHs"), for the single-ray closest hit.
//
// Each axis of a node gets a power-of-two scale, the least for which 255
// steps from the node's box lo reach its hi, and each child plane the q
// whose decoded value quant_plane(q, scale, origin) is the tightest one
// still outside the exact plane: lo rounded down, hi up. Decoding is one
// fma, so it is monotonic in q, and q = 0 (the origin, the least lo of the
// children) and q = 255 (at or past the greatest hi, by the scale's choice)
// always qualify: the search below always ends, and the decoded box always
// contains the exact one, for any finite coordinates (huge ones: the fma
// does not overflow in between; flat boxes: q_lo = q_hi on that axis).
// A ray then meets a superset of the exact boxes, with an entry t no later,
// so no leaf that could hold the answer is culled, and the answers (the
// least t and triangle index, independent of visiting order) do not change.
#include "trace/bvh_quant.hpp"

#include <algorithm>
#include <cmath>

namespace shadelab {

namespace {

// The least power of two s (2^-126 .. 2^127, normal) with
// quant_plane(255, s, lo) >= hi; lo <= hi, both finite.
float quant_scale(float lo, float hi) {
    const double extent = static_cast<double>(hi) - static_cast<double>(lo);
    int e = -126;
    if (extent > 0.0) e = std::clamp(static_cast<int>(std::ceil(std::log2(extent / 255.0))), -126, 127);
    while (e < 127 && quant_plane(255, std::ldexp(1.0f, e), lo) < hi) ++e;
    while (e > -126 && quant_plane(255, std::ldexp(1.0f, e - 1), lo) >= hi) --e;
    return std::ldexp(1.0f, e);
}

// The greatest q whose plane is at or below x (x >= origin, so q = 0 does).
uint8_t quantise_down(float x, float scale, float origin) {
    const double guess = std::floor((static_cast<double>(x) - origin) / scale);
    int q = static_cast<int>(std::clamp(guess, 0.0, 255.0));
    while (q > 0 && quant_plane(static_cast<uint8_t>(q), scale, origin) > x) --q;
    while (q < 255 && quant_plane(static_cast<uint8_t>(q + 1), scale, origin) <= x) ++q;
    return static_cast<uint8_t>(q);
}

// The least q whose plane is at or above x (q = 255 does, by quant_scale).
uint8_t quantise_up(float x, float scale, float origin) {
    const double guess = std::ceil((static_cast<double>(x) - origin) / scale);
    int q = static_cast<int>(std::clamp(guess, 0.0, 255.0));
    while (q < 255 && quant_plane(static_cast<uint8_t>(q), scale, origin) < x) ++q;
    while (q > 0 && quant_plane(static_cast<uint8_t>(q - 1), scale, origin) >= x) --q;
    return static_cast<uint8_t>(q);
}

BvhQuantNode quantise(const BvhWideNode& w) {
    BvhQuantNode n{};
    const int count = static_cast<int>(w.count);
    n.valid = (1u << count) - 1u;
    for (int c = 0; c < bvh_width; ++c) n.child[c] = w.child[c];
    for (int a = 0; a < 3; ++a) {
        float lo = w.bounds[0][a][0], hi = w.bounds[1][a][0];
        for (int c = 1; c < count; ++c) lo = std::min(lo, w.bounds[0][a][c]), hi = std::max(hi, w.bounds[1][a][c]);
        n.origin[a] = lo;
        n.scale[a] = quant_scale(lo, hi);
        for (int c = 0; c < count; ++c) {
            n.q[0][a][c] = quantise_down(w.bounds[0][a][c], n.scale[a], lo);
            n.q[1][a][c] = quantise_up(w.bounds[1][a][c], n.scale[a], lo);
        }
    }
    return n;
}

}  // namespace

void build_quant_bvh(Bvh& bvh) {
    bvh.quant.clear();
    bvh.quant.reserve(bvh.wide.size());
    for (const BvhWideNode& w : bvh.wide) bvh.quant.push_back(quantise(w));
}

}  // namespace shadelab
