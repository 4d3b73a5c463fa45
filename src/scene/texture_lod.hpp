// texture_lod.hpp — a pixel's level of detail from its footprint, as
// branch-free inline arithmetic: the scalar filter (texture_filter.cpp)
// and the shade stage's per-run passes (shade/texture_passes.cpp) share
// it, so a texel read one way or the other is the same number, and g++
// vectorises the passes (selects and min/max, no branches, no libm calls).
//
// lambda = log2(rho), rho the footprint's size in texels of level 0; it is
// taken from rho² (0.5·log2 rho², no square root) with log2_approx
// (base/fast_pow.hpp): exact at powers of two (mantissa 1 gives t = 0), so
// the level picked where rho is a power of two is the one log2 picks, and
// elsewhere within ~2e-7 of log2f for lambda < 16 (a few float roundings of
// the polynomial; the series' truncation is < 3e-10): a trilinear blend
// weight moves by that much, far below one 8-bit level.
#pragma once
#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "base/fast_pow.hpp"

namespace shadelab {

// lambda from rho², clamped to [0, top]: magnification, zero and NaN read
// level 0 (max(1, NaN) is 1), an infinite footprint the coarsest level
// (log2_approx(Inf) is about 128).
inline float lambda_from_rho2(float rho2, float top) {
    return std::min(0.5f * log2_approx(std::max(1.0f, rho2)), top);
}

// The squared lengths, in texels of level 0, of a footprint's two
// derivatives (already through -s); both 0 when either is NaN (a NaN
// footprint reads level 0 with one probe).
struct FootprintLengths {
    float lx2, ly2;
};
inline FootprintLengths footprint_lengths(glm::vec2 ax, glm::vec2 ay, glm::vec2 size) {
    const glm::vec2 x = ax * size, y = ay * size;
    const float lx2 = glm::dot(x, x), ly2 = glm::dot(y, y);
    const bool nan = std::isnan(lx2 + ly2);  // one compare: no bool logic (see aniso_lod)
    return {nan ? 0.0f : lx2, nan ? 0.0f : ly2};
}

// The anisotropic footprint (EXT_texture_filter_anisotropic, 1999): Pmax
// and Pmin the longer and shorter derivative in texels, N =
// min(ceil(Pmax/Pmin), max_aniso) probes (as a float, for the SoA passes),
// lambda = log2(Pmax/N), the probes along the longer derivative. One probe
// and no axis for a zero footprint, on the 1x1 level (every probe would
// read the same texel) and for an axis that is not finite. With one probe
// lambda is exactly the trilinear one (Pmax²/1 = rho²).
struct AnisoLod {
    float lambda, probes;
    glm::vec2 axis;
};
inline AnisoLod aniso_lod(FootprintLengths l, glm::vec2 ax, glm::vec2 ay, float max_aniso, float top,
                          bool coarsest_one_texel) {
    const float pmax2 = std::max(l.lx2, l.ly2), pmin2 = std::min(l.lx2, l.ly2);
    const float ratio = std::sqrt(pmax2 / pmin2);  // Inf for a line footprint; NaN for 0/0 or Inf/Inf
    const float n = ratio < max_aniso ? std::ceil(ratio) : max_aniso;
    const float lambda = lambda_from_rho2(pmax2 / (n * n), top);
    const bool major_x = l.lx2 >= l.ly2;
    const float axis_s = major_x ? ax.x : ay.x, axis_t = major_x ? ax.y : ay.y;
    // The reasons for one probe as 0/1 floats, not bools: g++ if-converts
    // bool logic into byte-wide selects that do not mix with the float
    // lanes, and then refuses to vectorise the footprint pass.
    const float zero = static_cast<float>(!(pmax2 > 0.0f));
    const float on_one_texel = static_cast<float>(coarsest_one_texel) * static_cast<float>(lambda >= top);
    const float infinite_axis = static_cast<float>(!(std::abs(axis_s) <= 3.4028235e38f)) +
                                static_cast<float>(!(std::abs(axis_t) <= 3.4028235e38f));  // NaN too
    const bool one = zero + on_one_texel + infinite_axis > 0.0f;
    return {zero > 0.0f ? 0.0f : lambda, one ? 1.0f : n, glm::vec2(one ? 0.0f : axis_s, one ? 0.0f : axis_t)};
}

}  // namespace shadelab
