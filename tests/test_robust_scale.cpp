// Numerical contract, clause "scale invariance": the scene scaled by any power of two in
// [2^-60, 2^60] builds the same tree (same node sequence, same leaf order, same Stats) and
// answers rays with the same primitives and exactly scaled distances; 1e-20 and 1e20 work.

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

template <class T, class Policy>
struct Config {
    using Scalar = T;
    using Split = Policy;
};

template <class T>
std::vector<bvh::Triangle<T>> scale_test_scene() {
    // A closed sphere, a soup of mixed sizes, and a cluster of tiny triangles: the SAH sees
    // areas spanning many orders of magnitude.
    auto triangles = bvh_support::icosphere<T>(2, 1.0, {0.3, 0.1, -0.2});
    const auto soup = bvh_support::random_soup<T>(300, 11, 2.0, 0.1);
    const auto tiny = bvh_support::random_soup<T>(100, 12, 1e-3, 1e-5);
    triangles.insert(triangles.end(), soup.begin(), soup.end());
    triangles.insert(triangles.end(), tiny.begin(), tiny.end());
    return triangles;
}

}  // namespace

TEMPLATE_TEST_CASE("scale: a power-of-two scaled scene builds the same tree and gives the same hits", "[robust][scale]",
                   (Config<float, bvh::MidpointSplit>), (Config<float, bvh::MedianSplit>),
                   (Config<float, bvh::BinnedSahSplit<>>), (Config<float, bvh::SweepSahSplit>),
                   (Config<double, bvh::MidpointSplit>), (Config<double, bvh::MedianSplit>),
                   (Config<double, bvh::BinnedSahSplit<>>), (Config<double, bvh::SweepSahSplit>)) {
    using T = typename TestType::Scalar;
    using Tree = bvh::Bvh<bvh::Triangle<T>, typename TestType::Split>;
    const auto triangles = scale_test_scene<T>();
    const Tree base(triangles);
    const bvh::Stats base_stats = base.stats();
    auto rays = bvh_support::rays_from_shell<T>(base.bounds(), effort(600), 3);
    const auto inside = bvh_support::rays_from_inside<T>(base.bounds(), effort(600), 4);
    rays.insert(rays.end(), inside.begin(), inside.end());
    std::vector<std::optional<bvh::Hit<T>>> base_hits;
    for (const auto& ray : rays) base_hits.push_back(base.closest_hit(ray));

    std::size_t ray_count = 0;
    for (int exponent : {-60, -47, -30, -13, -1, 1, 9, 30, 47, 60}) {
        const double factor = std::ldexp(1.0, exponent);
        const Tree tree(bvh_support::scaled(triangles, factor));
        INFO("scale 2^" << exponent);
        REQUIRE(tree.nodes().size() == base.nodes().size());
        std::size_t different_nodes = 0;
        for (std::size_t i = 0; i < tree.nodes().size(); ++i) {
            const auto& a = base.nodes()[i];
            const auto& b = tree.nodes()[i];
            bool same = a.index == b.index && a.count == b.count;
            for (int axis = 0; axis < 3; ++axis)
                same = same && T(double(a.bounds.min[axis]) * factor) == b.bounds.min[axis] &&
                       T(double(a.bounds.max[axis]) * factor) == b.bounds.max[axis];
            different_nodes += !same;
        }
        CHECK(different_nodes == 0);
        std::size_t different_order = 0;
        for (std::size_t i = 0; i < tree.size(); ++i) different_order += tree.original_index(i) != base.original_index(i);
        CHECK(different_order == 0);
        const bvh::Stats stats = tree.stats();
        CHECK(stats.sah_cost == base_stats.sah_cost);
        CHECK(stats.max_depth == base_stats.max_depth);
        CHECK(stats.leaf_count == base_stats.leaf_count);

        std::size_t different_hits = 0;
        for (std::size_t r = 0; r < rays.size(); ++r) {
            const auto hit = tree.closest_hit(bvh_support::scaled(rays[r], factor));
            const auto& expected = base_hits[r];
            const bool same = bool(hit) == bool(expected) &&
                              (!hit || (hit->primitive == expected->primitive &&
                                        hit->t == T(double(expected->t) * factor) && hit->u == expected->u &&
                                        hit->v == expected->v));
            different_hits += !same;
        }
        ray_count += rays.size();
        CHECK(different_hits == 0);
    }
    INFO(ray_count << " scaled rays");
    SUCCEED();
}

TEMPLATE_TEST_CASE("scale: scenes scaled by 1e-20 and 1e20 build good trees and answer like the reference",
                   "[robust][scale]", float, double) {
    using T = TestType;
    const auto triangles = scale_test_scene<T>();
    const bvh::Bvh<bvh::Triangle<T>> base(triangles);
    for (double factor : {1e-20, 1e-7, 1e7, 1e20}) {
        INFO("scale " << factor);
        const auto scaled = bvh_support::scaled(triangles, factor);
        const bvh::Bvh<bvh::Triangle<T>> tree(scaled);
        const bvh::Stats stats = tree.stats();
        // Not bit-identical (1e20 is no power of two), but the same quality of tree.
        CHECK(std::isfinite(stats.sah_cost));
        CHECK(stats.sah_cost == Approx(base.stats().sah_cost).epsilon(0.05));
        const bvh_support::Wide tolerance = bvh_support::tolerance_for<T>(bvh_support::Wide(2 * factor));
        const bvh_support::Reference<T> reference(scaled, 4 * tolerance);
        auto rays = bvh_support::rays_from_shell<T>(tree.bounds(), effort(800), 21);
        const auto inside = bvh_support::rays_from_inside<T>(tree.bounds(), effort(800), 22);
        rays.insert(rays.end(), inside.begin(), inside.end());
        const auto tally = bvh_support::compare_with_reference(
            tree, reference, rays, [&](const bvh::Ray<T>&, const bvh_support::ReferenceHit&) { return tolerance; });
        INFO(tally.rays << " rays, " << tally.excused << " excused; " << tally.first_failure);
        CHECK(tally.failures() == 0);
        // Most rays are unambiguous: the comparison is not vacuous.
        CHECK(tally.agree > tally.rays * 9 / 10);
    }
}

TEST_CASE("scale: millimetre and micrometre triangles are hit like unit ones (no absolute epsilon)",
          "[robust][scale]") {
    using T = float;
    const auto mesh = bvh_support::icosphere_mesh<T>(3);
    for (double factor : {1e-3, 1e-6, 1e-9}) {
        const bvh::Bvh<bvh::Triangle<T>> tree(bvh_support::scaled(mesh.triangles(), factor));
        bvh_support::Random random(8);
        std::size_t misses = 0;
        const std::size_t count = effort(20000);
        for (std::size_t i = 0; i < count; ++i) {
            const auto d = random.direction();
            if (!tree.closest_hit({bvh::Vec3<T>(0), {T(d[0]), T(d[1]), T(d[2])}})) ++misses;
        }
        INFO("scale " << factor << ", " << count << " rays from the centre");
        CHECK(misses == 0);
    }
}
