// mtl_fixture.hpp — writing small OBJ/MTL files for the material tests
// (test_translucency.cpp, test_subsurface.cpp).
#pragma once
#include <fstream>
#include <string>
#include <vector>

#include "shadelab/mesh.hpp"
#include "shadelab/obj_load.hpp"

namespace shadelab::fixture {

inline std::string write_file(const std::string& dir, const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

// The material of a one-triangle OBJ whose MTL is "newmtl m" then `body`
// (so the body's first line is line 2 of a.mtl).
inline Material load_material(const std::string& dir, const std::string& body, std::vector<std::string>* w) {
    write_file(dir, "a.mtl", "newmtl m\n" + body);
    const std::string obj = write_file(dir, "a.obj", "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n");
    const Mesh mesh = load_obj(obj, ModelPlacement{}, w);
    return mesh.materials.at(mesh.material_of.at(0));
}

}  // namespace shadelab::fixture
