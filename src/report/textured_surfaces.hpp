// textured_surfaces.hpp — the textured geometry of the report's texture
// knobs (report.cpp): a checker texture, and one height field given three
// ways (a bump map's texels, a flat UV-mapped plane to carry it, and the
// same field as displaced geometry with its exact normals), all from one
// definition so the bump map and its reference cannot drift apart.
#pragma once
#include <glm/glm.hpp>

#include "shadelab/mesh.hpp"
#include "shadelab/texture.hpp"
#include "report/reference.hpp"

namespace shadelab {

// A size x size checker of `squares` x `squares` cells, colours a and b
// (linear), cell (0, 0) a.
SharedTexture checker_texture(int size, int squares, glm::vec3 a, glm::vec3 b);

// h(u, v) = amplitude · (1 + sin(2πk u) · sin(2πk v)), k = periods, over the
// rectangle corner + u·edge1 + v·edge2 (u, v in [0, 1]), raised along
// N = normalize(edge1 × edge2). Periodic in u and v, so the bump map tiles.
struct HeightField {
    glm::dvec3 corner, edge1, edge2;
    double amplitude = 0.0;
    int periods = 1;
    double height(double u, double v) const;
    glm::dvec2 gradient(double u, double v) const;  // (dh/du, dh/dv)
};

// The two surfaces of the texture knobs (report.cpp). A floor of 20 x 40
// units (normal +Y), its texture coordinates 0..1 across it (the knob's
// map -s repeats the texture).
inline const TexturedRectangle checker_floor{{-10, 0, 2}, {20, 0, 0}, {0, 0, -40}, {0, 0}, {1, 0}, {0, 1}, 0};
// A 2 x 2 plane (normal +Y) with 8 x 8 bumps 4 thousandths high: slopes
// up to 2π·8·0.004/2 ≈ 0.1, shallow enough that the parallax a bump map
// leaves out (about slope / tan(view elevation) of the relief's shading)
// stays small next to the normals it gets right or wrong.
inline const HeightField waves{{-1, 0, 1}, {2, 0, 0}, {0, 0, -2}, 0.004, 8};

// The field as a bump map of size x size texels: red = h / (2·amplitude)
// at each texel centre (in [0, 1]); used with -bm 2·amplitude
// (bump_multiplier below) the map's height is h again.
SharedTexture height_texture(const HeightField& field, int size);
inline float bump_multiplier(const HeightField& field) { return static_cast<float>(2.0 * field.amplitude); }

// The rectangle as cells x cells quads (two triangles each, counter-clockwise
// about N), texture coordinates (u, v), one material (none set). With
// `displaced`, each vertex is raised by h along N and gets the field's exact
// normal normalize(P_u × P_v), P_u = edge1 + h_u N, P_v = edge2 + h_v N;
// without, the flat plane at the field's mean height (amplitude) and N, so
// that its edges are where the relief's are on average.
Mesh height_field_grid(const HeightField& field, int cells, bool displaced);

}  // namespace shadelab
