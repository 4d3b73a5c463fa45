// sheet.hpp — labelled comparison sheets and text drawn by the rasterizer.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/image.hpp"
#include "shadelab/scene.hpp"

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

struct CompareOptions {
    bool timing = true;  // label each panel with its render time (median)
    bool diff = false;   // add a row of difference heat maps
    int timing_frames = 3;
};

// One panel of a sheet, for callers and tests.
struct PanelResult {
    std::string label;
    double median_ms = 0;
    double max_diff = 0;  // against the reference panel of its row (diff row)
};

// Renders `scene` as a sheet: columns flat / Gouraud / Phong shading, rows
// Phong / Blinn-Phong reflection, each panel labelled with its mode (and
// time). With `diff`, one more row of heat maps (see README).
Image compare_sheet(const Scene& scene, const CompareOptions& options, std::vector<PanelResult>* panels);

}  // namespace shadelab
