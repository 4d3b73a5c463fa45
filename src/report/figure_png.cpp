// figure_png.cpp — a Figure (figure.hpp) drawn into an image by the
// renderer's own rasterizer (text.hpp): the raster back end.
#include <algorithm>
#include <cmath>
#include <string>

#include "report/figure.hpp"
#include "report/text.hpp"

namespace shadelab {

namespace {

// stb_easy_font draws ASCII only: × and – are spelled plainly, anything
// else that is not ASCII is left out (the SVG keeps the original).
std::string ascii(const std::string& text) {
    std::string out;
    for (size_t i = 0; i < text.size(); ++i) {
        if (text.compare(i, 2, "\xC3\x97") == 0) out += 'x', i += 1;         // ×
        else if (text.compare(i, 3, "\xE2\x80\x93") == 0) out += '-', i += 2;  // –
        else if (text.compare(i, 3, "\xE2\x80\xA6") == 0) out += "...", i += 2;  // …
        else if (static_cast<unsigned char>(text[i]) < 0x80) out += text[i];
    }
    return out;
}

// A polyline, solid or dashed. The dash pattern runs on across corners
// (as SVG's stroke-dasharray does), so a dashed line bending at a point
// keeps its rhythm.
void draw_stroke(Image& image, const FigureStroke& s) {
    float phase = 0.0f;  // distance into the current on+off period
    for (size_t i = 1; i < s.points.size(); ++i) {
        const glm::vec2 a = s.points[i - 1], b = s.points[i];
        if (!(s.dash > 0.0f)) {
            draw_line(image, a, b, s.width, s.colour);
            continue;
        }
        const float len = glm::length(b - a);
        if (!(len > 0.0f) || !std::isfinite(len)) continue;
        for (float t = 0.0f; t < len;) {
            const float in_period = std::fmod(phase, 2.0f * s.dash);
            const bool on = in_period < s.dash;
            const float step = std::min(len - t, (on ? s.dash : 2.0f * s.dash) - in_period);
            if (!(step > 0.0f)) break;  // float rounding at a dash end: never loop in place
            if (on) draw_line(image, a + (b - a) * (t / len), a + (b - a) * ((t + step) / len), s.width, s.colour);
            t += step, phase += step;
        }
    }
}

int left_edge(const FigureText& t, const std::string& text) {
    const int w = text_width(text, t.size);
    const int x = static_cast<int>(std::lround(t.at.x));
    return t.anchor == TextAnchor::start ? x : t.anchor == TextAnchor::middle ? x - w / 2 : x - w;
}

}  // namespace

Image figure_image(const Figure& f) {
    Image img = make_image(f.width, f.height, f.background);
    for (const FigureStroke& s : f.strokes) draw_stroke(img, s);
    for (const FigureShape& s : f.shapes) fill_polygon(img, s.corners.data(), static_cast<int>(s.corners.size()), s.colour);
    for (const FigureText& t : f.texts) {
        const std::string text = ascii(t.text);
        draw_text(img, left_edge(t, text), static_cast<int>(std::lround(t.at.y)), text, t.size, t.colour);
    }
    return img;
}

}  // namespace shadelab
