#pragma once
/// \file stats.hpp
/// Statistics of a built tree: sizes, shape and its SAH cost.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <ostream>
#include <utility>
#include <vector>

#include "bvh/build_options.hpp"
#include "bvh/node.hpp"

namespace bvh {

/// Counts and quality measures of one tree. A tree of b leaves has b - 1 inner nodes.
struct Stats {
    std::size_t node_count = 0, inner_count = 0, leaf_count = 0, primitive_count = 0;
    std::size_t max_depth = 0;  ///< depth of the deepest leaf; the root alone has depth 0
    std::size_t min_leaf_size = 0, max_leaf_size = 0;
    double mean_leaf_size = 0;
    /// SAH cost: sum over inner nodes of traversal_cost * area(node) / area(root) plus sum
    /// over leaves of intersection_cost * count * area(leaf) / area(root).
    double sah_cost = 0;
    /// Everything the tree holds, as allocated: traversal nodes, leaf storage (triangle packs,
    /// or primitives and their input indices) and the binary view once nodes() has made it.
    std::size_t memory_bytes = 0;
    std::size_t traversal_node_count = 0;  ///< nodes of the traversal layout
    std::size_t traversal_width = 0;       ///< children per traversal node (2, 4 or 8)
};

inline std::ostream& operator<<(std::ostream& out, const Stats& s) {
    return out << "nodes " << s.node_count << " (inner " << s.inner_count << ", leaves " << s.leaf_count << ")\n"
               << "primitives " << s.primitive_count << "\n"
               << "depth " << s.max_depth << "\n"
               << "leaf size min " << s.min_leaf_size << ", mean " << s.mean_leaf_size << ", max "
               << s.max_leaf_size << "\n"
               << "SAH cost " << s.sah_cost << "\n"
               << "traversal nodes " << s.traversal_node_count << " (" << s.traversal_width << " wide)\n"
               << "memory " << s.memory_bytes << " bytes";
}

/// Walks `nodes` (root first) without recursion. `memory_bytes` is left for the caller.
template <class T>
Stats compute_stats(const std::vector<BvhNode<T>>& nodes, const BuildOptions& options) {
    Stats s;
    s.node_count = nodes.size();
    if (nodes.empty()) return s;
    const Aabb<T>& root = nodes[0].bounds;
    const T unit = std::max({root.extent().x, root.extent().y, root.extent().z});
    const double root_area = unit > 0 ? double(normalised_half_area(root, unit)) : 0.0;
    const auto relative_area = [&](const Aabb<T>& box) {
        return root_area > 0 ? double(normalised_half_area(box, unit)) / root_area : 1.0;
    };
    s.min_leaf_size = SIZE_MAX;
    std::vector<std::pair<std::uint32_t, std::size_t>> stack{{0u, std::size_t(0)}};
    while (!stack.empty()) {
        const auto [index, depth] = stack.back();
        stack.pop_back();
        const BvhNode<T>& node = nodes[index];
        s.max_depth = std::max(s.max_depth, depth);
        if (node.is_leaf()) {
            ++s.leaf_count;
            s.primitive_count += node.count;
            s.min_leaf_size = std::min<std::size_t>(s.min_leaf_size, node.count);
            s.max_leaf_size = std::max<std::size_t>(s.max_leaf_size, node.count);
            s.sah_cost += options.intersection_cost * node.count * relative_area(node.bounds);
        } else {
            ++s.inner_count;
            s.sah_cost += options.traversal_cost * relative_area(node.bounds);
            stack.push_back({node.index, depth + 1});
            stack.push_back({node.index + 1, depth + 1});
        }
    }
    s.mean_leaf_size = double(s.primitive_count) / double(s.leaf_count);
    return s;
}

}  // namespace bvh
