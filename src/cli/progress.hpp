// progress.hpp — a progress bar on stderr for long renders.
//
// Shown only when stderr is a terminal, --quiet is off, and the frame,
// extrapolated from its progress so far, will take more than a second:
// "[#########.........]  45%  2.1 s left", redrawn a few times a second on
// one line and erased when the frame is done. Pipes and CI logs get none
// of it (the 'wrote' line on stdout is the summary).
#pragma once
#include <atomic>
#include <thread>

#include "shadelab/render.hpp"

namespace shadelab::cli {

class ProgressBar {
public:
    // Starts watching `ctx` (does nothing when `enabled` is false or stderr
    // is not a terminal).
    ProgressBar(const RenderContext& ctx, bool enabled);
    ~ProgressBar();  // stops and erases the bar
    ProgressBar(const ProgressBar&) = delete;
    ProgressBar& operator=(const ProgressBar&) = delete;

private:
    void watch();
    const RenderContext& ctx_;
    std::atomic<bool> done_{false};
    bool drawn_ = false;
    std::thread thread_;
};

}  // namespace shadelab::cli
