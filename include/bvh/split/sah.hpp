#pragma once
/// \file split/sah.hpp
/// The surface area heuristic (Goldsmith & Salmon 1987, MacDonald & Booth 1990) shared by
/// the SAH split policies.

#include <algorithm>
#include <cstddef>

#include "bvh/split/lane_box.hpp"
#include "bvh/split/split.hpp"

namespace bvh {

/// SAH bookkeeping for one node. Areas are normalised by the node's largest extent, so
/// costs are the same for the scene scaled by any power of two, and never overflow.
template <class T>
struct SahNode {
    T unit;          ///< largest extent of the node box (0 when all primitives are one point)
    T inverse_unit;  ///< 1 / unit (0 when unit is 0); extents are multiplied by it
    double area;     ///< half area of the node box in units of `unit`
    const BuildOptions& options;

    explicit SahNode(const SplitTask<T>& task)
        : unit(std::max({task.bounds.extent().x, task.bounds.extent().y, task.bounds.extent().z})),
          inverse_unit(unit > 0 ? T(1) / unit : T(0)),
          area(half_area(task.bounds)),
          options(task.options) {}

    double half_area(const Aabb<T>& box) const { return double(LaneBox<T>(box).half_area(inverse_unit)); }
    double half_area(const LaneBox<T>& box) const { return double(box.half_area(inverse_unit)); }

    /// Expected cost of splitting, given sum(area_child * count_child) over both children.
    double split_cost(double weighted_child_area) const {
        return options.traversal_cost + options.intersection_cost * weighted_child_area / area;
    }
    double leaf_cost(std::size_t count) const { return options.intersection_cost * double(count); }

    /// True when a leaf is allowed and no split can be cheaper: a split costs at least
    /// traversal_cost (child areas are >= 0). Saves the search on most nodes of 2 primitives.
    bool leaf_is_certain(const SplitTask<T>& task) const {
        return task.size() <= task.max_leaf_size && options.intersection_cost >= 0 &&
               leaf_cost(task.size()) <= options.traversal_cost;
    }

    /// True when a leaf is allowed and no more expensive than the best split.
    bool prefers_leaf(const SplitTask<T>& task, double best_split_cost) const {
        return task.size() <= task.max_leaf_size && leaf_cost(task.size()) <= best_split_cost;
    }
};

}  // namespace bvh
