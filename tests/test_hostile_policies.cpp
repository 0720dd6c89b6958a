// A split policy is user code the builder must not trust: whatever one returns, the tree is
// correct (every query agrees with the reference, every invariant holds) or the build throws
// std::invalid_argument naming the mistake, and a failed rebuild keeps the old tree. Each
// policy here is one of the returns that once corrupted memory, looped or built a wrong tree.

#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace {

/// The library's binned SAH, then `Break` applied to its answer.
template <class Break>
struct Breaking {
    Break change;
    template <class T>
    std::optional<bvh::Split<T>> operator()(bvh::SplitTask<T>& task) const {
        auto split = bvh::BinnedSahSplit<>{}(task);
        if (split) change(task, *split);
        return split;
    }
};

template <int Axis>
struct PlaneOnAxis {  // a plane split on a bad axis
    template <class T>
    void operator()(bvh::SplitTask<T>& task, bvh::Split<T>& split) const {
        split = bvh::Split<T>{Axis, task.centroid_bounds.center().x};
    }
};
/// `box` shrunk about its centre to a quarter of its size.
template <class T>
bvh::Aabb<T> quarter_size(const bvh::Aabb<T>& box) {
    const bvh::Vec3<T> c = box.center(), h = box.extent() * T(0.125);
    return {c - h, c + h};
}
struct ShrunkChildren {  // the children's boxes a quarter of the right size
    template <class T>
    void operator()(bvh::SplitTask<T>&, bvh::Split<T>& split) const {
        if (split.children)
            for (auto& child : *split.children) child.bounds = quarter_size(child.bounds);
    }
};
struct EmptyChildren {
    template <class T>
    void operator()(bvh::SplitTask<T>&, bvh::Split<T>& split) const {
        if (split.children) (*split.children)[0].bounds = (*split.children)[1].bounds = bvh::Aabb<T>{};
    }
};
struct NanChildren {
    template <class T>
    void operator()(bvh::SplitTask<T>&, bvh::Split<T>& split) const {
        if (!split.children) return;
        const T nan = std::numeric_limits<T>::quiet_NaN();
        for (auto& child : *split.children) child.bounds.min.x = child.bounds.max.y = nan;
    }
};
struct TinyCentroidBoxes {  // the children's centroid boxes a quarter of the right size
    template <class T>
    void operator()(bvh::SplitTask<T>&, bvh::Split<T>& split) const {
        if (split.children)
            for (auto& child : *split.children) child.centroid_bounds = quarter_size(child.centroid_bounds);
    }
};
struct RewrittenIndex {  // the references' input indices overwritten
    template <class T>
    void operator()(bvh::SplitTask<T>& task, bvh::Split<T>&) const {
        if (task.size() > 8) task.begin[1].index = task.begin[0].index;
    }
};
struct OutOfRangeIndex {
    template <class T>
    void operator()(bvh::SplitTask<T>& task, bvh::Split<T>&) const {
        if (task.size() > 8) task.begin[0].index = 0xfffffff0u;
    }
};
struct ShrunkReferenceBoxes {  // the references' own boxes overwritten with points
    template <class T>
    void operator()(bvh::SplitTask<T>& task, bvh::Split<T>&) const {
        for (auto* ref = task.begin; ref != task.end; ++ref) ref->bounds = bvh::Aabb<T>::of_point(ref->centroid);
    }
};

template <class Policy, class T>
using Tree = bvh::Bvh<bvh::Triangle<T>, Policy, 4>;

}  // namespace

TEMPLATE_TEST_CASE("hostile policies: wrong boxes give a slower tree, never a wrong one", "[hostile][policy]",
                   Breaking<ShrunkChildren>, Breaking<EmptyChildren>, Breaking<NanChildren>,
                   Breaking<TinyCentroidBoxes>, Breaking<ShrunkReferenceBoxes>) {
    using T = float;
    const auto& scene = test::generated_scene<T>("soup");
    for (const std::size_t threads : {1, 8}) {
        bvh::BuildOptions options;
        options.threads = threads;
        options.parallel_threshold = 64;  // so that threads get subtrees
        INFO("threads " << threads);
        const Tree<TestType, T> tree(scene.triangles, options);
        test::check_invariants(tree, scene.triangles, options);
        test::check_queries(tree, scene, "hostile policy");
    }
}

TEST_CASE("hostile policies: a plane on a bad axis is an error that names it", "[hostile][policy]") {
    const auto triangles = test::generated_triangles<float>("soup");
    CHECK_THROWS_WITH((Tree<Breaking<PlaneOnAxis<-1>>, float>(triangles)),
                      "bvh::Bvh: the split policy returned a plane on axis -1 (expected 0, 1 or 2)");
    CHECK_THROWS_WITH((Tree<Breaking<PlaneOnAxis<1000000>>, float>(triangles)),
                      "bvh::Bvh: the split policy returned a plane on axis 1000000 (expected 0, 1 or 2)");
    CHECK_THROWS_AS((Tree<Breaking<PlaneOnAxis<3>>, double>(test::generated_triangles<double>("soup"))),
                    std::invalid_argument);
}

TEST_CASE("hostile policies: rewritten references are an error, not a loop or a lost primitive",
          "[hostile][policy]") {
    const auto triangles = test::generated_triangles<float>("soup");
    for (const std::size_t threads : {1, 8}) {
        bvh::BuildOptions options;
        options.threads = threads;
        options.parallel_threshold = 64;
        CHECK_THROWS_WITH((Tree<Breaking<RewrittenIndex>, float>(triangles, options)),
                          Catch::Contains("the split policy changed the primitive references"));
        CHECK_THROWS_WITH((Tree<Breaking<OutOfRangeIndex>, float>(triangles, options)),
                          Catch::Contains("is out of range"));
    }
}

namespace {
/// Builds like the binned SAH until told to throw.
struct ThrowOnDemand {
    bool fail = false;
    template <class T>
    std::optional<bvh::Split<T>> operator()(bvh::SplitTask<T>& task) const {
        if (fail && task.depth == 2) throw std::runtime_error("policy gave up");
        return bvh::BinnedSahSplit<>{}(task);
    }
};
}  // namespace

TEST_CASE("a rebuild that fails in the policy keeps the old tree", "[hostile][rebuild]") {
    using T = float;
    const auto& sphere = test::generated_scene<T>("sphere");
    bvh::Bvh<bvh::Triangle<T>, ThrowOnDemand> tree(sphere.triangles);
    CHECK_THROWS_WITH(tree.rebuild(test::generated_triangles<T>("soup"), ThrowOnDemand{true}), "policy gave up");
    test::check_invariants(tree, sphere.triangles);
    test::check_queries(tree, sphere, "after a failed rebuild");
}

TEMPLATE_TEST_CASE("hostile policies: the tree is the same for every thread count", "[hostile][threads]",
                   Breaking<ShrunkChildren>, Breaking<ShrunkReferenceBoxes>, Breaking<NanChildren>) {
    const auto triangles = test::generated_triangles<double>("soup");
    bvh::BuildOptions serial;
    serial.threads = 1;
    const Tree<TestType, double> reference(triangles, serial);
    for (const std::size_t threads : {2, 3, 8, 16}) {
        bvh::BuildOptions parallel;
        parallel.threads = threads;
        parallel.parallel_threshold = 16;
        INFO("threads " << threads);
        CHECK(test::same_tree(Tree<TestType, double>(triangles, parallel), reference));
    }
}
