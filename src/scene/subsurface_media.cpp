// subsurface_media.cpp — Jensen et al. 2001, Table 2 (subsurface_media.hpp).
#include "scene/subsurface_media.hpp"

#include <algorithm>
#include <array>
#include <cctype>

namespace shadelab {

namespace {

// Jensen, Marschner, Levoy & Hanrahan 2001, Table 2: σs' and σa in 1/mm
// (R, G, B) and η, as printed. Spectralon's σa is printed as 0.00.
constexpr std::array<MeasuredMedium, 12> table = {{
    {"apple", {2.29f, 2.39f, 1.97f}, {0.0030f, 0.0034f, 0.046f}, 1.3f},
    {"chicken1", {0.15f, 0.21f, 0.38f}, {0.015f, 0.077f, 0.19f}, 1.3f},
    {"chicken2", {0.19f, 0.25f, 0.32f}, {0.018f, 0.088f, 0.20f}, 1.3f},
    {"cream", {7.38f, 5.47f, 3.15f}, {0.0002f, 0.0028f, 0.0163f}, 1.3f},
    {"ketchup", {0.18f, 0.07f, 0.03f}, {0.061f, 0.97f, 1.45f}, 1.3f},
    {"marble", {2.19f, 2.62f, 3.00f}, {0.0021f, 0.0041f, 0.0071f}, 1.5f},
    {"potato", {0.68f, 0.70f, 0.55f}, {0.0024f, 0.0090f, 0.12f}, 1.3f},
    {"skimmilk", {0.70f, 1.22f, 1.90f}, {0.0014f, 0.0025f, 0.0142f}, 1.3f},
    {"skin1", {0.74f, 0.88f, 1.01f}, {0.032f, 0.17f, 0.48f}, 1.3f},
    {"skin2", {1.09f, 1.59f, 1.79f}, {0.013f, 0.070f, 0.145f}, 1.3f},
    {"spectralon", {11.6f, 20.4f, 14.9f}, {0.0f, 0.0f, 0.0f}, 1.3f},
    {"wholemilk", {2.55f, 3.21f, 3.77f}, {0.0011f, 0.0024f, 0.014f}, 1.3f},
}};

bool same_ignoring_case(std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
           });
}

}  // namespace

std::span<const MeasuredMedium> measured_media() { return table; }

const MeasuredMedium* find_medium(std::string_view name) {
    for (const MeasuredMedium& m : table)
        if (same_ignoring_case(m.name, name)) return &m;
    return nullptr;
}

std::string medium_names() {
    std::string s;
    for (const MeasuredMedium& m : table) s += (s.empty() ? "" : ", ") + std::string(m.name);
    return s;
}

}  // namespace shadelab
