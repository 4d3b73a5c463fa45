// bench_traced.cpp — the traced rows of `shadelab bench` ("sphere 2k +
// floor", 1920x1080, Phong, Blinn-Phong, 2 threads) on their own, for
// comparing two builds: it links only the public API, so the same source
// builds against an old and a new lib/libshadelab.a, and
// tests/bench/traced_ab.sh alternates the two binaries in one run.
//
//   bin/bench-traced [-n FRAMES] [ROW...]   ROW: plain hard rect soft glass (default: all)
//   FRAMES: at least this many timed frames (default 5) and ~400 ms
//
// Prints one line per row: "<row> <median ms> <frames>". The scene is
// bench.cpp's add_traced_rows, written out again with the public API.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "shadelab/geometry.hpp"
#include "shadelab/render.hpp"

using namespace shadelab;

namespace {

Scene floor_scene() {
    Mesh m = make_uv_sphere_with_about(2000);
    Mesh floor = make_plane();
    for (glm::vec3& p : floor.positions) p = glm::vec3(4.0f * p.x, -1.0f, -4.0f * p.y);
    for (glm::vec3& n : floor.normals) n = glm::vec3(0.0f, 1.0f, 0.0f);
    append_mesh(m, floor);
    Material b;
    b.name = "bench";
    b.kd = {0.8f, 0.35f, 0.2f};
    b.ka = 0.1f * b.kd;
    b.ks = glm::vec3(0.6f);
    b.ns = 40.0f;
    m.materials = {b};
    m.material_of.assign(m.triangles.size(), 0);
    Scene s;
    s.mesh = std::move(m);
    RenderSettings& r = s.settings;
    r.width = 1920, r.height = 1080;
    r.camera = Camera{};
    r.camera_given = true;
    r.ambient = glm::vec3(1.0f);
    r.background = {0.05f, 0.05f, 0.1f};
    r.point_lights = {{{3, 3, 3}, {14, 13, 12}}, {{-4, 1, 2}, {3, 4, 6}}};
    r.lights_given = true;
    r.shading = Shading::phong;
    r.reflection = Reflection::blinn;
    r.threads = 2;
    return s;
}

Scene row_scene(const std::string& row) {
    Scene s = floor_scene();
    if (row == "hard") s.settings.shadows = true;
    if (row == "rect" || row == "soft") {
        AreaLight l;
        l.corner = {-1.0f, 3.0f, -1.0f}, l.edge1 = {2.0f, 0.0f, 0.0f}, l.edge2 = {0.0f, 0.0f, 2.0f};
        l.radiance = glm::vec3(3.0f);
        s.settings.point_lights.clear();
        s.settings.area_lights = {l};
        s.settings.shadows = row == "soft";
    }
    if (row == "glass") {
        Material g = s.mesh.materials[0];
        g.illum = 7, g.ni = 1.5f, g.kd = g.ka = glm::vec3(0.0f);
        s.mesh.materials.push_back(g);
        for (size_t t = 0; t + 2 < s.mesh.triangles.size(); ++t) s.mesh.material_of[t] = 1;
    }
    return s;
}

// Median frame ms over at least 5 frames and about 400 ms (bench.cpp's budget).
void time_row(const std::string& row, size_t min_frames) {
    const Scene scene = row_scene(row);
    const EffectPlan plan = make_plan(scene);
    RenderContextPtr ctx = make_render_context();
    render_frame(scene, plan, *ctx);
    std::vector<double> ms;
    double total = 0;
    while (ms.size() < 40 && (ms.size() < min_frames || total < 400)) {
        RenderStats st;
        render_frame(scene, plan, *ctx, &st);
        ms.push_back(st.times.frame);
        total += st.times.frame;
    }
    std::printf("%s %.3f %zu\n", row.c_str(), summarize_times(ms).median, ms.size());
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> rows;
    size_t min_frames = 5;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "-n") == 0 && i + 1 < argc) min_frames = std::max(1, std::atoi(argv[++i]));
        else rows.push_back(argv[i]);
    }
    if (rows.empty()) rows = {"plain", "hard", "rect", "soft", "glass"};
    for (const std::string& r : rows) {
        if (r != "plain" && r != "hard" && r != "rect" && r != "soft" && r != "glass") {
            std::fprintf(stderr, "bench-traced: unknown row '%s' (plain hard rect soft glass)\n", r.c_str());
            return 2;
        }
        time_row(r, min_frames);
    }
    return 0;
}
