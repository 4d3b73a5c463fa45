// bench.cpp — `shadelab bench` (make bench): the fixed benchmark table.
//
// The first block is the llvmpipe floor: Mesa's software OpenGL rasterizer,
// 2 threads on this kind of 2-core machine, same scenes and setup (README,
// "Performance" / "Benchmark"). shadelab must be no slower on any of those rows.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "cli/bench_load.hpp"
#include "cli/bench_rays.hpp"
#include "cli/bench_rig.hpp"
#include "cli/bench_subsurface.hpp"
#include "cli/bench_threads.hpp"
#include "cli/bench_wall.hpp"
#include "cli/cli.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/render.hpp"
#include "shadelab/texture.hpp"

namespace shadelab::cli {

namespace {

struct Row {
    std::string name;
    MeshMaker mesh;
    int w, h;
    Shading shading;
    int lights;
    bool cull;
    double llvmpipe_ms;  // 0: no floor for this row
    std::string effect = "";                 // the traced rows: what the scene adds
    std::function<void(Scene&)> add = {};    // ... and how
};

struct Timing {
    double median, min, max;
    StageTimes stages;  // of the median frame
};

Timing time_frames(const Scene& scene, double budget_ms, int min_frames, int max_frames) {
    const EffectPlan plan = make_plan(scene);
    RenderContextPtr ctx = make_render_context();
    render_frame(scene, plan, *ctx);  // warm-up: buffers sized, caches warm
    std::vector<std::pair<double, StageTimes>> frames;
    double total = 0;
    while (static_cast<int>(frames.size()) < max_frames &&
           (static_cast<int>(frames.size()) < min_frames || total < budget_ms)) {
        RenderStats st;
        render_frame(scene, plan, *ctx, &st);
        frames.push_back({st.times.frame, st.times});
        total += st.times.frame;
    }
    std::vector<double> ms;
    for (const auto& f : frames) ms.push_back(f.first);
    const TimingSummary s = summarize_times(ms);
    // The stage split of the frame nearest the median.
    std::sort(frames.begin(), frames.end(), [](auto& a, auto& b) { return a.first < b.first; });
    return {s.median, s.min, s.max, frames[frames.size() / 2].second};
}

MeshMaker sphere(int64_t n) { return sphere_maker(n); }
const MeshMaker full = [] { return full_image_triangle(); };
constexpr Shading P = Shading::phong, F = Shading::flat, G = Shading::gouraud;

// llvmpipe's median ms on each floor scene, in bench_rig.hpp's
// floor_scenes() order (the bunny last; 0: no floor yet). `make
// bench-llvmpipe` measures them side by side with shadelab (2 cores,
// LP_NUM_THREADS=2, malloc tuned; README, "Performance") and prints this
// array as its last line: paste it here from a run on a quiet machine of
// this kind. Until then these are the earlier typed-in values; the loaded
// runs of 2026-12-17 could not give absolute times (README).
constexpr double llvmpipe_floor_ms[] = {17, 2.7, 11, 28, 85, 200, 93, 0};

// The rows with an llvmpipe floor (and the bunny at full HD): run even by --quick.
std::vector<Row> floor_rows(const MeshMaker* bunny) {
    std::vector<Row> rows;
    for (const FloorScene& f : floor_scenes(bunny))
        rows.push_back({f.name, f.mesh, 1920, 1080, f.shading, 2, f.cull, llvmpipe_floor_ms[rows.size()]});
    return rows;
}

// Every model x size x shading x lights x culling: where the time goes as
// each grows.
void add_matrix_rows(std::vector<Row>& rows, const MeshMaker* bunny) {
    const std::vector<std::pair<std::string, MeshMaker>> models = {
        {"sphere 2k", sphere(2000)}, {"sphere 50k", sphere(50000)}, {"sphere 500k", sphere(500000)},
        {"sphere 2M", sphere(2000000)}};
    const std::pair<int, int> sizes[] = {{640, 480}, {1920, 1080}};
    for (const auto& [name, make] : models)
        for (const auto& [w, h] : sizes)
            for (Shading s : {F, G, P})
                for (int lights : {2, 8})
                    for (bool cull : {false, true}) rows.push_back({name, make, w, h, s, lights, cull, 0});
    if (bunny)
        for (const auto& [w, h] : sizes)
            for (Shading s : {F, G, P})
                for (bool cull : {false, true}) rows.push_back({"bunny 69k", *bunny, w, h, s, 2, cull, 0});
    for (Shading s : {F, G, P}) rows.push_back({"full-image triangle", full, 640, 480, s, 8, false, 0});
}

// What the traced path costs, against the same scene on the plain path.
void add_traced_rows(std::vector<Row>& rows) {
    const MeshMaker floor_scene = [] { return sphere_on_floor(); };
    const auto effect = [](const char* name) { return [name](Scene& s) { add_traced_effect(s, name); }; };
    rows.push_back({"sphere 2k + floor", floor_scene, 1920, 1080, P, 2, false, 0, "plain"});
    rows.push_back({"sphere 2k + floor", floor_scene, 1920, 1080, P, 2, false, 0, "hard shadows", effect("hard")});
    rows.push_back({"sphere 2k + floor", floor_scene, 1920, 1080, P, 0, false, 0, "rect light 16", effect("rect")});
    rows.push_back({"sphere 2k + floor", floor_scene, 1920, 1080, P, 0, false, 0, "rect 16 + soft shadows", effect("soft")});
    rows.push_back({"sphere 2k + floor", floor_scene, 1920, 1080, P, 2, false, 0, "glass sphere, depth 4", effect("glass")});
}

// A 1024 x 1024 checkerboard with a colour ramp (so no two mip levels
// agree), repeated 8 times across the full-image triangle.
SharedTexture bench_texture() {
    const int n = 1024;
    std::vector<glm::vec4> texels(static_cast<size_t>(n) * n);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const float check = ((x / 64) ^ (y / 64)) & 1 ? 1.0f : 0.25f;
            texels[static_cast<size_t>(y) * n + x] = glm::vec4(check, check * x / n, check * y / n, 1.0f);
        }
    return texture_from_texels(n, n, std::move(texels), "bench checker 1024x1024");
}

// What texturing costs: the full-image triangle with map_Kd, head-on, and
// a floor seen at a grazing angle, where the anisotropic filter works.
void add_texture_rows(std::vector<Row>& rows) {
    const auto textured = [](TextureFilter filter, bool grazing) {
        return [filter, grazing](Scene& s) {
            Mesh& m = s.mesh;
            m.texcoords.clear();
            for (const glm::vec3& p : m.positions) m.texcoords.push_back(glm::vec2(p.x, p.y) * (8.0f / 12.0f));
            m.textures = {bench_texture()};
            m.materials[0].map_kd.texture = 0;
            s.settings.filter = filter;
            if (grazing) s.settings.camera.eye = {0.0, -2.6, 0.5}, s.settings.camera.up = {0.0, 0.0, 1.0};
        };
    };
    const auto plain_grazing = [](Scene& s) { s.settings.camera.eye = {0.0, -2.6, 0.5}, s.settings.camera.up = {0.0, 0.0, 1.0}; };
    rows.push_back({"full-image triangle", full, 1920, 1080, P, 2, false, 0, "untextured"});
    rows.push_back({"full-image triangle", full, 1920, 1080, P, 2, false, 0, "map_Kd trilinear",
                    textured(TextureFilter::trilinear, false)});
    rows.push_back({"full-image triangle", full, 1920, 1080, P, 2, false, 0, "map_Kd anisotropic 16",
                    textured(TextureFilter::anisotropic, false)});
    rows.push_back({"full-image triangle", full, 1920, 1080, P, 2, false, 0, "grazing, untextured", plain_grazing});
    rows.push_back({"full-image triangle", full, 1920, 1080, P, 2, false, 0, "grazing, map_Kd trilinear",
                    textured(TextureFilter::trilinear, true)});
    rows.push_back({"full-image triangle", full, 1920, 1080, P, 2, false, 0, "grazing, map_Kd anisotropic 16",
                    textured(TextureFilter::anisotropic, true)});
}

void print_header() {
    std::printf("shadelab bench: Blinn-Phong, eye (0,0,3), fov 45, 2 threads; median over repeated frames\n");
    std::printf("%-20s %9s %9s %-7s %3s %4s %22s %8s %8s %9s  %s\n", "scene", "tris", "pixels", "shading", "L",
                "cull", "ms/frame (min-max)", "Mtri/s", "Mpix/s", "llvmpipe", "stages ms: xform clip raster shade");
}

void print_row(const Row& row, const Scene& scene, const Timing& t) {
    const double pixels = static_cast<double>(row.w) * row.h;
    char floor[32] = "";
    if (row.llvmpipe_ms > 0) std::snprintf(floor, sizeof floor, "%.1f %.1fx", row.llvmpipe_ms, row.llvmpipe_ms / t.median);
    std::printf("%-20s %9zu %9.0f %-7s %3d %4s %8.2f (%5.2f-%6.2f) %8.1f %8.1f %9s  %.2f %.2f %.2f %.2f%s%s\n",
                row.name.c_str(), scene.mesh.triangles.size(), pixels, std::string(label(row.shading)).c_str(),
                row.lights, row.cull ? "on" : "off", t.median, t.min, t.max,
                scene.mesh.triangles.size() / (t.median * 1e3), pixels / (t.median * 1e3), floor,
                t.stages.transform, t.stages.clip, t.stages.rasterize, t.stages.shade,
                row.effect.empty() ? "" : "  ", row.effect.c_str());
    std::fflush(stdout);
}

}  // namespace

int run_bench(const Params& params) {
    const bool quick = params.quick;
    if (params.load_only) return print_load_table(false), 0;
    Mesh bunny;
    const MeshMaker bun = [&bunny] { return bunny; };
    const MeshMaker* have_bunny = load_bench_bunny(bunny) ? &bun : nullptr;
    std::vector<Row> rows = floor_rows(have_bunny);
    if (!quick) {
        add_matrix_rows(rows, have_bunny);
        add_traced_rows(rows);
        add_texture_rows(rows);
    }
    print_header();
    // Consecutive rows share a mesh: it is built once per run of rows.
    std::string last_mesh_name;
    Mesh mesh;
    for (const Row& row : rows) {
        if (row.name != last_mesh_name) {
            mesh = row.mesh();
            last_mesh_name = row.name;
        }
        Scene scene = bench_scene(mesh, row.w, row.h, row.shading, row.lights, row.cull, 2);
        if (row.add) row.add(scene);
        const bool big = mesh.triangles.size() > 400000;
        print_row(row, scene, time_frames(scene, quick ? 150 : 400, big ? 3 : 5, quick ? 10 : 40));
    }
    std::printf("llvmpipe column: its median ms and how many times faster shadelab is (> 1x = faster)\n");
    print_scaling_table(quick);
    print_showcase_wall(quick);
    print_load_table(quick);
    if (!quick) print_ray_table(have_bunny ? &bunny : nullptr);
    if (!quick) print_subsurface_table(have_bunny ? &bunny : nullptr);
    return 0;
}

}  // namespace shadelab::cli
