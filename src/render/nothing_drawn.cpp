// nothing_drawn.cpp — nothing_drawn of render.hpp: an empty picture is
// almost always a mistake (a camera looking away, a flat model seen
// edge-on, --cull on a mesh wound the other way), and the bin stage already
// counts why each triangle was dropped, so saying which costs nothing.
#include <string>
#include <vector>

#include "shadelab/render.hpp"

namespace shadelab {

namespace {

std::string count(uint64_t n, const char* one, const char* many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
}

// Several reasons at once: each with its count, the rest (triangles that
// reach the view but fall between pixel centres) last.
std::string mixed_reasons(const RenderStats& s, uint64_t too_small) {
    std::vector<std::string> parts;
    if (s.triangles_zero_area)
        parts.push_back(count(s.triangles_zero_area, "has", "have") + " zero area on screen (seen edge-on)");
    if (s.triangles_outside) parts.push_back(count(s.triangles_outside, "lies", "lie") + " outside the view");
    if (s.triangles_culled)
        parts.push_back(count(s.triangles_culled, "was", "were") + " culled as back faces (--cull)");
    if (too_small) parts.push_back(count(too_small, "covers", "cover") + " no pixel centre (too small)");
    std::string out = "nothing drawn: of " + count(s.triangles, "triangle", "triangles") + ", ";
    for (size_t i = 0; i < parts.size(); ++i) out += (i == 0 ? "" : i + 1 == parts.size() ? " and " : ", ") + parts[i];
    return out;
}

}  // namespace

std::string nothing_drawn(const RenderStats& s) {
    if (s.pixels_covered > 0) return {};
    const uint64_t n = s.triangles;
    if (n == 0) return "nothing drawn: the scene has no triangles";
    const std::string all = count(n, "triangle", "triangles");
    if (s.triangles_zero_area == n)
        return "nothing drawn: the model is seen edge-on, its triangles have zero area on screen (" + all + ")";
    if (s.triangles_outside == n) return "nothing drawn: the model lies outside the view (all " + all + ")";
    if (s.triangles_culled == n)
        return "nothing drawn: every triangle was culled as a back face (--cull or 'cull on'; " + all + ")";
    const uint64_t dropped = s.triangles_zero_area + s.triangles_outside + s.triangles_culled;
    const uint64_t too_small = dropped < n ? n - dropped : 0;
    if (too_small == n) return "nothing drawn: the model is too small to cover a pixel centre (" + all + ")";
    return mixed_reasons(s, too_small);
}

}  // namespace shadelab
