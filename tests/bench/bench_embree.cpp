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

// Mrays/s, one thread, median of 5 runs each. The last column: shadelab
// single / Embree single for closest hit, shadelab batched / (Embree 16-wide
// / 2) for occlusion: issue 11's goal 2 is met where it is >= 1.
int main() {
    RTCDevice dev = rtcNewDevice("threads=1");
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
