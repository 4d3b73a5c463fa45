// text.hpp — text, rectangles and lines drawn by the renderer's own
// rasterizer into an image: the labels of compare sheets and the report's plot.
#pragma once
#include <string_view>

#include <glm/glm.hpp>

#include "shadelab/image.hpp"

namespace shadelab {

// Text from stb_easy_font (quads, no font files), each quad drawn as two
// triangles by the renderer's own rasterizer (raster.hpp). `scale` is an
// integer pixel zoom; (x, y) is the top-left corner in image pixels (row 0
// at the top). Colour is linear RGB in [0,1].
void draw_text(Image& image, int x, int y, std::string_view text, int scale, glm::vec3 colour);
int text_width(std::string_view text, int scale);
int text_height(int scale);

// A filled axis-aligned rectangle and a thin line (as a quad), also
// through the rasterizer: for sheets and plots.
void fill_rect(Image& image, int x0, int y0, int x1, int y1, glm::vec3 colour);
void draw_line(Image& image, glm::vec2 a, glm::vec2 b, float width, glm::vec3 colour);
// A filled convex polygon of up to 8 corners (either winding; more are
// ignored): the plot's markers.
void fill_polygon(Image& image, const glm::vec2* corners, int count, glm::vec3 colour);

}  // namespace shadelab
