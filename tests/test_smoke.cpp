#include <bvh/bvh.hpp>

#include "catch.hpp"

TEST_CASE("a single triangle is hit through its middle", "[smoke]") {
    std::vector<bvh::Triangle<float>> triangles = {{{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}}};
    bvh::Bvh<bvh::Triangle<float>> tree(triangles);
    const auto hit = tree.closest_hit({{0, 0, -1}, {0, 0, 1}});
    REQUIRE(hit);
    CHECK(hit->t == 1.0f);
    CHECK_FALSE(tree.closest_hit({{5, 5, -1}, {0, 0, 1}}));
}
