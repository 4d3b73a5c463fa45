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

#include "shadelab/geometry.hpp"
#include "shadelab/obj_load.hpp"

using namespace shadelab;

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

struct SimpleRay {
    glm::vec3 o, d;
    float tmax;
};

RTCRay to_rtc(const SimpleRay& r) {
    RTCRay e{};
    e.org_x = r.o.x, e.org_y = r.o.y, e.org_z = r.o.z, e.tnear = 0.0f;
    e.dir_x = r.d.x, e.dir_y = r.d.y, e.dir_z = r.d.z, e.time = 0.0f;
    e.tfar = r.tmax, e.mask = ~0u, e.id = 0, e.flags = 0;
    return e;
}

glm::vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<float> g;
    for (;;) {
        const glm::vec3 v(g(rng), g(rng), g(rng));
        if (glm::dot(v, v) > 1e-6f) return glm::normalize(v);
    }
}

std::vector<SimpleRay> shadow_rays(float floor_y) {
    const glm::vec3 light(2.0f, 3.0f, 1.0f);
    std::vector<SimpleRay> rays;
    for (int j = 0; j < 1080; ++j)
        for (int i = 0; i < 1920; ++i) {
            const glm::vec3 o(-4.0f + 8.0f * (i + 0.5f) / 1920, floor_y + 1e-3f, -4.0f + 8.0f * (j + 0.5f) / 1080);
            rays.push_back({o, light - o, 1.0f - 1e-4f});
        }
    return rays;
}

void closest_row(RTCScene scene) {
    std::mt19937 rng(12);
    std::vector<SimpleRay> rays;
    for (int i = 0; i < 200000; ++i) rays.push_back({(i % 2 ? 0.9f : 3.0f) * random_unit(rng), random_unit(rng), INFINITY});
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    const double s = median_seconds([&] {
        for (const SimpleRay& r : rays) {
            RTCRayHit rh{};
            rh.ray = to_rtc(r);
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(scene, &ctx, &rh);
        }
    });
    std::printf("%-44s %9zu %12.2f %12s\n", "random closest hit, sphere 100k", rays.size(), rays.size() / s * 1e-6, "-");
}

void shadow_row(const char* name, RTCScene scene, const std::vector<SimpleRay>& rays) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    const double single = median_seconds([&] {
        for (const SimpleRay& r : rays) {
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
                const SimpleRay& r = rays[live ? b + k : b];
                p.org_x[k] = r.o.x, p.org_y[k] = r.o.y, p.org_z[k] = r.o.z, p.tnear[k] = 0.0f;
                p.dir_x[k] = r.d.x, p.dir_y[k] = r.d.y, p.dir_z[k] = r.d.z, p.tfar[k] = r.tmax;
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
    shadow_row("1080p floor shadow rays, sphere 100k", s, shadow_rays(-1.0f));
    std::vector<std::string> warnings;
    try {
        const Mesh bunny = load_obj("../shared/models/bunny/stanford-bunny.obj", ModelPlacement{true, glm::dmat4(1.0)},
                                    &warnings);
        float floor_y = INFINITY;
        for (const glm::vec3& p : bunny.positions) floor_y = std::min(floor_y, p.y);
        RTCScene b = make_scene(dev, bunny);
        shadow_row("1080p floor shadow rays, bunny 69k", b, shadow_rays(floor_y));
        rtcReleaseScene(b);
    } catch (const std::exception& e) {
        std::printf("bunny skipped: %s\n", e.what());
    }
    rtcReleaseScene(s);
    rtcReleaseDevice(dev);
}
