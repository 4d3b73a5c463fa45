// plot.cpp — the report's plot: error against time per frame, one line per
// series (flat, Gouraud and Phong shading separately, not one zig-zag per
// knob), laid out once as a Figure (figure.hpp) and drawn as PNG and SVG.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "shadelab/report.hpp"
#include "report/figure.hpp"
#include "base/basics.hpp"

namespace shadelab {

std::vector<PlotSeries> plot_series(const std::vector<KnobResult>& results) {
    std::vector<PlotSeries> out;
    for (size_t k = 0; k < results.size(); ++k) {
        const size_t first = out.size();  // this knob's series start here
        for (const SettingResult& r : results[k].rows) {
            auto it = std::find_if(out.begin() + static_cast<std::ptrdiff_t>(first), out.end(),
                                   [&](const PlotSeries& s) { return s.name == r.series; });
            if (it == out.end()) {
                out.push_back({k, r.series, {}, 0});
                it = out.end() - 1;
            }
            const double t = r.ms.median, e = r.error.rmse;
            if (t > 0.0 && e > 0.0 && std::isfinite(t) && std::isfinite(e)) it->points.push_back({t, e});
            else ++it->left_out;
        }
    }
    return out;
}

namespace {

const glm::vec3 ink(0.1f), grid_major(0.8f), grid_minor(0.92f);
const glm::vec3 palette[] = {{0.85f, 0.1f, 0.1f}, {0.1f, 0.4f, 0.85f}, {0.1f, 0.6f, 0.2f}, {0.75f, 0.45f, 0.0f},
                             {0.55f, 0.1f, 0.7f}, {0.0f, 0.6f, 0.6f},  {0.4f, 0.4f, 0.4f}, {0.9f, 0.3f, 0.6f},
                             {0.45f, 0.3f, 0.1f}, {0.2f, 0.2f, 0.55f}, {0.5f, 0.62f, 0.0f}};
constexpr float line_height = 14.0f;  // legend rows: a 12-pixel text line and a gap

// The plotting area and its log10 ranges, whole decades holding every point.
struct Axes {
    float x0, x1, y0, y1;
    double tmin, tmax, emin, emax;
    float px(double t) const { return static_cast<float>(x0 + (std::log10(t) - tmin) / (tmax - tmin) * (x1 - x0)); }
    float py(double e) const { return static_cast<float>(y1 - (std::log10(e) - emin) / (emax - emin) * (y1 - y0)); }
};

Axes make_axes(const std::vector<PlotSeries>& series, int width, int height) {
    Axes a{78.0f, static_cast<float>(width - 290), 44.0f, static_cast<float>(height - 52), INFINITY, -INFINITY,
           INFINITY, -INFINITY};
    for (const PlotSeries& s : series)
        for (const glm::dvec2& p : s.points) {
            a.tmin = std::min(a.tmin, std::log10(p.x)), a.tmax = std::max(a.tmax, std::log10(p.x));
            a.emin = std::min(a.emin, std::log10(p.y)), a.emax = std::max(a.emax, std::log10(p.y));
        }
    if (!(a.tmin <= a.tmax)) a.tmin = 0, a.tmax = 1, a.emin = -3, a.emax = 0;  // nothing to plot
    a.tmin = std::floor(a.tmin), a.tmax = std::max(std::ceil(a.tmax), a.tmin + 1);
    a.emin = std::floor(a.emin), a.emax = std::max(std::ceil(a.emax), a.emin + 1);
    return a;
}

// m·10^e as a person writes it: 0.002, 50, 1000; 1e-6 and 2e7 beyond four digits.
std::string tick_label(int m, int e) {
    if (e < -4 || e > 4) return std::to_string(m) + "e" + std::to_string(e);
    if (e >= 0) return format_number("%.0f", m * std::pow(10.0, e));
    return format_number(("%." + std::to_string(-e) + "f").c_str(), m * std::pow(10.0, e));
}

// Grid lines at 1..9 of every decade; labels at each decade, and at 2 and 5
// too when the axis spans at most two decades (else too few values to read).
void add_axis_ticks(Figure& f, const Axes& a, bool time_axis) {
    const double lo = time_axis ? a.tmin : a.emin, hi = time_axis ? a.tmax : a.emax;
    const bool fine = hi - lo <= 2.0;
    for (int e = static_cast<int>(lo); e <= static_cast<int>(hi); ++e)
        for (int m = 1; m <= 9; ++m) {
            const double v = m * std::pow(10.0, e);
            if (std::log10(v) > hi + 1e-9) break;
            const bool label = m == 1 || (fine && (m == 2 || m == 5));
            const glm::vec3 c = m == 1 ? grid_major : grid_minor;
            if (time_axis) {
                const float x = a.px(v);
                f.strokes.push_back({{{x, a.y0}, {x, a.y1}}, 1.0f, c});
                if (label) f.texts.push_back({{x, a.y1 + 6}, tick_label(m, e), TextAnchor::middle, 1, ink});
            } else {
                const float y = a.py(v);
                f.strokes.push_back({{{a.x0, y}, {a.x1, y}}, 1.0f, c});
                if (label) f.texts.push_back({{a.x0 - 6, y - 5}, tick_label(m, e), TextAnchor::end, 1, ink});
            }
        }
}

void add_frame_and_titles(Figure& f, const Axes& a) {
    f.strokes.push_back({{{a.x0, a.y1}, {a.x1, a.y1}}, 1.5f, ink});
    f.strokes.push_back({{{a.x0, a.y0}, {a.x0, a.y1}}, 1.5f, ink});
    f.texts.push_back({{a.x0, 10}, "Accuracy and its cost: error against time per frame (log-log; lower left is better)",
                       TextAnchor::start, 1, ink});
    f.texts.push_back({{(a.x0 + a.x1) / 2, a.y1 + 26}, "time per frame (ms, median of the timed frames)",
                       TextAnchor::middle, 1, ink});
    f.texts.push_back({{8, a.y0 - 18}, "error (RMSE of the linear colour, 0..1)", TextAnchor::start, 1, ink});
}

// Series of one knob differ by dash and marker; knobs differ by colour.
float dash_of(int i) { return std::array<float, 4>{0.0f, 6.0f, 2.0f, 10.0f}[static_cast<size_t>(i % 4)]; }

// Square, triangle, diamond, octagon (a round dot) about `c`.
std::vector<glm::vec2> marker(int i, glm::vec2 c) {
    const float r = 3.5f;
    switch (i % 4) {
        case 0: return {c + glm::vec2(-r, -r), c + glm::vec2(r, -r), c + glm::vec2(r, r), c + glm::vec2(-r, r)};
        case 1: return {c + glm::vec2(0, -r * 1.2f), c + glm::vec2(r * 1.1f, r), c + glm::vec2(-r * 1.1f, r)};
        case 2: return {c + glm::vec2(0, -r * 1.3f), c + glm::vec2(r * 1.3f, 0), c + glm::vec2(0, r * 1.3f), c + glm::vec2(-r * 1.3f, 0)};
        default: {
            std::vector<glm::vec2> p;
            for (int k = 0; k < 8; ++k) {
                const float t = static_cast<float>(k) * 0.785398f + 0.392699f;  // 45° steps, flat on top
                p.push_back(c + glm::vec2(std::cos(t), std::sin(t)) * (r * 1.1f));
            }
            return p;
        }
    }
}

// Which series of its knob each series is (0, 1, ...): its dash and marker.
std::vector<int> index_in_knob(const std::vector<PlotSeries>& series) {
    std::vector<int> idx;
    for (size_t i = 0; i < series.size(); ++i)
        idx.push_back(i > 0 && series[i - 1].knob == series[i].knob ? idx.back() + 1 : 0);
    return idx;
}

void add_series(Figure& f, const Axes& a, const std::vector<PlotSeries>& series) {
    const std::vector<int> idx = index_in_knob(series);
    for (size_t i = 0; i < series.size(); ++i) {
        const PlotSeries& s = series[i];
        if (s.points.empty()) continue;
        const glm::vec3 c = palette[s.knob % std::size(palette)];
        FigureStroke line{{}, 1.5f, c, dash_of(idx[i]), s.name.empty() ? "knob " + std::to_string(s.knob + 1)
                                                                        : "knob " + std::to_string(s.knob + 1) + ": " + s.name};
        for (const glm::dvec2& p : s.points) {
            line.points.push_back({a.px(p.x), a.py(p.y)});
            f.shapes.push_back({marker(idx[i], line.points.back()), c});
        }
        f.strokes.push_back(std::move(line));
    }
}

size_t utf8_length(const std::string& s) {
    return static_cast<size_t>(std::count_if(s.begin(), s.end(), [](char c) { return (c & 0xC0) != 0x80; }));
}

// Greedy word wrap at `width` characters (UTF-8 aware), for legend entries.
std::vector<std::string> wrap(const std::string& text, size_t width) {
    std::vector<std::string> lines{""};
    size_t start = 0;
    while (start < text.size()) {
        const size_t end = std::min(text.find(' ', start), text.size());
        const std::string word = text.substr(start, end - start);
        if (!lines.back().empty() && utf8_length(lines.back()) + 1 + utf8_length(word) > width) lines.push_back("");
        lines.back() += (lines.back().empty() ? "" : " ") + word;
        start = end + 1;
    }
    return lines;
}

// "3. Anti-aliasing: N×N supersampling (sphere edge)" -> "3. Anti-aliasing".
std::string short_name(const std::string& knob) { return knob.substr(0, std::min(knob.find(": "), knob.find(" ("))); }

// One legend row: a line sample with the series' dash and marker, then its text.
float legend_row(Figure& f, float x, float y, const std::string& text, glm::vec3 c, int idx) {
    f.strokes.push_back({{{x, y + 5}, {x + 24, y + 5}}, 1.5f, c, dash_of(idx)});
    f.shapes.push_back({marker(idx, {x + 12, y + 5}), c});
    for (const std::string& line : wrap(text, 34)) {
        f.texts.push_back({{x + 32, y}, line, TextAnchor::start, 1, ink});
        y += line_height;
    }
    return y;
}

// Knob by knob: a knob with one line gets one row named after it; a knob
// with several gets its name, then one row per series. Zero-error rows are
// counted at the end (they have no place on a log axis).
void add_legend(Figure& f, const Axes& a, const std::vector<KnobResult>& results, const std::vector<PlotSeries>& series) {
    const std::vector<int> idx = index_in_knob(series);
    const float x = a.x1 + 20;
    float y = a.y0;
    int left_out = 0;
    for (size_t k = 0; k < results.size(); ++k) {
        std::vector<size_t> drawn;
        for (size_t i = 0; i < series.size(); ++i) {
            if (series[i].knob != k) continue;
            left_out += series[i].left_out;
            if (!series[i].points.empty()) drawn.push_back(i);
        }
        if (drawn.empty()) continue;
        const glm::vec3 c = palette[k % std::size(palette)];
        const std::string name = short_name(results[k].name);
        if (drawn.size() == 1 && series[drawn[0]].name.empty()) {
            y = legend_row(f, x, y, name, c, idx[drawn[0]]) + 4;
            continue;
        }
        for (const std::string& line : wrap(name, 40)) {
            f.texts.push_back({{x, y}, line, TextAnchor::start, 1, ink});
            y += line_height;
        }
        for (size_t i : drawn) y = legend_row(f, x + 8, y, series[i].name, c, idx[i]);
        y += 4;
    }
    if (left_out == 0) return;
    const std::string note =
        "Not shown: " + std::to_string(left_out) + " setting(s) with zero error (the reference itself; no place on a log axis)";
    for (const std::string& line : wrap(note, 42)) {
        f.texts.push_back({{x, y + 6}, line, TextAnchor::start, 1, glm::vec3(0.45f)});
        y += line_height;
    }
}

Figure error_time_figure(const std::vector<KnobResult>& results, int width, int height) {
    Figure f;
    f.width = width, f.height = height;
    const std::vector<PlotSeries> series = plot_series(results);
    const Axes a = make_axes(series, width, height);
    add_axis_ticks(f, a, true);
    add_axis_ticks(f, a, false);
    add_frame_and_titles(f, a);
    add_series(f, a, series);
    add_legend(f, a, results, series);
    return f;
}

}  // namespace

Image error_time_plot(const std::vector<KnobResult>& results, int width, int height) {
    return figure_image(error_time_figure(results, width, height));
}

std::string error_time_svg(const std::vector<KnobResult>& results, int width, int height) {
    return figure_svg(error_time_figure(results, width, height));
}

}  // namespace shadelab
