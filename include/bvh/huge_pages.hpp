#pragma once
/// \file huge_pages.hpp
/// Asks the kernel to back large, not yet touched build buffers with huge pages. On the
/// project's VM the first touch of a 4 KiB page costs about 10 us: 128 MB of fresh memory
/// took 330 ms to fill with 4 KiB pages and 15 ms with 2 MiB ones, and a 1M-triangle build
/// touches that much. A hint only: without Linux (or when the kernel declines) nothing changes.

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

#include "bvh/error.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace bvh::detail {

/// Advises huge pages for the 2 MiB-aligned pages lying wholly inside [data, data + bytes)
/// (from 4 MB); with `populate`, also faults the whole range in with one call
/// (MADV_POPULATE_WRITE, Linux 5.14) from 64 KB: for buffers that will be filled completely,
/// that is cheaper than a trap per page (40 MB: 9 -> 6 ms; 4 KiB pages: ~30 % less).
inline void advise_huge_pages(void* data, std::size_t bytes, bool populate = false) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr std::uintptr_t huge = std::uintptr_t(1) << 21, small = std::uintptr_t(1) << 12;
    if (bytes < 16 * small) return;  // a few faults at most
    const auto first = reinterpret_cast<std::uintptr_t>(data);
    const std::uintptr_t begin = (first + huge - 1) & ~(huge - 1), end = (first + bytes) & ~(huge - 1);
    if (bytes >= 2 * huge && begin < end) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#if defined(MADV_POPULATE_WRITE)
    // Only the pages wholly inside the buffer: the allocator may use the partial ones.
    const std::uintptr_t page_begin = (first + small - 1) & ~(small - 1), page_end = (first + bytes) & ~(small - 1);
    if (populate && page_begin < page_end)
        madvise(reinterpret_cast<void*>(page_begin), page_end - page_begin, MADV_POPULATE_WRITE);  // a hint too
#else
    (void)populate;
#endif
#else
    (void)data;
    (void)bytes;
    (void)populate;
#endif
}

/// The allocator of the tree's private buffers (build references, traversal nodes, triangle
/// packs). From 1 MiB a buffer starts on a 2 MiB boundary and spans whole 2 MiB pages, advised
/// as huge pages, so its first touch costs a fault per 2 MiB instead of one per 4 KiB (a cold
/// bunny build faulted 680 times for its references alone), unless the rounding would add
/// more than an eighth. The rounding is counted by allocated_bytes().
template <class T>
struct HugePageAllocator {
    using value_type = T;
    static constexpr std::size_t huge_page = std::size_t(1) << 21;
    static constexpr std::size_t threshold = std::size_t(1) << 20;

    HugePageAllocator() = default;
    template <class U>
    HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

    /// True when `count` elements go on huge pages: from 1 MiB, and only where rounding up to
    /// whole huge pages adds at most an eighth (a 2.9 MB buffer would take 4 MB).
    static bool on_huge_pages(std::size_t count) {
        const std::size_t bytes = count * sizeof(T);
        return bytes >= threshold && rounded(bytes) - bytes <= bytes / 8;
    }
    /// Bytes that `count` elements really occupy.
    static std::size_t allocated_bytes(std::size_t count) {
        const std::size_t bytes = count * sizeof(T);
        return on_huge_pages(count) ? rounded(bytes) : bytes;
    }

    T* allocate(std::size_t count) {
        if (count > std::size_t(-1) / sizeof(T) / 2) detail::throw_error(std::bad_array_new_length());
        const std::size_t bytes = allocated_bytes(count);
        if (!on_huge_pages(count)) return static_cast<T*>(::operator new(bytes, std::align_val_t(alignof(T))));
        void* data = ::operator new(bytes, std::align_val_t(huge_page));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
        madvise(data, bytes, MADV_HUGEPAGE);  // a hint: refused, it changes nothing
#endif
        return static_cast<T*>(data);
    }

    void deallocate(T* data, std::size_t count) noexcept {
        if (!on_huge_pages(count))
            ::operator delete(data, std::align_val_t(alignof(T)));
        else
            ::operator delete(data, std::align_val_t(huge_page));
    }

    static std::size_t rounded(std::size_t bytes) { return (bytes + huge_page - 1) & ~(huge_page - 1); }

    friend bool operator==(const HugePageAllocator&, const HugePageAllocator&) { return true; }
    friend bool operator!=(const HugePageAllocator&, const HugePageAllocator&) { return false; }
};

/// A vector on HugePageAllocator.
template <class T>
using HugePageVector = std::vector<T, HugePageAllocator<T>>;

/// v.reserve(count), with huge pages advised for the new storage (call before touching it);
/// `populate` when all of it will be written (not for a reserve that only estimates).
/// Storage that already holds `count` is kept as it is.
template <class T, class Allocator>
void reserve_huge(std::vector<T, Allocator>& v, std::size_t count, bool populate = false) {
    if (v.capacity() >= count) return;
    v.reserve(count);
    advise_huge_pages(v.data(), v.capacity() * sizeof(T), populate);
}

}  // namespace bvh::detail
