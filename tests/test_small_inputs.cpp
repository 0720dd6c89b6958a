// Edge cases of the input: no triangles, one to three, 10,000 identical ones (coincident
// centroids), and primitives with non-finite bounds.

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "test_support.hpp"

namespace {

/// Rays that cover a tiny scene: all three kinds of scenes.hpp.
template <class T>
std::unique_ptr<test::Scene<T>> small_scene(std::size_t n) {
    return test::make_scene("soup of " + std::to_string(n), bvh_support::random_soup<T>(n, 5 + std::uint32_t(n), 1, 0.8),
                            2000, 64, 31);
}

template <class Tree>
void check_answers_nothing(const Tree& tree) {
    using T = typename Tree::Scalar;
    const auto rays = bvh_support::random_rays(bvh::Aabb<T>{{-1, -1, -1}, {1, 1, 1}}, 100, 3);
    std::size_t hits = 0, visits = 0, found = 0;
    for (const auto& ray : rays) {
        hits += tree.closest_hit(ray).has_value() + tree.any_hit(ray);
        tree.traverse(ray, [&](const auto&, std::uint32_t, bvh::Ray<T>&) { return ++visits, false; });
    }
    const T inf = std::numeric_limits<T>::infinity();
    for (const auto& region : {bvh::Aabb<T>{{-inf, -inf, -inf}, {inf, inf, inf}}, bvh::Aabb<T>{{0, 0, 0}, {1, 1, 1}}})
        tree.query(region, [&](const auto&, std::uint32_t) { ++found; });
    CHECK(hits == 0);
    CHECK(visits == 0);
    CHECK(found == 0);
    CHECK(tree.bounds().empty());
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("an empty input gives an empty tree that answers nothing", "[small]", test::AllConfigs) {
    using Tree = typename TestType::Tree;
    INFO(TestType::name());
    const std::vector<bvh::Triangle<typename TestType::scalar>> none;
    const Tree built(none);
    test::check_invariants(built, none);
    check_answers_nothing(built);
    const Tree default_constructed;
    test::check_invariants(default_constructed, none);
    check_answers_nothing(default_constructed);
    const bvh::Stats s = built.stats();
    CHECK(s.inner_count == 0);
    CHECK(s.max_depth == 0);
}

TEMPLATE_LIST_TEST_CASE("one, two and three triangles", "[small]", test::AllConfigs) {
    using Tree = typename TestType::Tree;
    using T = typename TestType::scalar;
    for (std::size_t n : {1, 2, 3}) {
        const auto scene = small_scene<T>(n);
        INFO(TestType::name() << ", " << n << " triangles");
        const Tree tree(scene->triangles);
        test::check_invariants(tree, scene->triangles);
        test::check_queries(tree, *scene, TestType::name());
        const std::size_t hits = std::size_t(std::count_if(scene->closest.begin(), scene->closest.end(),
                                                           [](const auto& h) { return h.hit; }));
        CHECK(hits > 20);  // the rays do reach the triangles
    }
}

TEMPLATE_LIST_TEST_CASE("10,000 identical triangles split by index within the leaf cap", "[small][coincident]",
                        test::AllConfigs) {
    using Tree = typename TestType::Tree;
    using T = typename TestType::scalar;
    INFO(TestType::name());
    const bvh::Triangle<T> triangle{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    const std::vector<bvh::Triangle<T>> same(10000, triangle);
    const Tree tree(same);
    test::check_invariants(tree, same);
    CHECK(tree.stats().max_leaf_size <= TestType::leaf_size);

    const bvh::Ray<T> through{{T(0.25), T(0.25), -1}, {0, 0, 1}};
    const auto hit = tree.closest_hit(through);
    REQUIRE(hit);
    CHECK(hit->primitive < same.size());
    CHECK(hit->t == T(1));
    CHECK(tree.any_hit(through));
    CHECK_FALSE(tree.any_hit({{2, 2, -1}, {0, 0, 1}}));
    std::size_t found = 0;
    tree.query(bvh::Aabb<T>::of_point({1, 0, 0}), [&](const auto&, std::uint32_t) { ++found; });
    CHECK(found == same.size());

    // Coincident centroids with different boxes: concentric triangles of growing size.
    std::vector<bvh::Triangle<T>> concentric;
    for (int i = 1; i <= 1000; ++i) {
        const T s = T(i) / 100;
        concentric.push_back({{-s, -s, 0}, {2 * s, -s, 0}, {-s, 2 * s, 0}});  // centroid (0, 0, 0)
    }
    const Tree nested(concentric);
    test::check_invariants(nested, concentric);
}

namespace {

/// A primitive whose bounds are whatever the test says, to feed the builder bad input.
template <class T>
struct Blob {
    using Scalar = T;
    bvh::Vec3<T> low, high;
    bvh::Aabb<T> bounds() const { return {low, high}; }
    bvh::Vec3<T> centroid() const { return (low + high) * T(0.5); }
};

}  // namespace

TEMPLATE_TEST_CASE("a primitive with a non-finite bound is rejected with its index", "[small][bad-input]", float,
                   double) {
    using T = TestType;
    const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
    const auto soup = bvh_support::random_soup<T>(10, 3);
    for (const std::size_t bad : {std::size_t(0), std::size_t(7), std::size_t(9)}) {
        for (const T value : {nan, inf, -inf}) {
            auto triangles = soup;
            triangles[bad].p1.y = value;
            INFO("triangle " << bad << " with a coordinate " << value);
            CHECK_THROWS_AS(bvh::Bvh<bvh::Triangle<T>>(triangles), std::invalid_argument);
            CHECK_THROWS_WITH(bvh::Bvh<bvh::Triangle<T>>(triangles),
                              Catch::Contains("primitive " + std::to_string(bad) + " "));
            CHECK_THROWS_WITH((bvh::Bvh<bvh::Triangle<T>, bvh::MidpointSplit, 1>(triangles)),
                              Catch::Contains("primitive " + std::to_string(bad) + " "));
        }
    }
    // The same for a user primitive whose box is infinite, among many good ones.
    std::vector<Blob<T>> blobs(5000, Blob<T>{{0, 0, 0}, {1, 1, 1}});
    blobs[4321].high.z = inf;
    CHECK_THROWS_WITH(bvh::Bvh<Blob<T>>(blobs), Catch::Contains("primitive 4321 "));
    blobs[4321].high.z = 1;
    CHECK_NOTHROW(bvh::Bvh<Blob<T>>(blobs));
}

TEMPLATE_TEST_CASE("triangles collapsed to the origin, and to the smallest subnormal", "[small][coincident][subnormal]",
                   float, double) {
    // The whole scene one point at the origin: no scale to bring it to (the frame of a scene of
    // zero extent once took the exponent of 0, INT_MIN, found by the OFF fuzzer).
    using T = TestType;
    const T tiny = std::numeric_limits<T>::denorm_min();
    for (const T far : {T(0), tiny}) {
        const std::vector<bvh::Triangle<T>> triangles(100, bvh::Triangle<T>{{0, 0, 0}, {far, 0, 0}, {0, far, 0}});
        const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
        test::check_invariants(tree, triangles);
        // Degenerate at the origin: no hit. The subnormal one is hit through its vertex (0, 0, 0),
        // by a ray whose origin is 2^149 (float) scene sizes away: too far for the scene's frame.
        const bvh::Ray<T> ray{{0, 0, -1}, {0, 0, 1}};
        const auto hit = tree.closest_hit(ray);
        REQUIRE(hit.has_value() == (far != 0));
        CHECK(tree.any_hit(ray) == (far != 0));
        if (hit) {
            CHECK(hit->t == 1);
            // Against the same triangle at unit size (Triangle::intersect alone has no frame: in
            // double its products of subnormals underflow).
            const auto reference = bvh::Triangle<T>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}.intersect(ray);
            REQUIRE(reference.has_value());
            CHECK((hit->u == reference->u && hit->v == reference->v && hit->t == reference->t));
        }
        // Infinite regions: every box overlaps, and the walk must not enter an unused lane.
        const T inf = std::numeric_limits<T>::infinity();
        for (const bvh::Aabb<T>& region : {bvh::Aabb<T>{bvh::Vec3<T>(-1), bvh::Vec3<T>(1)},
                                           bvh::Aabb<T>{bvh::Vec3<T>(-inf), bvh::Vec3<T>(inf)}}) {
            std::size_t found = 0;
            tree.query(region, [&](const auto&, std::uint32_t) { ++found; });
            CHECK(found == triangles.size());
        }
    }
}

namespace {

/// A primitive whose box, centroid and refusal the test scripts: bad input of every kind at
/// chosen places among many good primitives.
template <class T>
struct ScriptedBox {
    using Scalar = T;
    bvh::Vec3<T> low{0}, high{1}, centre{T(0.5)};
    bool refuses = false;
    bvh::Aabb<T> bounds() const {
        if (refuses) throw std::invalid_argument("refused");
        return {low, high};
    }
    bvh::Vec3<T> centroid() const { return centre; }
};

}  // namespace

TEMPLATE_TEST_CASE("bad input among many primitives: the lowest bad index is named, whatever is wrong with it",
                   "[small][bad-input][refit]", float, double) {
    using T = TestType;
    using Box = ScriptedBox<T>;
    const T inf = std::numeric_limits<T>::infinity(), big = std::numeric_limits<T>::max();
    // 140,000 primitives: two chunks of validation with two threads ([0, 70000), [70000, ...)).
    const std::vector<Box> good(140000);
    const auto with = [&](std::initializer_list<std::pair<std::size_t, Box>> bad) {
        std::vector<Box> boxes = good;
        for (const auto& [index, box] : bad) boxes[index] = box;
        return boxes;
    };
    const Box empty{{0, 2, 0}, {1, 1, 1}, {T(0.5), T(1.5), T(0.5)}};
    const Box infinite{{0, 0, -inf}, {1, 1, 1}, {T(0.5), T(0.5), -inf}};
    const Box centre_overflows{{big, big, 0}, {big, big, 1}, {inf, big, T(0.5)}};  // (low + high) / 2 in T
    const Box centre_infinite{{0, 0, 0}, {1, 1, 1}, {T(0.5), inf, T(0.5)}};
    Box refusing;
    refusing.refuses = true;
    struct Case {
        std::vector<Box> boxes;
        std::string message;
    };
    const std::vector<Case> cases{
        {with({{100, empty}, {90000, infinite}}), "bvh::Bvh: primitive 100 has an empty bound"},
        {with({{80000, empty}, {75000, centre_overflows}}), "bvh::Bvh: primitive 75000 has a non-finite bound"},
        {with({{70001, infinite}, {70000, empty}}), "bvh::Bvh: primitive 70000 has an empty bound"},
        {with({{10, refusing}, {5000, empty}}), "bvh::Bvh: primitive 10: refused"},
        {with({{20, refusing}, {10, infinite}}), "bvh::Bvh: primitive 10 has a non-finite bound"},
        {with({{139999, centre_overflows}}), "bvh::Bvh: primitive 139999 has a non-finite bound"},
        {with({{123456, empty}}), "bvh::Bvh: primitive 123456 has an empty bound"},
        {with({{42, infinite}}), "bvh::Bvh: primitive 42 has a non-finite bound"},
        {with({{77777, centre_infinite}}), "bvh::Bvh: primitive 77777 has a non-finite bound"},
        {with({{69999, refusing}}), "bvh::Bvh: primitive 69999: refused"},
    };
    bvh::Bvh<Box> tree(good);
    for (const std::size_t threads : {std::size_t(1), std::size_t(2)}) {
        bvh::BuildOptions options;
        options.threads = threads;
        for (const Case& c : cases) {
            INFO(threads << " thread(s): " << c.message);
            CHECK_THROWS_WITH(bvh::Bvh<Box>(c.boxes, options), c.message);
            CHECK_THROWS_WITH(tree.refit(c.boxes), c.message);
        }
    }
    // Coordinates near the largest finite value are good: their sums overflow, and the careful
    // check accepts them.
    const Box huge{bvh::Vec3<T>(big), bvh::Vec3<T>(big), bvh::Vec3<T>(big)};
    const Box huge_negative{bvh::Vec3<T>(-big), bvh::Vec3<T>(-big), bvh::Vec3<T>(-big)};
    const auto huge_ones = with({{3, huge}, {70003, huge_negative}});
    bvh::BuildOptions two_threads;
    two_threads.threads = 2;
    const bvh::Bvh<Box> huge_tree(huge_ones, two_threads);
    CHECK(huge_tree.bounds().max.x == big);
    CHECK(huge_tree.bounds().min.z == -big);
    tree.refit(huge_ones);
    CHECK(tree.bounds().max.y == big);
}
