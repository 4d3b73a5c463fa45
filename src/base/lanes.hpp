// lanes.hpp — eight floats in one AVX2 register (GCC vector extensions),
// and the few operations the shading formulas need, overloaded for a plain
// float too. A formula written once as a template over F (float or Lanes)
// then gives the scalar code and the eight-lane code the same operations in
// the same order, hence the same bits (IEEE arithmetic is per lane).
//
// Why not leave it to the auto-vectoriser: in its loops std::max/std::min
// become a compare and a blend (g++ must keep their NaN and signed-zero
// behaviour), where one vmaxps/vminps has exactly that behaviour when its
// operands are swapped (below); and a kernel written on lanes keeps its
// inputs and sums in registers across all the lights of a block.
#pragma once
#include <immintrin.h>

#include <bit>
#include <concepts>
#include <cstdint>
#include <cstring>

namespace shadelab {

using Lanes = float __attribute__((vector_size(32)));
using IntLanes = int32_t __attribute__((vector_size(32)));
inline constexpr int lane_count = 8;

// F is a shading formula's number type: a float, or eight of them.
template <class F>
concept LaneFloat = std::same_as<F, float> || std::same_as<F, Lanes>;

// The same value in every lane (a float stays itself).
template <LaneFloat F>
inline F splat(float x) {
    if constexpr (std::same_as<F, float>) return x;
    else return Lanes{x, x, x, x, x, x, x, x};
}

// std::max(a, b) is (a < b) ? b : a; vmaxps(x, y) is (x > y) ? x : y,
// which returns y when either is NaN and when both are zeros. So
// std::max(a, b) == vmaxps(b, a) bit for bit, NaN and -0 included; the
// same for std::min(a, b) == vminps(b, a). Test: Kernel.LaneMinMaxAreStdMinMax.
inline float max_of(float a, float b) { return a < b ? b : a; }
inline float min_of(float a, float b) { return b < a ? b : a; }
inline Lanes max_of(Lanes a, Lanes b) { return _mm256_max_ps(b, a); }
inline Lanes min_of(Lanes a, Lanes b) { return _mm256_min_ps(b, a); }

inline float sqrt_of(float x) { return __builtin_sqrtf(x); }
inline Lanes sqrt_of(Lanes x) { return _mm256_sqrt_ps(x); }

// 1.0f where a comparison held, else 0.0f: static_cast<float>(bool) per lane.
// (As a select: written static_cast<float>(c), this function stops g++ 12
// from vectorising add_light's loop once inlined there, as it did.)
inline float one_if(bool c) { return c ? 1.0f : 0.0f; }
inline Lanes one_if(IntLanes c) { return std::bit_cast<Lanes>(c & std::bit_cast<int32_t>(1.0f)); }

// x where a comparison held, else +0.0f: c ? x : 0.0f per lane (one and).
inline float keep_if(bool c, float x) { return c ? x : 0.0f; }
inline Lanes keep_if(IntLanes c, Lanes x) { return std::bit_cast<Lanes>(c & std::bit_cast<IntLanes>(x)); }

// 1 where a comparison held, else 0, as integers.
inline int32_t int_if(bool c) { return static_cast<int32_t>(c); }
inline IntLanes int_if(IntLanes c) { return c & 1; }

// The integers of the same width as F, and the conversions between them.
template <LaneFloat F>
using IntOf = std::conditional_t<std::same_as<F, float>, int32_t, IntLanes>;
inline int32_t bits_of(float x) { return std::bit_cast<int32_t>(x); }
inline IntLanes bits_of(Lanes x) { return std::bit_cast<IntLanes>(x); }
inline float float_of_bits(int32_t i) { return std::bit_cast<float>(i); }
inline Lanes float_of_bits(IntLanes i) { return std::bit_cast<Lanes>(i); }
inline float to_float(int32_t i) { return static_cast<float>(i); }
inline Lanes to_float(IntLanes i) { return __builtin_convertvector(i, Lanes); }
// Truncation towards zero (cvttss2si / vcvttps2dq); the callers keep x
// within the int32 range.
inline int32_t truncate_to_int(float x) { return static_cast<int32_t>(x); }
inline IntLanes truncate_to_int(Lanes x) { return __builtin_convertvector(x, IntLanes); }

// Eight floats from p (unaligned), and back.
inline Lanes load_lanes(const float* p) {
    Lanes v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
inline void store_lanes(float* p, Lanes v) { std::memcpy(p, &v, sizeof v); }

// The first `count` (0..8) lanes: a mask for a block's tail. Masked loads
// read 0 in the other lanes and touch no memory there; masked stores leave
// it alone.
inline IntLanes first_lanes(int count) {
    const IntLanes index{0, 1, 2, 3, 4, 5, 6, 7};
    return index < count;
}
inline Lanes load_lanes(const float* p, IntLanes mask) { return _mm256_maskload_ps(p, reinterpret_cast<__m256i>(mask)); }
inline void store_lanes(float* p, IntLanes mask, Lanes v) { _mm256_maskstore_ps(p, reinterpret_cast<__m256i>(mask), v); }

}  // namespace shadelab
