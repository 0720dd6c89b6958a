// A tree built from an indexed mesh is the tree built from its triangles, without the vector of
// triangles: the same nodes, leaf order and packs, the same answers; refit from moved vertices
// likewise; bad indices are named.

#include <stdexcept>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh/mesh.hpp>

#include "test_support.hpp"

namespace {

/// A mesh whose vertices are shared by several faces: a grid of `side` x `side` quads.
bvh::Mesh<float> grid_mesh(std::uint32_t side) {
    bvh::Mesh<float> mesh;
    bvh_support::Random random(3);
    for (std::uint32_t y = 0; y <= side; ++y)
        for (std::uint32_t x = 0; x <= side; ++x)
            mesh.vertices.push_back({float(x), float(y), float(random.uniform(-0.5, 0.5))});
    for (std::uint32_t y = 0; y < side; ++y)
        for (std::uint32_t x = 0; x < side; ++x) {
            const std::uint32_t a = y * (side + 1) + x, b = a + 1, c = a + side + 1, d = c + 1;
            mesh.faces.push_back({a, b, d});
            mesh.faces.push_back({a, d, c});
        }
    return mesh;
}

template <class Tree>
bool same_packs(const Tree& a, const Tree& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (!test::same_primitive(a.primitives()[i], b.primitives()[i])) return false;
    return true;
}

}  // namespace

TEST_CASE("a tree built from an indexed mesh is the tree built from its triangles", "[mesh]") {
    bvh::Mesh<float> mesh = grid_mesh(40);
    const bvh::Bvh<bvh::Triangle<float>> from_mesh(mesh), from_triangles(bvh::triangles(mesh));
    CHECK(test::same_tree(from_mesh, from_triangles));
    CHECK(same_packs(from_mesh, from_triangles));
    const auto scene = test::make_scene("grid mesh", bvh::triangles(mesh), 2000, 60, 5);
    test::check_queries(from_mesh, *scene, "built from the mesh");

    // The tree keeps no pointer into the mesh: changing or freeing it changes no answer.
    bvh::Bvh<bvh::Triangle<float>> kept(mesh);
    for (auto& v : mesh.vertices) v.z += 10;
    test::check_queries(kept, *scene, "after the mesh changed");
    bvh::Mesh<float>().vertices.swap(mesh.vertices);
    test::check_queries(kept, *scene, "after the mesh's vertices were freed");
}

TEST_CASE("refit and rebuild from a mesh's moved vertices", "[mesh][refit]") {
    const bvh::Mesh<float> rest = grid_mesh(30);
    bvh::Mesh<float> moved = rest;
    for (auto& v : moved.vertices) v = {v.x + 0.3f * v.y, v.y, v.z + 0.05f * v.x * v.x};
    bvh::Bvh<bvh::Triangle<float>> tree(rest), reference(bvh::triangles(rest));
    tree.refit(moved);
    reference.refit(bvh::triangles(moved));
    CHECK(test::same_tree(tree, reference));
    CHECK(same_packs(tree, reference));
    const auto scene = test::make_scene("moved grid mesh", bvh::triangles(moved), 2000, 60, 6);
    test::check_queries(tree, *scene, "refitted from the mesh");

    tree.rebuild(moved);
    CHECK(test::same_tree(tree, bvh::Bvh<bvh::Triangle<float>>(bvh::triangles(moved))));
}

TEST_CASE("a mesh face that names a missing vertex is reported, and the tree stays", "[mesh]") {
    bvh::Mesh<float> mesh = grid_mesh(4);
    bvh::Mesh<float> bad = mesh;
    bad.faces[7][1] = 999;
    CHECK_THROWS_AS(bvh::Bvh<bvh::Triangle<float>>(bad), std::out_of_range);
    CHECK_THROWS_WITH(bvh::Bvh<bvh::Triangle<float>>(bad),
                      Catch::Contains("face 7 refers to vertex 999 but the mesh has 25 vertices"));
    bvh::Bvh<bvh::Triangle<float>> tree(mesh);
    const bvh::Bvh<bvh::Triangle<float>> before = tree;
    CHECK_THROWS_AS(tree.refit(bad), std::out_of_range);
    CHECK_THROWS_AS(tree.rebuild(bad), std::out_of_range);
    CHECK(test::same_tree(tree, before));
    bad.faces.pop_back();
    bad.faces[7][1] = 1;
    CHECK_THROWS_WITH(tree.refit(bad), Catch::Contains("31 primitives, but the tree holds 32"));
}
