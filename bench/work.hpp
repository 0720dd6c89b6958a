#pragma once
/// \file bench/work.hpp
/// Node visits and primitive tests per ray, counted with the tree's own generic walk
/// (traverse_nodes) and box test, outside any timed loop.

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include <bvh/aabb.hpp>
#include <bvh/ray.hpp>
#include <bvh/ray_box.hpp>

namespace bench {

/// Mean work per ray of one query over one ray set.
struct Work {
    double boxes_per_ray = 0;       ///< box tests, i.e. nodes visited (root and both children of each entered inner node)
    double primitives_per_ray = 0;  ///< primitive intersection tests
    double hit_fraction = 0;        ///< fraction of rays that hit something
};

/// Counts the work of closest-hit (any = false) or any-hit (any = true) queries of `rays` on
/// `tree`: the same walk, box test and cut-off as Bvh::closest_hit / any_hit.
template <class Tree, class Scalar>
Work count_work(const Tree& tree, const std::vector<bvh::Ray<Scalar>>& rays, bool any) {
    using Primitive = typename std::decay_t<decltype(std::declval<const Tree&>().primitives())>::value_type;
    struct Counter {
        bvh::Ray<Scalar> ray;
        bvh::BoxRay<Scalar> box_ray;
        bool any;
        std::size_t boxes = 0, primitives = 0;
        bool hit = false;
        bool enter(const bvh::Aabb<Scalar>& box, Scalar& entry) {
            ++boxes;
            return box_ray.intersect(box, entry);
        }
        Scalar cutoff() const { return bvh::BoxRay<Scalar>::padded_far(ray.tmax); }  // as the tree's walk
        bool leaf(const Primitive& primitive, std::uint32_t) {
            ++primitives;
            const auto found = primitive.intersect(ray);
            if (!found) return false;
            hit = true;
            if (any) return true;
            ray.tmax = found->t;
            box_ray = bvh::BoxRay<Scalar>(ray);
            return false;
        }
    };
    Work work;
    std::size_t boxes = 0, primitives = 0, hits = 0;
    for (const auto& ray : rays) {
        if (!bvh::is_valid(ray)) continue;
        Counter counter{ray, bvh::BoxRay<Scalar>(ray), any};
        tree.traverse_nodes(counter);
        boxes += counter.boxes;
        primitives += counter.primitives;
        hits += counter.hit;
    }
    if (!rays.empty()) {
        work.boxes_per_ray = double(boxes) / double(rays.size());
        work.primitives_per_ray = double(primitives) / double(rays.size());
        work.hit_fraction = double(hits) / double(rays.size());
    }
    return work;
}

}  // namespace bench
