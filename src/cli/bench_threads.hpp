// bench_threads.hpp — the bench's "Scaling" table: the same frame on one
// thread and on two, frames alternated in one run, so the ratio is a
// same-moment comparison on a shared machine (goal 5 of issue 11: two
// threads at least 1.8x one).
#pragma once

#include "shadelab/mesh.hpp"
#include "shadelab/scene.hpp"

namespace shadelab::cli {

// Prints the table (the bench rig: 1920x1080, Phong, Blinn-Phong, 2 point
// lights) for the full-image triangle, the fitted koala
// (../shared/models/koala/koala.obj; its row is skipped when it does not
// load) and the 2M-triangle UV sphere; `quick` takes fewer frames.
void print_scaling_table(bool quick);

}  // namespace shadelab::cli
