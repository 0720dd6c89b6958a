// The build's threads: one ThreadPool per build by default, or an Executor the caller passes
// in (BuildOptions::executor). Every executor gives the tree a one-thread build gives.

#include <atomic>
#include <cstddef>
#include <stdexcept>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh/executor.hpp>

#include "test_support.hpp"

namespace {

/// A user's executor that runs the workers one after the other on the calling thread: the
/// builder must not depend on its workers running at once.
struct OneByOne final : bvh::Executor {
    std::size_t workers;
    std::size_t runs = 0;
    explicit OneByOne(std::size_t n) : workers(n) {}
    std::size_t size() const override { return workers; }
    void run(bvh::WorkerJob job) override {
        ++runs;
        for (std::size_t w = workers; w-- > 0;) job(w);  // last worker first, for good measure
    }
};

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

    OneByOne user(4);
    bvh::BuildOptions custom;
    custom.executor = &user;
    custom.parallel_threshold = 16;
    const Tree tree(triangles, custom);
    CHECK(test::same_tree(tree, reference));
    CHECK(user.runs >= 1);  // the parallel phases went through it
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
