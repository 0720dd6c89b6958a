#pragma once
/// \file parallel.hpp
/// The loop helper of the build: a range split into contiguous chunks over an Executor.

#include <algorithm>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

#include "bvh/error.hpp"
#include "bvh/executor.hpp"

namespace bvh::detail {

/// Worker count for BuildOptions::threads (0 = all hardware threads).
inline std::size_t resolve_threads(std::size_t requested) {
    return requested != 0 ? requested : std::max<std::size_t>(1, std::thread::hardware_concurrency());
}

/// Calls chunk(begin, end) over [0, count) split into up to executor.size() contiguous pieces.
/// Serial (on the calling thread, not through the executor) below `min_parallel` items, where
/// handing out work costs more than it saves. If pieces throw, the exception of the lowest
/// piece is rethrown: a loop that stops at its first bad item names the lowest bad index.
template <class Chunk>
void for_each_chunk(Executor& executor, std::size_t count, std::size_t min_parallel, Chunk&& chunk) {
    const std::size_t pieces =
        count < min_parallel ? 1 : std::min(executor.size(), count / std::max<std::size_t>(min_parallel / 2, 1) + 1);
    if (pieces <= 1) return chunk(std::size_t(0), count);
#if BVH_EXCEPTIONS
    std::vector<std::exception_ptr> failures(pieces);
    executor.run([&](std::size_t piece) {
        if (piece >= pieces) return;
        try {
            chunk(count * piece / pieces, count * (piece + 1) / pieces);
        } catch (...) {
            failures[piece] = std::current_exception();
        }
    });
    for (auto& failure : failures)
        if (failure) std::rethrow_exception(failure);
#else
    // Without exceptions the first failing piece aborts: its index need not be the lowest.
    executor.run([&](std::size_t piece) {
        if (piece < pieces) chunk(count * piece / pieces, count * (piece + 1) / pieces);
    });
#endif
}

}  // namespace bvh::detail
