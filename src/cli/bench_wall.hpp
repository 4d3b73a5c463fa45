// bench_wall.hpp — the bench's whole-render table: one 1080p showcase
// render as `shadelab render` does it (load, first frame, encode and
// write), against a warm frame of the same scene.
#pragma once

namespace shadelab::cli {

// Prints the table; `quick` takes fewer runs. Models are read from models/.
void print_showcase_wall(bool quick);

}  // namespace shadelab::cli
