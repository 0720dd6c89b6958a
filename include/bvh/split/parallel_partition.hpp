#pragma once
/// \file split/parallel_partition.hpp
/// block_partition's result on the build's workers, for the largest nodes. std::partition (and
/// so block_partition) swaps the k-th primitive of the left side's positions that goes right
/// with the k-th from the end of the right side's positions that goes left. Once the side of
/// every primitive is known, the pairs are found per piece, and a piece's swaps touch no other
/// piece's pairs: the same order, hence the same tree, on any number of workers.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "bvh/executor.hpp"
#include "bvh/parallel.hpp"
#include "bvh/split/block_partition.hpp"
#include "bvh/split/build_kernels.hpp"

namespace bvh::detail {

/// Moves the primitives of [first, last) for which goes_left is true before the others, in
/// block_partition's order, in pieces on `executor` (pieces_for). `left_total` is the number
/// that go left (the bins' count). Returns first + left_total, or nullptr with the range
/// untouched if `left_total` was not that number. Positions are 32-bit: fewer than 2^32
/// primitives, as a tree has.
template <class T, class GoesLeft>
PrimitiveRef<T>* parallel_partition(Isa isa, PrimitiveRef<T>* first, PrimitiveRef<T>* last, std::size_t left_total,
                                    const GoesLeft& goes_left, Executor& executor, std::size_t min_parallel) {
    const std::size_t n = std::size_t(last - first);
    struct Piece {
        std::size_t begin = 0, to_right = 0, to_left = 0;  // to_right: wrong-side positions before left_total
    };
    std::vector<Piece> pieces(pieces_for(executor, n, min_parallel));
    // Each piece's wrong-side positions, from its begin; not zeroed, so that each piece's part
    // is first touched by its own worker.
    const std::unique_ptr<std::uint32_t[]> misplaced(new std::uint32_t[n]);
    for_each_piece(executor, n, min_parallel, [&](std::size_t p, std::size_t begin, std::size_t end) {
        Piece& piece = pieces[p];
        piece.begin = begin;
        const MisplacedCount count = with_build_kernels(isa, [&](auto set) {
            return decltype(set)::find_misplaced(first, begin, end, left_total, goes_left, misplaced.get() + begin);
        });
        piece.to_right = count.before;
        piece.to_left = count.total - count.before;
    });
    // As many go right from the left side as go left from the right side iff left_total is right.
    std::size_t to_right = 0, to_left = 0;
    for (const Piece& piece : pieces) {
        to_right += piece.to_right;
        to_left += piece.to_left;
    }
    if (to_right != to_left) return nullptr;

    // Pair k: the k-th wrong-side position before left_total, and the k-th from the end after it.
    std::vector<std::size_t> first_pair(pieces.size(), 0);
    for (std::size_t p = 1; p < pieces.size(); ++p) first_pair[p] = first_pair[p - 1] + pieces[p - 1].to_right;
    const auto swap_pairs = [&](std::size_t p) {
        const Piece& piece = pieces[p];
        if (piece.to_right == 0) return;
        // The partner of pair k: pieces from the last backwards, each's to_left positions from its last.
        std::size_t q = pieces.size() - 1, skip = first_pair[p];
        while (skip >= pieces[q].to_left) skip -= pieces[q--].to_left;
        std::size_t j = pieces[q].to_left - 1 - skip;
        const std::uint32_t* goes_right = misplaced.get() + piece.begin;
        for (std::size_t i = 0;;) {
            const std::uint32_t* goes_left_list = misplaced.get() + pieces[q].begin + pieces[q].to_right;
            std::swap(first[goes_right[i]], first[goes_left_list[j]]);
            if (++i == piece.to_right) return;
            if (j > 0) {
                --j;
            } else {
                do --q;
                while (pieces[q].to_left == 0);
                j = pieces[q].to_left - 1;
            }
        }
    };
    if (pieces.size() == 1) {
        swap_pairs(0);
    } else {
        executor.run([&](std::size_t p) {
            if (p < pieces.size()) swap_pairs(p);
        });
    }
    return first + left_total;
}

}  // namespace bvh::detail
