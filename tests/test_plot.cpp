// test_plot.cpp — the report's plot: series grouping, the shared layout and
// its SVG back end (well-formed, one polyline per series, labels as text).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "report/figure.hpp"
#include "shadelab/report.hpp"

using namespace shadelab;

namespace {

SettingResult row(const std::string& series, double ms, double rmse) {
    SettingResult r;
    r.label = series + " row";
    r.series = series;
    r.ms = {ms, ms, ms};
    r.error.rmse = rmse;
    return r;
}

// Two knobs: one with three series (a zero-error row among them), one
// with a single unnamed series whose times do not rise with its settings.
std::vector<KnobResult> small_report() {
    KnobResult a;
    a.name = "1. Shading mode x tessellation (sphere)";
    a.rows = {row("flat", 1.0, 0.1), row("flat", 2.0, 0.05), row("Gouraud", 1.5, 0.08), row("Phong", 3.0, 0.0),
              row("Phong", 4.0, 0.01), row("flat", 3.0, 0.02)};
    KnobResult b;
    b.name = "2. Depth <&> \"quoted\": detail";
    b.rows = {row("", 10.0, 0.3), row("", 5.0, 0.2), row("", 20.0, 0.001)};
    return {a, b};
}

size_t count(const std::string& s, const std::string& needle) {
    size_t n = 0;
    for (size_t at = s.find(needle); at != std::string::npos; at = s.find(needle, at + 1)) ++n;
    return n;
}

// Why `xml` is not well-formed in the basic sense, or empty: every tag
// closed in order, one root <svg>, no raw '<' or stray '&' in text.
std::string xml_problem(const std::string& xml) {
    std::vector<std::string> open;
    int roots = 0;
    for (size_t i = 0; i < xml.size();) {
        if (xml[i] == '&') {
            const size_t semi = xml.find(';', i);
            const std::string entity = xml.substr(i, semi == std::string::npos ? 1 : semi - i + 1);
            if (entity != "&amp;" && entity != "&lt;" && entity != "&gt;" && entity != "&quot;" && entity != "&apos;")
                return "bad entity at " + std::to_string(i);
        }
        if (xml[i] != '<') { ++i; continue; }
        const size_t end = xml.find('>', i);
        if (end == std::string::npos) return "unclosed '<' at " + std::to_string(i);
        const std::string tag = xml.substr(i + 1, end - i - 1);
        i = end + 1;
        if (tag.empty() || tag.find('<') != std::string::npos) return "'<' inside a tag: " + tag;
        if (tag.front() == '?') continue;  // the XML declaration
        const std::string name = tag.substr(tag.front() == '/', tag.find_first_of(" /\n", 1) - (tag.front() == '/'));
        if (tag.front() == '/') {
            if (open.empty() || open.back() != name) return "</" + name + "> closes " + (open.empty() ? "nothing" : open.back());
            open.pop_back();
        } else if (tag.back() != '/') {
            if (open.empty()) ++roots;
            open.push_back(name);
        } else if (open.empty()) {
            return "<" + name + "/> outside the root";
        }
        if (tag.find('"') != std::string::npos && count(tag, "\"") % 2 != 0) return "odd quotes in <" + tag + ">";
    }
    if (!open.empty()) return "<" + open.back() + "> never closed";
    if (roots != 1) return std::to_string(roots) + " root elements";
    return {};
}

}  // namespace

TEST(Plot, SeriesGroupRowsByKnobAndSeriesInTheKnobsOrder) {
    const std::vector<PlotSeries> s = plot_series(small_report());
    ASSERT_EQ(s.size(), 4u);
    EXPECT_EQ(s[0].knob, 0u);
    EXPECT_EQ(s[0].name, "flat");
    // The settings' order, not sorted by time: the line follows the knob's quantity.
    EXPECT_EQ(s[0].points, (std::vector<glm::dvec2>{{1.0, 0.1}, {2.0, 0.05}, {3.0, 0.02}}));
    EXPECT_EQ(s[1].name, "Gouraud");
    EXPECT_EQ(s[1].points.size(), 1u);
    EXPECT_EQ(s[2].name, "Phong");
    EXPECT_EQ(s[2].points, (std::vector<glm::dvec2>{{4.0, 0.01}}));
    EXPECT_EQ(s[2].left_out, 1);  // zero error: no place on a log axis
    EXPECT_EQ(s[3].knob, 1u);
    EXPECT_EQ(s[3].name, "");
    EXPECT_EQ(s[3].points, (std::vector<glm::dvec2>{{10.0, 0.3}, {5.0, 0.2}, {20.0, 0.001}}));
}

TEST(Plot, TheSameSeriesNameInTwoKnobsIsTwoSeries) {
    std::vector<KnobResult> r = small_report();
    r[1].rows = {row("flat", 1.0, 0.5)};
    const std::vector<PlotSeries> s = plot_series(r);
    ASSERT_EQ(s.size(), 4u);
    EXPECT_EQ(s[3].knob, 1u);
    EXPECT_EQ(s[3].name, "flat");
    EXPECT_EQ(s[0].points.size(), 3u);
}

TEST(Plot, SvgIsWellFormedWithOnePolylinePerSeriesAndReadableLabels) {
    const std::string svg = error_time_svg(small_report(), 900, 600);
    ASSERT_TRUE(svg.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg ")) << svg.substr(0, 100);
    EXPECT_EQ(xml_problem(svg), "");
    EXPECT_NE(svg.find("width=\"900\" height=\"600\" viewBox=\"0 0 900 600\""), std::string::npos);
    // One data polyline per series with points (flat, Gouraud, Phong, knob 2).
    EXPECT_EQ(count(svg, "<polyline data-series="), 4u);
    EXPECT_EQ(count(svg, "<polyline"), 4u);
    for (const char* series : {"knob 1: flat", "knob 1: Gouraud", "knob 1: Phong", "knob 2"})
        EXPECT_NE(svg.find("data-series=\"" + std::string(series) + "\""), std::string::npos) << series;
    // Axis titles with quantity and unit, tick values, legend entries: all as <text>.
    for (const char* label : {">time per frame (ms, median of the timed frames)</text>",
                              ">error (RMSE of the linear colour, 0..1)</text>", ">1</text>", ">10</text>",
                              ">100</text>", ">0.001</text>", ">0.01</text>", ">0.1</text>",
                              ">1. Shading mode x tessellation</text>", ">flat</text>", ">Gouraud</text>",
                              ">Phong</text>", ">Not shown: 1 setting(s) with zero error"})
        EXPECT_NE(svg.find(label), std::string::npos) << label;
    // The second knob's name is escaped, not cut into the markup.
    EXPECT_NE(svg.find(">2. Depth &lt;&amp;&gt; &quot;quoted&quot;</text>"), std::string::npos);
    EXPECT_EQ(svg.find("<&>"), std::string::npos);
}

TEST(Plot, PngAndSvgAreOneLayout) {
    const std::vector<KnobResult> r = small_report();
    const Image png = error_time_plot(r, 640, 480);
    EXPECT_EQ(png.width, 640);
    EXPECT_EQ(png.height, 480);
    // Each data point is a marker in both: a <polygon> in the SVG (with the
    // legend's swatch markers: 4 series), filled pixels of the knob's colour in the PNG.
    const std::string svg = error_time_svg(r, 640, 480);
    EXPECT_EQ(count(svg, "<polygon"), 3u + 1u + 1u + 3u + 4u);
    EXPECT_NE(svg.find("fill=\"#d91a1a\""), std::string::npos);  // knob 1's red, 8-bit as in the PNG
    int red = 0;
    for (size_t i = 0; i + 2 < png.rgb.size(); i += 3)
        red += png.rgb[i] == 0xd9 && png.rgb[i + 1] == 0x1a && png.rgb[i + 2] == 0x1a;
    EXPECT_GT(red, 100);
}

TEST(Plot, FigureSvgWritesEachPrimitive) {
    Figure f;
    f.width = 40, f.height = 20;
    f.strokes.push_back({{{0, 0}, {10, 5}}, 1.5f, glm::vec3(0.0f), 0.0f, ""});
    f.strokes.push_back({{{0, 0}, {5, 5}, {10, 0}}, 2.0f, glm::vec3(1.0f), 4.0f, "a&b"});
    f.shapes.push_back({{{0, 0}, {4, 0}, {4, 4}}, glm::vec3(1.0f, 0.0f, 0.0f)});
    f.texts.push_back({{30, 10}, "x < y", TextAnchor::middle, 1, glm::vec3(0.0f)});
    const std::string svg = figure_svg(f);
    EXPECT_EQ(xml_problem(svg), "");
    EXPECT_NE(svg.find("<line x1=\"0\" y1=\"0\" x2=\"10\" y2=\"5\" stroke=\"#000000\" stroke-width=\"1.5\"/>"),
              std::string::npos) << svg;
    EXPECT_NE(svg.find("<polyline data-series=\"a&amp;b\" points=\"0,0 5,5 10,0\" fill=\"none\" stroke=\"#ffffff\" "
                       "stroke-width=\"2\" stroke-dasharray=\"4\""),
              std::string::npos) << svg;
    EXPECT_NE(svg.find("<polygon points=\"0,0 4,0 4,4\" fill=\"#ff0000\"/>"), std::string::npos) << svg;
    EXPECT_NE(svg.find("text-anchor=\"middle\" fill=\"#000000\">x &lt; y</text>"), std::string::npos) << svg;
    // The PNG of the same figure: the red triangle drawn over the strokes,
    // the background where nothing is.
    const Image img = figure_image(f);
    EXPECT_EQ(img.at(3, 1)[0], 255);
    EXPECT_EQ(img.at(3, 1)[1], 0);
    EXPECT_EQ(img.at(18, 3)[0], 255);
    EXPECT_EQ(img.at(18, 3)[1], 255);
}

TEST(Plot, TickLabelsPastFourDigitsUseAShortExponent) {
    KnobResult k;
    k.name = "tiny errors";
    k.rows = {row("", 1.0, 3e-6), row("", 2.0, 5e-5)};
    const std::string svg = error_time_svg({k}, 600, 400);
    for (const char* label : {">1e-6</text>", ">1e-5</text>", ">0.0001</text>", ">2</text>", ">5</text>"})
        EXPECT_NE(svg.find(label), std::string::npos) << label;
}
