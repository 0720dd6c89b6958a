// Structural invariants of the tree for every configuration (split policy x leaf size x
// scalar) on the generated scenes; determinism across thread counts; the depth bound.

#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <string>
#include <vector>

#include "test_support.hpp"

TEMPLATE_LIST_TEST_CASE("tree invariants hold on the generated scenes", "[invariants]", test::AllConfigs) {
    using Tree = typename TestType::Tree;
    using T = typename TestType::scalar;
    for (const char* name : test::generated_scene_names) {
        INFO(TestType::name() << " on " << name);
        const auto triangles = test::generated_triangles<T>(name);
        const Tree tree(triangles);
        test::check_invariants(tree, triangles);
    }
}

TEMPLATE_LIST_TEST_CASE("the tree is the same for every thread count", "[invariants][threads]", test::AllConfigs) {
    using Tree = typename TestType::Tree;
    using T = typename TestType::scalar;
    INFO(TestType::name());
    const auto triangles = test::generated_triangles<T>("soup");
    bvh::BuildOptions serial;
    serial.threads = 1;
    const Tree reference(triangles, serial);
    for (std::size_t threads : {2, 3, 8}) {
        bvh::BuildOptions parallel;
        parallel.threads = threads;
        parallel.parallel_threshold = 16;  // small, so that subtrees really go to other threads
        INFO("threads " << threads);
        const Tree tree(triangles, parallel);
        test::check_invariants(tree, triangles, parallel);
        CHECK(test::same_tree(tree, reference));
    }
}

// Exponentially spaced triangles: the midpoint split peels off one triangle per level, so
// without the depth bound the tree would be as deep as the scene is large.
template <class T>
std::vector<bvh::Triangle<T>> exponential_row(int count) {
    std::vector<bvh::Triangle<T>> triangles;
    for (int i = 0; i < count; ++i) {
        const T x = std::ldexp(T(1), i);
        triangles.push_back({{x, 0, 0}, {x, 1, 0}, {x, 0, 1}});
    }
    return triangles;
}

TEMPLATE_LIST_TEST_CASE("BuildOptions::max_depth is respected", "[invariants][depth]", test::AllConfigs) {
    using Tree = typename TestType::Tree;
    using T = typename TestType::scalar;
    INFO(TestType::name());
    const auto row = exponential_row<T>(120);  // 2^119 still fits in a float
    {
        const Tree tree(row);  // default bound 64
        test::check_invariants(tree, row);
        CHECK(tree.stats().max_depth <= 64);
    }
    for (std::size_t max_depth : {std::size_t(1), std::size_t(8), std::size_t(12)}) {
        bvh::BuildOptions options;
        options.max_depth = max_depth;
        INFO("max_depth " << max_depth);
        const Tree tree(row, options);
        test::check_invariants(tree, row, options);  // checks depth <= max(max_depth, levels needed)
        const auto soup = test::generated_triangles<T>("soup");
        const Tree soup_tree(soup, options);
        test::check_invariants(soup_tree, soup, options);
    }
}

// Bvh::rebuild must give exactly the tree a new Bvh gives, whatever the tree held before
// (smaller, larger, nothing), on one thread and in parallel, and keep the tree when a
// primitive is rejected. (The gather path, for large inputs, is rebuilt in test_genericity.)
using RebuildConfigs = std::tuple<test::Config<bvh::BinnedSahSplit<>, 4, float>, test::Config<bvh::SweepSahSplit, 16, double>,
                                  test::Config<bvh::MidpointSplit, 1, float>>;

TEMPLATE_LIST_TEST_CASE("rebuild gives the tree a new Bvh gives and keeps it on bad input", "[invariants][rebuild]",
                        RebuildConfigs) {
    using Tree = typename TestType::Tree;
    using T = typename TestType::scalar;
    for (std::size_t threads : {1, 2}) {
        bvh::BuildOptions options;
        options.threads = threads;
        options.parallel_threshold = 16;  // small, so that the parallel path runs on these scenes
        INFO(TestType::name() << ", threads " << threads);
        Tree tree(test::generated_triangles<T>("sphere"), options);
        // grid and soup are larger than sphere; sphere again is smaller than both.
        for (const char* name : {"grid", "soup", "sphere"}) {
            INFO("rebuilt with " << name);
            const auto triangles = test::generated_triangles<T>(name);
            tree.rebuild(triangles);
            const Tree fresh(triangles, options);
            CHECK(test::same_tree(tree, fresh));
            test::check_invariants(tree, triangles, options);
            test::check_queries(tree, test::generated_scene<T>(name), TestType::name() + " rebuilt");
        }
        auto bad = test::generated_triangles<T>("soup");
        bad[5].p1.y = std::numeric_limits<T>::quiet_NaN();
        CHECK_THROWS_AS(tree.rebuild(bad), std::invalid_argument);
        CHECK(test::same_tree(tree, Tree(test::generated_triangles<T>("sphere"), options)));
        test::check_queries(tree, test::generated_scene<T>("sphere"), TestType::name() + " after a rejected rebuild");
        tree.rebuild({});
        CHECK(tree.empty());
        CHECK(tree.nodes().empty());
        CHECK_FALSE(tree.closest_hit({{0, 0, -5}, {0, 0, 1}}).has_value());
        const auto sphere = test::generated_triangles<T>("sphere");
        tree.rebuild(sphere);  // into the emptied tree
        CHECK(test::same_tree(tree, Tree(sphere, options)));
        test::check_queries(tree, test::generated_scene<T>("sphere"), TestType::name() + " rebuilt after empty");
    }
}
