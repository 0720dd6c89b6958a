#pragma once
/// \file traversal_cost.hpp
/// Closest hit that also counts the work it did: box tests and primitive tests. For
/// traversal-cost heatmaps and benchmarks; bvh.hpp does not include it, so ordinary queries
/// pay nothing for the counters.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <type_traits>

#include "bvh/aabb.hpp"
#include "bvh/hit.hpp"
#include "bvh/primitive.hpp"
#include "bvh/ray.hpp"
#include "bvh/ray_box.hpp"
#include "bvh/watertight.hpp"

namespace bvh::debug {

/// The answer of closest_hit_counted: the hit, and the work spent finding it.
template <class T>
struct CountedHit {
    std::optional<Hit<T>> hit;          ///< same as Bvh::closest_hit
    std::size_t nodes_visited = 0;      ///< box tests, the root's included
    std::size_t primitives_tested = 0;  ///< primitive intersection tests
};

/// Bvh::closest_hit(ray) walked through Bvh::traverse_nodes with counters: the same order
/// and cut-offs, so the counts are those closest_hit incurs, except that boxes are tested
/// one at a time (BoxRay) rather than in pairs (PairRay), which may decide a grazing ray
/// differently (see tests/test_robust_pair.cpp).
/// An invalid ray (see is_valid) visits nothing and counts zero.
template <class Tree>
CountedHit<typename Tree::Scalar> closest_hit_counted(const Tree& tree, const Ray<typename Tree::Scalar>& ray) {
    using T = typename Tree::Scalar;
    using P = typename std::decay_t<decltype(tree.primitives())>::value_type;
    static_assert(is_ray_intersectable_v<P>, "closest_hit_counted needs a primitive with intersect(const Ray&)");
    CountedHit<T> result;
    if (!is_valid(ray)) return result;

    // The prepared ray is used when the primitive accepts it, as in Bvh::closest_hit.
    using PreparedRay = std::conditional_t<has_prepared_intersect_v<P>, WatertightRay<T>, Ray<T>>;
    struct CountingWalk {
        BoxRay<T> box_ray;
        PreparedRay prepared;
        CountedHit<T>& result;
        bool enter(const Aabb<T>& box, T& entry) {
            ++result.nodes_visited;
            return box_ray.intersect(box, entry);
        }
        T cutoff() const { return BoxRay<T>::padded_far(box_ray.tmax); }  // as Bvh's own walk
        bool leaf(const P& primitive, std::uint32_t id) {
            ++result.primitives_tested;
            auto hit = primitive.intersect(prepared);
            if (hit && (!result.hit || hit->t < result.hit->t)) {
                hit->primitive = id;
                result.hit = hit;
                box_ray.tmax = hit->t;
                prepared.tmax = hit->t;
            }
            return false;
        }
    } walk{BoxRay<T>(ray), PreparedRay(ray), result};
    tree.traverse_nodes(walk);
    return result;
}

}  // namespace bvh::debug
