// The build's threads: one ThreadPool per build by default, or an Executor the caller passes
// in (BuildOptions::executor). Every executor gives the tree a one-thread build gives.

#include <atomic>
#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh/executor.hpp>

#include "test_support.hpp"

namespace {

/// Throws from inside a parallel build.
struct ThrowingSplit {
    template <class T>
    std::optional<bvh::Split<T>> operator()(bvh::SplitTask<T>& task) const {
        if (task.depth == 3) throw std::runtime_error("policy failure at depth 3");
        return bvh::BinnedSahSplit<>{}(task);
    }
};

}  // namespace

TEMPLATE_TEST_CASE("executors: a kept pool, a user's executor and a one-thread build give the same tree",
                   "[executor][threads]", float, double) {
    using T = TestType;
    using Tree = bvh::Bvh<bvh::Triangle<T>>;
    const auto triangles = test::generated_triangles<T>("soup");
    bvh::BuildOptions serial;
    serial.threads = 1;
    const Tree reference(triangles, serial);

    bvh::ThreadPool pool(3);
    bvh::BuildOptions pooled;
    pooled.executor = &pool;
    pooled.parallel_threshold = 16;  // small, so that subtrees really go to other workers
    for (int build = 0; build < 3; ++build) {  // the same pool serves build after build
        const Tree tree(triangles, pooled);
        CHECK(test::same_tree(tree, reference));
    }

    test::OneByOne user(4);
    bvh::BuildOptions custom;
    custom.executor = &user;
    custom.parallel_threshold = 16;
    const Tree tree(triangles, custom);
    CHECK(test::same_tree(tree, reference));
    CHECK(user.runs >= 1);  // the parallel phases went through it
}

namespace {
/// The binned SAH, noting which nodes were offered the build's workers.
struct WatchedSplit {
    std::atomic<std::size_t>* offered;  // nodes whose task had an executor
    std::atomic<std::size_t>* smallest_offered;
    template <class T>
    std::optional<bvh::Split<T>> operator()(bvh::SplitTask<T>& task) const {
        if (task.executor) {
            ++*offered;
            std::size_t seen = smallest_offered->load();
            while (task.size() < seen && !smallest_offered->compare_exchange_weak(seen, task.size())) {
            }
        }
        return bvh::BinnedSahSplit<>{}(task);
    }
};
/// The same, for a policy that does not say it uses the workers.
struct UnwatchedSplit : WatchedSplit {};
}  // namespace

template <>
struct bvh::uses_split_executor<WatchedSplit> : std::true_type {};

TEST_CASE("executors: the largest nodes of a parallel build are offered to the policy with the workers",
          "[executor][threads]") {
    const auto triangles = bvh_support::random_soup<float>(20000, 21, 1.0, 0.03);
    std::atomic<std::size_t> offered{0}, smallest{~std::size_t(0)};
    const WatchedSplit policy{&offered, &smallest};
    using Tree = bvh::Bvh<bvh::Triangle<float>, WatchedSplit>;
    bvh::BuildOptions options;
    options.threads = 1;
    const Tree reference(triangles, options, policy);
    CHECK(offered == 0);  // no workers to offer
    for (const std::size_t workers : {std::size_t(2), std::size_t(3), std::size_t(8)}) {
        CAPTURE(workers);
        test::OneByOne executor(workers);
        options.executor = &executor;
        options.parallel_threshold = 256;
        offered = 0;
        smallest = ~std::size_t(0);
        const Tree tree(triangles, options, policy);
        CHECK(test::same_tree(tree, reference));
        // Until there is a node per worker: the root, then the largest of the pending ones.
        CHECK(offered >= 1);
        CHECK(offered <= workers - 1);
        CHECK(smallest >= triangles.size() / (8 * workers));  // only top nodes, never a subtree's
        // Not to a policy that does not say it uses them: it would split them alone.
        offered = 0;
        const bvh::Bvh<bvh::Triangle<float>, UnwatchedSplit> unwatched(triangles, options, UnwatchedSplit{policy});
        CHECK(offered == 0);
        CHECK(test::same_tree(unwatched, reference));
    }
}

TEST_CASE("executors: an exception in a worker reaches the caller and the pool stays usable", "[executor][threads]") {
    const auto triangles = test::generated_triangles<float>("soup");
    bvh::ThreadPool pool(2);
    bvh::BuildOptions options;
    options.executor = &pool;
    options.parallel_threshold = 16;
    using Throwing = bvh::Bvh<bvh::Triangle<float>, ThrowingSplit>;
    CHECK_THROWS_WITH(Throwing(triangles, options), "policy failure at depth 3");
    const bvh::Bvh<bvh::Triangle<float>> tree(triangles, options);
    CHECK(tree.size() == triangles.size());

    std::atomic<int> calls{0}, bad_workers{0};  // no Catch2 assertion off the main thread
    pool.run([&](std::size_t worker) {
        bad_workers += worker >= 2;
        ++calls;
    });
    CHECK(calls == 2);
    CHECK(bad_workers == 0);
}

namespace {

template <class T, int W>
void check_parallel_collapse(const std::vector<bvh::BvhNode<T>>& binary) {
    const auto collapsed = [&](bvh::Executor& executor, std::size_t min_parallel) {
        bvh::detail::WideTree<T, W> wide;
        bvh::detail::collapse(binary, wide, 1.0, 1.0, 4, executor, min_parallel,
                              [&](std::uint32_t n) { return binary[n].index; });
        return wide;
    };
    bvh::SequentialExecutor serial;
    const auto reference = collapsed(serial, 1);
    bvh::ThreadPool pool(3);
    test::OneByOne user(5);
    for (const std::size_t min_parallel : {std::size_t(2), std::size_t(64), std::size_t(1000)}) {
        for (bvh::Executor* executor : {static_cast<bvh::Executor*>(&pool), static_cast<bvh::Executor*>(&user)}) {
            const auto got = collapsed(*executor, min_parallel);
            INFO(W << "-wide, min_parallel " << min_parallel << ", " << executor->size() << " workers");
            REQUIRE(got.nodes.size() == reference.nodes.size());
            CHECK(got.shapes == reference.shapes);
            std::size_t differing = 0;
            const auto same = [](const auto& x, const auto& y) { return std::memcmp(&x, &y, sizeof x) == 0; };
            for (std::size_t i = 0; i < got.nodes.size(); ++i) {
                const auto &x = got.nodes[i], &y = reference.nodes[i];
                differing += !(same(x.lo_x, y.lo_x) && same(x.hi_x, y.hi_x) && same(x.lo_y, y.lo_y) &&
                               same(x.hi_y, y.hi_y) && same(x.lo_z, y.lo_z) && same(x.hi_z, y.hi_z) &&
                               same(x.index, y.index) && same(x.meta, y.meta));
            }
            CHECK(differing == 0);
        }
    }
}

}  // namespace

TEMPLATE_TEST_CASE("executors: the collapse into wide nodes is the same on any executor", "[executor][threads][wide]",
                   float, double) {
    using T = TestType;
    // Skewed (a sphere's SAH tree) and bushy (a soup) trees, large enough for many subtree tasks.
    for (const auto& triangles : {bvh_support::icosphere<T>(5, 1.5, {0.25, -0.5, 0.125}), bvh_support::random_soup<T>(20000, 5)}) {
        bvh::BuildOptions options;
        options.threads = 1;
        const std::vector<bvh::BvhNode<T>> binary = bvh::Bvh<bvh::Triangle<T>>(triangles, options).nodes();
        check_parallel_collapse<T, 2>(binary);
        check_parallel_collapse<T, 4>(binary);
        check_parallel_collapse<T, 8>(binary);
    }
}
