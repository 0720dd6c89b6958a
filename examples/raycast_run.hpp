#pragma once
/// \file raycast_run.hpp
/// The body of raycast for one tree type: load, build, render, print. Included only by the
/// generated files that instantiate it, so each instance compiles once.

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>

#include "camera.hpp"
#include "pgm.hpp"
#include "raycast_options.hpp"
#include "render.hpp"

namespace raycast {

inline double milliseconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

/// Reads the scene and prints its "scene" line.
template <class T>
bvh::Mesh<T> load_scene(const Options& options) {
    const auto start = std::chrono::steady_clock::now();
    bvh::Mesh<T> mesh = bvh::io::load_off<T>(options.scene);
    std::cout << "scene    " << options.scene << ": " << mesh.vertices.size() << " vertices, " << mesh.faces.size()
              << " triangles (read in " << std::fixed << std::setprecision(1) << milliseconds_since(start) << " ms)\n";
    return mesh;
}

/// --threads, 0 meaning every hardware thread.
inline std::size_t thread_count(const Options& options) {
    return options.threads != 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
}

/// --camera, or a view framing `box`.
template <class T>
examples::Camera camera_for(const Options& options, const bvh::Aabb<T>& box) {
    const double aspect = double(options.width) / double(options.height);
    return options.camera.empty()
               ? examples::Camera::framing({bvh::Vec3<double>(box.min), bvh::Vec3<double>(box.max)}, aspect)
               : examples::Camera::parse(options.camera);
}

/// Everything after option parsing, for one concrete tree type.
template <class Tree>
void run(const Options& options) {
    using T = typename Tree::Scalar;
    const bvh::Mesh<T> mesh = load_scene<T>(options);

    bvh::BuildOptions build_options;
    build_options.threads = options.threads;
    const auto build_start = std::chrono::steady_clock::now();
    const Tree tree(mesh, build_options);  // from the indexed mesh; hits map back with tree.primitive(id)
    const double build_ms = milliseconds_since(build_start);

    const std::size_t threads = thread_count(options);
    std::cout << "tree     split " << examples::to_string(options.split) << ", leaf <= " << Tree::max_leaf_triangles
              << ", " << (sizeof(T) == 4 ? "float" : "double") << ", " << threads << " thread(s)\n"
              << tree.stats() << "\n"
              << "build    " << build_ms << " ms\n";

    const examples::Camera camera = camera_for(options, tree.bounds());
    std::cout << "camera   " << camera.to_string() << "\n";

    const auto shaded = examples::render_shaded(tree, camera, options.width, options.height, threads);
    const double rays = double(options.width * options.height);
    std::cout << "render   " << options.width << "x" << options.height << " in " << shaded.seconds * 1e3
              << " ms, " << std::setprecision(2) << rays / shaded.seconds * 1e-6 << " Mrays/s, hit fraction "
              << std::setprecision(3) << double(shaded.hits) / rays << "\n";
    examples::write_pgm(options.out, shaded.image);
    std::cout << "image    " << options.out << "\n";

    if (!options.heatmap.empty()) {
        const auto cost = examples::render_cost(tree, camera, options.width, options.height, threads);
        const std::uint32_t p99 = examples::percentile(cost.nodes_visited, 99);
        double total = 0;
        std::uint32_t most = 0;
        for (const std::uint32_t c : cost.nodes_visited) {
            total += c;
            most = std::max(most, c);
        }
        std::cout << "heatmap  nodes visited per ray: mean " << std::setprecision(1) << total / rays << ", 99th percentile "
                  << p99 << " (white), max " << most << "; counted in " << cost.seconds * 1e3 << " ms\n";
        examples::write_pgm(options.heatmap, examples::heatmap(cost, p99));
        std::cout << "heatmap  " << options.heatmap << "\n";
    }
}

}  // namespace raycast
