// light_fixture.hpp — a set of point and directional lights as the
// LightArrays the shading kernel reads (test_shade.cpp, test_kernel_lanes.cpp).
#pragma once
#include <random>
#include <vector>

#include <glm/glm.hpp>

#include "shade/shade.hpp"

namespace shadelab::fixture {

struct Lights {
    std::vector<float> pp[3], pi[3], dd[3], dr[3];  // point positions, intensities; directions, radiances
    LightArrays arrays(glm::vec3 eye, glm::vec3 la) const {
        LightArrays l;
        l.point_count = static_cast<int>(pp[0].size());
        l.directional_count = static_cast<int>(dd[0].size());
        l.pos_x = pp[0].data(), l.pos_y = pp[1].data(), l.pos_z = pp[2].data();
        l.int_r = pi[0].data(), l.int_g = pi[1].data(), l.int_b = pi[2].data();
        l.dir_x = dd[0].data(), l.dir_y = dd[1].data(), l.dir_z = dd[2].data();
        l.rad_r = dr[0].data(), l.rad_g = dr[1].data(), l.rad_b = dr[2].data();
        l.ambient_r = la.r, l.ambient_g = la.g, l.ambient_b = la.b;
        l.eye_x = eye.x, l.eye_y = eye.y, l.eye_z = eye.z;
        return l;
    }
    void point(glm::vec3 p, glm::vec3 i) {
        for (int c = 0; c < 3; ++c) pp[c].push_back(p[c]), pi[c].push_back(i[c]);
    }
    void towards(glm::vec3 d, glm::vec3 r) {
        d = glm::normalize(d);
        for (int c = 0; c < 3; ++c) dd[c].push_back(d[c]), dr[c].push_back(r[c]);
    }
};

// ShadePoints over a kernel test's slot arrays whose first 13 slots are
// position, normal, Kd, Ks and Ns (the blocks of test_sampled_lanes.cpp and
// test_shadowed_lanes.cpp); no texture coordinates.
inline ShadePoints points_of(const std::vector<float>* a) {
    return ShadePoints{a[0].data(), a[1].data(), a[2].data(),  a[3].data(),  a[4].data(),  a[5].data(),
                       nullptr,     nullptr,     nullptr,      a[6].data(),  a[7].data(),  a[8].data(),
                       a[9].data(), a[10].data(), a[11].data(), a[12].data()};
}

// A random unit vector (normal components, normalised).
inline glm::vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<float> g;
    for (;;) {
        const glm::vec3 v(g(rng), g(rng), g(rng));
        if (glm::dot(v, v) > 1e-6f) return glm::normalize(v);
    }
}

}  // namespace shadelab::fixture
