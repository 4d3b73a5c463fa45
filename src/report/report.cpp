// report.cpp — the accuracy report: the knobs table, timing, errors (the plot: plot.cpp).
//
// Adding a knob is one function returning its Knob (its scene, its settings
// as scene-file statements, and its reference) and one line in
// accuracy_knobs(). Everything else (timing, errors, the markdown table,
// the plot) is shared.
#include "shadelab/report.hpp"
#include "report/reference.hpp"
#include "report/subsurface_knob.hpp"
#include "report/textured_surfaces.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include "shadelab/error.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/optics.hpp"
#include "shadelab/scene_file.hpp"
#include "base/basics.hpp"

namespace shadelab {

namespace {

const auto fmt = format_number;

// Renders `scene` once (the image that is measured), then times frames.
struct Rendered {
    LinearImage image;
    TimingSummary ms;
    int frames = 0;
};
Rendered render_and_time(const Scene& scene, const ReportOptions& o) {
    const EffectPlan plan = make_plan(scene);
    RenderContextPtr ctx = make_render_context();
    Rendered r;
    render_frame(scene, plan, *ctx, nullptr, &r.image);  // also the warm-up: buffers sized, caches warm
    std::vector<double> times;
    double total = 0;
    while (static_cast<int>(times.size()) < o.max_frames &&
           (static_cast<int>(times.size()) < o.min_frames || total < o.budget_ms)) {
        RenderStats st;
        render_frame(scene, plan, *ctx, &st);
        times.push_back(st.times.frame);
        total += st.times.frame;
    }
    r.ms = summarize_times(times);
    r.frames = static_cast<int>(times.size());
    return r;
}

// ---- scenes -----------------------------------------------------------------

RenderSettings base_settings(int w, int h, glm::dvec3 eye, glm::dvec3 target) {
    RenderSettings s;
    s.width = w, s.height = h;
    s.camera.eye = eye, s.camera.target = target;
    s.camera.fov_deg = 45, s.camera.near = 0.1, s.camera.far = 100;
    s.camera_given = true;
    s.lights_given = true;
    s.background = {0.05f, 0.05f, 0.1f};
    s.ambient = glm::vec3(0.1f);
    s.shading = Shading::phong;
    s.reflection = Reflection::blinn;
    return s;
}

Material glossy(glm::vec3 kd, glm::vec3 ks, float ns) {
    Material m;
    m.name = "glossy";
    m.kd = kd, m.ka = kd, m.ks = ks, m.ns = ns;
    return m;
}

void one_material(Mesh& mesh, const Material& m) {
    mesh.materials = {m};
    mesh.material_of.assign(mesh.triangles.size(), 0);
}

// A rectangle corner + s·e1 + t·e2 as cells x cells quads (two triangles
// each, counter-clockwise about e1 × e2); with two materials, a checker.
Mesh grid(glm::dvec3 corner, glm::dvec3 e1, glm::dvec3 e2, int cells, std::vector<Material> materials) {
    Mesh m;
    const glm::vec3 n(glm::normalize(glm::cross(e1, e2)));
    for (int j = 0; j <= cells; ++j)
        for (int i = 0; i <= cells; ++i) {
            m.positions.push_back(glm::vec3(corner + e1 * (double(i) / cells) + e2 * (double(j) / cells)));
            m.normals.push_back(n);
        }
    const auto at = [cells](int i, int j) { return static_cast<uint32_t>(j * (cells + 1) + i); };
    for (int j = 0; j < cells; ++j)
        for (int i = 0; i < cells; ++i) {
            const uint32_t mat = materials.size() > 1 ? static_cast<uint32_t>((i + j) % 2) : 0u;
            m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
            m.material_of.insert(m.material_of.end(), {mat, mat});
        }
    m.materials = std::move(materials);
    return m;
}

Mesh moved(Mesh mesh, glm::dvec3 offset, double scale = 1.0) {
    for (glm::vec3& p : mesh.positions) p = glm::vec3(glm::dvec3(p) * scale + offset);
    return mesh;
}

// The glossy sphere of the shading, anti-aliasing and reflection knobs.
const Material sphere_material = glossy({0.8f, 0.35f, 0.2f}, glm::vec3(0.6f), 40.0f);

Scene sphere_scene(int size, int64_t triangles, float ns = 40.0f) {
    Scene s;
    s.settings = base_settings(size, size, {0, 0, 3}, {0, 0, 0});
    s.settings.point_lights = {{{3, 3, 3}, {14, 13, 12}}, {{-4, 1, 2}, {3, 4, 6}}};
    s.mesh = make_uv_sphere_with_about(triangles);
    Material m = sphere_material;
    m.ns = ns;
    one_material(s.mesh, m);
    return s;
}

// A floor seen at a grazing angle, lit by a point light just above it:
// the pool of light shows where interpolated positions go wrong.
const glm::dvec3 floor_corner{-1.5, -0.6, -5.0}, floor_e1{3.0, 0.0, 0.0}, floor_e2{0.0, 0.0, 6.0};
Scene floor_scene(int size, int cells) {
    Scene s;
    s.settings = base_settings(size, size, {0, 0.2, 3}, {0, -0.4, -1});
    s.settings.point_lights = {{{0.3f, -0.3f, -1.0f}, {0.6f, 0.6f, 0.5f}}};
    s.mesh = grid(floor_corner, floor_e2, floor_e1, cells, {glossy({0.7f, 0.7f, 0.6f}, glm::vec3(0.5f), 30.0f)});
    return s;
}

// A glass sphere in front of a checker floor and a mirror (illum 7 and 3).
Scene glass_scene(int size) {
    Scene s;
    s.settings = base_settings(size, size, {0, 0.6, 3.2}, {0, -0.3, 0});
    s.settings.point_lights = {{{2, 3, 3}, {14, 13, 12}}, {{-3, 2, 1}, {3, 3, 4}}};
    s.settings.ambient = glm::vec3(0.15f);
    Material dark = glossy({0.1f, 0.1f, 0.12f}, glm::vec3(0.2f), 20.0f), light = glossy({0.8f, 0.8f, 0.75f}, glm::vec3(0.2f), 20.0f);
    s.mesh = grid({-3, -1, 2}, {6, 0, 0}, {0, 0, -6}, 8, {dark, light});
    Mesh glass = moved(make_uv_sphere_with_about(1280), {0, -0.2, 0}, 0.8);
    Material g = glossy(glm::vec3(0.0f), glm::vec3(0.6f), 200.0f);
    g.name = "glass", g.ka = glm::vec3(0.0f), g.illum = 7, g.ni = 1.5f, g.tf = glm::vec3(0.98f);
    one_material(glass, g);
    append_mesh(s.mesh, glass);
    Mesh mirror = grid({-2, -1, -2.5}, {4, 0, 0}, {0, 3, 0}, 1, {});
    Material mm = glossy(glm::vec3(0.05f), glm::vec3(0.9f), 100.0f);
    mm.name = "mirror", mm.illum = 3;
    one_material(mirror, mm);
    append_mesh(s.mesh, mirror);
    return s;
}

// A diffuse floor under one rectangular area light (no ambient, Ks = 0):
// its radiance is Kd·E with E known in closed form.
const glm::dvec3 lit_corner{-2.0, -1.0, 1.0}, lit_e1{4.0, 0.0, 0.0}, lit_e2{0.0, 0.0, -5.0};
Scene area_scene(int size) {
    Scene s;
    s.settings = base_settings(size, size, {0, 1.2, 3}, {0, -1, -1});
    s.settings.ambient = glm::vec3(0.0f);
    AreaLight l;
    l.shape = AreaShape::rect;
    l.corner = {-0.6f, 0.2f, -1.8f}, l.edge1 = {1.2f, 0, 0}, l.edge2 = {0, 0, 0.8f};  // emits down: e1 x e2 = -Y
    l.radiance = glm::vec3(2.0f);
    l.shadows = false;
    s.settings.area_lights = {l};
    s.mesh = grid(lit_corner, lit_e1, lit_e2, 1, {glossy({0.8f, 0.8f, 0.8f}, glm::vec3(0.0f), 1.0f)});
    s.mesh.materials[0].ka = glm::vec3(0.0f);
    return s;
}

// The float pipeline far from the origin: a glossy sphere, its camera and
// its lights all moved by `offset` along x (the positions are rounded to
// float there, as a CAD or GIS export would be).
Scene far_scene(int size, double offset) {
    const glm::dvec3 o(offset, 0.0, 0.0);
    Scene s;
    s.settings = base_settings(size, size, o + glm::dvec3(0, 0, 3), o);
    s.settings.point_lights = {{glm::vec3(o + glm::dvec3(3, 3, 3)), {14, 13, 12}},
                               {glm::vec3(o + glm::dvec3(-4, 1, 2)), {3, 4, 6}}};
    s.mesh = moved(make_uv_sphere_with_about(1280), o);
    one_material(s.mesh, sphere_material);
    return s;
}

// The checker floor (textured_surfaces.hpp) seen from just above it, so
// that its checks shrink to many per pixel towards the horizon: 16 x 16
// checks of 4 texels in a 64² texture, repeated 10 x 20 times
// (map_Kd -s 10 20). Lit straight down by one directional light with Ka = 0, Ks = 0,
// Kd 1 × map_Kd: a pixel is the texel times E (box_filtered_texture_reference).
Scene checker_floor_scene(int size) {
    Scene s;
    s.settings = base_settings(size, size, {0, 0.4, 2.5}, {0, 0, -3});
    s.settings.ambient = glm::vec3(0.0f);
    s.settings.directional_lights = {{{0, -1, 0}, glm::vec3(1.0f), false}};
    s.mesh = height_field_grid({checker_floor.corner, checker_floor.edge1, checker_floor.edge2}, 1, false);
    Material m = glossy(glm::vec3(1.0f), glm::vec3(0.0f), 1.0f);
    m.ka = glm::vec3(0.0f);
    m.map_kd.texture = 0, m.map_kd.scale = {10.0f, 20.0f};
    one_material(s.mesh, m);
    s.mesh.textures = {checker_texture(64, 16, glm::vec3(0.85f), glm::vec3(0.05f))};
    return s;
}

// The waved plane (textured_surfaces.hpp) seen from above at about 45°,
// one directional light at about 25° elevation from the side so the relief
// shows; no shadows.
Scene waves_scene(int size) {
    Scene s;
    s.settings = base_settings(size, size, {0, 1.8, 1.5}, {0, 0, -0.2});
    s.settings.directional_lights = {{glm::vec3(glm::normalize(glm::dvec3(-1, -0.5, -0.3))), glm::vec3(1.2f), false}};
    return s;
}

// The waves as a flat 2-triangle plane carrying a bump map of
// `texels`² (0: no bump map), or as a displaced grid of `cells`² quads.
Scene bump_plane_scene(int size, int texels) {
    Scene s = waves_scene(size);
    s.mesh = height_field_grid(waves, 1, false);
    Material m = glossy({0.7f, 0.7f, 0.7f}, glm::vec3(0.3f), 30.0f);
    if (texels > 0) {
        s.mesh.textures = {height_texture(waves, texels)};
        m.bump.texture = 0, m.bump.bump_multiplier = bump_multiplier(waves);
    }
    one_material(s.mesh, m);
    return s;
}
Scene displaced_scene(int size, int cells) {
    Scene s = waves_scene(size);
    s.mesh = height_field_grid(waves, cells, true);
    one_material(s.mesh, glossy({0.7f, 0.7f, 0.7f}, glm::vec3(0.3f), 30.0f));
    return s;
}

std::string count_label(int64_t n) { return n >= 1000 ? std::to_string((n + 500) / 1000) + "k" : std::to_string(n); }

}  // namespace

// ---- measuring ----------------------------------------------------------------

ErrorStats image_error(const LinearImage& image, const LinearImage& reference) {
    if (image.size() != reference.size()) throw std::invalid_argument("image_error: the images differ in size");
    double sum = 0, worst = 0;
    for (size_t i = 0; i < image.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            const double a = std::clamp(static_cast<double>(image[i][c]), 0.0, 1.0);
            const double b = std::clamp(static_cast<double>(reference[i][c]), 0.0, 1.0);
            // std::clamp keeps a NaN: count it as the largest possible error.
            const double d = std::isnan(a) || std::isnan(b) ? 1.0 : std::abs(a - b);
            sum += d * d;
            worst = std::max(worst, d);
        }
    ErrorStats e;
    const double n = 3.0 * static_cast<double>(std::max<size_t>(image.size(), 1));
    e.rmse = std::sqrt(sum / n);
    e.max_abs = worst;
    // PSNR with peak 1 (linear colour in [0, 1]): 20·log10(peak / RMSE).
    e.psnr = e.rmse > 0.0 ? -20.0 * std::log10(e.rmse) : INFINITY;
    return e;
}

// Ordinary least squares (Legendre 1805, "Nouvelles méthodes pour la détermination des orbites des comètes").
double log_log_slope(const std::vector<double>& x, const std::vector<double>& y) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
        if (!(x[i] > 0.0) || !(y[i] > 0.0)) continue;
        const double lx = std::log(x[i]), ly = std::log(y[i]);
        sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly, ++n;
    }
    const double den = n * sxx - sx * sx;
    return n >= 2 && den > 0.0 ? (n * sxy - sx * sy) / den : 0.0;
}

void apply_statements(Scene& scene, const std::string& statements, const std::string& where) {
    SceneDescription d;
    d.settings = scene.settings;
    size_t start = 0;
    while (start <= statements.size()) {
        const size_t end = std::min(statements.find(';', start), statements.size());
        apply_statement(d, std::string_view(statements).substr(start, end - start), where, 0, "");
        start = end + 1;
    }
    scene.settings = d.settings;
}

KnobResult run_knob(const Knob& knob, const ReportOptions& options) {
    KnobResult result;
    result.name = knob.name;
    result.reference = knob.reference;
    result.unavailable = knob.unavailable;
    if (!knob.unavailable.empty()) return result;
    ReportOptions o = options;
    if (knob.max_frames > 0) {
        o.max_frames = std::min(o.max_frames, knob.max_frames);
        o.min_frames = std::min(o.min_frames, o.max_frames);
    }
    std::map<int, Scene> scenes;  // built once per variant
    const auto scene_of = [&](int v) -> const Scene& {
        auto it = scenes.find(v);
        if (it == scenes.end()) it = scenes.emplace(v, knob.scene(v)).first;
        return it->second;
    };
    std::map<int, LinearImage> references;
    double reference_total = 0;
    const auto reference_of = [&](int v) -> const LinearImage& {
        const int rv = knob.reference_scene < 0 ? v : knob.reference_scene;
        auto it = references.find(rv);
        if (it != references.end()) return it->second;
        Scene ref = scene_of(rv);
        ref.settings.threads = o.threads;
        apply_statements(ref, knob.reference_statements, knob.name + " (reference)");
        const auto t0 = Clock::now();
        LinearImage image;
        if (knob.reference_image) image = knob.reference_image(ref);
        else render(ref, nullptr, &image);
        reference_total += ms_since(t0);
        return references.emplace(rv, std::move(image)).first->second;
    };
    for (const KnobSetting& setting : knob.settings) {
        Scene scene = scene_of(setting.scene);
        scene.settings.threads = o.threads;
        apply_statements(scene, setting.statements, knob.name + ": " + setting.label);
        const Rendered r = render_and_time(scene, o);
        SettingResult row;
        row.label = setting.label;
        row.x = setting.x;
        row.series = setting.series;
        row.frames = r.frames;
        row.ms = r.ms;
        row.error = image_error(r.image, reference_of(setting.scene));
        result.rows.push_back(row);
    }
    result.reference_images = static_cast<int>(references.size());
    result.reference_ms = references.empty() ? 0.0 : reference_total / static_cast<double>(references.size());
    double cheapest = INFINITY;
    for (const SettingResult& r : result.rows) cheapest = std::min(cheapest, r.ms.median);
    for (SettingResult& r : result.rows) r.vs_cheapest = cheapest > 0.0 ? r.ms.median / cheapest : 1.0;
    if (knob.fit_slope) {
        std::vector<double> xs, ys;
        for (const SettingResult& r : result.rows) xs.push_back(r.x), ys.push_back(r.error.rmse);
        result.has_slope = true;
        result.slope = log_log_slope(xs, ys);
    }
    if (knob.extra) result.extra = knob.extra();
    return result;
}

std::string knob_markdown(const KnobResult& k) {
    std::string s = "### " + k.name + "\n\n";
    if (!k.unavailable.empty()) return s + "Not measured on this machine: " + k.unavailable + ".\n\n";
    double cheapest = INFINITY;
    for (const SettingResult& r : k.rows) cheapest = std::min(cheapest, r.ms.median);
    s += "Reference: " + k.reference + " (" + fmt("%.1f", k.reference_ms) + " ms per reference image";
    if (cheapest > 0.0 && cheapest < INFINITY) s += ", " + fmt("%.1f", k.reference_ms / cheapest) + "x the cheapest setting";
    s += ").\n\n";
    s += "| setting | median ms (min–max) | RMSE | max abs error | PSNR dB | time vs cheapest |\n";
    s += "|---|---|---|---|---|---|\n";
    for (const SettingResult& r : k.rows) {
        s += "| " + r.label + " | " + fmt("%.2f", r.ms.median) + " (" + fmt("%.2f", r.ms.min) + "–" +
             fmt("%.2f", r.ms.max) + ") | " + fmt("%.3g", r.error.rmse) + " | " + fmt("%.3g", r.error.max_abs) + " | " +
             (std::isfinite(r.error.psnr) ? fmt("%.1f", r.error.psnr) : std::string("∞ (equal)")) + " | " +
             fmt("%.2f", r.vs_cheapest) + "x |\n";
    }
    // The N^-0.5 of plain Monte Carlo: Metropolis & Ulam 1949, "The Monte Carlo Method".
    if (k.has_slope)
        s += "\nFitted convergence slope (least squares, log RMSE against log samples): **" + fmt("%.2f", k.slope) +
             "**. Plain Monte Carlo converges as N^-0.5; stratified sampling of a smooth integrand falls faster.\n";
    if (!k.extra.empty()) s += "\n" + k.extra;
    return s + "\n";
}

// Schlick 1994, "An Inexpensive BRDF Model for Physically-based Rendering" (the approximation);
// Fresnel 1823, the reflection equations for unpolarised light (the exact R).
std::string schlick_error_markdown(double n) {
    std::string s = "Schlick's approximation against the exact Fresnel equations (unpolarised R), index 1 : " +
                    fmt("%.2f", n) + ":\n\n";
    s += "| θi (deg) | R exact, 1→n | Schlick | abs error | R exact, n→1 | Schlick | abs error |\n|---|---|---|---|---|---|---|\n";
    const double deg = 3.14159265358979323846 / 180.0;
    for (double a : {0.0, 10.0, 20.0, 30.0, 40.0, 41.0, 50.0, 60.0, 70.0, 80.0, 85.0, 89.0}) {
        const double c = std::cos(a * deg);
        const double ri = fresnel_exact(c, 1.0, n).r, si = fresnel_schlick(c, 1.0, n);
        const double ro = fresnel_exact(c, n, 1.0).r, so = fresnel_schlick(c, n, 1.0);
        s += "| " + fmt("%.0f", a) + " | " + fmt("%.4f", ri) + " | " + fmt("%.4f", si) + " | " + fmt("%.4f", std::abs(si - ri)) +
             " | " + fmt("%.4f", ro) + " | " + fmt("%.4f", so) + " | " + fmt("%.4f", std::abs(so - ro)) + " |\n";
    }
    // The largest error over every 0.001 degree, each way.
    double worst_in = 0, at_in = 0, worst_out = 0, at_out = 0;
    for (int i = 0; i <= 90000; ++i) {
        const double a = i * 0.001, c = std::cos(a * deg);
        const double ei = std::abs(fresnel_schlick(c, 1.0, n) - fresnel_exact(c, 1.0, n).r);
        const double eo = std::abs(fresnel_schlick(c, n, 1.0) - fresnel_exact(c, n, 1.0).r);
        if (ei > worst_in) worst_in = ei, at_in = a;
        if (eo > worst_out) worst_out = eo, at_out = a;
    }
    s += "\nLargest error over all angles (every 0.001°): " + fmt("%.4f", worst_in) + " at " + fmt("%.1f", at_in) +
         "° going into the denser medium, " + fmt("%.4f", worst_out) + " at " + fmt("%.1f", at_out) +
         "° coming out of it (Schlick uses cos θt there; beyond the critical angle both are 1).\n";
    return s;
}

// ---- the knobs ----------------------------------------------------------------

namespace {

// Each knob below is one table of the report; `size` is the image side,
// `half` the smaller side of the knobs that render many samples per pixel.

// 1. Shading mode x tessellation, against the exact sphere.
Knob shading_knob(int size) {
    static const int64_t tessellations[] = {80, 320, 1280, 5120, 20480, 81920};
    Knob k;
    k.name = "1. Shading mode × tessellation (Blinn-Phong sphere)";
    k.reference = "the exact sphere, shaded per pixel at the ray–sphere hit with the true normal (reference.cpp)";
    k.scene = [size](int v) { return sphere_scene(size, tessellations[v]); };
    static const char* const modes[][2] = {{"flat", "flat shading"}, {"gouraud", "Gouraud shading"}, {"phong", "Phong shading"}};
    for (const auto& [mode, series] : modes)
        for (int v = 0; v < 6; ++v) {
            const auto tris = static_cast<int64_t>(make_uv_sphere_with_about(tessellations[v]).triangles.size());
            k.settings.push_back({std::string(mode) + ", " + count_label(tris) + " triangles", v,
                                  std::string("shading ") + mode, static_cast<double>(tris), series});
        }
    k.reference_image = [](const Scene& s) { return sphere_reference(s, glm::dvec3(0.0), 1.0, 0); };
    return k;
}

// 2. Perspective-correct against affine interpolation on a tilted floor.
Knob interpolation_knob(int size) {
    Knob k;
    k.name = "2. Perspective-correct vs affine interpolation (tilted floor, Phong shading)";
    k.reference = "the exact floor, shaded per pixel at the ray–plane hit (reference.cpp)";
    k.scene = [size](int v) { return floor_scene(size, v == 0 ? 1 : 8); };
    k.settings = {{"perspective, 2 triangles", 0, "interp perspective", 2, "Phong, perspective"},
                  {"affine, 2 triangles", 0, "interp affine", 2, "Phong, affine"},
                  {"perspective, 128 triangles", 1, "interp perspective", 128, "Phong, perspective"},
                  {"affine, 128 triangles", 1, "interp affine", 128, "Phong, affine"},
                  {"gouraud perspective, 128 triangles", 1, "interp perspective; shading gouraud", 128,
                   "Gouraud, perspective"},
                  {"gouraud affine, 128 triangles", 1, "interp affine; shading gouraud", 128, "Gouraud, affine"}};
    k.reference_image = [](const Scene& s) { return rectangle_reference(s, floor_corner, floor_e2, floor_e1, 0); };
    return k;
}

// 3. Anti-aliasing.
Knob antialiasing_knob(int half) {
    Knob k;
    k.name = "3. Anti-aliasing: N×N supersampling, box filter (sphere edge, " + std::to_string(half) + "×" +
             std::to_string(half) + ")";
    k.reference = "the same render with aa 16 (256 samples per pixel)";
    k.scene = [half](int) { return sphere_scene(half, 5120); };
    for (int n : {1, 2, 4, 8})
        k.settings.push_back({"aa " + std::to_string(n) + " (" + std::to_string(n * n) + " samples)", 0,
                              "aa " + std::to_string(n), static_cast<double>(n * n)});
    k.reference_statements = "aa 16";
    return k;
}

// 4. Phong against Blinn-Phong at matched highlight size.
Knob reflection_knob(int size) {
    Knob k;
    k.name = "4. Reflection model: Phong vs Blinn-Phong at matched highlight size (5k-triangle sphere)";
    k.reference = "the same render with Phong reflection, Ns 20";
    k.scene = [size](int v) { return sphere_scene(size, 5120, v == 0 ? 20.0f : 80.0f); };
    // Three alternatives, not one quantity rising: a series (a lone point) each.
    k.settings = {{"phong, Ns 20", 0, "reflection phong", 0, "Phong, Ns 20"},
                  {"blinn, Ns 80 (4x: matched)", 1, "reflection blinn", 0, "Blinn-Phong, Ns 80 (matched)"},
                  {"blinn, Ns 20 (same exponent)", 0, "reflection blinn", 0, "Blinn-Phong, Ns 20"}};
    k.reference_statements = "reflection phong";
    return k;
}

// 5. Float pipeline against the double-precision reference path.
Knob precision_knob(int size) {
    static const double offsets[] = {0.0, 1e3, 1e4, 1e5};
    Knob k;
    k.name = "5. Number precision: the float pipeline vs a double-precision path (1280-triangle sphere far from the origin)";
    k.reference = "the same mesh intersected per pixel in double, hit point and normal in double, recentred on the eye "
                  "before the float kernel (reference.cpp mesh_reference_double; brute force)";
    k.scene = [size](int v) { return far_scene(size, offsets[v]); };
    k.settings = {{"float pipeline, at the origin", 0, ""},
                  {"float pipeline, 1e3 from the origin", 1, ""},
                  {"float pipeline, 1e4 from the origin", 2, ""},
                  {"float pipeline, 1e5 from the origin", 3, ""}};
    k.reference_scene = -1;
    k.reference_image = [](const Scene& s) { return mesh_reference_double(s); };
    return k;
}

// 6. Fresnel models on glass.
Knob fresnel_knob(int size) {
    Knob k;
    k.name = "6. Fresnel: none / Schlick / exact (glass sphere, mirror, checker floor; max-depth 4)";
    k.reference = "the same render with exact Fresnel";
    k.scene = [size](int) { return glass_scene(size); };
    k.settings = {{"fresnel none", 0, "fresnel none"},
                  {"fresnel schlick", 0, "fresnel schlick"},
                  {"fresnel exact", 0, "fresnel exact"}};
    k.reference_statements = "fresnel exact";
    k.extra = [] { return schlick_error_markdown(1.5); };
    return k;
}

// 7. Reflection / refraction depth.
Knob depth_knob(int size) {
    Knob k;
    k.name = "7. Reflection and refraction depth (glass sphere, mirror, checker floor)";
    k.reference = "the same render with max-depth 16 (max_depth_limit)";
    k.scene = [size](int) { return glass_scene(size); };
    for (int d : {0, 1, 2, 3, 4, 6, 8})
        k.settings.push_back({"max-depth " + std::to_string(d), 0, "max-depth " + std::to_string(d), double(d)});
    k.reference_statements = "max-depth 16";
    return k;
}

// 8. Area-light samples against the closed-form irradiance.
Knob light_samples_knob(int half) {
    Knob k;
    k.name = "8. Area-light samples per point (diffuse floor under a rectangular light, " + std::to_string(half) +
             "×" + std::to_string(half) + ")";
    k.reference = "Kd·E with E the closed-form irradiance of the rectangle (area_light.hpp irradiance_closed_form) "
                  "at the exact ray–plane hit (reference.cpp)";
    k.scene = [half](int) { return area_scene(half); };
    for (int n : {1, 4, 16, 64, 256, 1024})
        k.settings.push_back({std::to_string(n) + " samples", 0, "light-samples " + std::to_string(n), double(n)});
    k.reference_image = [](const Scene& s) { return irradiance_reference(s, lit_corner, lit_e1, lit_e2, 0); };
    k.fit_slope = true;
    return k;
}

// 9. Texture filters on a grazing checker floor, against the box-filtered footprint.
Knob texture_filter_knob(int size) {
    Knob k;
    k.name = "9. Texture filter: nearest / bilinear / trilinear / anisotropic (checker floor at a grazing angle)";
    k.reference = "the exact box-filtered footprint: per pixel, the level-0 texel nearest each sub-pixel ray's exact hit "
                  "on the floor plane (16×16 stratified rays, two per texel the footprint spans along an axis where that is "
                  "more, up to 256), averaged, times the light (reference.cpp box_filtered_texture_reference)";
    k.scene = [size](int) { return checker_floor_scene(size); };
    // Three lone points and one line: anisotropic probes 1 (trilinear), 4, 16.
    k.settings = {{"nearest", 0, "filter nearest", 0, "nearest"},
                  {"bilinear", 0, "filter bilinear", 0, "bilinear"},
                  {"trilinear", 0, "filter trilinear", 1, "trilinear, anisotropic 4, 16"},
                  {"anisotropic 4", 0, "filter anisotropic; anisotropy 4", 4, "trilinear, anisotropic 4, 16"},
                  {"anisotropic 16", 0, "filter anisotropic; anisotropy 16", 16, "trilinear, anisotropic 4, 16"}};
    k.reference_image = [](const Scene& s) { return box_filtered_texture_reference(s, checker_floor, 16); };
    return k;
}

// 10. A bump map against the geometry it stands for.
constexpr int bump_texels[] = {64, 256, 1024}, grid_cells[] = {12, 24, 48, 96}, reference_cells = 512;
Knob bump_knob(int size) {
    Knob k;
    k.name = "10. Bump map vs geometry (waved plane, one grazing light, no shadows)";
    k.reference = "the same height field as a displaced " + std::to_string(reference_cells) + "×" +
                  std::to_string(reference_cells) + " grid (" + count_label(2 * reference_cells * reference_cells) +
                  " triangles) with exact normals, Phong shading; a bump map has neither the parallax nor the "
                  "self-shadowing of real relief, and the reference has no shadows either";
    // Variants: 0..2 the bump map's sizes, 3 the plane without it, 4..7 the grids, 8 the reference.
    k.scene = [size](int v) {
        if (v < 3) return bump_plane_scene(size, bump_texels[v]);
        if (v == 3) return bump_plane_scene(size, 0);
        return displaced_scene(size, v < 8 ? grid_cells[v - 4] : reference_cells);
    };
    for (int v = 0; v < 3; ++v) {
        const std::string n = std::to_string(bump_texels[v]);
        k.settings.push_back({"bump map " + n + "², 2 triangles, phong", v, "shading phong", double(bump_texels[v]),
                              "bump map (Phong), 64² to 1024² texels"});
    }
    // Gouraud lights the vertices only, so a bump map changes nothing: one
    // line with the plane that has none.
    const std::string flat = "no relief: Gouraud (bump map not applied), no bump map";
    k.settings.push_back({"bump map 256², 2 triangles, gouraud (bump maps are per pixel: none)", 1, "shading gouraud", 0, flat});
    k.settings.push_back({"no bump map, 2 triangles, phong", 3, "shading phong", 0, flat});
    for (const char* mode : {"phong", "gouraud"})
        for (int v = 0; v < 4; ++v) {
            const int c = grid_cells[v];
            k.settings.push_back({"displaced grid, " + count_label(2 * c * c) + " triangles, " + mode, 4 + v,
                                  std::string("shading ") + mode, double(2 * c * c),
                                  std::string("geometry (") + (mode[0] == 'p' ? "Phong" : "Gouraud") + "), 288 to 18k triangles"});
        }
    k.reference_scene = 8;
    k.reference_statements = "shading phong";
    return k;
}

}  // namespace

std::vector<Knob> accuracy_knobs(int size) {
    const int half = std::max(8, size / 2);
    std::vector<Knob> knobs;
    knobs.push_back(shading_knob(size));
    knobs.push_back(interpolation_knob(size));
    knobs.push_back(antialiasing_knob(half));
    knobs.push_back(reflection_knob(size));
    knobs.push_back(precision_knob(size));
    knobs.push_back(fresnel_knob(size));
    knobs.push_back(depth_knob(size));
    knobs.push_back(light_samples_knob(half));
    knobs.push_back(texture_filter_knob(size));
    knobs.push_back(bump_knob(size));
    knobs.push_back(subsurface_knob(std::max(16, size / 4)));
    return knobs;
}

}  // namespace shadelab
