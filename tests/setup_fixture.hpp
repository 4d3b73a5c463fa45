// setup_fixture.hpp — comparing two triangle setups field by field, bit for
// bit (test_raster.cpp's reference setup, test_setup_lanes.cpp's 8 lanes).
#pragma once
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <type_traits>

#include "raster/raster.hpp"

namespace shadelab::fixture {

// Every field of two setups, floats and doubles by their bits.
inline void expect_same_setup(const TriangleSetup& s, const TriangleSetup& r, int case_index) {
    const auto bits = [](auto v) { return std::bit_cast<std::conditional_t<sizeof(v) == 8, uint64_t, uint32_t>>(v); };
    for (int i = 0; i < 3; ++i) {
        ASSERT_EQ(s.e_a[i], r.e_a[i]) << case_index;
        ASSERT_EQ(s.e_b[i], r.e_b[i]) << case_index;
        ASSERT_EQ(s.e_c[i], r.e_c[i]) << case_index;
        ASSERT_EQ(bits(s.e_inv[i]), bits(r.e_inv[i])) << case_index;
    }
    const float TriangleSetup::*planes[] = {&TriangleSetup::q0, &TriangleSetup::qx, &TriangleSetup::qy,
                                            &TriangleSetup::u0, &TriangleSetup::ux, &TriangleSetup::uy,
                                            &TriangleSetup::v0, &TriangleSetup::vx, &TriangleSetup::vy};
    for (const auto plane : planes) ASSERT_EQ(bits(s.*plane), bits(r.*plane)) << case_index;
    ASSERT_EQ(s.x_ref, r.x_ref) << case_index;
    ASSERT_EQ(s.y_ref, r.y_ref) << case_index;
    ASSERT_EQ(s.xmin, r.xmin) << case_index;
    ASSERT_EQ(s.xmax, r.xmax) << case_index;
    ASSERT_EQ(s.ymin, r.ymin) << case_index;
    ASSERT_EQ(s.ymax, r.ymax) << case_index;
    ASSERT_EQ(s.small_coverage, r.small_coverage) << case_index;
    ASSERT_EQ(s.back_facing, r.back_facing) << case_index;
}

}  // namespace shadelab::fixture
