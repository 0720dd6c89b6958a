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
    std::size_t leaf_block;  ///< primitives tested together (see SplitTask::leaf_block)

    explicit SahNode(const SplitTask<T>& task)
        : unit(std::max({task.bounds.extent().x, task.bounds.extent().y, task.bounds.extent().z})),
          inverse_unit(unit > 0 ? T(1) / unit : T(0)),
          area(half_area(task.bounds)),
          options(task.options),
          leaf_block(std::max<std::size_t>(task.leaf_block, 1)) {}

    double half_area(const Aabb<T>& box) const { return double(LaneBox<T>(box).half_area(inverse_unit)); }
    double half_area(const LaneBox<T>& box) const { return double(box.half_area(inverse_unit)); }

    /// Expected cost of splitting, given sum(area_child * blocks(count_child)) over both children.
    double split_cost(double weighted_child_area) const {
        return options.traversal_cost + options.intersection_cost * weighted_child_area / area;
    }
    /// Tests a leaf of `count` primitives costs: one per block of leaf_block (a triangle pack
    /// of 1 to 4 costs the same), so the SAH fills leaves up to the block (bunny: mean leaf
    /// 2.8 -> 3.8, a third fewer leaves and nodes).
    double blocks(std::size_t count) const { return double((count + leaf_block - 1) / leaf_block); }
    double leaf_cost(std::size_t count) const { return options.intersection_cost * blocks(count); }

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
