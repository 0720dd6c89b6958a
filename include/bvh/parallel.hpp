#pragma once
/// \file parallel.hpp
/// The loop helpers of the build: a range split into contiguous pieces over an Executor.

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

/// Pieces for_each_piece cuts `count` items into on `executor`: one below `min_parallel`
/// items, where handing out work costs more than it saves, else up to one per worker, of at
/// least about min_parallel / 3 items each.
inline std::size_t pieces_for(const Executor& executor, std::size_t count, std::size_t min_parallel) {
    return count < min_parallel ? 1 : std::min(executor.size(), count / std::max<std::size_t>(min_parallel / 2, 1) + 1);
}

/// Calls chunk(piece, begin, end) for the contiguous pieces of [0, count) (pieces_for; the
/// piece-th piece is [count * piece / pieces, count * (piece + 1) / pieces)), each on its own
/// worker, and returns how many there were. One piece runs on the calling thread, not through
/// the executor. If pieces throw, the exception of the lowest piece is rethrown: a loop that
/// stops at its first bad item names the lowest bad index.
template <class Chunk>
std::size_t for_each_piece(Executor& executor, std::size_t count, std::size_t min_parallel, Chunk&& chunk) {
    const std::size_t pieces = pieces_for(executor, count, min_parallel);
    if (pieces <= 1) {
        chunk(std::size_t(0), std::size_t(0), count);
        return 1;
    }
#if BVH_EXCEPTIONS
    std::vector<std::exception_ptr> failures(pieces);
    executor.run([&](std::size_t piece) {
        if (piece >= pieces) return;
        try {
            chunk(piece, count * piece / pieces, count * (piece + 1) / pieces);
        } catch (...) {
            failures[piece] = std::current_exception();
        }
    });
    for (auto& failure : failures)
        if (failure) std::rethrow_exception(failure);
#else
    // Without exceptions the first failing piece aborts: its index need not be the lowest.
    executor.run([&](std::size_t piece) {
        if (piece < pieces) chunk(piece, count * piece / pieces, count * (piece + 1) / pieces);
    });
#endif
    return pieces;
}

/// for_each_piece without the piece's number: chunk(begin, end).
template <class Chunk>
void for_each_chunk(Executor& executor, std::size_t count, std::size_t min_parallel, Chunk&& chunk) {
    for_each_piece(executor, count, min_parallel,
                   [&](std::size_t, std::size_t begin, std::size_t end) { chunk(begin, end); });
}

}  // namespace bvh::detail
