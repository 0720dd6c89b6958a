// Numerical contract, clause "degenerate input": zero-area triangles never hit and do not
// disturb the build; coincident triangles, long slivers and exponentially spaced triangles
// (deep midpoint trees) build within the depth bound and answer correctly.

#include <cmath>
#include <cstdint>
#include <vector>

#include <bvh/bvh.hpp>

#include "bvh_support/reference.hpp"
#include "bvh_support/robust_scenes.hpp"
#include "bvh_support/scenes.hpp"
#include "catch.hpp"

using bvh_support::effort;

namespace {

template <class T, class Policy, std::size_t Leaf = 4>
struct Config {
    using Scalar = T;
    using Split = Policy;
    static constexpr std::size_t leaf = Leaf;
};

}  // namespace

#define BVH_ROBUST_CONFIGS                                                                                          \
    (Config<float, bvh::MidpointSplit>), (Config<float, bvh::MedianSplit>), (Config<float, bvh::BinnedSahSplit<>>), \
        (Config<float, bvh::SweepSahSplit>), (Config<double, bvh::MidpointSplit, 1>),                                \
        (Config<double, bvh::BinnedSahSplit<>, 1>), (Config<double, bvh::SweepSahSplit, 2>)

TEMPLATE_TEST_CASE("degenerate: zero-area triangles never hit and leave the other answers intact",
                   "[robust][degenerate]", BVH_ROBUST_CONFIGS) {
    using T = typename TestType::Scalar;
    using Tree = bvh::Bvh<bvh::Triangle<T>, typename TestType::Split, TestType::leaf>;
    auto triangles = bvh_support::random_soup<T>(300, 71, 1.0, 0.1);
    const std::size_t valid = triangles.size();
    bvh_support::Random random(72);
    std::vector<bvh::Vec3<T>> targets;
    for (int i = 0; i < 60; ++i) {
        // Points on a grid of 2^-10 and steps of 2^-6: every vertex sum is exact, so the
        // collinear triangles are exactly collinear.
        const bvh::Vec3<T> p{T(std::ldexp(double(random.below(2048)) - 1024, -10)),
                             T(std::ldexp(double(random.below(2048)) - 1024, -10)),
                             T(std::ldexp(double(random.below(2048)) - 1024, -10))};
        for (const auto& t : bvh_support::degenerate_triangles<T>(p, T(1.0 / 64))) {
            triangles.push_back(t);
            targets.push_back(t.p0);
            targets.push_back(t.p1);
            targets.push_back((t.p0 + t.p2) * T(0.5));
            targets.push_back((t.p0 + t.p1 + t.p2) / T(3));
        }
    }
    const Tree tree(triangles);
    std::vector<bvh::Ray<T>> rays = bvh_support::rays_from_inside<T>(tree.bounds(), effort(2000), 73);
    for (const auto& target : targets) {
        const auto d = random.direction();
        const bvh::Vec3<T> direction{T(d[0]), T(d[1]), T(d[2])};
        rays.push_back({target - direction, direction});
        bvh::Ray<T> axis_ray{target, bvh::Vec3<T>(T(0))};
        axis_ray.direction[int(random.below(3))] = T(1);
        axis_ray.origin -= axis_ray.direction;
        rays.push_back(axis_ray);
    }
    std::size_t degenerate_hits = 0;
    for (const auto& ray : rays) {
        // Every triangle the ray hits, not just the nearest.
        tree.traverse(ray, [&](const bvh::Triangle<T>& t, std::uint32_t id, bvh::Ray<T>&) {
            if (id >= valid && t.intersect(ray)) ++degenerate_hits;
            return false;
        });
        const auto hit = tree.closest_hit(ray);
        if (hit && hit->primitive >= valid) ++degenerate_hits;
    }
    INFO(rays.size() << " rays, many aimed at degenerate triangles");
    CHECK(degenerate_hits == 0);

    // The valid triangles answer as if the degenerate ones were not there.
    const std::vector<bvh::Triangle<T>> only_valid(triangles.begin(), triangles.begin() + std::ptrdiff_t(valid));
    const bvh_support::Reference<T> reference(only_valid, 1e-3);
    const auto tally = bvh_support::compare_with_reference(
        tree, reference, rays,
        [](const bvh::Ray<T>&, const bvh_support::ReferenceHit&) { return bvh_support::tolerance_for<T>(2); });
    INFO(tally.excused << " excused; " << tally.first_failure);
    CHECK(tally.failures() == 0);
    CHECK(tree.stats().max_leaf_size <= TestType::leaf);
}

TEMPLATE_TEST_CASE("degenerate: thousands of coincident triangles", "[robust][degenerate]", BVH_ROBUST_CONFIGS) {
    using T = typename TestType::Scalar;
    using Tree = bvh::Bvh<bvh::Triangle<T>, typename TestType::Split, TestType::leaf>;
    const bvh::Triangle<T> one{{T(0.1), T(0.2), T(0.3)}, {T(1.3), T(0.25), T(0.3)}, {T(0.4), T(1.1), T(0.35)}};
    std::vector<bvh::Triangle<T>> triangles(effort(4000) + 1000, one);
    const Tree tree(triangles);
    const bvh::Stats stats = tree.stats();
    CHECK(stats.max_leaf_size <= TestType::leaf);
    CHECK(stats.max_depth <= 64);
    CHECK(stats.primitive_count == triangles.size());
    const bvh::Ray<T> ray{{T(0.5), T(0.5), T(-1)}, {T(0), T(0), T(1)}};
    const auto expected = one.intersect(ray);
    REQUIRE(expected);
    const auto hit = tree.closest_hit(ray);
    REQUIRE(hit);
    CHECK(hit->t == expected->t);
    CHECK(tree.any_hit(ray));
    std::size_t found = 0;
    tree.query(one.bounds(), [&](const bvh::Triangle<T>&, std::uint32_t) { ++found; });
    CHECK(found == triangles.size());
}

TEMPLATE_TEST_CASE("degenerate: very long slivers answer like the reference", "[robust][degenerate]",
                   BVH_ROBUST_CONFIGS) {
    using T = typename TestType::Scalar;
    using Tree = bvh::Bvh<bvh::Triangle<T>, typename TestType::Split, TestType::leaf>;
    // 200 slivers 100 long and 1e-3 wide, in a fan of random directions through a box.
    bvh_support::Random random(81);
    std::vector<bvh::Triangle<T>> triangles;
    for (int i = 0; i < 200; ++i) {
        const auto a = random.point({-1, -1, -1}, {1, 1, 1});
        const auto d = random.direction();
        const auto w = random.direction();
        const auto at = [&](double s, double width) {
            return bvh::Vec3<T>(T(a[0] + s * d[0] + width * w[0]), T(a[1] + s * d[1] + width * w[1]),
                                T(a[2] + s * d[2] + width * w[2]));
        };
        triangles.push_back({at(-50, 0), at(50, 0), at(0, 1e-3)});
    }
    const Tree tree(triangles);
    const bvh_support::Reference<T> reference(triangles, 1e-3);
    std::vector<bvh::Ray<T>> rays;
    for (std::size_t i = 0; i < effort(6000); ++i) {
        // Aimed at a random point of a random sliver, from a random direction.
        const auto& t = triangles[random.below(std::uint32_t(triangles.size()))];
        const double b1 = random.uniform(), b2 = random.uniform() * (1 - b1);
        const bvh::Vec3<T> target = t.p0 + T(b1) * (t.p1 - t.p0) + T(b2) * (t.p2 - t.p0);
        const auto d = random.direction();
        const bvh::Vec3<T> direction{T(d[0]), T(d[1]), T(d[2])};
        rays.push_back({target - T(3) * direction, direction});
    }
    const auto tally = bvh_support::compare_with_reference(
        tree, reference, rays, [](const bvh::Ray<T>&, const bvh_support::ReferenceHit&) {
            // Errors scale with the distance to the far vertices (50 away); in double the edge
            // functions are rounded, which amplifies t errors by the aspect ratio (1e5), see
            // docs/precision.md. In float they are exact.
            return bvh_support::tolerance_for<T>(100) * (sizeof(T) == 8 ? 1e5 : 1);
        });
    INFO(tally.rays << " rays, " << tally.agree << " agree, " << tally.excused << " excused; "
                    << tally.first_failure);
    CHECK(tally.failures() == 0);
    CHECK(tally.agree > tally.rays * 8 / 10);
}

TEMPLATE_TEST_CASE("degenerate: exponentially spaced triangles stay within the depth bound and are all found",
                   "[robust][degenerate]", BVH_ROBUST_CONFIGS) {
    using T = typename TestType::Scalar;
    using Tree = bvh::Bvh<bvh::Triangle<T>, typename TestType::Split, TestType::leaf>;
    // x = 1.5^i: 200 fit in float (1.5^200 ~ 1.6e35), 400 in double.
    const std::size_t n = sizeof(T) == 4 ? 200 : 400;
    const auto triangles = bvh_support::exponential_strip<T>(n);
    for (std::size_t max_depth : {std::size_t(64), std::size_t(20)}) {
        bvh::BuildOptions options;
        options.max_depth = max_depth;
        const Tree tree(triangles, options);
        const bvh::Stats stats = tree.stats();
        INFO("max_depth option " << max_depth << ", tree depth " << stats.max_depth);
        CHECK(stats.max_depth <= max_depth);
        CHECK(stats.max_leaf_size <= TestType::leaf);
        std::size_t wrong = 0;
        for (std::size_t i = 0; i < n; ++i) {
            // From between triangle i-1 and i towards +x: triangle i is the nearest hit.
            const T x = triangles[i].p0.x;
            const T before = i == 0 ? T(0) : T((double(x) + double(triangles[i - 1].p0.x)) / 2);
            const auto hit = tree.closest_hit({{before, T(0.25), T(0.25)}, {T(1), T(0), T(0)}});
            if (!hit || hit->primitive != i) ++wrong;
            // And from beyond the last one back towards -x, stopping just past triangle i.
            const auto back = tree.closest_hit({{T(2) * triangles[n - 1].p0.x, T(0.25), T(0.25)}, {T(-1), T(0), T(0)}});
            if (!back || back->primitive != n - 1) ++wrong;
        }
        CHECK(wrong == 0);
    }
}
