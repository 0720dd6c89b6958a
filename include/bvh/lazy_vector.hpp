#pragma once
/// \file lazy_vector.hpp
/// A vector that a const member function fills on first use, thread-safely: the tree's views
/// that only some programs need (the binary nodes, the id -> storage map) cost nothing until
/// asked for, and a built tree stays safe to query from many threads.

#include <atomic>
#include <cstddef>
#include <mutex>
#include <utility>
#include <vector>

namespace bvh::detail {

/// A std::vector<E> made by the first get() and kept; copies and moves carry it along.
template <class E>
class LazyVector {
public:
    LazyVector() = default;
    LazyVector(const LazyVector& other) { copy_from(other); }
    LazyVector& operator=(const LazyVector& other) {
        if (this != &other) {
            reset();
            copy_from(other);
        }
        return *this;
    }
    LazyVector(LazyVector&& other) noexcept { take(other); }
    LazyVector& operator=(LazyVector&& other) noexcept {
        if (this != &other) take(other);
        return *this;
    }

    /// The vector, made by make() (returning std::vector<E>) on the first call. Double-checked:
    /// after the first call a get() is one acquire load.
    template <class Make>
    const std::vector<E>& get(Make&& make) const {
        if (!ready_.load(std::memory_order_acquire)) {
            const std::lock_guard<std::mutex> lock(mutex_);
            if (!ready_.load(std::memory_order_relaxed)) {
                items_ = make();
                ready_.store(true, std::memory_order_release);
            }
        }
        return items_;
    }
    /// The vector if made, else nullptr.
    const std::vector<E>* made() const { return ready_.load(std::memory_order_acquire) ? &items_ : nullptr; }
    /// Drops the vector (not while other threads read the tree).
    void reset() {
        std::vector<E>().swap(items_);
        ready_.store(false, std::memory_order_release);
    }
    std::size_t memory_bytes() const { return made() ? items_.capacity() * sizeof(E) : 0; }

private:
    void copy_from(const LazyVector& other) {
        if (const auto* items = other.made()) {
            items_ = *items;
            ready_.store(true, std::memory_order_release);
        }
    }
    void take(LazyVector& other) {
        items_ = std::move(other.items_);
        ready_.store(other.ready_.load(std::memory_order_acquire), std::memory_order_release);
        other.reset();
    }
    mutable std::mutex mutex_;
    mutable std::atomic<bool> ready_{false};
    mutable std::vector<E> items_;
};

}  // namespace bvh::detail
