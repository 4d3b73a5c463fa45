// fast_pow.hpp — x^n for the specular lobes, written so g++ vectorises it.
//
// std::pow is a library call: it stops the span loops from vectorising.
// spec_pow computes x^n = 2^(n * log2 x) with two short polynomials on the
// float's exponent and mantissa fields. Relative error < 1e-6 + 2.5e-7·|y|
// with y = n·log2(x) (the second part: a few float roundings of y itself),
// for x in [2^-126, 1] and n >= 0; tests/test_shade.cpp checks it against
// std::pow in double. Results below 2^-64 are returned as exactly 0: they are
// invisible in any 8-bit image, and letting them fall into subnormal
// floats would slow every later multiply by 20-25%.
#pragma once
#include <algorithm>
#include <bit>
#include <cstdint>

#include "base/lanes.hpp"

namespace shadelab {

// Range reduction to [sqrt(1/2), sqrt(2)) and t = (m-1)/(m+1): Cody & Waite 1980's log scheme.
// log2(x) for finite x > 0 (normal floats): x = m * 2^e with m in
// [sqrt(1/2), sqrt(2)), log2(m) = (2/ln 2) * atanh(t), t = (m-1)/(m+1),
// atanh by its odd series to t^9 (|t| <= 0.1716: truncation < 3e-10).
// Each function is a template over F (a float, or eight in Lanes): the
// scalar and the lane code are the same operations (lanes.hpp).
template <LaneFloat F>
inline F log2_approx(F x) {
    using I = IntOf<F>;
    const I bits = bits_of(x);
    // Shift by the bits of sqrt(1/2) so the mantissa lands in [sqrt(1/2), sqrt(2)).
    const I offset = bits - 0x3f3504f3;
    const I e = offset >> 23;
    const F m = float_of_bits(bits - (e << 23));
    const F t = (m - 1.0f) / (m + 1.0f);
    const F t2 = t * t;
    const F series = t * (1.0f + t2 * (1.0f / 3 + t2 * (1.0f / 5 + t2 * (1.0f / 7 + t2 * (1.0f / 9)))));
    return to_float(e) + 2.885390081777927f * series;  // 2/ln 2
}

// floor(x) for |x| < 2^31. For a float by truncation and a correction
// for negative x: std::floor itself stops g++ from vectorising add_light's
// loops. On lanes one vroundps, the same value in fewer, shorter steps.
inline float floor_of(float x) {
    int32_t i = truncate_to_int(x);
    i -= int_if(to_float(i) > x);
    return to_float(i);
}
inline Lanes floor_of(Lanes x) { return _mm256_floor_ps(x); }

// 2^y for y in [-64, 0]: y = i + f, f in [0, 1), 2^f by a polynomial of
// degree 6 in f, 2^i put straight into the exponent field. The polynomial
// is a Chebyshev fit of 2^f on [0, 1] (Trefethen 2013, "Approximation
// Theory and Approximation Practice", ch. 4): relative error < 7e-8 in
// float arithmetic (test SpecPow.Exp2AgainstDouble), where the Taylor series
// in f·ln 2 to degree 7 it replaces had 7.9e-7 (its truncated term
// (ln 2)^8/8! at f near 1), and one multiply and one step fewer. Its
// constant term rounds to 1.0f and p(1) to 2.0f, so 2^0 = 1 and 2^-k = 2^-k
// exactly.
template <LaneFloat F>
inline F exp2_approx(F y) {
    using I = IntOf<F>;
    const F fl = floor_of(y);
    const I i = truncate_to_int(fl);  // exact: fl is an integer in [-64, 0]
    const F f = y - fl;
    const F p = 1.0000000025307452f +
                f * (0.6931469327588669f +
                     f * (0.24023045441230567f +
                          f * (0.05548063019670533f +
                               f * (0.009684186310342369f + f * (0.001239133183441148f + f * 0.00021865784786598053f)))));
    const I scale_bits = (i + 127) << 23;
    return p * float_of_bits(scale_bits);
}

// x^n for x in [0, 1] and n >= 0, with 0^0 = 1 as in std::pow.
// The special cases are masks multiplied in (0 or 1, exact), not selects:
// g++ 12 turns these selects into control flow and then refuses to
// vectorise the loop.
// y = n·log2(x) and 2^y, the power before its masks.
template <LaneFloat F>
struct PowParts {
    F y, r;
};
template <LaneFloat F>
inline PowParts<F> pow_parts(F x, F n) {
    const F safe_x = min_of(max_of(x, splat<F>(1.1754944e-38f)), splat<F>(1.0f));  // keep log2 finite
    const F y = n * log2_approx(safe_x);
    return {y, exp2_approx(max_of(y, splat<F>(-64.0f)))};
}
template <LaneFloat F>
inline F spec_pow(F x, F n) {
    const auto [y, r] = pow_parts(x, n);
    const F not_tiny = one_if(y > -64.0f);  // results under 2^-64 flushed to exactly 0
    const F defined = max_of(one_if(x > 0.0f), one_if(n == 0.0f));  // 0^n = 0 for n > 0
    return r * not_tiny * defined;
}
// spec_pow(x, n) where `keep` holds (a lobe's N·L > 0), 0 elsewhere, on
// lanes, with the masks ANDed before they multiply r once: a product of
// 0s and 1s is their AND, and r·(a·b·c) has the bits of ((r·a)·b)·c, even
// for r = ±inf or NaN (one NaN operand; inf·0 at the first 0). One multiply
// after r's long chain instead of three (the area-light sample kernel,
// shade/sampled_light.cpp). Not for the other kernels: there g++ then
// fuses their multiply-adds otherwise (other bits, Kernel.LanesGiveTheBitsOfThePasses).
inline Lanes spec_pow_where(Lanes x, Lanes n, IntLanes keep) {
    const auto [y, r] = pow_parts(x, n);
    const IntLanes not_tiny = y > -64.0f;
    const IntLanes defined = (x > 0.0f) | (n == 0.0f);
    return r * one_if(not_tiny & defined & keep);
}
// The scalar forms for callers with other number types (converted to float).
inline float log2_approx(float x) { return log2_approx<float>(x); }
inline float spec_pow(float x, float n) { return spec_pow<float>(x, n); }

}  // namespace shadelab

namespace shadelab {

// e^(-x) for x >= 0 (Ward's lobe), by the same 2^y; below 2^-64 exactly 0.
inline float exp_neg(float x) {
    const float y = -std::max(x, 0.0f) * 1.4426950408889634f;  // log2(e)
    return exp2_approx(std::max(y, -64.0f)) * static_cast<float>(y > -64.0f);
}

}  // namespace shadelab
