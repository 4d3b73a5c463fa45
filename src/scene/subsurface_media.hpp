// subsurface_media.hpp — the measured scattering media an MTL
// `subsurface NAME` names: Jensen, Marschner, Levoy & Hanrahan 2001,
// "A Practical Model for Subsurface Light Transport", Table 2.
#pragma once
#include <span>
#include <string>
#include <string_view>

#include <glm/glm.hpp>

namespace shadelab {

// One row of the table: coefficients per millimetre for R, G, B.
struct MeasuredMedium {
    std::string_view name;     // lower case, as the MTL key takes it (case-insensitive)
    glm::vec3 sigma_s_prime;   // reduced scattering σs', 1/mm
    glm::vec3 sigma_a;         // absorption σa, 1/mm
    float eta;                 // relative index of refraction
};

std::span<const MeasuredMedium> measured_media();

// The medium called `name` (ignoring case), or null.
const MeasuredMedium* find_medium(std::string_view name);

// "apple, chicken1, ..." for messages.
std::string medium_names();

}  // namespace shadelab
