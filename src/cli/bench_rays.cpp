// bench_rays.cpp — ray throughput of the BVH queries, one thread (the rays
// are made up front; only the queries are timed). Median of 5 runs of each.
#include "cli/bench_rays.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "cli/bench_rig.hpp"
#include "cli/ray_workloads.hpp"
#include "trace/bvh.hpp"
#include "shadelab/geometry.hpp"

namespace shadelab::cli {

namespace {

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

// Shadow rays from a floor just under the model (its lowest point).
void model_row(const char* name, const Mesh& m) {
    const Bvh bvh = build_bvh(m.positions, m.triangles);
    float floor_y = INFINITY;
    for (const glm::vec3& p : m.positions) floor_y = std::min(floor_y, p.y);
    row(name, bvh, shadow_rays(floor_y), false);
}

}  // namespace

void print_ray_table(const Mesh* bunny) {
    std::printf("\nBVH rays, 1 thread, median of 5 runs       rays    single Mrays/s  batched Mrays/s\n");
    const Mesh sphere = make_uv_sphere_with_about(100000);
    const Bvh bs = build_bvh(sphere.positions, sphere.triangles);
    row("random closest hit, sphere 100k", bs, random_rays(), true);
    row("1080p floor shadow rays, sphere 100k", bs, shadow_rays(-1.0f), false);
    // The 100k scanned mesh of issue 11's shadow workloads (as in
    // tests/bench/bench_embree.cpp).
    Mesh koala;
    if (load_bench_model("../shared/models/koala/koala.obj", "koala ray row", koala))
        model_row("1080p floor shadow rays, koala 100k", koala);
    if (bunny) model_row("1080p floor shadow rays, bunny 69k", *bunny);
}

}  // namespace shadelab::cli
