// textured_surfaces.cpp — checker and height-field textures and meshes
// for the texture knobs (textured_surfaces.hpp).
#include "report/textured_surfaces.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace shadelab {

namespace {
constexpr double two_pi = 6.283185307179586476925;
}

SharedTexture checker_texture(int size, int squares, glm::vec3 a, glm::vec3 b) {
    std::vector<glm::vec4> texels(static_cast<size_t>(size) * size);
    const int cell = std::max(1, size / std::max(squares, 1));
    for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i)
            texels[static_cast<size_t>(j) * size + i] = glm::vec4((i / cell + j / cell) % 2 == 0 ? a : b, 1.0f);
    return texture_from_texels(size, size, std::move(texels), "checker " + std::to_string(size));
}

double HeightField::height(double u, double v) const {
    return amplitude * (1.0 + std::sin(two_pi * periods * u) * std::sin(two_pi * periods * v));
}

glm::dvec2 HeightField::gradient(double u, double v) const {
    const double w = two_pi * periods, su = std::sin(w * u), sv = std::sin(w * v);
    return amplitude * w * glm::dvec2(std::cos(w * u) * sv, su * std::cos(w * v));
}

SharedTexture height_texture(const HeightField& field, int size) {
    std::vector<glm::vec4> texels(static_cast<size_t>(size) * size);
    for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
            // Texel (i, j) has its centre at ((i + 1/2)/n, (j + 1/2)/n) (texture.hpp).
            const double h = field.height((i + 0.5) / size, (j + 0.5) / size) / (2.0 * field.amplitude);
            texels[static_cast<size_t>(j) * size + i] = glm::vec4(glm::vec3(static_cast<float>(h)), 1.0f);
        }
    return texture_from_texels(size, size, std::move(texels), "height field " + std::to_string(size));
}

Mesh height_field_grid(const HeightField& f, int cells, bool displaced) {
    Mesh m;
    const glm::dvec3 n = glm::normalize(glm::cross(f.edge1, f.edge2));
    for (int j = 0; j <= cells; ++j)
        for (int i = 0; i <= cells; ++i) {
            const double u = static_cast<double>(i) / cells, v = static_cast<double>(j) / cells;
            const double h = displaced ? f.height(u, v) : f.amplitude;
            const glm::dvec2 g = displaced ? f.gradient(u, v) : glm::dvec2(0.0);
            m.positions.push_back(glm::vec3(f.corner + u * f.edge1 + v * f.edge2 + h * n));
            m.normals.push_back(glm::vec3(glm::normalize(glm::cross(f.edge1 + g.x * n, f.edge2 + g.y * n))));
            m.texcoords.push_back(glm::vec2(static_cast<float>(u), static_cast<float>(v)));
        }
    const auto at = [cells](int i, int j) { return static_cast<uint32_t>(j * (cells + 1) + i); };
    for (int j = 0; j < cells; ++j)
        for (int i = 0; i < cells; ++i) {
            m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    m.material_of.assign(m.triangles.size(), 0);
    return m;
}

}  // namespace shadelab
