// raycast: renders an OFF scene through the BVH into a shaded PGM and a heatmap of the
// nodes visited per pixel, and prints the tree's Stats with build and render times; or many
// instances of the scene (--instances), or the scene animated with a refit per frame (--animate).

#include <exception>
#include <iostream>

#include <bvh/triangle.hpp>

#include "dispatch.hpp"
#include "raycast_options.hpp"

int main(int argc, char** argv) {
    raycast::Options options;
    try {
        options = raycast::parse_options(argc, argv);
    } catch (const examples::UsageError& e) {
        std::cerr << "raycast: " << e.what() << "\n(run 'raycast --help' for the options)\n";
        return 2;
    }
    if (options.help) {
        std::cout << raycast::usage;
        return 0;
    }
    try {
        if (options.instances != 0) {
            raycast::run_instances(options);
            return 0;
        }
        if (options.frames != 0) {
            raycast::run_animation(options);
            return 0;
        }
        examples::with_tree_type<bvh::Triangle>(options.scalar, options.split, options.leaf, [&](auto tree_tag) {
            raycast::run<typename decltype(tree_tag)::type>(options);
        });
    } catch (const std::exception& e) {
        std::cerr << "raycast: error: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
