// medium_lights.hpp — the lights that feed a medium, one emitter at a time:
// point and directional lights, and the samples of every active area light
// drawn as the traced path draws them for surfaces (direct_light.cpp: the
// light's sample count, strata_layout, area_light_sample_seed),
// so the probe hits (subsurface.cpp) and the walk's collisions
// (random_walk.cpp) see the same lights as every other surface.
#pragma once
#include <cmath>
#include <cstdint>

#include <glm/glm.hpp>

#include "scene/area_light.hpp"
#include "shade/shade_rows.hpp"

namespace shadelab {

// One light, or one sample of an area light, as a receiver sees it.
struct Emitter {
    enum Kind : uint8_t { point, directional, area_sample } kind = point;
    bool shadowed = false;
    glm::vec3 at{0.0f};       // position (point, area sample) or unit direction towards the light (directional)
    glm::dvec3 power{0.0};    // intensity (point), radiance E (directional), radiance Le (area sample)
    const PreparedLight* light = nullptr;  // area sample: its light
    LightSample sample{};                  // area sample: the point drawn on it
    int samples = 1;                       // area sample: of how many
};

// What an emitter gives at receiver x: the unit direction towards it, the
// distance to it (INFINITY for directional) and the irradiance on a surface
// facing it (no receiver cosine): E (directional), I/r² (point),
// Le·cosθ_light/r²/pdf/N (area sample, area_light.hpp's sample_weight).
struct Arrival {
    glm::vec3 dir{0.0f};
    float dist = 0.0f;
    glm::dvec3 e{0.0};
    bool ok = false;  // false: x is on the light, or the sample weighs nothing
};
Arrival arrival(const Emitter& e, glm::vec3 x);

// Whether nothing blocks the segment from x (offset off its surface along
// the side of unit normal `side`, which faces the light) to the emitter;
// `ignore` is x's own triangle. Counts the ray.
bool emitter_visible(const Bvh& bvh, const Emitter& e, glm::vec3 x, glm::vec3 side, uint32_t ignore, uint64_t& rays);

// Calls f(const Emitter&) for every sample of every active area light,
// seeded from `point_seed` as the traced path seeds a pixel's samples.
template <class F>
void for_each_area_sample(const ShadeFrame& job, uint32_t point_seed, F&& f) {
    for (size_t j = 0; j < job.area.lights.size(); ++j) {
        const uint32_t li = job.area.lights[j];
        const AreaLight& light = job.settings.area_lights[li];
        const PreparedLight prepared = prepare_light(light);
        if (!prepared.ok) continue;
        Emitter e;
        e.kind = Emitter::area_sample, e.shadowed = job.area.shadows[j] != 0, e.light = &prepared;
        e.samples = job.area.samples[j];
        e.power = glm::dvec3(glm::min(light.radiance, glm::vec3(max_light)));
        const StrataLayout strata = strata_layout(e.samples);
        const uint32_t seed = area_light_sample_seed(point_seed, li);
        for (int smp = 0; smp < e.samples; ++smp) {
            const glm::vec2 u = stratified_sample(strata, smp, seed);
            e.sample = sample_light(prepared, u.x, u.y);
            e.at = e.sample.position;
            f(static_cast<const Emitter&>(e));
        }
    }
}

// Calls f(const Emitter&) for every point and directional light (the
// shadowed ones marked), then for every area-light sample (above).
template <class F>
void for_each_emitter(const ShadeFrame& job, uint32_t point_seed, F&& f) {
    for (const LightArrays* l : {&job.lights, &job.shadowed}) {
        Emitter e;
        e.shadowed = l == &job.shadowed;
        e.kind = Emitter::point;
        for (int i = 0; i < l->point_count; ++i) {
            e.at = {l->pos_x[i], l->pos_y[i], l->pos_z[i]}, e.power = {l->int_r[i], l->int_g[i], l->int_b[i]};
            f(static_cast<const Emitter&>(e));
        }
        e.kind = Emitter::directional;
        for (int i = 0; i < l->directional_count; ++i) {
            e.at = {l->dir_x[i], l->dir_y[i], l->dir_z[i]}, e.power = {l->rad_r[i], l->rad_g[i], l->rad_b[i]};
            f(static_cast<const Emitter&>(e));
        }
    }
    for_each_area_sample(job, point_seed, f);
}

}  // namespace shadelab
