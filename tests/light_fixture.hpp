// light_fixture.hpp — a set of point and directional lights as the
// LightArrays the shading kernel reads (test_shade.cpp, test_kernel_lanes.cpp).
#pragma once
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

}  // namespace shadelab::fixture
