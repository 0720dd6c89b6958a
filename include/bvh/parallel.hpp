#pragma once
/// \file parallel.hpp
/// The one threading helper the builder needs: split a loop into contiguous chunks.

#include <algorithm>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace bvh::detail {

/// Worker count for BuildOptions::threads (0 = all hardware threads).
inline std::size_t resolve_threads(std::size_t requested) {
    return requested != 0 ? requested : std::max<std::size_t>(1, std::thread::hardware_concurrency());
}

/// Calls chunk(begin, end) over [0, count) split into up to `threads` contiguous pieces, the
/// first on the calling thread. Serial below `min_parallel` items, where starting threads
/// costs more than it saves. The first exception thrown by any piece is rethrown.
template <class Chunk>
void for_each_chunk(std::size_t count, std::size_t threads, std::size_t min_parallel, Chunk&& chunk) {
    const std::size_t pieces = count < min_parallel ? 1 : std::min(threads, count / (min_parallel / 2) + 1);
    if (pieces <= 1) return chunk(std::size_t(0), count);
    std::vector<std::exception_ptr> failures(pieces);
    std::vector<std::thread> workers;
    workers.reserve(pieces - 1);
    const auto run = [&](std::size_t piece) {
        try {
            chunk(count * piece / pieces, count * (piece + 1) / pieces);
        } catch (...) {
            failures[piece] = std::current_exception();
        }
    };
    for (std::size_t piece = 1; piece < pieces; ++piece) workers.emplace_back(run, piece);
    run(0);
    for (auto& worker : workers) worker.join();
    for (auto& failure : failures)
        if (failure) std::rethrow_exception(failure);
}

}  // namespace bvh::detail
