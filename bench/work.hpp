#pragma once
/// \file bench/work.hpp
/// Work per ray, counted by the tree's own walk (Bvh::closest_hit / any_hit with counters,
/// debug/traversal_cost.hpp), outside any timed loop: the counts are those of the timed code.

#include <cstddef>
#include <vector>

#include <bvh/debug/traversal_cost.hpp>
#include <bvh/ray.hpp>

namespace bench {

/// Mean work per ray of one query over one ray set.
struct Work {
    double nodes_per_ray = 0;       ///< traversal nodes visited: the walk's sequential steps
    double boxes_per_ray = 0;       ///< child boxes tested (nodes x width)
    double leaves_per_ray = 0;      ///< leaves reached
    double primitives_per_ray = 0;  ///< primitive intersection tests
    double hit_fraction = 0;        ///< fraction of rays that hit something
};

/// Counts the work of closest-hit (any = false) or any-hit (any = true) queries of `rays` on `tree`.
template <class Tree, class Scalar>
Work count_work(const Tree& tree, const std::vector<bvh::Ray<Scalar>>& rays, bool any) {
    bvh::debug::WalkCounters counters;
    std::size_t hits = 0;
    for (const auto& ray : rays) hits += any ? tree.any_hit(ray, counters) : tree.closest_hit(ray, counters).has_value();
    Work work;
    if (rays.empty()) return work;
    const double n = double(rays.size());
    work.nodes_per_ray = double(counters.nodes) / n;
    work.boxes_per_ray = double(counters.boxes) / n;
    work.leaves_per_ray = double(counters.leaves) / n;
    work.primitives_per_ray = double(counters.primitives) / n;
    work.hit_fraction = double(hits) / n;
    return work;
}

}  // namespace bench
