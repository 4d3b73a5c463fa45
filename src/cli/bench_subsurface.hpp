// bench_subsurface.hpp — the bench's subsurface table: what each model
// costs on the 69k bunny in marble, against the same bunny opaque.
#pragma once

#include "shadelab/mesh.hpp"
#include "shadelab/scene.hpp"

namespace shadelab::cli {

// Prints the table (the bench rig around the bunny: its material, camera,
// 2 point lights, 2 threads), or one line saying why not (no bunny, no
// models/marble.mtl). `bunny` is the fitted bunny (nullptr: absent).
void print_subsurface_table(const Mesh* bunny);

}  // namespace shadelab::cli
