// test_bench_load.cpp — the loading table's peak-memory probe
// (src/cli/bench_load.hpp): a forked child, its high-water mark reset.
#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>
#include <vector>

#include "cli/bench_load.hpp"
#include "shadelab/obj_load.hpp"

using shadelab::cli::child_peak_bytes;

namespace {
constexpr int64_t mib = 1024 * 1024;
}

TEST(BenchLoad, ChildPeakSeesWhatTheWorkTouches) {
    const int64_t nothing = child_peak_bytes([] {});
    const int64_t touched = child_peak_bytes([] {
        std::vector<char> block(64 * mib);
        std::memset(block.data(), 1, block.size());  // resident, not only reserved
        volatile char keep = block[block.size() / 2];
        (void)keep;
    });
    ASSERT_GE(nothing, 0);
    EXPECT_LT(nothing, 4 * mib);
    EXPECT_GE(touched, 60 * mib);
    // The sanitizer build's shadow memory adds an eighth of what is touched.
#if defined(__SANITIZE_ADDRESS__)
    EXPECT_LT(touched, 80 * mib);
#else
    EXPECT_LT(touched, 72 * mib);
#endif
}

TEST(BenchLoad, ChildPeakIsNotTheParentsPeak) {
    // The parent holds 96 MiB resident while the child measures: its baseline is reset past it.
    std::vector<char> held(96 * mib);
    std::memset(held.data(), 2, held.size());
    EXPECT_LT(child_peak_bytes([] {}), 4 * mib);
    EXPECT_EQ(held[12345], 2);
}

TEST(BenchLoad, ChildPeakOfALoadIsPositive) {
    const int64_t peak = child_peak_bytes([] {
        std::vector<std::string> warnings;
        shadelab::load_obj("../shared/models/bunny/stanford-bunny.obj", {}, &warnings);
    });
    EXPECT_GT(peak, 1 * mib);  // the bunny's 2.3 MB of text, parsed
}

TEST(BenchLoad, ChildPeakOfFailedWorkIsMinusOne) {
    EXPECT_EQ(child_peak_bytes([] { throw std::runtime_error("no"); }), -1);
}
