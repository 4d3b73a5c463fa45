// bench_bvh_cpu.cpp — the BVH's ray rates in thread CPU time, for old/new
// comparisons on a shared machine (tests/bench/bvh_ab.sh). Wall time there
// moves by a third from run to run as other jobs take the cores; the
// thread's CPU time does not count the time it waits descheduled (the
// caches it finds polluted still count). Uses only what the BVH API has
// had since the batched queries, so the same source builds against an old
// tree's headers and library.
//   bench-bvh-cpu            the BvhPerf rays (100k UV sphere): single and
//                            batched closest hit, and batched occlusion of
//                            the 1080p floor shadow rays
//   bench-bvh-cpu MODEL.obj  single and batched occlusion of the 1080p
//                            floor shadow rays around the model
//   bench-bvh-cpu --closest-once  the BvhPerf rays traced once by the single
//                            closest-hit query, no timing: for counting its
//                            instructions per ray, which do not move with
//                            the machine's load:
//     valgrind --tool=callgrind --toggle-collect='shadelab::intersect_closest(shadelab::Bvh const&, shadelab::Ray const&, shadelab::RayHit&)' bin/bench-bvh-cpu --closest-once
//                            (instructions collected / 200,000)
//   bench-bvh-cpu --closest-best RUNS TRIANGLES  the single closest hit on the
//                            BvhPerf rays over a UV sphere of about TRIANGLES
//                            triangles: the best of RUNS runs (the run the
//                            other jobs on the machine disturbed least), for
//                            A/B rounds of a change of a few percent
// One line: Mrays/s, median of 5 runs each, and a hash of the answers.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <string>
#include <vector>

#include "cli/ray_workloads.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/obj_load.hpp"

using namespace shadelab;

namespace {

double cpu_seconds() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Mrays/s of `run` over n rays, median of 5 runs, thread CPU time.
double rate(size_t n, const std::function<void()>& run) {
    std::vector<double> s;
    for (int i = 0; i < 5; ++i) {
        const double t0 = cpu_seconds();
        run();
        s.push_back(cpu_seconds() - t0);
    }
    std::sort(s.begin(), s.end());
    return static_cast<double>(n) * 1e-6 / s[2];
}

unsigned long long hash_hits(const std::vector<RayHit>& hits) {
    unsigned long long h = 0;
    for (const RayHit& x : hits) h = h * 1000003u + x.triangle + (std::isfinite(x.t) ? static_cast<unsigned>(x.t * 1e6f) : 7u);
    return h;
}

size_t count_blocked(const std::vector<uint8_t>& b) { return static_cast<size_t>(std::count(b.begin(), b.end(), 1)); }

void sphere_rates() {
    const Mesh m = make_uv_sphere_with_about(100000);
    const Bvh bvh = build_bvh(m.positions, m.triangles);
    const std::vector<Ray> rays = cli::random_rays();
    std::vector<RayHit> hits(rays.size());
    const double single = rate(rays.size(), [&] {
        for (size_t i = 0; i < rays.size(); ++i) intersect_closest(bvh, rays[i], hits[i]);
    });
    const unsigned long long h = hash_hits(hits);
    const double batched = rate(rays.size(), [&] { intersect_closest(bvh, rays, hits); });
    const std::vector<Ray> shadow = cli::shadow_rays(-1.0f);
    std::vector<uint8_t> blocked(shadow.size());
    const double occ = rate(shadow.size(), [&] { occluded(bvh, shadow, blocked); });
    std::printf("closest-single %.3f closest-batched %.3f occluded-batched %.3f (build %.1f ms, hash %llu, blocked %zu)\n",
                single, batched, occ, bvh.build_ms, h, count_blocked(blocked));
}

void closest_once() {
    const Mesh m = make_uv_sphere_with_about(100000);
    const Bvh bvh = build_bvh(m.positions, m.triangles);
    const std::vector<Ray> rays = cli::random_rays();
    std::vector<RayHit> hits(rays.size());
    for (size_t i = 0; i < rays.size(); ++i) intersect_closest(bvh, rays[i], hits[i]);
    std::printf("closest-once %zu rays (hash %llu)\n", rays.size(), hash_hits(hits));
}

void closest_best(int runs, long triangles) {
    const Mesh m = make_uv_sphere_with_about(triangles);
    const Bvh bvh = build_bvh(m.positions, m.triangles);
    const std::vector<Ray> rays = cli::random_rays();
    std::vector<RayHit> hits(rays.size());
    double best = INFINITY;
    for (int r = 0; r < runs; ++r) {
        const double t0 = cpu_seconds();
        for (size_t i = 0; i < rays.size(); ++i) intersect_closest(bvh, rays[i], hits[i]);
        best = std::min(best, cpu_seconds() - t0);
    }
    std::printf("closest-best %.3f Mrays/s (%zu triangles, best of %d, hash %llu)\n",
                static_cast<double>(rays.size()) * 1e-6 / best, m.triangles.size(), runs, hash_hits(hits));
}

void model_rates(const char* path) {
    std::vector<std::string> warnings;
    const Mesh m = load_obj(path, ModelPlacement{true, glm::dmat4(1.0)}, &warnings);
    float floor_y = INFINITY;
    for (const glm::vec3& p : m.positions) floor_y = std::min(floor_y, p.y);
    const Bvh bvh = build_bvh(m.positions, m.triangles);
    const std::vector<Ray> shadow = cli::shadow_rays(floor_y);
    std::vector<uint8_t> blocked(shadow.size());
    const double single = rate(shadow.size(), [&] {
        for (size_t i = 0; i < shadow.size(); ++i) blocked[i] = occluded(bvh, shadow[i]);
    });
    const double batched = rate(shadow.size(), [&] { occluded(bvh, shadow, blocked); });
    std::printf("occluded-single %.3f occluded-batched %.3f (build %.1f ms, blocked %zu)\n", single, batched,
                bvh.build_ms, count_blocked(blocked));
}

}  // namespace

int main(int argc, char** argv) {
    try {
        if (argc > 1 && std::string(argv[1]) == "--closest-once") closest_once();
        else if (argc > 3 && std::string(argv[1]) == "--closest-best") closest_best(std::stoi(argv[2]), std::stol(argv[3]));
        else if (argc > 1) model_rates(argv[1]);
        else sphere_rates();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench-bvh-cpu: %s\n", e.what());
        return 1;
    }
}
