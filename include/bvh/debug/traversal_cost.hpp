#pragma once
/// \file traversal_cost.hpp
/// Closest hit and any hit that also count the work they did: traversal nodes visited, leaves
/// reached and primitives tested. For traversal-cost heatmaps and benchmarks. The counters
/// live in the tree's own walk, which compiles them out for ordinary queries: the counts are
/// those of the code that is timed. bvh.hpp does not include this header.

#include <cstddef>
#include <optional>

#include "bvh/hit.hpp"
#include "bvh/ray.hpp"

namespace bvh::debug {

/// Work counters for Bvh::closest_hit(ray, counters) and any_hit(ray, counters).
struct WalkCounters {
    static constexpr bool enabled = true;
    std::size_t nodes = 0;       ///< traversal nodes visited (each tests all its children's boxes at once)
    std::size_t boxes = 0;       ///< child boxes tested: the nodes' widths summed
    std::size_t leaves = 0;      ///< leaves reached
    std::size_t primitives = 0;  ///< primitives in those leaves (all are tested)
    void node(unsigned box_count) {
        ++nodes;
        boxes += box_count;
    }
    void leaf(unsigned primitive_count) {
        ++leaves;
        primitives += primitive_count;
    }
};

/// The answer of closest_hit_counted / any_hit_counted: the hit, and the work spent finding it.
template <class T>
struct CountedHit {
    std::optional<Hit<T>> hit;          ///< the same as Bvh::closest_hit (any_hit: some hit, or none)
    std::size_t nodes_visited = 0;      ///< traversal nodes visited
    std::size_t leaves_visited = 0;     ///< leaves reached
    std::size_t primitives_tested = 0;  ///< primitive intersection tests
};

/// Bvh::closest_hit(ray) with its work counted. An invalid ray visits nothing and counts zero.
template <class Tree>
CountedHit<typename Tree::Scalar> closest_hit_counted(const Tree& tree, const Ray<typename Tree::Scalar>& ray) {
    WalkCounters counters;
    CountedHit<typename Tree::Scalar> result;
    result.hit = tree.closest_hit(ray, counters);
    result.nodes_visited = counters.nodes;
    result.leaves_visited = counters.leaves;
    result.primitives_tested = counters.primitives;
    return result;
}

/// Bvh::any_hit(ray) with its work counted; `hit` is set (to a zero Hit) when it hits.
template <class Tree>
CountedHit<typename Tree::Scalar> any_hit_counted(const Tree& tree, const Ray<typename Tree::Scalar>& ray) {
    WalkCounters counters;
    CountedHit<typename Tree::Scalar> result;
    if (tree.any_hit(ray, counters)) result.hit = Hit<typename Tree::Scalar>{};
    result.nodes_visited = counters.nodes;
    result.leaves_visited = counters.leaves;
    result.primitives_tested = counters.primitives;
    return result;
}

}  // namespace bvh::debug
