#pragma once
/// \file split/sweep_sah.hpp
/// Full-sweep SAH: the primitives are sorted by centroid on each axis and the SAH is
/// evaluated between every pair of neighbours (MacDonald & Booth 1990). The best tree of
/// the four policies, O(n log n) per node.

#include <algorithm>
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include "bvh/split/lane_box.hpp"
#include "bvh/split/sah.hpp"
#include "bvh/split/split.hpp"

namespace bvh {

struct SweepSahSplit {
    template <class T>
    std::optional<Split<T>> operator()(SplitTask<T>& task) const {
        const SahNode<T> sah(task);
        const std::size_t n = task.size();
        if (n < 2 || !(sah.area > 0)) return std::nullopt;
        // Scratch reused across nodes of one thread: no allocation per node once warm.
        thread_local std::vector<double> right_weighted;
        right_weighted.resize(n);
        const auto by_axis = [](int axis) {
            // Ties broken by input index: the order, hence the tree, is fully determined.
            return [axis](const PrimitiveRef<T>& a, const PrimitiveRef<T>& b) {
                return a.centroid[axis] < b.centroid[axis] ||
                       (a.centroid[axis] == b.centroid[axis] && a.index < b.index);
            };
        };
        double best_cost = std::numeric_limits<double>::infinity();
        int best_axis = -1, sorted_axis = -1;
        std::size_t best_count = 0;
        for (int axis = 0; axis < 3; ++axis) {
            if (!(task.centroid_bounds.extent()[axis] > 0)) continue;
            std::sort(task.begin, task.end, by_axis(axis));
            sorted_axis = axis;
            LaneBox<T> right;
            for (std::size_t i = n - 1; i > 0; --i) {
                right.extend(LaneBox<T>(task.begin[i].bounds));
                right_weighted[i] = sah.half_area(right) * double(n - i);
            }
            LaneBox<T> left;
            for (std::size_t i = 1; i < n; ++i) {
                left.extend(LaneBox<T>(task.begin[i - 1].bounds));
                const double cost =
                    sah.split_cost(sah.half_area(left) * double(i) + right_weighted[i]);
                if (cost < best_cost) {
                    best_cost = cost;
                    best_axis = axis;
                    best_count = i;
                }
            }
        }
        if (best_axis < 0 || sah.prefers_leaf(task, best_cost)) return std::nullopt;
        if (sorted_axis != best_axis) std::sort(task.begin, task.end, by_axis(best_axis));
        return Split<T>{best_axis, task.begin[best_count].centroid[best_axis], best_count};
    }
};

}  // namespace bvh
