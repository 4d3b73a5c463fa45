// bench_subsurface.hpp — the bench's subsurface table: what each model
// costs on the 69k bunny in marble, against the same bunny opaque.
#pragma once
#include <functional>

#include "shadelab/mesh.hpp"
#include "shadelab/scene.hpp"

namespace shadelab::cli {

// The bench's own rig around a mesh at a size (its material, camera,
// lights and threads), so these rows are priced like the others.
using BenchScene = std::function<Scene(const Mesh& mesh, int width, int height)>;

// Prints the table, or one line saying why not (no bunny, no
// models/marble.mtl). `bunny` is the fitted bunny (nullptr: absent).
void print_subsurface_table(const Mesh* bunny, const BenchScene& bench_scene);

}  // namespace shadelab::cli
