// bench_embree.cpp — the yardstick: the workloads of shadelab bench's ray
// table (src/cli/bench_rays.cpp) traced by Embree 3, one thread, and by
// shadelab's own BVH in the same process, row by row (so the ratio compares
// runs that were neighbours in time on a shared machine). Issue 11's goal is
// set against Embree's 16-wide packets (rtcOccluded16), so that column is
// here beside single rays and 8-wide packets. A separate program
// (`make bench-embree`), never linked into lib/ or bin/shadelab.
#include <embree3/rtcore.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <ctime>
#include <vector>

#include "cli/ray_workloads.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/obj_load.hpp"

using namespace shadelab;

namespace {

RTCScene make_scene(RTCDevice dev, const Mesh& m) {
    RTCScene scene = rtcNewScene(dev);
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), m.positions.size()));
    for (size_t i = 0; i < m.positions.size(); ++i)
        for (int a = 0; a < 3; ++a) v[3 * i + a] = m.positions[i][a];
    auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), m.triangles.size()));
    for (size_t i = 0; i < m.triangles.size(); ++i)
        for (int a = 0; a < 3; ++a) ix[3 * i + a] = m.triangles[i][a];
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene);
    return scene;
}

using cli::median_seconds;

RTCRay to_rtc(const Ray& r) {
    RTCRay e{};
    e.org_x = r.origin.x, e.org_y = r.origin.y, e.org_z = r.origin.z, e.tnear = 0.0f;
    e.dir_x = r.dir.x, e.dir_y = r.dir.y, e.dir_z = r.dir.z, e.time = 0.0f;
    e.tfar = r.tmax, e.mask = ~0u, e.id = 0, e.flags = 0;
    return e;
}

void closest_row(RTCScene scene, const Mesh& mesh) {
    const std::vector<Ray> rays = cli::random_rays();
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    const double n = static_cast<double>(rays.size()) * 1e-6;
    const double embree = n / median_seconds([&] {
        for (const Ray& r : rays) {
            RTCRayHit rh{};
            rh.ray = to_rtc(r);
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(scene, &ctx, &rh);
        }
    });
    const Bvh bvh = build_bvh(mesh.positions, mesh.triangles);
    std::vector<RayHit> hits(rays.size());
    const double single = n / median_seconds([&] {
        for (size_t i = 0; i < rays.size(); ++i) intersect_closest(bvh, rays[i], hits[i]);
    });
    const double batched = n / median_seconds([&] { intersect_closest(bvh, rays, hits); });
    std::printf("%-40s %8zu %8.2f %8s %8s | %8.2f %8.2f | %6.2f\n", "random closest hit, sphere 100k", rays.size(),
                embree, "-", "-", single, batched, single / embree);
    std::fflush(stdout);
}

// bench_bvh_cpu.cpp's hash of the hits (BvhPerf's rays give 14125293869685924993).
unsigned long long hash_hits(const std::vector<RayHit>& hits) {
    unsigned long long h = 0;
    for (const RayHit& x : hits) h = h * 1000003u + x.triangle + (std::isfinite(x.t) ? static_cast<unsigned>(x.t * 1e6f) : 7u);
    return h;
}

// One run's thread CPU time in seconds: other processes on the machine
// take wall time, not this thread's CPU time.
double thread_seconds(const std::function<void()>& run) {
    timespec a{}, b{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &a);
    run();
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &b);
    return static_cast<double>(b.tv_sec - a.tv_sec) + 1e-9 * static_cast<double>(b.tv_nsec - a.tv_nsec);
}

// `bench-embree --closest ROUNDS`: the closest-hit row only, Embree's
// rtcIntersect1 and shadelab's single query alternated run by run in thread
// CPU time, so that each ratio compares two neighbouring runs on a loaded
// machine. Prints each round's rates and ratio, then the median ratio (the
// goal: >= 1). The hits hash is BvhPerf's.
void closest_rounds(RTCScene scene, const Mesh& mesh, int rounds) {
    const std::vector<Ray> rays = cli::random_rays();
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    const Bvh bvh = build_bvh(mesh.positions, mesh.triangles);
    std::vector<RayHit> hits(rays.size());
    const double n = static_cast<double>(rays.size()) * 1e-6;
    std::vector<double> ratios;
    for (int round = 0; round < rounds; ++round) {
        const double embree = n / thread_seconds([&] {
            for (const Ray& r : rays) {
                RTCRayHit rh{};
                rh.ray = to_rtc(r);
                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(scene, &ctx, &rh);
            }
        });
        const double ours = n / thread_seconds([&] {
            for (size_t i = 0; i < rays.size(); ++i) intersect_closest(bvh, rays[i], hits[i]);
        });
        ratios.push_back(ours / embree);
        std::printf("round %d: embree-1 %.3f ours-1 %.3f Mrays/s (thread CPU time), ratio %.3f\n", round, embree, ours,
                    ours / embree);
    }
    std::sort(ratios.begin(), ratios.end());
    std::printf("closest hit, sphere 100k: ours-1 / embree-1 median %.3f over %d rounds (min %.3f, max %.3f), hash %llu\n",
                ratios[ratios.size() / 2], rounds, ratios.front(), ratios.back(),
                hash_hits(hits));
}

// Embree's packet of W rays (RTCRayW) from rays[b ..], spare lanes invalid.
template <class Packet, int W>
void fill_packet(const std::vector<Ray>& rays, size_t b, Packet& p, int* valid) {
    for (int k = 0; k < W; ++k) {
        const bool live = b + k < rays.size();
        valid[k] = live ? -1 : 0;
        const Ray& r = rays[live ? b + k : b];
        p.org_x[k] = r.origin.x, p.org_y[k] = r.origin.y, p.org_z[k] = r.origin.z, p.tnear[k] = 0.0f;
        p.dir_x[k] = r.dir.x, p.dir_y[k] = r.dir.y, p.dir_z[k] = r.dir.z, p.tfar[k] = r.tmax;
        p.mask[k] = ~0u, p.time[k] = 0.0f, p.id[k] = 0, p.flags[k] = 0;
    }
}

struct ShadowRates {
    double single, packet8, packet16;
};

ShadowRates embree_shadow(RTCScene scene, const std::vector<Ray>& rays) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    const double n = static_cast<double>(rays.size()) * 1e-6;
    ShadowRates r{};
    r.single = n / median_seconds([&] {
        for (const Ray& ray : rays) {
            RTCRay e = to_rtc(ray);
            rtcOccluded1(scene, &ctx, &e);
        }
    });
    r.packet8 = n / median_seconds([&] {
        for (size_t b = 0; b < rays.size(); b += 8) {
            alignas(32) RTCRay8 p{};
            alignas(32) int valid[8];
            fill_packet<RTCRay8, 8>(rays, b, p, valid);
            rtcOccluded8(valid, scene, &ctx, &p);
        }
    });
    r.packet16 = n / median_seconds([&] {
        for (size_t b = 0; b < rays.size(); b += 16) {
            alignas(64) RTCRay16 p{};
            alignas(64) int valid[16];
            fill_packet<RTCRay16, 16>(rays, b, p, valid);
            rtcOccluded16(valid, scene, &ctx, &p);
        }
    });
    return r;
}

// One workload: Embree's three rates, then shadelab's single and batched
// occlusion on the same rays, and the batched rate over half Embree's
// 16-wide rate (issue 11 goal 2 is met where that is >= 1).
void shadow_row(const char* name, RTCScene scene, const Mesh& mesh, const std::vector<Ray>& rays) {
    const ShadowRates e = embree_shadow(scene, rays);
    const Bvh bvh = build_bvh(mesh.positions, mesh.triangles);
    std::vector<uint8_t> blocked(rays.size());
    const double n = static_cast<double>(rays.size()) * 1e-6;
    const double single = n / median_seconds([&] {
        for (size_t i = 0; i < rays.size(); ++i) blocked[i] = occluded(bvh, rays[i]);
    });
    const double batched = n / median_seconds([&] { occluded(bvh, rays, blocked); });
    std::printf("%-40s %8zu %8.2f %8.2f %8.2f | %8.2f %8.2f | %6.2f\n", name, rays.size(), e.single, e.packet8,
                e.packet16, single, batched, batched / (0.5 * e.packet16));
    std::fflush(stdout);
}

float lowest_y(const Mesh& m) {
    float y = INFINITY;
    for (const glm::vec3& p : m.positions) y = std::min(y, p.y);
    return y;
}

// A model of ../shared/models as `shadelab render` fits it, or its row skipped.
void model_row(RTCDevice dev, const char* name, const char* path) {
    std::vector<std::string> warnings;
    try {
        const Mesh m = load_obj(path, ModelPlacement{true, glm::dmat4(1.0)}, &warnings);
        RTCScene s = make_scene(dev, m);
        shadow_row(name, s, m, cli::shadow_rays(lowest_y(m)));
        rtcReleaseScene(s);
    } catch (const std::exception& e) {
        std::printf("%s skipped: %s\n", name, e.what());
    }
}

}  // namespace

// Mrays/s, one thread, median of 5 runs each (`--closest ROUNDS`: see
// closest_rounds). The last column: shadelab
// single / Embree single for closest hit, shadelab batched / (Embree 16-wide
// / 2) for occlusion: issue 11's goal 2 is met where it is >= 1.
int main(int argc, char** argv) {
    RTCDevice dev = rtcNewDevice("threads=1");
    if (argc > 2 && std::string(argv[1]) == "--closest") {
        const Mesh sphere = make_uv_sphere_with_about(100000);
        RTCScene s = make_scene(dev, sphere);
        closest_rounds(s, sphere, std::max(1, std::stoi(argv[2])));
        rtcReleaseScene(s);
        rtcReleaseDevice(dev);
        return 0;
    }
    std::printf("Embree %d.%d against shadelab, 1 thread, Mrays/s (median of 5 runs)\n", RTC_VERSION_MAJOR,
                RTC_VERSION_MINOR);
    std::printf("%-40s %8s %8s %8s %8s | %8s %8s | %6s\n", "workload", "rays", "embree-1", "embree-8", "embree-16",
                "ours-1", "ours-bat", "goal");
    const Mesh sphere = make_uv_sphere_with_about(100000);
    RTCScene s = make_scene(dev, sphere);
    closest_row(s, sphere);
    shadow_row("1080p floor shadow rays, sphere 100k", s, sphere, cli::shadow_rays(-1.0f));
    rtcReleaseScene(s);
    model_row(dev, "1080p floor shadow rays, koala 100k", "../shared/models/koala/koala.obj");
    model_row(dev, "1080p floor shadow rays, bunny 69k", "../shared/models/bunny/stanford-bunny.obj");
    rtcReleaseDevice(dev);
}
