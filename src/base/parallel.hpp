// parallel.hpp — a small persistent worker pool for the frame's phases.
//
// Threads are started once per RenderContext and reused by every phase of
// every frame: starting threads per phase costs more than a small frame.
// Work is always split by the caller into pieces whose result does not
// depend on which worker runs them, so images stay bit-identical.
//
// A frame runs several jobs back to back (transform, bin, strips), microseconds
// apart. Sleeping on the condition variable between them costs a futex
// wake-up each time, and on a virtual machine waking an idle vCPU takes tens
// to hundreds of microseconds; so a worker that finished a job first spins
// (spin_window) watching for the next one, and the caller spins the same
// while it waits for the workers' last pieces, before either sleeps.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace shadelab {

class WorkerPool {
public:
    WorkerPool() = default;
    WorkerPool(const WorkerPool&) = delete;
    WorkerPool& operator=(const WorkerPool&) = delete;
    ~WorkerPool();

    // Runs fn(w) for w in [0, workers) and waits for all; the calling thread
    // is worker 0. Grows the pool as needed. If any fn throws (say
    // std::bad_alloc), run still waits for every worker, then rethrows the
    // first exception on the calling thread.
    void run(int workers, const std::function<void(int)>& fn);

    // How long a worker or the caller busy-waits before it sleeps.
    static constexpr std::chrono::microseconds spin_window{200};

private:
    void loop(int index);
    std::vector<std::thread> threads_;
    std::mutex mutex_;
    std::condition_variable start_, done_;
    const std::function<void(int)>* job_ = nullptr;
    int active_ = 0;       // workers (besides the caller) taking part in this job
    // Written under mutex_; atomic so that the spinning side may watch them
    // without it (it takes mutex_ before it acts on what it saw).
    std::atomic<int> pending_{0};  // of those, still running
    std::atomic<unsigned long> generation_{0};
    bool stop_ = false;
    std::exception_ptr error_;  // the first exception a worker threw in this job
};

// Phases with less work than this run on one thread: waking the pool
// costs more than they take.
inline constexpr size_t min_parallel_items = 16384;

// Runs fn(worker) on `workers` workers of `pool` (a lambda, by reference).
template <class Fn>
inline void run_workers(WorkerPool& pool, int workers, Fn&& fn) {
    pool.run(workers, std::function<void(int)>(std::ref(fn)));
}

}  // namespace shadelab
