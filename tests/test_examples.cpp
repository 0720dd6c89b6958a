// Unit tests of the example programs' building blocks (camera, PGM, command line, dispatch,
// heatmap scaling) and of the debug headers they use (traversal counting, OFF sketches).
// The programs themselves are run end to end by the ctest entries in examples/CMakeLists.txt.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh/debug/sketch.hpp>
#include <bvh/debug/traversal_cost.hpp>
#include <bvh/kernels.hpp>
#include <bvh/debug/tree_levels.hpp>
#include <bvh/io/off.hpp>
#include <bvh_support/scenes.hpp>

#include "../examples/camera.hpp"
#include "../examples/cli.hpp"
#include "../examples/dispatch.hpp"
#include "../examples/pgm.hpp"
#include "../examples/render.hpp"
#include "catch.hpp"

namespace {

using Vec = bvh::Vec3<double>;

// Projects p with the camera's own rays: finds the pixel coordinates (continuous, 0..size)
// by intersecting the image plane spanned by the rays of pixels (0,0), (1,0) and (0,1).
struct Projection {
    double x, y;
    bool in_front;
};
Projection project(const examples::Camera& camera, const Vec& p, std::size_t width, std::size_t height) {
    const Vec eye = camera.eye();
    const auto at = [&](std::size_t x, std::size_t y) { return Vec(camera.ray<double>(x, y, width, height).direction); };
    const Vec d00 = at(0, 0), d10 = at(1, 0), d01 = at(0, 1);
    // Directions scaled onto the plane at unit distance along the view axis.
    const Vec forward = glm::normalize(camera.target() - eye);
    const auto on_plane = [&](const Vec& d) { return d / glm::dot(d, forward); };
    const Vec o = on_plane(d00), dx = on_plane(d10) - o, dy = on_plane(d01) - o;
    const Vec q = p - eye;
    const double depth = glm::dot(q, forward);
    const Vec r = q / depth - o;
    return {glm::dot(r, dx) / glm::dot(dx, dx) + 0.5, glm::dot(r, dy) / glm::dot(dy, dy) + 0.5, depth > 0};
}

}  // namespace

TEST_CASE("camera: the centre ray looks at the target and rows run top to bottom", "[examples]") {
    const examples::Camera camera(Vec(1, 2, 3), Vec(-1, 0.5, 0), 50);
    const auto centre = camera.ray<double>(50, 50, 101, 101);
    const Vec towards = glm::normalize(camera.target() - camera.eye());
    CHECK(glm::length(centre.direction - towards) < 1e-12);
    CHECK(centre.origin == camera.eye());
    // Top row points higher (+y) than the bottom row; left column further left than the right.
    CHECK(camera.ray<double>(50, 0, 101, 101).direction.y > camera.ray<double>(50, 100, 101, 101).direction.y);
    const Vec right = glm::cross(towards, Vec(0, 1, 0));
    CHECK(glm::dot(camera.ray<double>(0, 50, 101, 101).direction, right) < 0);
    CHECK(glm::dot(camera.ray<double>(100, 50, 101, 101).direction, right) > 0);
    // The vertical field of view is the angle between the top and bottom edge rays.
    const auto top = camera.ray<double>(50, 0, 101, 1001), bottom = camera.ray<double>(50, 1000, 101, 1001);
    const double angle = std::acos(glm::dot(top.direction, bottom.direction)) * 180 / 3.14159265358979323846;
    CHECK(angle == Approx(50).epsilon(0.01));
}

TEST_CASE("camera: the default view keeps every corner of the bounds in the frame, tightly", "[examples]") {
    const bvh::Aabb<double> boxes[] = {{Vec(-1, -1, -1), Vec(1, 1, 1)},
                                       {Vec(-0.09, 0.03, -0.06), Vec(0.06, 0.19, 0.06)},
                                       {Vec(100, 0, 0), Vec(101, 20, 3)}};
    for (const auto& box : boxes)
        for (const auto& [width, height] : {std::pair<std::size_t, std::size_t>{800, 800}, {320, 200}, {200, 320}}) {
            const auto camera = examples::Camera::framing(box, double(width) / double(height));
            double margin = 1e300;
            for (int corner = 0; corner < 8; ++corner) {
                const Vec p(corner & 1 ? box.max.x : box.min.x, corner & 2 ? box.max.y : box.min.y,
                            corner & 4 ? box.max.z : box.min.z);
                const auto pixel = project(camera, p, width, height);
                REQUIRE(pixel.in_front);
                CHECK(pixel.x >= 0);
                CHECK(pixel.x <= double(width));
                CHECK(pixel.y >= 0);
                CHECK(pixel.y <= double(height));
                margin = std::min({margin, pixel.x, pixel.y, double(width) - pixel.x, double(height) - pixel.y});
            }
            // Tight: some corner comes within 5 % of the frame's edge.
            CHECK(margin < 0.05 * double(std::min(width, height)));
            // Seen from above, in front and to the right (+x, +y, +z of the centre).
            const Vec from = camera.eye() - box.center();
            CHECK((from.x > 0 && from.y > 0 && from.z > 0));
        }
}

TEST_CASE("camera: --camera text is parsed and bad text is rejected", "[examples]") {
    const auto camera = examples::Camera::parse("1,2,3, 4,5,6,20");
    CHECK(camera.eye() == Vec(1, 2, 3));
    CHECK(camera.target() == Vec(4, 5, 6));
    CHECK(camera.fov_degrees() == 20);
    CHECK(examples::Camera::parse(camera.to_string()).eye() == camera.eye());
    CHECK(examples::Camera::parse("0,0,1,0,0,0").fov_degrees() == 35);
    CHECK_THROWS_WITH(examples::Camera::parse("1,2,3"), Catch::Contains("got 3 numbers"));
    CHECK_THROWS_WITH(examples::Camera::parse("1,2,x,0,0,0"), Catch::Contains("'x' is not a number"));
    CHECK_THROWS_WITH(examples::Camera::parse("1,2,3e,0,0,0"), Catch::Contains("not a number"));
    CHECK_THROWS_WITH(examples::Camera::parse("0,0,0,0,0,0"), Catch::Contains("distinct"));
    CHECK_THROWS_WITH(examples::Camera::parse("0,0,1,0,0,0,180"), Catch::Contains("field of view"));
    // Looking straight down still gives a usable basis.
    const auto down = examples::Camera(Vec(0, 5, 0), Vec(0, 0, 0), 40).ray<double>(3, 3, 7, 7);
    CHECK(glm::length(down.direction - Vec(0, -1, 0)) < 1e-12);
}

TEST_CASE("pgm: write then read gives back the same pixels", "[examples]") {
    examples::GrayImage image(7, 3);
    for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = std::uint8_t(i * 37 + 10);
    const std::string path = "test_examples_roundtrip.pgm";
    examples::write_pgm(path, image);
    const auto back = examples::read_pgm(path);
    CHECK(back.width == 7);
    CHECK(back.height == 3);
    CHECK(back.pixels == image.pixels);
    {  // The header is exactly the binary P5 form.
        std::ifstream in(path, std::ios::binary);
        std::string header(11, '\0');
        in.read(&header[0], 11);
        CHECK(header == "P5\n7 3\n255\n");
    }
    std::remove(path.c_str());
    CHECK_THROWS_WITH(examples::write_pgm("no-such-directory/x.pgm", image), Catch::Contains("no-such-directory/x.pgm"));
}

TEST_CASE("cli: options, values, flags and their errors", "[examples]") {
    const char* argv[] = {"prog", "scene.off", "--leaf", "8", "--size=64x32", "--help"};
    const auto args = examples::split_arguments(6, argv, {"--leaf", "--size"}, {"--help"});
    CHECK(args.positional == std::vector<std::string>{"scene.off"});
    CHECK(args.get("--leaf", "") == "8");
    CHECK(args.get("--size", "") == "64x32");
    CHECK(args.get("--split", "sah") == "sah");
    CHECK(args.has("--help"));
    const char* unknown[] = {"prog", "--lead", "8"};
    CHECK_THROWS_WITH(examples::split_arguments(3, unknown, {"--leaf"}, {}), "unknown option '--lead'");
    const char* missing[] = {"prog", "--leaf"};
    CHECK_THROWS_WITH(examples::split_arguments(2, missing, {"--leaf"}, {}), Catch::Contains("needs a value"));
    CHECK(examples::parse_size("640x480") == std::pair<std::size_t, std::size_t>{640, 480});
    for (const char* bad : {"640", "0x10", "10x", "x10", "-5x5", "10x99999", "1.5x2"})
        CHECK_THROWS_AS(examples::parse_size(bad), examples::UsageError);
    CHECK(examples::parse_depth_range("2..5") == std::pair<std::size_t, std::size_t>{2, 5});
    CHECK(examples::parse_depth_range("3") == std::pair<std::size_t, std::size_t>{3, 3});
    CHECK_THROWS_AS(examples::parse_depth_range("5..2"), examples::UsageError);
    CHECK_THROWS_AS(examples::parse_count("12a", "--threads", 0, 64), examples::UsageError);
    CHECK_THROWS_AS(examples::parse_count("65", "--threads", 0, 64), examples::UsageError);
    CHECK(examples::parse_count("64", "--threads", 0, 64) == 64);
}

TEST_CASE("dispatch: every run-time choice reaches its own compile-time instance", "[examples]") {
    std::vector<std::string> seen;
    for (const char* split : {"midpoint", "median", "sah", "sweep"})
        for (const char* leaf : {"1", "2", "4", "8", "16"})
            for (const char* scalar : {"float", "double"}) {
                const auto choice = examples::parse_split(split);
                const std::size_t leaf_size = examples::parse_leaf(leaf);
                const auto scalar_choice = examples::parse_scalar(scalar);
                examples::with_tree_type<bvh::Triangle>(scalar_choice, choice, leaf_size, [&](auto tag) {
                    using Tree = typename decltype(tag)::type;
                    using T = typename Tree::Scalar;
                    CHECK(Tree::max_leaf_triangles == leaf_size);
                    CHECK(std::is_same_v<T, double> == (std::string(scalar) == "double"));
                    // Its policy is the named one, and the instance builds and keeps its leaf bound.
                    examples::with_split_policy(choice, [&](auto policy) {
                        using Policy = typename decltype(policy)::type;
                        CHECK(std::is_same_v<Tree, bvh::Bvh<bvh::Triangle<T>, Policy, Tree::max_leaf_triangles>>);
                    });
#ifndef BVH_TEST_FEW_CONFIGS
                    // Building all 40 trees here doubled this file's compile time; the few-config
                    // loop (make test) checks the mapping by type, the full matrix also builds.
                    const Tree tree(bvh_support::random_soup<T>(60, 7));
                    CHECK(tree.stats().max_leaf_size <= leaf_size);
#endif
                    seen.push_back(std::string(split) + leaf + scalar);
                });
            }
    std::sort(seen.begin(), seen.end());
    CHECK(std::unique(seen.begin(), seen.end()) == seen.end());
    CHECK(seen.size() == 40);
    CHECK_THROWS_WITH(examples::parse_split("sha"), Catch::Contains("unknown policy 'sha'"));
    CHECK_THROWS_AS(examples::parse_leaf("3"), examples::UsageError);
    CHECK_THROWS_AS(examples::parse_scalar("half"), examples::UsageError);
}

TEST_CASE("heatmap: the 99th percentile is white and scaling is linear below it", "[examples]") {
    std::vector<std::uint32_t> values(200);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = std::uint32_t((i * 7919) % 200);  // 0..199 shuffled
    // Nearest rank: the smallest value with at least 99 % of the values at or below it.
    std::vector<std::uint32_t> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    CHECK(examples::percentile(values, 99) == sorted[197]);
    CHECK(examples::percentile(values, 100) == sorted.back());
    CHECK(examples::percentile(values, 0) == sorted.front());
    CHECK(examples::percentile({}, 99) == 0);

    examples::CostRender cost{4, 1, {0, 50, 100, 400}, 0};
    const auto image = examples::heatmap(cost, 100);
    CHECK(image.pixels == std::vector<std::uint8_t>{0, 128, 255, 255});
}

TEST_CASE("closest_hit_counted answers as closest_hit and counts the nodes it visits", "[examples][debug]") {
    const auto triangles = bvh_support::random_soup<float>(500, 3);
    using Tree = bvh::Bvh<bvh::Triangle<float>>;
    const Tree tree(triangles);
    const auto& nodes = tree.traversal_nodes();
    const auto rays = bvh_support::random_rays(tree.bounds(), 300, 11);
    std::size_t hits = 0;
    for (const auto& ray : rays) {
        const auto expected = tree.closest_hit(ray);
        const auto counted = bvh::debug::closest_hit_counted(tree, ray);
        REQUIRE(counted.hit.has_value() == expected.has_value());
        if (expected) {
            ++hits;
            CHECK(counted.hit->primitive == expected->primitive);
            CHECK(counted.hit->t == expected->t);
            CHECK(counted.primitives_tested >= 1);
        }
        // The root is always visited, and no node twice.
        CHECK(counted.nodes_visited >= 1);
        CHECK(counted.nodes_visited <= nodes.size());
        CHECK(counted.leaves_visited * Tree::max_leaf_triangles >= counted.primitives_tested);
        // An independent count, with the tree's own node test: every node the ray enters, walked
        // without pruning, is an upper bound (closest_hit prunes with the hit distance).
        std::size_t unpruned = 0;
        std::vector<std::uint32_t> stack{0};
        while (!stack.empty()) {
            const auto& node = nodes[stack.back()];
            stack.pop_back();
            ++unpruned;
            alignas(64) float entry[Tree::width];
            const unsigned entered = bvh::detail::with_kernels(tree.isa(), [&](auto set) {
                return decltype(set)::intersect_node(ray, ray.tmax, node, entry);
            });
            for (int lane = 0; lane < Tree::width; ++lane)
                if ((entered >> lane & 1u) && !node.is_leaf(lane)) stack.push_back(node.index[lane]);
        }
        CHECK(counted.nodes_visited <= unpruned);
        // A visitor that never shortens the ray is offered every used lane of every node entered
        // (BoxRay's test): count them independently.
        struct Unpruned {
            bvh::BoxRay<float> box_ray;
            std::size_t tests = 0;
            bool enter(const bvh::Aabb<float>& box, float& key) {
                ++tests;
                return box_ray.intersect(box, key);
            }
            float cutoff() const { return std::numeric_limits<float>::infinity(); }
            bool leaf(const bvh::Triangle<float>&, std::uint32_t) { return false; }
        } walk{bvh::BoxRay<float>(ray)};
        tree.traverse_nodes(walk);
        std::size_t lanes = 0;
        const bvh::BoxRay<float> box_ray(ray);
        for (std::vector<std::uint32_t> todo{0}; !todo.empty();) {
            const auto& node = nodes[todo.back()];
            todo.pop_back();
            for (int lane = 0; lane < Tree::width; ++lane) {
                if (!node.used(lane)) continue;
                ++lanes;
                float entry = 0;
                if (box_ray.intersect(node.box(lane), entry) && !node.is_leaf(lane)) todo.push_back(node.index[lane]);
            }
        }
        CHECK(walk.tests == lanes);
    }
    CHECK(hits > 5);  // some rays do reach the scene (19 of 300 with this seed)
    // A ray that misses every child of the root costs one node; an invalid ray costs none.
    const auto box = tree.bounds();
    const auto away = bvh::debug::closest_hit_counted(tree, {box.max + bvh::Vec3<float>(1), {1, 0, 0}});
    CHECK(away.nodes_visited == 1);
    CHECK_FALSE(away.hit);
    CHECK(bvh::debug::closest_hit_counted(tree, {box.center(), {0, 0, 0}}).nodes_visited == 0);
}

TEST_CASE("sketch: boxes are 6 outward quads on the box's corners and the OFF reads back", "[examples][debug]") {
    bvh::debug::Sketch<double> sketch;
    const bvh::Aabb<double> box{Vec(-1, 2, 3), Vec(4, 5, 7)};
    sketch.add_box(box, {1, 2, 3});
    REQUIRE(sketch.faces.size() == 6);
    REQUIRE(sketch.vertices.size() == 8);
    for (const auto& v : sketch.vertices)
        for (int axis = 0; axis < 3; ++axis) CHECK((v[axis] == box.min[axis] || v[axis] == box.max[axis]));
    for (const auto& quad : sketch.faces) {
        REQUIRE(quad.size() == 4);
        const Vec a = sketch.vertices[quad[0]], b = sketch.vertices[quad[1]], c = sketch.vertices[quad[2]];
        const Vec d = sketch.vertices[quad[3]];
        const Vec face_centre = (a + b + c + d) / 4.0;
        const Vec normal = glm::cross(b - a, c - a);
        CHECK(glm::dot(normal, face_centre - box.center()) > 0);           // outward
        CHECK(glm::dot(glm::cross(c - a, d - a), normal) > 0);             // planar, convex, same winding
    }
    sketch.add_box(bvh::Aabb<double>{}, {});  // empty: nothing
    CHECK(sketch.faces.size() == 6);
    sketch.add_segment(Vec(0, 0, 0), Vec(0, 0, 10), 0.5, {9, 9, 9});
    CHECK(sketch.faces.size() == 8);
    sketch.add_segment(Vec(1, 1, 1), Vec(1, 1, 1), 0.5, {});  // zero length: nothing
    CHECK(sketch.faces.size() == 8);
    const bvh::Vec3<double> p(0.1, 0.30000000000000004, -0.0);
    sketch.add_triangles({{p, Vec(1, 0, 0), Vec(0, 1e-300, 0)}}, {});

    std::stringstream text;
    bvh::debug::write_off(text, sketch);
    CHECK(text.str().find("4 0 4 6 2 1 2 3\n") != std::string::npos);  // face, then its colour
    const auto mesh = bvh::io::read_off<double>(text);
    CHECK(mesh.vertices == sketch.vertices);  // max_digits10: exact
    CHECK(mesh.faces.size() == 6 * 2 + 2 * 2 + 1);
}

TEST_CASE("tree levels: the chosen depths, each node once, as boxes in a Mesh", "[examples][debug]") {
    const auto triangles = bvh_support::random_soup<float>(300, 5);
    const bvh::Bvh<bvh::Triangle<float>, bvh::MedianSplit, 2> tree(triangles);
    // Reference depths from the layout: children of node i are at index, index + 1.
    std::vector<std::size_t> depth(tree.nodes().size(), 0);
    for (std::size_t i = 0; i < tree.nodes().size(); ++i)
        if (!tree.nodes()[i].is_leaf())
            depth[tree.nodes()[i].index] = depth[tree.nodes()[i].index + 1] = depth[i] + 1;
    const std::size_t max_depth = tree.stats().max_depth;
    for (const auto& [first, last] : {std::pair<std::size_t, std::size_t>{0, 0}, {0, 3}, {2, 4}, {0, max_depth}, {max_depth + 1, 64}}) {
        std::size_t expected = 0;
        for (std::size_t d : depth) expected += d >= first && d <= last;
        std::size_t visited = 0;
        bvh::debug::for_each_node_at_depths(tree, first, last, [&](const auto& node, std::size_t d) {
            const std::size_t index = std::size_t(&node - tree.nodes().data());
            CHECK(depth[index] == d);
            ++visited;
        });
        CHECK(visited == expected);
        bvh::Mesh<float> mesh;
        bvh::debug::add_aabbs_to_mesh(mesh, tree, first, last);
        CHECK(mesh.vertices.size() == 8 * expected);
        CHECK(mesh.faces.size() == 12 * expected);
    }
    // Every node of the whole range, once.
    std::size_t all = 0;
    bvh::debug::for_each_node_at_depths(tree, 0, 64, [&](const auto&, std::size_t) { ++all; });
    CHECK(all == tree.nodes().size());
}
