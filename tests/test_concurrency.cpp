// A built tree is immutable: its const queries may run on many threads at once and must answer
// exactly as they do on one (README "Threads"). Any shared scratch state in the walk would break
// this (and show under the sanitizers).

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <thread>
#include <vector>

#include <bvh/bvh.hpp>

#include "bvh_support/robust_scenes.hpp"
#include "bvh_support/scenes.hpp"
#include "catch.hpp"
#include "test_support.hpp"

TEMPLATE_TEST_CASE("queries from four threads at once answer exactly as from one", "[queries][threads]", float,
                   double) {
    using T = TestType;
    const auto triangles = bvh_support::random_soup<T>(20000, 11, 1.0, 0.03);
    const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
    const auto rays = bvh_support::random_rays<T>(tree.bounds(), bvh_support::effort(20000), 5);
    const auto boxes = bvh_support::random_boxes<T>(tree.bounds(), bvh_support::effort(500), 6);

    struct Answers {
        std::vector<std::optional<bvh::Hit<T>>> closest;
        std::vector<char> any;
        std::vector<std::size_t> overlaps;
    };
    const auto answer = [&](Answers& a) {
        for (const auto& ray : rays) {
            a.closest.push_back(tree.closest_hit(ray));
            a.any.push_back(tree.any_hit(ray));
        }
        for (const auto& box : boxes) {
            std::size_t count = 0;
            tree.query(box, [&](const bvh::Triangle<T>&, std::uint32_t) { ++count; });
            a.overlaps.push_back(count);
        }
    };
    Answers serial;
    answer(serial);

    std::vector<Answers> parallel(4);
    std::vector<std::thread> threads;
    for (auto& a : parallel) threads.emplace_back(answer, std::ref(a));
    for (auto& t : threads) t.join();

    std::size_t differences = 0, hits = 0;
    for (const auto& a : parallel) {
        for (std::size_t i = 0; i < rays.size(); ++i) {
            const auto &x = serial.closest[i], &y = a.closest[i];
            hits += x.has_value();
            differences += x.has_value() != y.has_value() ||
                           (x && (x->primitive != y->primitive || x->t != y->t || x->u != y->u || x->v != y->v));
            differences += serial.any[i] != a.any[i];
        }
        differences += serial.overlaps != a.overlaps;
    }
    INFO(rays.size() << " rays and " << boxes.size() << " boxes on 4 threads, " << hits << " hits");
    CHECK(hits > 0);
    CHECK(differences == 0);
}

TEMPLATE_TEST_CASE("builds on 1 to 16 threads give the one-thread tree", "[build][threads]", float, double) {
    using T = TestType;
    const auto triangles = bvh_support::random_soup<T>(20000, 12, 1.0, 0.03);
    bvh::BuildOptions options;
    options.threads = 1;
    const bvh::Bvh<bvh::Triangle<T>> reference(triangles, options);
    for (const std::size_t threads : {2, 3, 4, 7, 16}) {
        options.threads = threads;
        options.parallel_threshold = 64;  // small, so that every worker gets subtrees
        const bvh::Bvh<bvh::Triangle<T>> tree(triangles, options);
        INFO(threads << " threads");
        CHECK(test::same_tree(tree, reference));
        std::size_t different = 0;
        for (std::size_t i = 0; i < tree.size(); ++i)
            different += !test::same_primitive(tree.primitives()[i], reference.primitives()[i]);
        CHECK(different == 0);
    }
}

TEMPLATE_TEST_CASE("builds on 1 to 16 threads give the one-thread tree when boxes touch both signed zeros",
                   "[build][threads]", float, double) {
    // -0 == +0, so a union's min or max between the two keeps whichever came first: boxes made
    // in pieces (per worker) would differ in the sign of a zero unless the builder makes the
    // zeros alike.
    using T = TestType;
    auto triangles = bvh_support::random_soup<T>(70000, 13, 1.0, 0.03);
    std::size_t zeros = 0, negative_zeros = 0;
    for (auto& t : triangles)
        for (bvh::Vec3<T>* p : {&t.p0, &t.p1, &t.p2})
            for (int axis = 0; axis < 3; ++axis)
                if ((*p)[axis] < T(0.1)) {
                    (*p)[axis] = (zeros++ % 3 == 0) ? T(-0.0) : T(0.0);
                    negative_zeros += std::signbit((*p)[axis]);
                }
    REQUIRE(negative_zeros > 1000);
    REQUIRE(zeros - negative_zeros > 1000);
    bvh::BuildOptions options;
    options.threads = 1;
    const bvh::Bvh<bvh::Triangle<T>> reference(triangles, options);
    for (const std::size_t threads : {2, 3, 4, 7, 16}) {
        options.threads = threads;
        options.parallel_threshold = 64;
        const bvh::Bvh<bvh::Triangle<T>> tree(triangles, options);
        INFO(threads << " threads");
        CHECK(test::same_tree(tree, reference));
        CHECK(test::same_box(tree.bounds(), reference.bounds()));
    }
    // Workers that finish last first, every time; and coordinates near the largest finite
    // value, for which the validation's sum overflows and the careful loop takes the bounds.
    auto huge = triangles;
    for (auto& t : huge)
        for (bvh::Vec3<T>* p : {&t.p0, &t.p1, &t.p2})
            if ((*p)[1] != 0) (*p)[1] = std::numeric_limits<T>::max() / 2;
    for (const auto* scene : {&triangles, &huge}) {
        options.threads = 1;
        options.executor = nullptr;
        const bvh::Bvh<bvh::Triangle<T>> one(*scene, options);
        for (const std::size_t workers : {2, 5}) {
            test::OneByOne executor(workers);
            options.executor = &executor;
            const bvh::Bvh<bvh::Triangle<T>> tree(*scene, options);
            INFO(workers << " workers, one by one, " << (scene == &huge ? "huge" : "unit") << " scene");
            CHECK(test::same_tree(tree, one));
            CHECK(test::same_box(tree.bounds(), one.bounds()));
        }
    }
    options.executor = nullptr;
}

TEMPLATE_TEST_CASE("the binary view asked for by many threads at once is made once", "[nodes][threads]", float, double) {
    using T = TestType;
    const auto triangles = bvh_support::random_soup<T>(5000, 13, 1.0, 0.03);
    const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
    std::vector<const void*> seen(8);
    std::vector<std::size_t> sizes(8);
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < seen.size(); ++i)
        threads.emplace_back([&, i] {
            const auto& nodes = tree.nodes();
            seen[i] = nodes.data();
            sizes[i] = nodes.size();
        });
    for (auto& t : threads) t.join();
    for (std::size_t i = 1; i < seen.size(); ++i) {
        CHECK(seen[i] == seen[0]);
        CHECK(sizes[i] == sizes[0]);
    }
    CHECK(sizes[0] == 2 * tree.stats().leaf_count - 1);
}

TEST_CASE("refit on several threads gives the one-thread tree", "[refit][threads]") {
    const auto input = bvh_support::random_soup<float>(20000, 9);
    // Every vertex moved by its own pseudo-random offset of up to a tenth of the scene.
    bvh_support::Random random(8);
    std::vector<bvh::Triangle<float>> motion;
    for (const auto& t : input) {
        const auto offset = [&] {
            return bvh::Vec3<float>{float(random.uniform(-0.1, 0.1)), float(random.uniform(-0.1, 0.1)),
                                    float(random.uniform(-0.1, 0.1))};
        };
        motion.push_back({t.p0 + offset(), t.p1 + offset(), t.p2 + offset()});
    }
    bvh::BuildOptions one;
    one.threads = 1;
    bvh::Bvh<bvh::Triangle<float>> reference(input, one);
    reference.refit(motion);
    for (std::size_t threads : {2, 3, 8}) {
        bvh::BuildOptions options;
        options.threads = threads;
        options.parallel_threshold = 1;  // the pool runs even for this small scene
        bvh::Bvh<bvh::Triangle<float>> tree(input, options);
        tree.refit(motion);
        INFO(threads << " threads");
        CHECK(test::same_tree(tree, reference));
        std::size_t different = 0;
        for (std::size_t i = 0; i < tree.size(); ++i)
            different += !test::same_primitive(tree.primitives()[i], reference.primitives()[i]);
        CHECK(different == 0);
    }
}

TEMPLATE_TEST_CASE("the id map asked for by many threads at once is made once", "[ids][threads]", float, double) {
    using T = TestType;
    const auto triangles = bvh_support::random_soup<T>(5000, 14, 1.0, 0.03);
    const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
    std::vector<std::size_t> wrong(8);
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < wrong.size(); ++i)
        threads.emplace_back([&, i] {
            for (std::uint32_t id = std::uint32_t(i); id < triangles.size(); id += 8)
                wrong[i] += !test::same_primitive(tree.primitive(id), triangles[id]);
        });
    for (auto& t : threads) t.join();
    for (const std::size_t w : wrong) CHECK(w == 0);
}
