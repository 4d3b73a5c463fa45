// medium_lights.cpp — emitters as a medium's boundary sees them (medium_lights.hpp).
#include "shade/medium_lights.hpp"

#include "shadelab/geometry.hpp"

namespace shadelab {

namespace {

// Shadow rays to an area sample stop this fraction short of it: the sample
// lies on the light's own triangles (as direct_light.cpp's shadow rays).
constexpr float area_shadow_end = 1.0f - 1e-4f;

}  // namespace

Arrival arrival(const Emitter& e, glm::vec3 x) {
    Arrival a;
    if (e.kind == Emitter::directional) {
        a.dir = e.at, a.dist = INFINITY, a.e = e.power, a.ok = true;
        return a;
    }
    const glm::vec3 d = e.at - x;
    const float r2 = glm::dot(d, d);
    if (!(r2 > tiny_length2)) return a;
    a.dir = d * inverse_length(r2), a.dist = std::sqrt(r2);
    const double w = e.kind == Emitter::point ? double(inverse_square_falloff(r2))
                                              : double(sample_weight(*e.light, e.sample, x, e.samples));
    a.e = w * e.power;
    a.ok = w > 0.0;
    return a;
}

bool emitter_visible(const Bvh& bvh, const Emitter& e, glm::vec3 x, glm::vec3 side, uint32_t ignore, uint64_t& rays) {
    ++rays;
    Ray ray;
    ray.origin = offset_ray_origin(x, side);
    const bool infinite = e.kind == Emitter::directional;
    ray.dir = infinite ? e.at : e.at - ray.origin;
    ray.tmax = infinite ? INFINITY : e.kind == Emitter::point ? 1.0f : area_shadow_end;
    ray.ignore = ignore;
    return !occluded(bvh, ray);
}

}  // namespace shadelab
