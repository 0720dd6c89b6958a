// The judge of the brute-force reference (support/include/bvh_support/reference.hpp), which
// every comparison test relies on: it may excuse skipping a hit that an error within the
// tolerance could lose (at tmin, or by a lone edge), and nothing else: not a robust hit, not
// a second triangle, not both sides of a shared edge.

#include <cstdint>
#include <optional>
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

/// The verdict on answering `ray` with (primitive, t), or with no hit when primitive < 0.
Verdict judge_answer(const bvh::Ray<T>& ray, long primitive, T t,
                     const std::vector<bvh::Triangle<T>>& triangles = stack_of_three()) {
    const bvh_support::Reference<T> reference(triangles, 1e-3);
    std::optional<bvh::Hit<T>> answer;
    if (primitive >= 0) answer = bvh::Hit<T>{std::uint32_t(primitive), t, 0, 0};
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
    // No hit at all is excused only when every hit could be lost; an index that names no
    // triangle never is.
    CHECK(judge_answer(near_edge, -1, 0) == Verdict::missed);
    CHECK(judge_answer(well_inside, -1, 0) == Verdict::missed);
    CHECK(judge_answer(near_edge, 7, 1) == Verdict::wrong_primitive);
    const bvh::Ray<T> short_near_edge{{1e-9, 0.5, 0}, {0, 0, 1}, 0, 1.5};  // sees the first only
    CHECK(judge_answer(short_near_edge, -1, 0) == Verdict::excused);
}

TEST_CASE("the judge does not excuse a ray that falls through a shared edge", "[reference]") {
    // Two triangles sharing the edge x = 0 on the plane z = 1, and a floor at z = 2.
    std::vector<bvh::Triangle<T>> triangles;
    triangles.push_back({{0, -1, 1}, {1, 0, 1}, {0, 1, 1}});
    triangles.push_back({{0, -1, 1}, {0, 1, 1}, {-1, 0, 1}});
    triangles.push_back({{-2, -2, 2}, {4, -2, 2}, {-2, 4, 2}});
    const bvh::Ray<T> by_the_edge{{1e-9, 0.25, 0}, {0, 0, 1}};  // 1e-9 inside the first triangle
    CHECK(judge_answer(by_the_edge, 0, 1, triangles) == Verdict::agree);
    CHECK(judge_answer(by_the_edge, 1, 1, triangles) == Verdict::excused);  // its neighbour
    CHECK(judge_answer(by_the_edge, 2, 2, triangles) == Verdict::wrong_primitive);  // through the crack
    CHECK(judge_answer(by_the_edge, -1, 0, triangles) == Verdict::missed);
}

TEST_CASE("the judge excuses missing every copy of a triangle at an edge of an open surface", "[reference]") {
    // One triangle twice (the second with the other winding), whose edge x = 0 bounds the
    // surface: nothing lies across it, so a ray through that edge may miss both copies, as a
    // rounding error may make it miss the one triangle alone. A copy is no neighbour.
    std::vector<bvh::Triangle<T>> copies;
    copies.push_back({{1, 0, 1}, {0, 1, 1}, {0, -1, 1}});
    copies.push_back({{1, 0, 1}, {0, -1, 1}, {0, 1, 1}});
    const bvh::Ray<T> on_the_edge{{0.5, 0.25, 0}, {-0.5, 0, 1}};  // meets z = 1 at x = 0
    const bvh::Ray<T> inside{{0.75, 0.1, 0}, {-0.5, 0, 1}};
    CHECK(judge_answer(on_the_edge, 0, 1, copies) == Verdict::agree);
    CHECK(judge_answer(on_the_edge, 1, 1, copies) == Verdict::excused);
    CHECK(judge_answer(on_the_edge, -1, 0, copies) == Verdict::excused);
    CHECK(judge_answer(inside, -1, 0, copies) == Verdict::missed);
    // With the mirror image across that edge the surface goes on: missing all three is a crack.
    copies.push_back({{-1, 0, 1}, {0, -1, 1}, {0, 1, 1}});
    CHECK(judge_answer(on_the_edge, -1, 0, copies) == Verdict::missed);
    CHECK(judge_answer(on_the_edge, 2, 1, copies) == Verdict::excused);
}
