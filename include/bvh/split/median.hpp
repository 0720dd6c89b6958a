#pragma once
/// \file split/median.hpp
/// Object median: half of the primitives on each side, along the longest axis of the
/// centroid box. Balanced trees of depth log2(n / leaf size) whatever the distribution.

#include <algorithm>
#include <optional>

#include "bvh/split/split.hpp"

namespace bvh {

struct MedianSplit {
    template <class T>
    std::optional<Split<T>> operator()(SplitTask<T>& task) const {
        if (task.size() <= task.max_leaf_size) return std::nullopt;
        const int axis = task.centroid_bounds.largest_axis();
        auto* middle = task.begin + task.size() / 2;
        // Ties are broken by input index so that the tree does not depend on the library's
        // nth_element implementation.
        std::nth_element(task.begin, middle, task.end, [axis](const PrimitiveRef<T>& a, const PrimitiveRef<T>& b) {
            return a.centroid[axis] < b.centroid[axis] || (a.centroid[axis] == b.centroid[axis] && a.index < b.index);
        });
        return Split<T>{axis, middle->centroid[axis], task.size() / 2};
    }
};

template <>
struct is_trusted_policy<MedianSplit> : std::true_type {};

}  // namespace bvh
