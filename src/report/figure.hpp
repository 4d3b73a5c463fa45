// figure.hpp — a 2-D figure as plain data, and its two back ends.
//
// A plot's layout is computed once, into a Figure (pixel coordinates, y
// down, row 0 at the top); figure_image draws it with the renderer's own
// rasterizer (text.hpp) and figure_svg writes it as SVG. Both read the same
// primitives in the same order, so the PNG and the SVG cannot drift apart:
// the only differences are the font (stb_easy_font against the viewer's
// sans-serif) and that the SVG keeps non-ASCII text that stb cannot draw.
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/image.hpp"

namespace shadelab {

// Where a text's `at` lies on its top edge.
enum class TextAnchor { start, middle, end };

struct FigureText {
    glm::vec2 at{0.0f};  // the top edge: its left end, middle or right end (anchor)
    std::string text{};  // UTF-8, one line
    TextAnchor anchor = TextAnchor::start;
    int size = 1;        // stb_easy_font's integer zoom; a 12-pixel line per unit
    glm::vec3 colour{0.0f};
};

// A polyline (two points for a plain line). `dash` > 0 draws dashes of that
// length with gaps of the same length; `series` names a data line (empty
// for axes, grid and legend strokes), kept in the SVG as data-series.
struct FigureStroke {
    std::vector<glm::vec2> points{};
    float width = 1.0f;
    glm::vec3 colour{0.0f};
    float dash = 0.0f;
    std::string series{};
};

// A filled convex polygon of at most 8 corners: a marker or a swatch.
struct FigureShape {
    std::vector<glm::vec2> corners;
    glm::vec3 colour{0.0f};
};

// Drawn in this order: background, strokes, shapes, texts (each in turn in
// the order given), so markers sit on lines and labels on top of both.
struct Figure {
    int width = 0, height = 0;
    glm::vec3 background{1.0f};
    std::vector<FigureStroke> strokes;
    std::vector<FigureShape> shapes;
    std::vector<FigureText> texts;
};

// Linear RGB in [0, 1], encoded to 8 bits as the renderer's own PNGs are.
Image figure_image(const Figure& figure);

// A standalone SVG 1.1 document: data strokes as <polyline>, the others as
// <line> (two points) or <polyline>, shapes as <polygon>, texts as <text>.
std::string figure_svg(const Figure& figure);

}  // namespace shadelab
