#pragma once
/// \file split/block_partition.hpp
/// The binned SAH's partition: libstdc++'s std::partition order, with the predicate evaluated
/// in blocks without branches (after Edelkamp & Weiss 2016, "BlockQuicksort"), and the
/// centroid boxes of both sides gathered on the way.

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "bvh/platform.hpp"
#include "bvh/split/lane_box.hpp"
#include "bvh/split/split.hpp"

namespace bvh::detail {

/// Centroid boxes of the two sides of a partition, extended without branches: the side is
/// an index (min/max with a selected infinity compiled to branches).
template <class T>
struct SideBoxes {
    LaneBox<T> sides[2];  ///< left, right

    void add(const PrimitiveRef<T>& ref, bool goes_left) { sides[goes_left ? 0 : 1].extend(LaneBox<T>(ref.centroid)); }
    const LaneBox<T>& left() const { return sides[0]; }
    const LaneBox<T>& right() const { return sides[1]; }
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

/// Moves the primitives for which goes_left is true before the others and returns the first
/// of the others, in exactly the order libstdc++'s std::partition leaves them: both swap the
/// k-th primitive from the left that goes right with the k-th from the right that goes left,
/// for as long as the first lies before the second. Here those positions are collected per
/// block of 64 in branch-free loops (the predicate is a coin toss on many scenes, and its
/// mispredictions were a quarter of the build time), then swapped pairwise. `boxes`
/// (SideBoxes or SideBounds) is told of every primitive and its side.
/// Always inlined: the build kernels (build_kernels.hpp) compile it under their own target.
template <class T, class Boxes, class GoesLeft>
BVH_ALWAYS_INLINE PrimitiveRef<T>* block_partition(PrimitiveRef<T>* first, PrimitiveRef<T>* last, Boxes& boxes, GoesLeft goes_left) {
    constexpr std::ptrdiff_t block = 64;
    std::uint8_t left_offsets[block], right_offsets[block];  // from first, and back from last - 1
    std::ptrdiff_t left_count = 0, right_count = 0, left_start = 0, right_start = 0;
    while (last - first >= 2 * block) {  // the two blocks are disjoint
        if (left_count == 0) {
            left_start = 0;
            for (std::ptrdiff_t i = 0; i < block; ++i) {
                const bool left = goes_left(first[i]);
                boxes.add(first[i], left);
                left_offsets[left_count] = std::uint8_t(i);
                left_count += !left;
            }
        }
        if (right_count == 0) {
            right_start = 0;
            for (std::ptrdiff_t i = 0; i < block; ++i) {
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
        if (left_count == 0) first += block;
        if (right_count == 0) last -= block;
    }
    // Resume the plain loop at the next unmatched positions (what lies before them is final).
    if (left_count > 0) first += left_offsets[left_start];
    if (right_count > 0) last -= right_offsets[right_start];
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

}  // namespace bvh::detail
