// frame_allocator.hpp — the allocator of the large per-frame buffers (the
// visibility buffer): no value-initialisation, and huge pages where the
// kernel offers them.
//
// Measured on the 1080p showcase: std::vector's resize zero-filled the
// 33 MB visibility buffer on the calling thread, 8100 page faults in a row,
// which made the first frame of a render several times a warm one. The
// rasterizer clears every strip's depth and tags before it draws (on the
// worker that owns the strip), so the buffer needs no zeroing of its own:
// with this allocator the first touch of each page happens once, in that
// clear, spread over the workers. Blocks of 4 MiB and more are aligned to
// 2 MiB and marked MADV_HUGEPAGE, so (with transparent huge pages in
// "madvise" or "always" mode) one fault maps 2 MiB instead of 4 KiB.
#pragma once
#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

#include <sys/mman.h>

namespace shadelab {

template <class T>
struct FrameAllocator {
    using value_type = T;
    static constexpr size_t huge_page = size_t{2} << 20;
    static constexpr size_t huge_from = size_t{4} << 20;

    FrameAllocator() = default;
    template <class U>
    FrameAllocator(const FrameAllocator<U>&) {}

    T* allocate(size_t n) {
        const size_t bytes = n * sizeof(T);
        if (n > static_cast<size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
        if (bytes < huge_from) return static_cast<T*>(::operator new(bytes));
        const size_t rounded = (bytes + huge_page - 1) / huge_page * huge_page;
        void* p = std::aligned_alloc(huge_page, rounded);
        if (!p) throw std::bad_alloc();
        ::madvise(p, rounded, MADV_HUGEPAGE);  // advice only: without huge pages, 4 KiB pages as before
        return static_cast<T*>(p);
    }
    void deallocate(T* p, size_t n) {
        if (n * sizeof(T) < huge_from) ::operator delete(p);
        else std::free(p);
    }
    // Default-initialisation: a float or an integer is left as it is.
    template <class U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(static_cast<Args&&>(args)...);
    }
    template <class U>
    bool operator==(const FrameAllocator<U>&) const { return true; }
};

// Marks the 2 MiB pages that lie wholly inside [p, p + bytes) for huge
// pages, for a buffer that another allocator made (the image's bytes, a
// std::vector the public API names): call it after reserve, before the
// first touch, so that resize's zero-fill faults 2 MiB at a time.
inline void advise_huge_pages(void* p, size_t bytes) {
    constexpr size_t page = FrameAllocator<char>::huge_page;
    const size_t first = (reinterpret_cast<size_t>(p) + page - 1) / page * page;
    const size_t end = (reinterpret_cast<size_t>(p) + bytes) / page * page;
    if (end > first) ::madvise(reinterpret_cast<void*>(first), end - first, MADV_HUGEPAGE);
}

// A vector whose resize leaves new elements uninitialised (see above).
template <class T>
using FrameVector = std::vector<T, FrameAllocator<T>>;

}  // namespace shadelab
