// ray_workloads.hpp — the rays of the bench's ray table, shared by
// `shadelab bench` (bench_rays.cpp) and the Embree yardstick
// (tests/bench/bench_embree.cpp), so both trace exactly the same rays.
#pragma once
#include <algorithm>
#include <chrono>
#include <functional>
#include <random>
#include <vector>

#include <glm/glm.hpp>

#include "trace/bvh.hpp"

namespace shadelab::cli {

// The median wall time in seconds of 5 runs of `run`.
inline double median_seconds(const std::function<void()>& run) {
    std::vector<double> s;
    for (int i = 0; i < 5; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        run();
        s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(s.begin(), s.end());
    return s[2];
}

inline glm::vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<float> g;
    for (;;) {
        const glm::vec3 v(g(rng), g(rng), g(rng));
        if (glm::dot(v, v) > 1e-6f) return glm::normalize(v);
    }
}

// The BvhPerf test's rays: from random points at radius 0.9 (inside) and 3.
inline std::vector<Ray> random_rays() {
    std::mt19937 rng(12);
    std::vector<Ray> rays;
    for (int i = 0; i < 200000; ++i) {
        Ray r;
        r.origin = (i % 2 ? 0.9f : 3.0f) * random_unit(rng);
        r.dir = random_unit(rng);
        rays.push_back(r);
    }
    return rays;
}

// 1920 x 1080 points on the 8 x 8 floor y = floor_y (just above it), each a
// shadow ray to the light at (2, 3, 1).
inline std::vector<Ray> shadow_rays(float floor_y) {
    const glm::vec3 light(2.0f, 3.0f, 1.0f);
    std::vector<Ray> rays;
    rays.reserve(1920 * 1080);
    for (int j = 0; j < 1080; ++j)
        for (int i = 0; i < 1920; ++i) {
            Ray r;
            r.origin = {-4.0f + 8.0f * (i + 0.5f) / 1920, floor_y + 1e-3f, -4.0f + 8.0f * (j + 0.5f) / 1080};
            r.dir = light - r.origin;
            r.tmax = 1.0f - 1e-4f;
            rays.push_back(r);
        }
    return rays;
}

}  // namespace shadelab::cli
