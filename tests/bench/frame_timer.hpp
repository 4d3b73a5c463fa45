// frame_timer.hpp — warm frames of one scene for the A/B bench programs
// (bench_traced.cpp, bench_floor.cpp): one untimed frame (it builds what
// the plan needs and sizes the buffers), then frames until at least
// `min_frames` and about 400 ms are spent, at most `max_frames`. Public API
// only, so one source builds against an old and a new library.
#pragma once
#include <ctime>
#include <vector>

#include "shadelab/render.hpp"

namespace shadelab::bench {

inline double process_cpu_ms() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

// Each frame's stage times; with `cpu`, `frame` is the process CPU time of
// the frame instead of its wall time.
inline std::vector<StageTimes> time_frames(const Scene& scene, size_t min_frames, size_t max_frames, bool cpu) {
    const EffectPlan plan = make_plan(scene);
    RenderContextPtr ctx = make_render_context();
    render_frame(scene, plan, *ctx);
    std::vector<StageTimes> frames;
    double total = 0;
    while (frames.size() < max_frames && (frames.size() < min_frames || total < 400)) {
        RenderStats st;
        const double c0 = process_cpu_ms();
        render_frame(scene, plan, *ctx, &st);
        total += st.times.frame;
        if (cpu) st.times.frame = process_cpu_ms() - c0;
        frames.push_back(st.times);
    }
    return frames;
}

}  // namespace shadelab::bench
