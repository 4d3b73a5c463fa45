// parallel.cpp — the worker pool (see parallel.hpp).
#include "base/parallel.hpp"

namespace shadelab {

namespace {

// Busy-waits until done() or the spin window has passed; says which.
template <class Done>
bool spin_until(Done&& done) {
    const auto end = std::chrono::steady_clock::now() + WorkerPool::spin_window;
    for (;;) {
        for (int i = 0; i < 64; ++i) {
            if (done()) return true;
#if defined(__x86_64__) || defined(__i386__)
            __builtin_ia32_pause();  // lets the core's other work (and the bus) breathe
#endif
        }
        if (std::chrono::steady_clock::now() >= end) return false;
    }
}

}  // namespace

WorkerPool::~WorkerPool() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_ = true;
    }
    start_.notify_all();
    for (std::thread& t : threads_) t.join();
}

void WorkerPool::loop(int index) {
    unsigned long seen = 0;
    for (;;) {
        const std::function<void(int)>* job;
        spin_until([&] { return generation_.load(std::memory_order_acquire) != seen; });
        {
            std::unique_lock<std::mutex> lock(mutex_);
            start_.wait(lock, [&] { return stop_ || (generation_ != seen && index <= active_); });
            if (stop_) return;
            seen = generation_;
            job = job_;
        }
        std::exception_ptr error;
        try {
            (*job)(index);
        } catch (...) {
            error = std::current_exception();
        }
        {
            std::lock_guard<std::mutex> lock(mutex_);
            if (error && !error_) error_ = error;
            if (--pending_ == 0) done_.notify_one();
        }
    }
}

void WorkerPool::run(int workers, const std::function<void(int)>& fn) {
    if (workers <= 1) {
        fn(0);
        return;
    }
    while (static_cast<int>(threads_.size()) < workers - 1) {
        const int index = static_cast<int>(threads_.size()) + 1;
        threads_.emplace_back([this, index] { loop(index); });
    }
    {
        std::lock_guard<std::mutex> lock(mutex_);
        job_ = &fn;
        active_ = workers - 1;
        pending_ = workers - 1;
        error_ = nullptr;
        ++generation_;
    }
    start_.notify_all();
    std::exception_ptr mine;
    try {
        fn(0);
    } catch (...) {
        mine = std::current_exception();
    }
    // Always wait: the workers are still using fn.
    spin_until([&] { return pending_.load(std::memory_order_acquire) == 0; });
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return pending_ == 0; });
    if (mine) std::rethrow_exception(mine);
    if (error_) std::rethrow_exception(error_);
}

}  // namespace shadelab
