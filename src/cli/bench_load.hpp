// bench_load.hpp — the bench's loading table: shadelab's load_obj against
// a plain tinyobjloader parse of the same file (the floor it is built on),
// in time and in peak memory, side by side in one run.
#pragma once
#include <cstdint>
#include <functional>

namespace shadelab::cli {

// The peak resident memory (bytes) that `work` adds on top of what the
// process holds, measured in a forked child so that nothing the bench
// process allocated before (or frees late) pollutes it: the child resets
// its high-water mark, runs `work` once and reports
// getrusage(RUSAGE_SELF).ru_maxrss minus its baseline through a pipe.
// -1 when it cannot be measured (fork failed, `work` threw, the child died).
int64_t child_peak_bytes(const std::function<void()>& work);

// Prints the table; `quick` leaves out the 2M-triangle sphere and takes
// fewer runs. Models are read from ../shared/models.
void print_load_table(bool quick);

}  // namespace shadelab::cli
