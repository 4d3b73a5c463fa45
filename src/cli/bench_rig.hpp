// bench_rig.hpp — the llvmpipe benchmark rig: material, camera, lights and
// the floor scenes, shared by `shadelab bench` (bench.cpp) and the llvmpipe
// yardstick (tests/bench/bench_llvmpipe.cpp), so both render exactly the
// same scenes. Header-only: the yardstick links lib/ only, not the CLI.
#pragma once
#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "shadelab/error.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/obj_load.hpp"
#include "shadelab/scene.hpp"

namespace shadelab::cli {

// The llvmpipe benchmark material.
inline Material bench_material() {
    Material m;
    m.name = "bench";
    m.kd = {0.8f, 0.35f, 0.2f};
    m.ka = 0.1f * m.kd;
    m.ks = glm::vec3(0.6f);
    m.ns = 40.0f;
    return m;
}

inline void set_bench_material(Mesh& mesh) {
    mesh.materials = {bench_material()};
    mesh.material_of.assign(mesh.triangles.size(), 0);
}

// One triangle, head-on at z = 0, larger than the view at any aspect used here.
inline Mesh full_image_triangle() {
    Mesh m;
    m.positions = {{-6.0f, -3.0f, 0.0f}, {6.0f, -3.0f, 0.0f}, {0.0f, 7.0f, 0.0f}};
    m.normals.assign(3, glm::vec3(0.0f, 0.0f, 1.0f));
    m.triangles = {{0, 1, 2}};
    set_bench_material(m);
    return m;
}

// The rig's first two point lights (the floor rows' "2 point lights"); rows
// with more lights add the six extra ones of bench_scene.
inline const PointLight bench_lights[2] = {{{3, 3, 3}, {14, 13, 12}}, {{-4, 1, 2}, {3, 4, 6}}};
inline constexpr glm::vec3 bench_ambient{1.0f};  // La
inline constexpr glm::vec3 bench_background{0.05f, 0.05f, 0.1f};

inline Scene bench_scene(Mesh mesh, int w, int h, Shading shading, int lights, bool cull, int threads) {
    Scene s;
    set_bench_material(mesh);
    s.mesh = std::move(mesh);
    RenderSettings& r = s.settings;
    r.width = w;
    r.height = h;
    r.camera = Camera{};  // eye (0,0,3), target 0, up +y, fov 45, near 0.1, far 100
    r.camera_given = true;
    r.ambient = bench_ambient;
    r.background = bench_background;
    r.point_lights = {bench_lights[0], bench_lights[1]};
    const PointLight extra[6] = {{{0, 4, 2}, {2, 2, 2}},  {{4, -2, 3}, {2, 1, 1}}, {{-3, -3, 3}, {1, 2, 1}},
                                 {{0, 0, 5}, {3, 3, 3}},  {{2, 5, -1}, {1, 1, 2}}, {{-5, 3, 1}, {2, 2, 1}}};
    for (int i = 2; i < lights; ++i) r.point_lights.push_back(extra[i - 2]);
    r.lights_given = true;
    r.shading = shading;
    r.reflection = Reflection::blinn;
    r.cull = cull;
    r.threads = threads;
    return s;
}

// The traced rows' scene: the 2k sphere standing on a floor, so shadows
// and reflections have something to fall on.
inline Mesh sphere_on_floor() {
    Mesh m = make_uv_sphere_with_about(2000);
    Mesh floor = make_plane();  // 2 x 2 in z = 0: turn it into y = -1, 8 x 8
    for (glm::vec3& p : floor.positions) p = glm::vec3(4.0f * p.x, -1.0f, -4.0f * p.y);
    for (glm::vec3& n : floor.normals) n = glm::vec3(0.0f, 1.0f, 0.0f);
    append_mesh(m, floor);
    return m;
}

// What a traced row adds to the sphere on its floor (a bench_scene with 2
// point lights): "plain" nothing; "hard" hard shadows of the 2 point lights;
// "rect" a 2 x 2 rect light of 16 samples emitting down instead of them,
// "soft" the same with soft shadows; "glass" the sphere (all but the floor's
// 2 triangles) in glass, depth 4. False for another name.
inline bool add_traced_effect(Scene& s, const std::string& effect) {
    if (effect == "hard") s.settings.shadows = true;
    if (effect == "rect" || effect == "soft") {
        AreaLight l;
        l.corner = {-1.0f, 3.0f, -1.0f}, l.edge1 = {2.0f, 0.0f, 0.0f}, l.edge2 = {0.0f, 0.0f, 2.0f};
        l.radiance = glm::vec3(3.0f);
        s.settings.point_lights.clear();
        s.settings.area_lights = {l};
        s.settings.shadows = effect == "soft";
    }
    if (effect == "glass") {
        Material g = s.mesh.materials[0];
        g.illum = 7, g.ni = 1.5f, g.kd = g.ka = glm::vec3(0.0f);
        s.mesh.materials.push_back(g);
        for (size_t t = 0; t + 2 < s.mesh.triangles.size(); ++t) s.mesh.material_of[t] = 1;
    }
    return effect == "plain" || effect == "hard" || effect == "rect" || effect == "soft" || effect == "glass";
}

// A model of ../shared/models, fitted as `shadelab render` fits a lone OBJ,
// or why not (its rows are then left out, the rest still runs).
inline bool load_bench_model(const std::string& path, const char* rows, Mesh& mesh) {
    std::vector<std::string> warnings;
    try {
        mesh = load_obj(path, ModelPlacement{true, glm::dmat4(1.0)}, &warnings);
        return true;
    } catch (const InputError& e) {
        std::fprintf(stderr, "bench: %s (%s skipped)\n", e.what(), rows);
        return false;
    }
}

inline bool load_bench_bunny(Mesh& bunny) {
    return load_bench_model("../shared/models/bunny/stanford-bunny.obj", "bunny rows", bunny);
}

using MeshMaker = std::function<Mesh()>;

inline MeshMaker sphere_maker(int64_t n) {
    return [n] { return make_uv_sphere_with_about(n); };
}

// The scenes with an llvmpipe floor: 1920 x 1080, 2 point lights.
struct FloorScene {
    std::string name;
    MeshMaker mesh;
    Shading shading;
    bool cull;
};

// In this order in both programs; the bunny last, when it loaded.
inline std::vector<FloorScene> floor_scenes(const MeshMaker* bunny) {
    const MeshMaker full = [] { return full_image_triangle(); };
    const Shading P = Shading::phong, F = Shading::flat;
    std::vector<FloorScene> rows = {
        {"full-image triangle", full, P, false},       {"full-image triangle", full, F, false},
        {"sphere 2k", sphere_maker(2000), P, false},    {"sphere 50k", sphere_maker(50000), P, false},
        {"sphere 500k", sphere_maker(500000), P, false}, {"sphere 2M", sphere_maker(2000000), P, false},
        {"sphere 2M", sphere_maker(2000000), P, true},
    };
    if (bunny) rows.push_back({"bunny 69k", *bunny, P, false});
    return rows;
}

}  // namespace shadelab::cli
