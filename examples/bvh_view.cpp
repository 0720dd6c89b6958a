// bvh-view: writes the boxes of chosen tree levels and a grid of camera rays as OFF files
// that MeshLab opens beside the scene, to see how a split policy partitions a mesh.

#include <algorithm>
#include <cstddef>
#include <exception>
#include <iostream>
#include <string>
#include <tuple>

#include <glm/geometric.hpp>

#include <bvh/bvh.hpp>
#include <bvh/debug/sketch.hpp>
#include <bvh/debug/tree_levels.hpp>
#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>

#include "camera.hpp"
#include "cli.hpp"
#include "dispatch.hpp"

#ifndef BVH_DEFAULT_SCENE
#define BVH_DEFAULT_SCENE "scenes/stanford-bunny.off"
#endif

namespace {

constexpr const char* usage = R"(usage: bvh-view [scene.off] [options]
Writes PREFIX-boxes.off (the boxes of tree levels, coloured by depth) and PREFIX-rays.off
(a grid of camera rays, each ending where it hits the scene) for MeshLab. Open them together
with scene.off and show the boxes as wireframe.
  --split midpoint|median|sah|sweep  split policy (default sah)
  --leaf 1|2|4|8|16                  most triangles per leaf (default 4)
  --depth A..B                       tree levels to draw, root = 0 (default 0..3)
  --rays N                           an N x N grid of rays, 0 = none (default 8)
  --camera ex,ey,ez,tx,ty,tz[,fov]   where the rays come from (default: raycast's 3/4 view)
  --out PREFIX                       output prefix (default bvh-view)
  --help                             this text
)";

struct Options {
    std::string scene = BVH_DEFAULT_SCENE;
    examples::SplitChoice split = examples::SplitChoice::sah;
    std::size_t leaf = 4;
    std::size_t first_depth = 0, last_depth = 3;
    std::size_t rays = 8;
    std::string camera;
    std::string prefix = "bvh-view";
    bool help = false;
};

Options parse_options(int argc, const char* const* argv) {
    const auto args =
        examples::split_arguments(argc, argv, {"--split", "--leaf", "--depth", "--rays", "--camera", "--out"}, {"--help"});
    Options options;
    options.help = args.has("--help");
    if (args.positional.size() > 1)
        throw examples::UsageError("more than one scene given ('" + args.positional[1] + "')");
    if (!args.positional.empty()) options.scene = args.positional[0];
    options.split = examples::parse_split(args.get("--split", "sah"));
    options.leaf = examples::parse_leaf(args.get("--leaf", "4"));
    std::tie(options.first_depth, options.last_depth) = examples::parse_depth_range(args.get("--depth", "0..3"));
    options.rays = examples::parse_count(args.get("--rays", "8"), "--rays", 0, 1000);
    options.camera = args.get("--camera", "");
    options.prefix = args.get("--out", options.prefix);
    if (options.prefix.empty()) throw examples::UsageError("--out needs a prefix");
    try {
        if (!options.camera.empty()) examples::Camera::parse(options.camera);
    } catch (const std::invalid_argument& e) {
        throw examples::UsageError(e.what());
    }
    return options;
}

template <class Tree>
void run(const Options& options) {
    using T = float;
    const auto triangles = bvh::triangles(bvh::io::load_off<T>(options.scene));
    const Tree tree(triangles);
    std::cout << "scene  " << options.scene << ": " << triangles.size() << " triangles, split "
              << examples::to_string(options.split) << ", leaf <= " << Tree::max_leaf_triangles << ", depth "
              << tree.stats().max_depth << "\n";

    bvh::debug::Sketch<T> boxes;
    bvh::debug::add_tree_levels(boxes, tree, options.first_depth, options.last_depth);
    const std::string boxes_path = options.prefix + "-boxes.off";
    bvh::debug::save_off(boxes_path, boxes);
    std::cout << "boxes  " << boxes_path << ": " << boxes.faces.size() / 6 << " boxes of depth " << options.first_depth
              << ".." << options.last_depth << "\n";

    const auto bounds = tree.bounds();
    const bvh::Aabb<double> box{bvh::Vec3<double>(bounds.min), bvh::Vec3<double>(bounds.max)};
    const examples::Camera camera =
        options.camera.empty() ? examples::Camera::framing(box, 1.0) : examples::Camera::parse(options.camera);
    // Rays are drawn as ribbons 1/500 of the scene's size wide; misses end beyond the scene.
    const double scene_size = box.empty() ? 1.0 : glm::length(box.extent());
    const T width = T(scene_size / 500);
    const double miss_length = glm::length(camera.eye() - camera.target()) + scene_size;
    bvh::debug::Sketch<T> rays;
    std::size_t hits = 0;
    for (std::size_t y = 0; y < options.rays; ++y)
        for (std::size_t x = 0; x < options.rays; ++x) {
            const auto ray = camera.ray<T>(x, y, options.rays, options.rays);
            const auto hit = tree.closest_hit(ray);
            hits += hit.has_value();
            const T length = hit ? hit->t : T(miss_length);
            rays.add_segment(ray.origin, ray.origin + length * ray.direction, width,
                             hit ? bvh::debug::Colour{250, 220, 40} : bvh::debug::Colour{90, 90, 90});
        }
    const std::string rays_path = options.prefix + "-rays.off";
    bvh::debug::save_off(rays_path, rays);
    std::cout << "rays   " << rays_path << ": " << options.rays * options.rays << " rays from " << camera.to_string()
              << ", " << hits << " hit (yellow), misses grey\n";
}

}  // namespace

int main(int argc, char** argv) {
    Options options;
    try {
        options = parse_options(argc, argv);
    } catch (const examples::UsageError& e) {
        std::cerr << "bvh-view: " << e.what() << "\n(run 'bvh-view --help' for the options)\n";
        return 2;
    }
    if (options.help) {
        std::cout << usage;
        return 0;
    }
    try {
        examples::with_split_policy(options.split, [&](auto policy_tag) {
            using Policy = typename decltype(policy_tag)::type;
            examples::with_leaf_size(options.leaf, [&](auto leaf_size) {
                run<bvh::Bvh<bvh::Triangle<float>, Policy, decltype(leaf_size)::value>>(options);
            });
        });
    } catch (const std::exception& e) {
        std::cerr << "bvh-view: error: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
