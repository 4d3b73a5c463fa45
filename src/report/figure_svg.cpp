// figure_svg.cpp — a Figure (figure.hpp) written as an SVG document: the
// vector back end. Coordinates are the Figure's pixels (viewBox = size), so
// the SVG overlays the PNG; text stays text (<text>), searchable and sharp.
#include <cstdio>
#include <string>

#include "report/figure.hpp"

namespace shadelab {

namespace {

// The same 8-bit value the PNG gets for a linear colour.
std::string svg_colour(glm::vec3 c) {
    char s[8];
    std::snprintf(s, sizeof s, "#%02x%02x%02x", encode_channel(c.r, false), encode_channel(c.g, false),
                  encode_channel(c.b, false));
    return s;
}

std::string num(float v) {
    char s[32];
    std::snprintf(s, sizeof s, "%.2f", static_cast<double>(v));
    std::string out = s;
    while (out.back() == '0') out.pop_back();  // 12.50 -> 12.5, 3.00 -> 3
    if (out.back() == '.') out.pop_back();
    return out == "-0" ? "0" : out;
}

// Text and attribute values: the five XML specials escaped, control bytes
// (not allowed in XML 1.0) dropped.
std::string xml_escape(const std::string& text) {
    std::string out;
    for (const char c : text) {
        if (c == '&') out += "&amp;";
        else if (c == '<') out += "&lt;";
        else if (c == '>') out += "&gt;";
        else if (c == '"') out += "&quot;";
        else if (c == '\'') out += "&apos;";
        else if (static_cast<unsigned char>(c) >= 0x20 || c == '\t') out += c;
    }
    return out;
}

std::string points(const std::vector<glm::vec2>& ps) {
    std::string s;
    for (const glm::vec2& p : ps) s += (s.empty() ? "" : " ") + num(p.x) + "," + num(p.y);
    return s;
}

std::string stroke_element(const FigureStroke& s) {
    std::string paint = " stroke=\"" + svg_colour(s.colour) + "\" stroke-width=\"" + num(s.width) + "\"";
    if (s.dash > 0.0f) paint += " stroke-dasharray=\"" + num(s.dash) + "\"";
    if (s.series.empty() && s.points.size() == 2)
        return "<line x1=\"" + num(s.points[0].x) + "\" y1=\"" + num(s.points[0].y) + "\" x2=\"" + num(s.points[1].x) +
               "\" y2=\"" + num(s.points[1].y) + "\"" + paint + "/>\n";
    const std::string name = s.series.empty() ? "" : " data-series=\"" + xml_escape(s.series) + "\"";
    return "<polyline" + name + " points=\"" + points(s.points) + "\" fill=\"none\"" + paint +
           " stroke-linejoin=\"round\"/>\n";
}

// stb_easy_font's glyphs fill about rows 1..8 of its 12-unit line: a 10-unit
// sans-serif font with its baseline 9 units below the top edge looks alike.
std::string text_element(const FigureText& t) {
    static const char* const anchors[] = {"start", "middle", "end"};
    const int size = t.size < 1 ? 1 : t.size;
    return "<text x=\"" + num(t.at.x) + "\" y=\"" + num(t.at.y + 9.0f * static_cast<float>(size)) +
           "\" font-size=\"" + std::to_string(10 * size) + "\" text-anchor=\"" + anchors[static_cast<int>(t.anchor)] +
           "\" fill=\"" + svg_colour(t.colour) + "\">" + xml_escape(t.text) + "</text>\n";
}

}  // namespace

std::string figure_svg(const Figure& f) {
    const std::string w = std::to_string(f.width), h = std::to_string(f.height);
    std::string s = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                    "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + w + "\" height=\"" + h +
                    "\" viewBox=\"0 0 " + w + " " + h + "\" font-family=\"Helvetica, Arial, sans-serif\">\n";
    s += "<rect x=\"0\" y=\"0\" width=\"" + w + "\" height=\"" + h + "\" fill=\"" + svg_colour(f.background) + "\"/>\n";
    for (const FigureStroke& st : f.strokes) s += stroke_element(st);
    for (const FigureShape& sh : f.shapes)
        s += "<polygon points=\"" + points(sh.corners) + "\" fill=\"" + svg_colour(sh.colour) + "\"/>\n";
    for (const FigureText& t : f.texts) s += text_element(t);
    return s + "</svg>\n";
}

}  // namespace shadelab
