// bench_rays.cpp — ray throughput of the BVH queries, one thread (the rays
// are made up front; only the queries are timed). Median of 5 runs of each.
#include "cli/bench_rays.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "trace/bvh.hpp"
#include "shadelab/geometry.hpp"

namespace shadelab::cli {

namespace {

double median_seconds(const std::function<void()>& run) {
    std::vector<double> s;
    for (int i = 0; i < 5; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        run();
        s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(s.begin(), s.end());
    return s[2];
}

glm::vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<float> g;
    for (;;) {
        const glm::vec3 v(g(rng), g(rng), g(rng));
        if (glm::dot(v, v) > 1e-6f) return glm::normalize(v);
    }
}

// The BvhPerf test's rays: from random points at radius 0.9 (inside) and 3.
std::vector<Ray> random_rays() {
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
std::vector<Ray> shadow_rays(float floor_y) {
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

void row(const char* name, const Bvh& bvh, const std::vector<Ray>& rays, bool closest) {
    std::vector<RayHit> hits(rays.size());
    std::vector<uint8_t> blocked(rays.size());
    const double single = median_seconds([&] {
        for (size_t i = 0; i < rays.size(); ++i) {
            if (closest) intersect_closest(bvh, rays[i], hits[i]);
            else blocked[i] = occluded(bvh, rays[i]);
        }
    });
    const double batch = median_seconds([&] {
        if (closest) intersect_closest(bvh, rays, hits);
        else occluded(bvh, rays, blocked);
    });
    const double n = static_cast<double>(rays.size());
    std::printf("%-44s %9zu %12.2f %12.2f\n", name, rays.size(), n / single * 1e-6, n / batch * 1e-6);
    std::fflush(stdout);
}

}  // namespace

void print_ray_table(const Mesh* bunny) {
    std::printf("\nBVH rays, 1 thread, median of 5 runs       rays    single Mrays/s  batched Mrays/s\n");
    const Mesh sphere = make_uv_sphere_with_about(100000);
    const Bvh bs = build_bvh(sphere.positions, sphere.triangles);
    row("random closest hit, sphere 100k", bs, random_rays(), true);
    row("1080p floor shadow rays, sphere 100k", bs, shadow_rays(-1.0f), false);
    if (!bunny) return;
    const Bvh bb = build_bvh(bunny->positions, bunny->triangles);
    float floor_y = INFINITY;
    for (const glm::vec3& p : bunny->positions) floor_y = std::min(floor_y, p.y);
    row("1080p floor shadow rays, bunny 69k", bb, shadow_rays(floor_y), false);
}

}  // namespace shadelab::cli
