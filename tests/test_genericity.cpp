// The tree is generic: a sphere primitive and a point primitive (no ray code at all), a
// user-written split policy of a few lines, policies whose bad answers the builder must
// overrule, and double precision where float could not even represent the scene.

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "test_support.hpp"

namespace {

/// A sphere primitive, as a user would write it.
template <class T>
struct Sphere {
    using Scalar = T;
    bvh::Vec3<T> center;
    T radius;
    bvh::Aabb<T> bounds() const { return {center - radius, center + radius}; }
    bvh::Vec3<T> centroid() const { return center; }
    // Products through bvh::opaque: never fused into multiply-adds, so the answer is the same
    // wherever the compiler inlines this (the tree's walk or the brute force below), as a
    // grazing ray's discriminant would otherwise change sign with the inlining.
    static T dot(const bvh::Vec3<T>& a, const bvh::Vec3<T>& b) {
        return (bvh::opaque(a.x * b.x) + bvh::opaque(a.y * b.y)) + bvh::opaque(a.z * b.z);
    }
    std::optional<bvh::Hit<T>> intersect(const bvh::Ray<T>& ray) const {
        const bvh::Vec3<T> oc = ray.origin - center;
        const T a = dot(ray.direction, ray.direction), b = dot(oc, ray.direction);
        const T c = dot(oc, oc) - bvh::opaque(radius * radius), discriminant = bvh::opaque(b * b) - bvh::opaque(a * c);
        if (discriminant < 0) return std::nullopt;
        const T root = std::sqrt(discriminant);
        for (const T t : {(-b - root) / a, (-b + root) / a})
            if (t >= ray.tmin && t <= ray.tmax) return bvh::Hit<T>{0, t, 0, 0};
        return std::nullopt;
    }
};

/// A point primitive: bounds and centroid only, so only region queries compile for it.
struct Point {
    using Scalar = float;
    bvh::Vec3<float> position;
    bvh::Aabb<float> bounds() const { return bvh::Aabb<float>::of_point(position); }
    bvh::Vec3<float> centroid() const { return position; }
};
static_assert(!bvh::is_ray_intersectable_v<Point>);
static_assert(bvh::is_ray_intersectable_v<Sphere<double>>);

/// A user-written policy: alternate the axis with the depth, split at the centroid box's middle.
struct AlternatingAxisSplit {
    template <class T>
    std::optional<bvh::Split<T>> operator()(bvh::SplitTask<T>& task) const {
        if (task.size() <= task.max_leaf_size) return std::nullopt;
        const int axis = int(task.depth % 3);
        return bvh::Split<T>{axis, task.centroid_bounds.center()[axis]};
    }
};

/// A broken policy: always puts everything on one side (a split plane beyond all centroids).
struct EverythingLeftSplit {
    template <class T>
    std::optional<bvh::Split<T>> operator()(bvh::SplitTask<T>& task) const {
        return bvh::Split<T>{0, task.centroid_bounds.max.x + 1};
    }
};
/// Another: claims an ordered split with all primitives left.
struct FullLeftCountSplit {
    template <class T>
    std::optional<bvh::Split<T>> operator()(bvh::SplitTask<T>& task) const {
        return bvh::Split<T>{0, 0, task.size()};
    }
};
/// And one that always asks for a leaf, however many primitives there are.
struct AlwaysLeafSplit {
    template <class T>
    std::optional<bvh::Split<T>> operator()(bvh::SplitTask<T>&) const {
        return std::nullopt;
    }
};

template <class T>
std::vector<Sphere<T>> random_spheres(std::size_t n, std::uint32_t seed) {
    bvh_support::Random random(seed);
    std::vector<Sphere<T>> spheres;
    for (std::size_t i = 0; i < n; ++i)
        spheres.push_back({bvh::Vec3<T>(T(random.uniform(-1, 1)), T(random.uniform(-1, 1)), T(random.uniform(-1, 1))),
                           T(random.uniform(0.01, 0.08))});
    return spheres;
}

}  // namespace

TEMPLATE_TEST_CASE("a sphere primitive works with every query", "[genericity]", float, double) {
    using T = TestType;
    const auto spheres = random_spheres<T>(1500, 9);
    const bvh::Bvh<Sphere<T>, bvh::SweepSahSplit, 2> tree(spheres);
    test::check_invariants(tree, spheres);
    const bvh::Aabb<T> box{bvh::Vec3<T>(-1), bvh::Vec3<T>(1)};
    std::size_t wrong_closest = 0, wrong_any = 0, hits = 0;
    for (const auto& ray : bvh_support::random_rays(box, 2000, 4)) {
        // Brute force over the spheres' own test: the tree must find the same nearest one.
        std::optional<bvh::Hit<T>> best;
        for (std::uint32_t i = 0; i < spheres.size(); ++i)
            if (auto h = spheres[i].intersect(ray); h && (!best || h->t < best->t)) best = bvh::Hit<T>{i, h->t, 0, 0};
        const auto hit = tree.closest_hit(ray);
        hits += best.has_value();
        if (best.has_value() != hit.has_value() || (best && (best->primitive != hit->primitive || best->t != hit->t)))
            ++wrong_closest;
        if (tree.any_hit(ray) != best.has_value()) ++wrong_any;
    }
    CHECK(hits > 200);
    CHECK(wrong_closest == 0);
    CHECK(wrong_any == 0);
    // primitive(id) maps an id back to the input sphere; the leaf-order view does not.
    std::size_t wrong_lookup = 0, leaf_order_differs = 0;
    for (std::uint32_t id = 0; id < spheres.size(); ++id) {
        wrong_lookup += !test::same_primitive(tree.primitive(id), spheres[id]);
        leaf_order_differs += !test::same_primitive(tree.leaf_primitives()[id], spheres[id]);
    }
    CHECK(wrong_lookup == 0);
    CHECK(leaf_order_differs > spheres.size() / 2);
    CHECK(&tree.primitive(tree.original_index(7)) == &tree.leaf_primitives()[7]);  // a reference, no copy
    std::size_t wrong_queries = 0;
    for (const auto& region : bvh_support::random_boxes(box, 200, 5)) {
        std::vector<std::uint32_t> found, expected;
        tree.query(region, [&](const Sphere<T>&, std::uint32_t id) { found.push_back(id); });
        for (std::uint32_t i = 0; i < spheres.size(); ++i)
            if (spheres[i].bounds().overlaps(region)) expected.push_back(i);
        std::sort(found.begin(), found.end());
        if (found != expected) ++wrong_queries;
    }
    CHECK(wrong_queries == 0);
}

TEST_CASE("a point primitive without intersect() builds and answers region queries", "[genericity]") {
    bvh_support::Random random(12);
    std::vector<Point> points;
    for (int i = 0; i < 3000; ++i)
        points.push_back({{float(random.uniform(-1, 1)), float(random.uniform(-1, 1)), float(random.uniform(-1, 1))}});
    const bvh::Bvh<Point, bvh::BinnedSahSplit<8>, 8> tree(points);
    test::check_invariants(tree, points);
    std::size_t wrong = 0;
    for (const auto& region : bvh_support::random_boxes(tree.bounds(), 200, 2)) {
        std::vector<std::uint32_t> found, expected;
        tree.query(region, [&](const Point&, std::uint32_t id) { found.push_back(id); });
        for (std::uint32_t i = 0; i < points.size(); ++i)
            if (region.overlaps(points[i].bounds())) expected.push_back(i);
        std::sort(found.begin(), found.end());
        if (found != expected) ++wrong;
    }
    CHECK(wrong == 0);
}

/// A point that owns heap memory: a primitive moved twice, or lost, shows as a wrong or
/// empty payload. `Padding` bytes make a few thousand of them exceed the size up to which
/// the tree sorts its input into leaf order in place, so both ways are tested.
template <std::size_t Padding>
struct OwningPoint {
    using Scalar = float;
    bvh::Vec3<float> position;
    std::vector<std::uint32_t> payload;
    char padding[Padding] = {};
    bvh::Aabb<float> bounds() const { return bvh::Aabb<float>::of_point(position); }
    bvh::Vec3<float> centroid() const { return position; }
};

/// Neither default-constructible nor assignable: the tree can only move-construct it.
struct ConstPoint {
    using Scalar = float;
    const bvh::Vec3<float> position;
    const std::vector<std::uint32_t> payload;
    bvh::Aabb<float> bounds() const { return bvh::Aabb<float>::of_point(position); }
    bvh::Vec3<float> centroid() const { return position; }
};

/// `count` random points, point i with the payload {i, ~i}.
template <class Point>
std::vector<Point> random_owning_points(std::size_t count, std::uint32_t seed) {
    bvh_support::Random random(seed);
    std::vector<Point> points;
    points.reserve(count);
    for (std::uint32_t i = 0; i < count; ++i) {
        const bvh::Vec3<float> p(float(random.uniform(-1, 1)), float(random.uniform(-1, 1)), float(random.uniform(-1, 1)));
        points.push_back(Point{p, std::vector<std::uint32_t>{i, ~i}});
    }
    return points;
}

/// Every input point appears once in the tree's leaf order, with its own payload.
template <class Tree>
void check_every_primitive_once(const Tree& tree, std::size_t count) {
    REQUIRE(tree.size() == count);
    std::vector<bool> seen(count);
    std::size_t wrong = 0, repeated = 0;
    for (std::size_t i = 0; i < tree.size(); ++i) {
        const std::uint32_t id = tree.original_index(i);
        if (id >= count || seen[id]) {
            ++repeated;
            continue;
        }
        seen[id] = true;
        wrong += tree.primitives()[i].payload != std::vector<std::uint32_t>{id, ~id};
    }
    CHECK(repeated == 0);
    CHECK(wrong == 0);
}

/// Built anew, and rebuilt into a tree that held more primitives (whose storage it reuses).
template <class Point>
void check_leaf_order_keeps_every_primitive(std::size_t count) {
    using Tree = bvh::Bvh<Point, bvh::BinnedSahSplit<>, 4>;
    const Tree tree(random_owning_points<Point>(count, 31));
    check_every_primitive_once(tree, count);
    Tree rebuilt(random_owning_points<Point>(count + count / 2, 32));
    rebuilt.rebuild(random_owning_points<Point>(count, 31));
    check_every_primitive_once(rebuilt, count);
    CHECK(test::same_tree(rebuilt, tree));
}

TEST_CASE("leaf order keeps every primitive, in place, by gather and by move-construction", "[genericity]") {
    check_leaf_order_keeps_every_primitive<OwningPoint<1>>(5000);     // in place
    check_leaf_order_keeps_every_primitive<OwningPoint<4096>>(2500);  // 10 MB: gathered
    check_leaf_order_keeps_every_primitive<ConstPoint>(3000);
}

TEMPLATE_TEST_CASE("a user-written split policy of a few lines", "[genericity][policy]", float, double) {
    const auto& scene = test::generated_scene<TestType>("sphere");
    const bvh::Bvh<bvh::Triangle<TestType>, AlternatingAxisSplit, 4> tree(scene.triangles);
    test::check_invariants(tree, scene.triangles);
    test::check_queries(tree, scene, "AlternatingAxisSplit leaf 4");
}

TEMPLATE_TEST_CASE("the builder overrules a policy's empty sides and oversized leaves", "[genericity][policy]", float,
                   double) {
    const auto triangles = test::generated_triangles<TestType>("soup");
    const bvh::Bvh<bvh::Triangle<TestType>, EverythingLeftSplit, 4> left(triangles);
    test::check_invariants(left, triangles);
    const bvh::Bvh<bvh::Triangle<TestType>, FullLeftCountSplit, 2> counted(triangles);
    test::check_invariants(counted, triangles);
    const bvh::Bvh<bvh::Triangle<TestType>, AlwaysLeafSplit, 8> leaf(triangles);
    test::check_invariants(leaf, triangles);
    const std::vector<bvh::Triangle<TestType>> same(500, triangles[0]);
    const bvh::Bvh<bvh::Triangle<TestType>, EverythingLeftSplit, 1> coincident(same);
    test::check_invariants(coincident, same);
}

TEST_CASE("a double-precision tree resolves a scene float cannot represent", "[genericity][double]") {
    // A fine grid far from the origin: spacing 1e-6 at 1e6, below float's resolution there
    // (ulp(1e6) = 0.0625 in float), so in float the triangles would collapse.
    auto grid = bvh_support::grid<double>(40, 40, 1e-6);
    for (auto& t : grid)
        for (auto* p : {&t.p0, &t.p1, &t.p2}) *p += bvh::Vec3<double>(1e6, -2e6, 3e6);
    auto scene = test::make_scene("grid at 1e6", grid, 10000, 200, 77);
    const bvh::Bvh<bvh::Triangle<double>, bvh::SweepSahSplit, 4> tree(scene->triangles);
    test::check_invariants(tree, scene->triangles);
    test::check_queries(tree, *scene, "SweepSahSplit leaf 4 double");
    std::size_t distinct_hits = 0;
    std::vector<bool> seen(grid.size());
    for (const auto& h : scene->closest)
        if (h.hit && !seen[h.primitive]) seen[h.primitive] = true, ++distinct_hits;
    CHECK(distinct_hits > grid.size() / 4);  // the rays do tell the tiny triangles apart
}
