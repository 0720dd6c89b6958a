// The split policies called directly on one node and checked against a brute-force
// reference: the binned SAH must pick the cheapest of its bin planes, with twice the bins on
// large nodes.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "test_support.hpp"

namespace {

using Ref = bvh::PrimitiveRef<float>;

/// Half the surface area, in double, of the union of `boxes`.
double half_area_of(const std::vector<bvh::Aabb<float>>& boxes) {
    bvh::Aabb<float> box;
    for (const auto& b : boxes) box.extend(b);
    const double dx = double(box.max.x) - box.min.x, dy = double(box.max.y) - box.min.y,
                 dz = double(box.max.z) - box.min.z;
    return dx * dy + dy * dz + dz * dx;
}

/// Area-weighted count of both sides, the part of the SAH cost that a split changes.
double weighted_cost(const std::vector<bvh::Aabb<float>>& left, const std::vector<bvh::Aabb<float>>& right) {
    return half_area_of(left) * double(left.size()) + half_area_of(right) * double(right.size());
}

/// The least weighted_cost over every plane between `bins` equal centroid bins on each axis
/// (bins computed in double from the centroid box), skipping planes with an empty side.
double best_plane_cost(const std::vector<Ref>& refs, const bvh::Aabb<float>& centroid_box, std::size_t bins) {
    double best = std::numeric_limits<double>::infinity();
    for (int axis = 0; axis < 3; ++axis) {
        const double low = centroid_box.min[axis], extent = double(centroid_box.max[axis]) - low;
        if (!(extent > 0)) continue;
        for (std::size_t plane = 1; plane < bins; ++plane) {
            std::vector<bvh::Aabb<float>> left, right;
            for (const Ref& ref : refs) {
                const double bin = std::floor((double(ref.centroid[axis]) - low) / extent * double(bins));
                (bin < double(plane) ? left : right).push_back(ref.bounds);
            }
            if (!left.empty() && !right.empty()) best = std::min(best, weighted_cost(left, right));
        }
    }
    return best;
}

/// The weighted cost of the split the policy made of `refs` (its left side first).
template <class Policy>
std::optional<double> policy_cost(std::vector<Ref> refs, const bvh::BuildOptions& options) {
    bvh::Aabb<float> bounds, centroids;
    for (const Ref& ref : refs) bounds.extend(ref.bounds), centroids.extend(ref.centroid);
    bvh::SplitTask<float> task{refs.data(), refs.data() + refs.size(), bounds, centroids, 0, 4, options};
    const auto split = Policy{}(task);
    if (!split) return std::nullopt;
    REQUIRE(split->left_count > 0);
    REQUIRE(split->left_count < refs.size());
    std::vector<bvh::Aabb<float>> left, right;
    for (std::size_t i = 0; i < refs.size(); ++i) (i < split->left_count ? left : right).push_back(refs[i].bounds);
    return weighted_cost(left, right);
}

std::vector<Ref> refs_of(const std::vector<bvh::Triangle<float>>& triangles) {
    std::vector<Ref> refs;
    for (std::uint32_t i = 0; i < triangles.size(); ++i)
        refs.push_back({triangles[i].bounds(), triangles[i].centroid(), i});
    return refs;
}

}  // namespace

TEST_CASE("binned SAH takes the cheapest bin plane, with twice the bins above large_node", "[policy][binned]") {
    using Policy = bvh::BinnedSahSplit<16>;
    static_assert(Policy::bin_count == 16 && Policy::large_node_bin_count == 32);
    const bvh::BuildOptions options;
    std::size_t finer_wins = 0;  // large nodes whose best 32-bin plane beats every 16-bin one
    for (const std::size_t n : {std::size_t(40), std::size_t(100), Policy::large_node, Policy::large_node + 1,
                                std::size_t(700), std::size_t(3000)}) {
        for (std::uint32_t seed = 1; seed <= 6; ++seed) {
            CAPTURE(n, seed);
            const std::vector<Ref> refs = refs_of(bvh_support::random_soup<float>(n, seed, 1.0, 0.3));
            bvh::Aabb<float> centroids;
            for (const Ref& ref : refs) centroids.extend(ref.centroid);
            const std::size_t bins = n > Policy::large_node ? 32 : 16;
            const double expected = best_plane_cost(refs, centroids, bins);
            const std::optional<double> chosen = policy_cost<Policy>(refs, options);
            REQUIRE(chosen);
            // Both costs come from the same float boxes; the policy compares planes by areas
            // it rounds to float precision, so a near tie may go either way within that.
            CHECK(*chosen == Approx(expected).epsilon(1e-6));
            if (bins == 32 && expected < best_plane_cost(refs, centroids, 16) * (1 - 1e-6)) ++finer_wins;
        }
    }
    // Otherwise the check above could not tell 32 bins from 16 on the large nodes.
    CHECK(finer_wins >= 3);
}

TEST_CASE("binned SAH with equal bin counts ignores the node size", "[policy][binned]") {
    const bvh::BuildOptions options;
    for (std::uint32_t seed = 1; seed <= 4; ++seed) {
        const std::vector<Ref> refs = refs_of(bvh_support::random_soup<float>(1000, seed, 1.0, 0.3));
        bvh::Aabb<float> centroids;
        for (const Ref& ref : refs) centroids.extend(ref.centroid);
        const std::optional<double> chosen = policy_cost<bvh::BinnedSahSplit<16, 16>>(refs, options);
        REQUIRE(chosen);
        CHECK(*chosen == Approx(best_plane_cost(refs, centroids, 16)).epsilon(1e-6));
    }
}

TEST_CASE("binned SAH on the build's workers makes the split, the order and the boxes it makes alone",
          "[policy][binned][threads]") {
    bvh::ThreadPool pool(3);
    test::OneByOne two(2), five(5);
    bvh::Executor* executors[] = {&pool, &two, &five};
    std::size_t parallel_cases = 0;
    for (const std::size_t n : {std::size_t(100), std::size_t(1000), std::size_t(20000)}) {
        for (std::uint32_t seed = 1; seed <= 3; ++seed) {
            const std::vector<Ref> input = refs_of(bvh_support::random_soup<float>(n, seed, 1.0, 0.05));
            bvh::Aabb<float> bounds, centroids;
            for (const Ref& ref : input) bounds.extend(ref.bounds), centroids.extend(ref.centroid);
            for (const std::size_t threshold : {std::size_t(16), std::size_t(4096)}) {
                bvh::BuildOptions options;
                options.parallel_threshold = threshold;
                std::vector<Ref> alone = input;
                bvh::SplitTask<float> serial_task{alone.data(), alone.data() + n, bounds, centroids, 0, 4, options, 4};
                const auto expected = bvh::BinnedSahSplit<>{}(serial_task);
                REQUIRE(expected);
                for (bvh::Executor* executor : executors) {
                    CAPTURE(n, seed, threshold, executor->size());
                    std::vector<Ref> refs = input;
                    bvh::SplitTask<float> task{refs.data(), refs.data() + n, bounds, centroids, 0,
                                               4,           options,         4,      executor};
                    const auto* counted = dynamic_cast<const test::OneByOne*>(executor);
                    const std::size_t runs_before = counted ? counted->runs : 0;
                    const auto split = bvh::BinnedSahSplit<>{}(task);
                    REQUIRE(split);
                    // The workers' path, not a fallback: the bins, the sides, the swaps and the
                    // centroid boxes each ran on them.
                    const bool pieces = bvh::detail::pieces_for(*executor, n, threshold) > 1;
                    if (counted) CHECK(counted->runs - runs_before == (pieces ? 4u : 0u));
                    CHECK(split->axis == expected->axis);
                    CHECK(std::memcmp(&split->position, &expected->position, sizeof(float)) == 0);
                    CHECK(split->left_count == expected->left_count);
                    REQUIRE(split->children);
                    for (int side = 0; side < 2; ++side) {
                        CHECK(test::same_box((*split->children)[side].bounds, (*expected->children)[side].bounds));
                        CHECK(test::same_box((*split->children)[side].centroid_bounds,
                                             (*expected->children)[side].centroid_bounds));
                    }
                    std::size_t moved = 0;
                    for (std::size_t i = 0; i < n; ++i) moved += refs[i].index != alone[i].index;
                    CHECK(moved == 0);
                    parallel_cases += pieces;
                }
            }
        }
    }
    CHECK(parallel_cases >= 20);  // the workers' path really ran
}

TEST_CASE("binned SAH keeps every bin index in range when centroids lie outside the centroid box",
          "[policies][hostile]") {
    // A user policy can hand the builder (and so the next call of the library's own policy) a
    // centroid box that is too small: centroids below it once gave negative bin indices.
    bvh_support::Random random(3);
    std::vector<Ref> refs;
    for (std::uint32_t i = 0; i < 300; ++i) {
        const bvh::Vec3<float> c(float(random.uniform(-1, 1)), float(random.uniform(-1, 1)), float(random.uniform(-1, 1)));
        refs.push_back({{c - 0.01f, c + 0.01f}, c, i});
    }
    bvh::Aabb<float> bounds, small{bvh::Vec3<float>(-0.1f), bvh::Vec3<float>(0.1f)};
    for (const Ref& ref : refs) bounds.extend(ref.bounds);
    const bvh::BuildOptions options;
    for (const std::size_t size : {std::size_t(100), std::size_t(300)}) {  // both bin counts
        bvh::SplitTask<float> task{refs.data(), refs.data() + size, bounds, small, 0, 4, options, 4};
        const auto split = bvh::BinnedSahSplit<>{}(task);
        REQUIRE(split.has_value());
        CHECK(split->left_count > 0);
        CHECK(split->left_count < size);
    }
}

TEST_CASE("full-sweep SAH takes the cheapest cut between centroid-sorted neighbours at every node size",
          "[policy][sweep]") {
    // Sizes on both sides of each of the sweep's paths: two primitives, the stack sorts of 8, 16
    // and 32, and the general one. Leaves of one primitive (as instances have: every node must
    // split) and of up to 4 (a leaf where it is cheaper than the best cut), at the default
    // costs and at a cheaper traversal, under which a pair is not certain to be a leaf.
    std::size_t leaves = 0, splits_below_max_leaf = 0;
    for (const auto& [max_leaf, traversal_cost] :
         {std::pair{std::size_t(1), 2.0}, {std::size_t(4), 2.0}, {std::size_t(4), 1.0}}) {
        bvh::BuildOptions options;
        options.traversal_cost = traversal_cost;
        for (const std::size_t n : {2, 3, 4, 5, 8, 9, 16, 17, 32, 33, 100}) {
            for (std::uint32_t seed = 1; seed <= 12; ++seed) {
                CAPTURE(max_leaf, traversal_cost, n, seed);
                // Wide triangles, so that the boxes overlap and leaves of 2 to 4 win sometimes; and
                // pairs of one triangle and its copy moved a little, which a leaf always beats.
                std::vector<bvh::Triangle<float>> triangles =
                    bvh_support::random_soup<float>(n, seed, 1.0, n <= 4 ? 1.5 : 0.4);
                if (n == 2 && seed % 2 == 0) {
                    const bvh::Vec3<float> step(1e-3f, 2e-3f, 0.0f);
                    triangles[1] = {triangles[0].p0 + step, triangles[0].p1 + step, triangles[0].p2 + step};
                }
                std::vector<Ref> refs = refs_of(triangles);
                bvh::Aabb<float> bounds, centroids;
                for (const Ref& ref : refs) bounds.extend(ref.bounds), centroids.extend(ref.centroid);
                double expected = std::numeric_limits<double>::infinity();
                int first_axis = -1;  // of positive centroid extent
                for (int axis = 0; axis < 3; ++axis) {
                    if (!(centroids.max[axis] > centroids.min[axis])) continue;
                    if (first_axis < 0) first_axis = axis;
                    std::vector<Ref> sorted = refs;
                    std::stable_sort(sorted.begin(), sorted.end(),
                                     [&](const Ref& a, const Ref& b) { return a.centroid[axis] < b.centroid[axis]; });
                    for (std::size_t cut = 1; cut < n; ++cut) {
                        std::vector<bvh::Aabb<float>> left, right;
                        for (std::size_t i = 0; i < n; ++i) (i < cut ? left : right).push_back(sorted[i].bounds);
                        expected = std::min(expected, weighted_cost(left, right));
                    }
                }
                // The SAH with the options' costs: a leaf of n against the best cut.
                const double split_cost =
                    options.traversal_cost + options.intersection_cost * expected / half_area_of({bounds});
                const double leaf_cost = options.intersection_cost * double(n);
                bvh::SplitTask<float> task{refs.data(), refs.data() + n, bounds, centroids, 0, max_leaf, options, 1};
                const auto split = bvh::SweepSahSplit{}(task);
                if (n <= max_leaf && std::abs(split_cost - leaf_cost) > 1e-6 * leaf_cost) {
                    CHECK(bool(split) == (split_cost < leaf_cost));
                    leaves += !split;
                    splits_below_max_leaf += bool(split);
                }
                if (!split) continue;
                REQUIRE(split->left_count > 0);
                REQUIRE(split->left_count < n);
                if (n == 2) CHECK(split->axis == first_axis);  // equal costs on every axis: the first wins
                std::vector<bvh::Aabb<float>> left, right;
                float left_most = -std::numeric_limits<float>::infinity();
                float right_least = std::numeric_limits<float>::infinity();
                for (std::size_t i = 0; i < n; ++i) {
                    const bool is_left = i < split->left_count;
                    (is_left ? left : right).push_back(refs[i].bounds);
                    const float c = refs[i].centroid[split->axis];
                    if (is_left)
                        left_most = std::max(left_most, c);
                    else
                        right_least = std::min(right_least, c);
                }
                CHECK(weighted_cost(left, right) == Approx(expected).epsilon(1e-6));
                // The references were put in order along the split's axis.
                CHECK(left_most <= right_least);
            }
        }
    }
    // Otherwise the leaf check above could not fail either way.
    CHECK(leaves > 0);
    CHECK(splits_below_max_leaf > 0);
}
