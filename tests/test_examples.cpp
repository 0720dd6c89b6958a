// Unit tests of the example programs' building blocks (camera, PGM, command line, dispatch,
// heatmap scaling, the instanced and animated scenes) and of the debug headers they use
// (traversal counting, OFF sketches).
// The programs themselves are run end to end by the ctest entries in examples/CMakeLists.txt.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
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
#include "../examples/scenes.hpp"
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

namespace {

/// A closed, lopsided blob (an icosphere stretched, sheared and lifted), so that turns and
/// scales of its instances show in the image and a wrong transform cannot go unseen.
bvh::Mesh<float> blob() {
    const auto sphere = bvh_support::icosphere_mesh<float>(2);
    bvh::Mesh<float> mesh;
    for (const auto& v : sphere.vertices)
        mesh.vertices.push_back({0.6f * v.x + 0.25f * v.y * v.y, 1.3f * v.y + 0.4f, 0.8f * v.z + 0.2f * v.x});
    for (const auto& f : sphere.faces) mesh.faces.push_back({f[0], f[1], f[2]});
    return mesh;
}

using SceneTree = bvh::Bvh<bvh::Triangle<float>>;
using SceneTop = bvh::Bvh<bvh::Instance<SceneTree>>;
using Wide = long double;
using WideVec = glm::vec<3, Wide>;

/// The brute force's answer for one ray: the nearest triangle whose barycentrics all clear
/// `margin`, or nothing; `ambiguous` when a triangle within the margin of an edge, or a
/// second triangle at nearly the same distance, could change the answer.
struct BruteHit {
    std::optional<std::size_t> triangle;
    Wide t = std::numeric_limits<Wide>::infinity();
    bool ambiguous = false;
};

BruteHit brute_closest(const std::vector<std::array<WideVec, 3>>& triangles, const WideVec& o, const WideVec& d) {
    constexpr Wide margin = 1e-5L;
    struct Candidate {
        Wide t;
        bool clear;
    };
    std::vector<std::pair<Candidate, std::size_t>> candidates;
    for (std::size_t i = 0; i < triangles.size(); ++i) {
        const auto& [a, b, c] = triangles[i];
        // Moller-Trumbore: barycentrics (1 - u - v, u, v) and t, no early exit on the edge.
        const WideVec e1 = b - a, e2 = c - a, p = glm::cross(d, e2);
        const Wide det = glm::dot(e1, p);
        if (det == 0) continue;
        const WideVec s = o - a, q = glm::cross(s, e1);
        const Wide u = glm::dot(s, p) / det, v = glm::dot(d, q) / det, t = glm::dot(e2, q) / det;
        const Wide lowest = std::min({u, v, 1 - u - v});
        if (t <= 0 || lowest < -margin) continue;
        candidates.push_back({{t, lowest > margin}, i});
    }
    BruteHit result;
    for (const auto& [candidate, i] : candidates)
        if (candidate.clear && candidate.t < result.t) result.t = candidate.t, result.triangle = i;
    for (const auto& [candidate, i] : candidates)
        if (i != result.triangle && candidate.t < result.t * (1 + 1e-5L)) result.ambiguous = true;
    return result;
}

}  // namespace

TEST_CASE("scenes: one instance under the identity renders as its plain tree, bit for bit",
          "[examples][raycast-scenes]") {
    const SceneTree tree(blob());
    const std::vector<bvh::Instance<SceneTree>> one = {{&tree, glm::mat4(1.0f), 0}};
    const SceneTop top(one);
    const auto box = tree.bounds();
    const auto camera = examples::Camera::framing({Vec(box.min), Vec(box.max)}, 48.0 / 36);
    const auto plain = examples::render_shaded(tree, camera, 48, 36, 2);
    const auto instanced = examples::render_shaded(top, camera, 48, 36, 2);
    CHECK(plain.hits > 48 * 36 / 8);  // the blob fills a good part of the frame, not all of it
    CHECK(plain.hits < 48 * 36);
    CHECK(instanced.hits == plain.hits);
    CHECK(instanced.image.pixels == plain.image.pixels);
}

TEST_CASE("scenes: placed instances stand on the ground plane, turned about +y and scaled 0.75..1.25",
          "[examples][raycast-scenes]") {
    const SceneTree tree(blob());
    const auto placements = examples::instance_placements(tree.bounds(), 10);
    REQUIRE(placements.size() == 10);
    CHECK(examples::instance_placements(tree.bounds(), 10) == placements);  // deterministic
    const double size = double(glm::length(tree.bounds().extent()));
    for (std::size_t i = 0; i < placements.size(); ++i) {
        const glm::mat4& m = placements[i];
        const double scale = double(m[1][1]);
        CHECK(scale >= 0.75);
        CHECK(scale <= 1.25);
        // The y axis stays vertical with the instance's scale; x and z turn in the ground plane.
        CHECK(m[0][1] == 0);
        CHECK(m[2][1] == 0);
        CHECK(m[1][0] == 0);
        CHECK(m[1][2] == 0);
        CHECK(std::hypot(double(m[0][0]), double(m[0][2])) == Approx(scale).epsilon(1e-6));
        const bvh::Instance<SceneTree> instance{&tree, m, 0};
        CHECK(std::abs(double(instance.bounds().min.y)) < 1e-5 * size);  // on y = 0
        // Distinct cells: no two instances share a centre.
        for (std::size_t j = 0; j < i; ++j)
            CHECK(glm::length(glm::vec3(placements[j][3]) - glm::vec3(m[3])) > 0.5 * size);
    }
}

TEST_CASE("scenes: the instanced render agrees with a brute force over the world-space triangles",
          "[examples][raycast-scenes]") {
    const bvh::Mesh<float> mesh = blob();
    const SceneTree tree(mesh);
    const auto placements = examples::instance_placements(tree.bounds(), 5);
    std::vector<bvh::Instance<SceneTree>> instances;
    for (std::size_t i = 0; i < placements.size(); ++i) instances.push_back({&tree, placements[i], std::uint32_t(i)});
    const SceneTop top(instances);
    // Every instance's triangles in world space, in long double: instance i, face f at i * faces + f.
    std::vector<std::array<WideVec, 3>> world;
    for (const auto& m : placements)
        for (const auto& face : mesh.faces) {
            std::array<WideVec, 3> triangle;
            for (int k = 0; k < 3; ++k) {
                const auto& v = mesh.vertices[face[std::size_t(k)]];
                for (int r = 0; r < 3; ++r)
                    triangle[std::size_t(k)][r] =
                        Wide(m[0][r]) * v.x + Wide(m[1][r]) * v.y + Wide(m[2][r]) * v.z + Wide(m[3][r]);
            }
            world.push_back(triangle);
        }
    const std::size_t width = 40, height = 30;
    const auto box = top.bounds();
    const auto camera = examples::Camera::framing({Vec(box.min), Vec(box.max)}, double(width) / double(height));
    const auto shaded = examples::render_shaded(top, camera, width, height, 2);
    std::size_t checked_hits = 0, checked_misses = 0, skipped = 0;
    std::vector<bool> seen(placements.size(), false);
    for (std::size_t y = 0; y < height; ++y)
        for (std::size_t x = 0; x < width; ++x) {
            const bvh::Ray<float> ray = camera.ray<float>(x, y, width, height);
            const WideVec o(ray.origin), d(ray.direction);
            const BruteHit expected = brute_closest(world, o, d);
            if (expected.ambiguous) {
                ++skipped;
                continue;
            }
            const auto hit = top.closest_hit(ray);
            const int pixel = shaded.image.at(x, y);
            if (!expected.triangle) {
                ++checked_misses;
                CHECK_FALSE(hit);
                CHECK(pixel == examples::background_grey);
                continue;
            }
            ++checked_hits;
            const std::size_t instance = *expected.triangle / mesh.faces.size(),
                              face = *expected.triangle % mesh.faces.size();
            seen[instance] = true;
            REQUIRE(hit);
            CHECK(hit->instance == instance);
            CHECK(hit->primitive == face);
            CHECK(std::abs(Wide(hit->t) - expected.t) <= 1e-5L * expected.t);
            // The grey of the world-space normal, from the world triangle's own edges.
            const auto& [a, b, c] = world[*expected.triangle];
            const WideVec n = glm::cross(b - a, c - a);
            const int grey = examples::shade(examples::facing(Vec(n), Vec(ray.direction)));
            CHECK(std::abs(pixel - grey) <= 1);
        }
    CHECK(skipped <= width * height / 20);
    CHECK(checked_hits > width * height / 10);
    CHECK(checked_misses > width * height / 10);
    CHECK(std::count(seen.begin(), seen.end(), true) >= 4);  // the check sees most instances
}

TEST_CASE("scenes: animation frame 0 is the rest mesh, and a refitted frame renders as a tree built on it",
          "[examples][raycast-scenes]") {
    const bvh::Mesh<float> rest = blob();
    const bvh::Aabb<float> rest_box = examples::mesh_bounds(rest);
    CHECK(examples::Wave::at(rest, rest_box, 0).vertices == rest.vertices);
    SceneTree tree(rest);
    const std::size_t width = 40, height = 30;
    const auto reach = examples::Wave::reach(rest_box);
    const auto camera = examples::Camera::framing({Vec(reach.min), Vec(reach.max)}, double(width) / double(height));
    const auto plain = examples::render_shaded(tree, camera, width, height, 2);
    CHECK(plain.hits > width * height / 10);
    for (const std::size_t frame : {0, 5, 16, 27}) {
        const bvh::Mesh<float> moved = examples::Wave::at(rest, rest_box, frame);
        tree.refit(moved);
        const auto refitted = examples::render_shaded(tree, camera, width, height, 2);
        const SceneTree fresh(moved);
        CHECK(refitted.image.pixels == examples::render_shaded(fresh, camera, width, height, 1).image.pixels);
        if (frame == 0) CHECK(refitted.image.pixels == plain.image.pixels);
        // The wave moves vertices sideways only, within its amplitude and the camera's reach.
        const double amplitude = examples::Wave::amplitude(rest_box, frame);
        double farthest = 0;
        for (std::size_t i = 0; i < rest.vertices.size(); ++i) {
            const auto& from = rest.vertices[i];
            const auto& to = moved.vertices[i];
            CHECK(to.y == from.y);
            farthest =
                std::max(farthest, std::hypot(double(to.x) - double(from.x), 2 * (double(to.z) - double(from.z))));
            CHECK(reach.contains(bvh::Aabb<float>::of_point(to)));
        }
        CHECK(farthest <= amplitude * (1 + 1e-6) + 1e-6);
        if (frame >= 16) {
            CHECK(farthest > 0.9 * amplitude);  // the top vertices sway by the full amplitude
            CHECK(refitted.image.pixels != plain.image.pixels);
        }
    }
}

TEST_CASE("scenes: --animate's frame files", "[examples][raycast-scenes]") {
    CHECK(examples::frame_path("out/wave.pgm", 7) == "out/wave-007.pgm");
    CHECK(examples::frame_path("wave", 12) == "wave-012.pgm");
    CHECK(examples::frame_path("w.pgm", 1234) == "w-1234.pgm");
    CHECK(examples::frame_path(".pgm", 0) == "-000.pgm");
}
