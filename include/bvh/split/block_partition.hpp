#pragma once
/// \file split/block_partition.hpp
/// The binned SAH's partition: libstdc++'s std::partition order, with the predicate evaluated
/// in blocks without branches (after Edelkamp & Weiss 2016, "BlockQuicksort"), and the
/// boxes of both sides gathered on the way if asked.

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "bvh/platform.hpp"
#include "bvh/split/lane_box.hpp"
#include "bvh/split/split.hpp"

namespace bvh::detail {

/// For a partition that gathers no boxes (the binned SAH takes its children's centroid boxes
/// in a pass of its own over each side: extending one of two boxes in memory per primitive,
/// chosen by its side, waits on the store of the last one).
struct NoBoxes {
    template <class Ref>
    void add(const Ref&, bool) {}
};

/// Both boxes of both sides (a child's ChildBounds), for splits whose policy has neither.
template <class T>
struct SideBounds {
    LaneBox<T> centroids[2], bounds[2];  ///< left, right

    void add(const PrimitiveRef<T>& ref, bool goes_left) {
        const int side = goes_left ? 0 : 1;
        centroids[side].extend(LaneBox<T>(ref.centroid));
        bounds[side].extend(LaneBox<T>(ref.bounds));
    }
    ChildBounds<T> child(int side) const { return {bounds[side].aabb(), centroids[side].aabb()}; }
};

/// The block rounds of block_partition with blocks of `Block` primitives, while the two blocks
/// are disjoint; then first and last move to the next unmatched positions (what lies before
/// them is final), where the next rounds, or the plain loop, resume.
template <std::ptrdiff_t Block, class T, class Boxes, class GoesLeft>
BVH_ALWAYS_INLINE void block_rounds(PrimitiveRef<T>*& first, PrimitiveRef<T>*& last, Boxes& boxes,
                                    GoesLeft& goes_left) {
    static_assert(Block <= 256, "offsets are bytes");
    // Offsets from first, and back from last - 1.
    std::uint8_t left_offsets[std::size_t(Block)], right_offsets[std::size_t(Block)];
    std::ptrdiff_t left_count = 0, right_count = 0, left_start = 0, right_start = 0;
    while (last - first >= 2 * Block) {
        if (left_count == 0) {
            left_start = 0;
            for (std::ptrdiff_t i = 0; i < Block; ++i) {
                const bool left = goes_left(first[i]);
                boxes.add(first[i], left);
                left_offsets[left_count] = std::uint8_t(i);
                left_count += !left;
            }
        }
        if (right_count == 0) {
            right_start = 0;
            for (std::ptrdiff_t i = 0; i < Block; ++i) {
                const bool left = goes_left(last[-1 - i]);
                boxes.add(last[-1 - i], left);
                right_offsets[right_count] = std::uint8_t(i);
                right_count += left;
            }
        }
        const std::ptrdiff_t swaps = std::min(left_count, right_count);
        for (std::ptrdiff_t k = 0; k < swaps; ++k)
            std::iter_swap(first + left_offsets[left_start + k], last - 1 - right_offsets[right_start + k]);
        left_count -= swaps;
        right_count -= swaps;
        left_start += swaps;
        right_start += swaps;
        if (left_count == 0) first += Block;
        if (right_count == 0) last -= Block;
    }
    if (left_count > 0) first += left_offsets[left_start];
    if (right_count > 0) last -= right_offsets[right_start];
}

/// Moves the primitives for which goes_left is true before the others and returns the first
/// of the others, in exactly the order libstdc++'s std::partition leaves them: both swap the
/// k-th primitive from the left that goes right with the k-th from the right that goes left,
/// for as long as the first lies before the second. Here those positions are collected per
/// block (64 primitives, then 16 for what remains of a range, or of a node, under 128; the
/// last fewer than 32 take the plain loop) in branch-free loops (the predicate is a coin toss
/// on many scenes, and its mispredictions were a quarter of the build time), then swapped
/// pairwise. `boxes` (NoBoxes or SideBounds) is told of every primitive and its side.
/// Always inlined: the build kernels (build_kernels.hpp) compile it under their own target.
template <class T, class Boxes, class GoesLeft>
BVH_ALWAYS_INLINE PrimitiveRef<T>* block_partition(PrimitiveRef<T>* first, PrimitiveRef<T>* last, Boxes& boxes,
                                                   GoesLeft goes_left) {
    block_rounds<64>(first, last, boxes, goes_left);
    block_rounds<16>(first, last, boxes, goes_left);
    for (;;) {  // libstdc++'s __partition for bidirectional iterators
        for (;; ++first) {
            if (first == last) return first;
            const bool left = goes_left(*first);
            boxes.add(*first, left);
            if (!left) break;
        }
        for (--last;; --last) {
            if (first == last) return first;
            const bool left = goes_left(*last);
            boxes.add(*last, left);
            if (left) break;
        }
        std::iter_swap(first, last);
        ++first;
    }
}

/// What find_misplaced found in its piece.
struct MisplacedCount {
    std::size_t total = 0;   ///< positions on the wrong side
    std::size_t before = 0;  ///< of which before the split (they go right)
};

/// The first pass of parallel_partition over positions [begin, end) of the range at `first`,
/// whose left side will be its first `left_total` positions: writes to `out` the positions of
/// the primitives on the wrong side, in order.
template <class T, class GoesLeft>
BVH_ALWAYS_INLINE MisplacedCount find_misplaced(const PrimitiveRef<T>* first, std::size_t begin, std::size_t end,
                                                std::size_t left_total, GoesLeft goes_left, std::uint32_t* out) {
    MisplacedCount count;
    for (std::size_t i = begin; i < end; ++i) {
        const bool left = goes_left(first[i]);
        const bool before = i < left_total;
        out[count.total] = std::uint32_t(i);
        count.total += std::size_t(before != left);
        count.before += std::size_t(before && !left);
    }
    return count;
}

}  // namespace bvh::detail
