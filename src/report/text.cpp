// text.cpp — text, rectangles and lines drawn by the renderer's own
// rasterizer (raster.hpp): every shape is a convex polygon in image
// coordinates, clipped to the image, fanned into triangles and filled with
// the exact fixed-point edge functions. No font files, no pixel plotting.
//
// Image coordinates here are continuous and y-down: pixel (i, j) covers
// [i, i+1] x [j, j+1], so its centre is (i + 0.5, j + 0.5). Window
// coordinates (raster.hpp) are y-up: image y = Y is window y = height - Y.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wconversion"
#include <stb_easy_font.h>
#pragma GCC diagnostic pop

#include "base/polygon_clip.hpp"
#include "raster/raster.hpp"
#include "report/text.hpp"

namespace shadelab {

namespace {

// The most corners a convex polygon can have after clipping a quad by the
// four sides of a box (each side adds at most one corner).
constexpr int max_poly = 8;

struct Poly {
    glm::dvec2 p[max_poly];
    int n = 0;
};

// Sutherland–Hodgman (Sutherland & Hodgman 1974; base/polygon_clip.hpp)
// against one axis-aligned line: keeps the part of the convex polygon where
// s * (v[axis] - limit) <= 0 (s = +1 or -1 picks the side). The shared
// clipper keeps distance >= 0, so the distance is s * (limit - v[axis]),
// the exact negation (rounding is symmetric). Corners beyond max_poly are
// dropped (a convex quad cut by the four box sides never has that many).
Poly clip_half_plane(const Poly& in, int axis, double limit, double s) {
    Poly out;
    clip_polygon(
        in.p, in.n, [&](const glm::dvec2& v) { return s * (limit - v[axis]); },
        [&](const glm::dvec2& in_end, const glm::dvec2& out_end, double t) {
            glm::dvec2 q = in_end + (out_end - in_end) * t;
            q[axis] = limit;  // exactly on the clip line, whatever the rounding
            return q;
        },
        [&](const glm::dvec2& v) {
            if (out.n < max_poly) out.p[out.n++] = v;
        });
    return out;
}

uint8_t encode(float c) { return encode_channel(c, false); }

// Fills a convex polygon given in image coordinates (either winding).
// Clipping to a box one pixel larger than the image keeps every corner in
// the fixed-point range of raster.hpp whatever the caller passes; the
// rasterizer itself then limits the triangles to the viewport.
void fill_convex(Image& image, Poly poly, glm::vec3 colour) {
    const int W = image.width, H = image.height;
    if (W <= 0 || H <= 0 || poly.n < 3) return;
    for (int i = 0; i < poly.n; ++i)
        if (!std::isfinite(poly.p[i].x) || !std::isfinite(poly.p[i].y)) return;
    poly = clip_half_plane(poly, 0, -1.0, -1.0);
    poly = clip_half_plane(poly, 0, W + 1.0, 1.0);
    poly = clip_half_plane(poly, 1, -1.0, -1.0);
    poly = clip_half_plane(poly, 1, H + 1.0, 1.0);
    if (poly.n < 3) return;

    RasterVertex v[max_poly];
    for (int i = 0; i < poly.n; ++i) {
        // Image y-down to window y-up (raster.hpp), snapped to 1/256 pixel.
        v[i].x = static_cast<int32_t>(std::lround(poly.p[i].x * subpixel_one));
        v[i].y = static_cast<int32_t>(std::lround((H - poly.p[i].y) * subpixel_one));
        v[i].q = 1.0f;
        v[i].b1 = v[i].b2 = 0.0f;
    }
    const uint8_t rgb[3] = {encode(colour.r), encode(colour.g), encode(colour.b)};
    // A fan over a convex polygon: the inner edges are shared, and the fill
    // rule gives each pixel on them to exactly one triangle.
    for (int i = 1; i + 1 < poly.n; ++i) {
        TriangleSetup t;
        if (!setup_triangle(v[0], v[i], v[i + 1], W, H, false, t)) continue;
        raster_spans(t, 0, H, [&](int y, int x0, int x1) {
            uint8_t* row = image.at(0, H - 1 - y);  // window row y is image row H-1-y
            for (int x = x0; x < x1; ++x) std::memcpy(row + 3 * x, rgb, 3);
        });
    }
}

void fill_box(Image& image, double x0, double y0, double x1, double y1, glm::vec3 colour) {
    Poly p;
    p.p[0] = {x0, y0};
    p.p[1] = {x1, y0};
    p.p[2] = {x1, y1};
    p.p[3] = {x0, y1};
    p.n = 4;
    fill_convex(image, p, colour);
}

// stb_easy_font indexes its glyph table by (c - 32) for c up to 126 and
// knows '\n': anything else (control bytes, UTF-8) becomes '?'.
std::string printable(std::string_view text) {
    std::string s(text);
    for (char& c : s)
        if (c != '\n' && (c < 32 || c > 126)) c = '?';
    return s;
}

int clamp_scale(int scale) { return std::clamp(scale, 1, 1 << 10); }

}  // namespace

int text_width(std::string_view text, int scale) {
    std::string s = printable(text);
    return stb_easy_font_width(s.data()) * clamp_scale(scale);
}

// One line of stb_easy_font is 12 units high (glyphs use rows 0..9).
int text_height(int scale) { return 12 * clamp_scale(scale); }

void draw_text(Image& image, int x, int y, std::string_view text, int scale, glm::vec3 colour) {
    std::string s = printable(text);
    if (s.empty()) return;
    scale = clamp_scale(scale);
    // About 270 bytes a character on average; grow until nothing was
    // truncated (the last quad slot stays free when the buffer was enough).
    std::vector<char> buf(s.size() * 512 + 64);
    int quads = 0;
    for (;;) {
        quads = stb_easy_font_print(0.0f, 0.0f, s.data(), nullptr, buf.data(), static_cast<int>(buf.size()));
        if (static_cast<size_t>(quads + 1) * 64 <= buf.size()) break;
        buf.resize(buf.size() * 2);
    }
    for (int q = 0; q < quads; ++q) {
        // Four corners of 16 bytes (x, y, z float; RGBA bytes): an
        // axis-aligned rectangle in font units, y down, 1 unit = 1 pixel.
        float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
        for (int k = 0; k < 4; ++k) {
            float xy[2];
            std::memcpy(xy, buf.data() + (static_cast<size_t>(q) * 4 + k) * 16, sizeof xy);
            for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], xy[a]), hi[a] = std::max(hi[a], xy[a]);
        }
        fill_box(image, x + static_cast<double>(lo[0]) * scale, y + static_cast<double>(lo[1]) * scale,
                 x + static_cast<double>(hi[0]) * scale, y + static_cast<double>(hi[1]) * scale, colour);
    }
}

void fill_rect(Image& image, int x0, int y0, int x1, int y1, glm::vec3 colour) {
    if (x0 == x1 || y0 == y1) return;
    fill_box(image, std::min(x0, x1), std::min(y0, y1), std::max(x0, x1), std::max(y0, y1), colour);
}

void draw_line(Image& image, glm::vec2 a, glm::vec2 b, float width, glm::vec3 colour) {
    if (!(width > 0.0f) || !std::isfinite(width)) return;
    const glm::dvec2 pa(a), pb(b);
    const glm::dvec2 d = pb - pa;
    const double len = std::sqrt(d.x * d.x + d.y * d.y);
    if (!(len > 0.0) || !std::isfinite(len)) return;  // no direction: nothing to draw
    // Half the width along the unit normal (-dy, dx) / |d| of the segment.
    const glm::dvec2 n = glm::dvec2(-d.y, d.x) * (0.5 * width / len);
    Poly p;
    p.p[0] = pa + n;
    p.p[1] = pb + n;
    p.p[2] = pb - n;
    p.p[3] = pa - n;
    p.n = 4;
    fill_convex(image, p, colour);
}

void fill_polygon(Image& image, const glm::vec2* corners, int count, glm::vec3 colour) {
    Poly p;
    for (int i = 0; i < std::min(count, max_poly); ++i) p.p[p.n++] = glm::dvec2(corners[i]);
    fill_convex(image, p, colour);
}

}  // namespace shadelab
