// bench_embree.cpp — the yardstick: the workloads of shadelab bench's ray
// table (src/cli/bench_rays.cpp) traced by Embree 3, one thread. A separate
// program (`make bench-embree`), never linked into lib/ or bin/shadelab.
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

void closest_row(RTCScene scene) {
    const std::vector<Ray> rays = cli::random_rays();
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    const double s = median_seconds([&] {
        for (const Ray& r : rays) {
            RTCRayHit rh{};
            rh.ray = to_rtc(r);
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(scene, &ctx, &rh);
        }
    });
    std::printf("%-44s %9zu %12.2f %12s\n", "random closest hit, sphere 100k", rays.size(), rays.size() / s * 1e-6, "-");
}

void shadow_row(const char* name, RTCScene scene, const std::vector<Ray>& rays) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    const double single = median_seconds([&] {
        for (const Ray& r : rays) {
            RTCRay e = to_rtc(r);
            rtcOccluded1(scene, &ctx, &e);
        }
    });
    const double packets = median_seconds([&] {
        for (size_t b = 0; b < rays.size(); b += 8) {
            alignas(32) RTCRay8 p{};
            alignas(32) int valid[8];
            for (int k = 0; k < 8; ++k) {
                const bool live = b + k < rays.size();
                valid[k] = live ? -1 : 0;
                const Ray& r = rays[live ? b + k : b];
                p.org_x[k] = r.origin.x, p.org_y[k] = r.origin.y, p.org_z[k] = r.origin.z, p.tnear[k] = 0.0f;
                p.dir_x[k] = r.dir.x, p.dir_y[k] = r.dir.y, p.dir_z[k] = r.dir.z, p.tfar[k] = r.tmax;
                p.mask[k] = ~0u, p.time[k] = 0.0f, p.id[k] = 0, p.flags[k] = 0;
            }
            rtcOccluded8(valid, scene, &ctx, &p);
        }
    });
    std::printf("%-44s %9zu %12.2f %12.2f\n", name, rays.size(), rays.size() / single * 1e-6,
                rays.size() / packets * 1e-6);
}

}  // namespace

int main() {
    RTCDevice dev = rtcNewDevice("threads=1");
    std::printf("Embree %d.%d, 1 thread, median of 5 runs       rays  single Mrays/s  packet-8 Mrays/s\n",
                RTC_VERSION_MAJOR, RTC_VERSION_MINOR);
    const Mesh sphere = make_uv_sphere_with_about(100000);
    RTCScene s = make_scene(dev, sphere);
    closest_row(s);
    shadow_row("1080p floor shadow rays, sphere 100k", s, cli::shadow_rays(-1.0f));
    std::vector<std::string> warnings;
    try {
        const Mesh bunny = load_obj("../shared/models/bunny/stanford-bunny.obj", ModelPlacement{true, glm::dmat4(1.0)},
                                    &warnings);
        float floor_y = INFINITY;
        for (const glm::vec3& p : bunny.positions) floor_y = std::min(floor_y, p.y);
        RTCScene b = make_scene(dev, bunny);
        shadow_row("1080p floor shadow rays, bunny 69k", b, cli::shadow_rays(floor_y));
        rtcReleaseScene(b);
    } catch (const std::exception& e) {
        std::printf("bunny skipped: %s\n", e.what());
    }
    rtcReleaseScene(s);
    rtcReleaseDevice(dev);
}
