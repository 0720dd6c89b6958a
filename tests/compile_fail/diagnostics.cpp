// Misuses that must fail to compile with a static_assert saying what is missing (tests/
// CMakeLists.txt builds each case and matches the message). BVH_DIAGNOSTIC picks the case.

#include <cstdint>
#include <string>
#include <vector>

#include <bvh/bvh.hpp>

namespace {

/// Bounds and centroid only: a valid primitive for region queries, not for ray queries.
struct Point {
    using Scalar = float;
    bvh::Vec3<float> position;
    bvh::Aabb<float> bounds() const { return bvh::Aabb<float>::of_point(position); }
    bvh::Vec3<float> centroid() const { return position; }
};

}  // namespace

int main() {
    const std::vector<Point> points(3);
    const bvh::Bvh<Point> tree(points);
    const bvh::Ray<float> ray{};
    const bvh::Aabb<float> region{};
#if BVH_DIAGNOSTIC == 1  // a ray query on a primitive without intersect
    return tree.closest_hit(ray).has_value() ? 1 : 0;
#elif BVH_DIAGNOSTIC == 2
    return tree.any_hit(ray) ? 1 : 0;
#elif BVH_DIAGNOSTIC == 3  // traverse's visitor without the ray parameter
    tree.traverse(ray, [](const Point&, std::uint32_t) { return false; });
#elif BVH_DIAGNOSTIC == 4  // query's callback without the id
    tree.query(region, [](const Point&) {});
#elif BVH_DIAGNOSTIC == 5  // query's callback returning what cannot be a stop flag
    tree.query(region, [](const Point&, std::uint32_t) { return std::string("stop"); });
#elif BVH_DIAGNOSTIC == 6  // a node visitor without cutoff() and leaf()
    struct EnterOnly {
        bool enter(const bvh::Aabb<float>&, float&) { return true; }
    };
    tree.traverse_nodes(EnterOnly{});
#else
    (void)ray;
    (void)region;
#endif
    return 0;
}
