#pragma once
/// \file split/midpoint.hpp
/// Spatial median: the middle of the longest axis of the centroid box. Fast to build, poor
/// trees on uneven scenes; the builder's fallback keeps it from leaving a side empty.

#include <optional>

#include "bvh/split/split.hpp"

namespace bvh {

struct MidpointSplit {
    template <class T>
    std::optional<Split<T>> operator()(SplitTask<T>& task) const {
        if (task.size() <= task.max_leaf_size) return std::nullopt;
        const int axis = task.centroid_bounds.largest_axis();
        return Split<T>{axis, task.centroid_bounds.center()[axis]};
    }
};

template <>
struct is_trusted_policy<MidpointSplit> : std::true_type {};

}  // namespace bvh
