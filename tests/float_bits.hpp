// float_bits.hpp — comparing floats bit for bit in the kernel tests
// (test_kernel_lanes.cpp, test_sampled_lanes.cpp, test_shadowed_lanes.cpp).
#pragma once
#include <bit>
#include <cmath>
#include <cstdint>

namespace shadelab::fixture {

inline bool same_bits(float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b); }

// A lane kernel's sum `got` against its reference passes' `want`: the same
// bits; in the sanitizer build, which fuses multiply-adds differently in the
// two forms, within 1e-5 relative (or both NaN).
inline bool sums_agree(float got, float want) {
#if defined(__SANITIZE_ADDRESS__)
    return same_bits(got, want) || (std::isnan(got) && std::isnan(want)) ||
           std::abs(got - want) <= 1e-5f * std::abs(want) + 1e-30f;
#else
    return same_bits(got, want);
#endif
}

}  // namespace shadelab::fixture
