// The judge of the brute-force reference (support/include/bvh_support/reference.hpp), which
// every comparison test relies on: it may excuse skipping a hit that an error within the
// tolerance could lose, and nothing else.

#include <vector>

#include "test_support.hpp"

namespace {

using T = double;
using bvh_support::Verdict;

/// Three stacked triangles on the planes z = 1, 2, 3, each covering the one below; a ray
/// along +z from (x, y, z0) meets them in that order.
std::vector<bvh::Triangle<T>> stack_of_three() {
    std::vector<bvh::Triangle<T>> triangles;
    triangles.push_back({{0, 0, 1}, {1, 0, 1}, {0, 1, 1}});
    triangles.push_back({{-1, -1, 2}, {2, -1, 2}, {-1, 2, 2}});
    triangles.push_back({{-2, -2, 3}, {3, -2, 3}, {-2, 3, 3}});
    return triangles;
}

Verdict judge_answer(const bvh::Ray<T>& ray, std::uint32_t primitive, T t) {
    const bvh_support::Reference<T> reference(stack_of_three(), 1e-3);
    const std::optional<bvh::Hit<T>> answer = bvh::Hit<T>{primitive, t, 0, 0};
    return reference.judge(ray, reference.closest_hit(ray), answer, 1e-6);
}

}  // namespace

TEST_CASE("the judge excuses only skipped hits that are within the tolerance of losing", "[reference]") {
    const bvh::Ray<T> well_inside{{0.25, 0.25, 0}, {0, 0, 1}};
    const bvh::Ray<T> near_edge{{1e-9, 0.5, 0}, {0, 0, 1}};  // 1e-9 inside the first triangle
    const bvh::Ray<T> starting_on_it{{0.25, 0.25, 1}, {0, 0, 1}};  // the first hit is at t = tmin = 0

    CHECK(judge_answer(well_inside, 0, 1) == Verdict::agree);
    // A robust first hit may not be skipped.
    CHECK(judge_answer(well_inside, 1, 2) == Verdict::wrong_primitive);
    // The first hit lies within the tolerance of an edge: the next one is a right answer too,
    // but not the one after it.
    CHECK(judge_answer(near_edge, 0, 1) == Verdict::agree);
    CHECK(judge_answer(near_edge, 1, 2) == Verdict::excused);
    CHECK(judge_answer(near_edge, 2, 3) == Verdict::wrong_primitive);
    // The first hit lies at tmin: likewise.
    CHECK(judge_answer(starting_on_it, 1, 1) == Verdict::excused);
    CHECK(judge_answer(starting_on_it, 2, 2) == Verdict::wrong_primitive);
}
