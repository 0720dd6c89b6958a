// Hits name input indices, and primitive(id) maps them back to the input primitive, while
// leaf_primitives() (= primitives()) is in leaf order: indexing it with a hit's id is the trap
// that primitive(id) exists to avoid.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <vector>

#include <bvh/bvh.hpp>

#include "bvh_support/scenes.hpp"
#include "catch.hpp"
#include "test_support.hpp"

TEMPLATE_TEST_CASE("primitive(hit->primitive) is the input triangle the brute force hits", "[ids][queries]", float,
                   double) {
    using T = TestType;
    for (const char* name : test::generated_scene_names) {
        const auto& scene = test::generated_scene<T>(name);
        INFO(name);
        const bvh::Bvh<bvh::Triangle<T>> tree(scene.triangles);
        std::size_t hits = 0, wrong_hit = 0, wrong_lookup = 0, leaf_order_differs = 0;
        for (std::size_t r = 0; r < scene.rays.size(); ++r) {
            const auto& ref = scene.closest[r];
            const auto hit = tree.closest_hit(scene.rays[r]);
            // Only unambiguous rays name one primitive: the reference's (long double) and ours agree.
            if (!ref.hit || !hit || !(ref.margin() > scene.tolerance)) continue;
            ++hits;
            if (hit->primitive != ref.primitive) ++wrong_hit;
            if (!test::same_primitive(tree.primitive(hit->primitive), scene.triangles[ref.primitive])) ++wrong_lookup;
            if (!test::same_primitive(tree.leaf_primitives()[hit->primitive], scene.triangles[ref.primitive]))
                ++leaf_order_differs;
        }
        CHECK(hits > scene.rays.size() / 10);  // a tenth of the rays hit unambiguously
        CHECK(wrong_hit == 0);
        CHECK(wrong_lookup == 0);
        // The trap is real on these scenes: the leaf order is not the input order.
        CHECK(leaf_order_differs > hits / 2);
        // Every id, not only the hit ones.
        std::size_t wrong_id = 0;
        for (std::uint32_t id = 0; id < scene.triangles.size(); ++id)
            wrong_id += !test::same_primitive(tree.primitive(id), scene.triangles[id]);
        CHECK(wrong_id == 0);
        // leaf_primitives()[i] and primitives()[i] (the contract's name of the same view) are the
        // input primitive original_index(i).
        std::size_t wrong_leaf = 0;
        for (std::size_t i = 0; i < tree.size(); ++i) {
            const auto& input = scene.triangles[tree.original_index(i)];
            wrong_leaf += !test::same_primitive(tree.leaf_primitives()[i], input) ||
                          !test::same_primitive(tree.primitives()[i], input);
        }
        CHECK(wrong_leaf == 0);
    }
}

TEST_CASE("primitive(id) rejects an id past the end and counts its map in memory_bytes", "[ids]") {
    const auto triangles = bvh_support::random_soup<float>(300, 5);
    bvh::Bvh<bvh::Triangle<float>> tree(triangles);
    const std::size_t before = tree.stats().memory_bytes;
    CHECK(test::same_primitive(tree.primitive(299), triangles[299]));
    CHECK(tree.stats().memory_bytes >= before + 300 * sizeof(std::uint32_t));
    CHECK_THROWS_AS(tree.primitive(300), std::out_of_range);
    // A rebuild drops the map of the old tree: ids name the new input.
    const auto other = bvh_support::random_soup<float>(100, 6);
    tree.rebuild(other);
    CHECK(test::same_primitive(tree.primitive(99), other[99]));
    CHECK_THROWS_AS(tree.primitive(100), std::out_of_range);
    // Copies and moves keep answering for the same ids.
    const bvh::Bvh<bvh::Triangle<float>> copy = tree;
    const bvh::Bvh<bvh::Triangle<float>> moved = std::move(tree);
    std::size_t wrong = 0;
    for (std::uint32_t id = 0; id < other.size(); ++id)
        wrong += !test::same_primitive(copy.primitive(id), other[id]) || !test::same_primitive(moved.primitive(id), other[id]);
    CHECK(wrong == 0);
    CHECK_THROWS_AS(bvh::Bvh<bvh::Triangle<float>>().primitive(0), std::out_of_range);
}
