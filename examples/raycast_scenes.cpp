// raycast --instances and --animate: the two renderer scenes of examples/scenes.hpp, on the
// default tree only (one more compiled instance, not forty).

#include <bvh/bvh.hpp>
#include <bvh/instance.hpp>
#include <bvh/io/off.hpp>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "camera.hpp"
#include "pgm.hpp"
#include "raycast_options.hpp"
#include "raycast_run.hpp"
#include "render.hpp"
#include "scenes.hpp"

namespace raycast {
namespace {

using Tree = bvh::Bvh<bvh::Triangle<float>>;
using Top = bvh::Bvh<bvh::Instance<Tree>>;

/// Renders, writes `path` and prints the render line.
template <class Scene>
void render_to(const Scene& scene, const examples::Camera& camera, const Options& options, const std::string& path,
                 const char* label) {
    const auto shaded = examples::render_shaded(scene, camera, options.width, options.height, thread_count(options));
    const double rays = double(options.width * options.height);
    examples::write_pgm(path, shaded.image);
    std::cout << label << options.width << "x" << options.height << " in " << std::setprecision(1)
              << shaded.seconds * 1e3 << " ms, " << std::setprecision(2) << rays / shaded.seconds * 1e-6
              << " Mrays/s, hit fraction " << std::setprecision(3) << double(shaded.hits) / rays << " -> " << path
              << "\n";
}

/// "1038 bytes", "42.5 KB", "3.7 MB".
std::string memory_text(std::size_t bytes) {
    std::ostringstream out;
    out << std::fixed;
    if (bytes < 10000)
        out << bytes << " bytes";
    else if (bytes < (1u << 20))
        out << std::setprecision(1) << double(bytes) / 1024 << " KB";
    else
        out << std::setprecision(1) << double(bytes) / (1 << 20) << " MB";
    return out.str();
}

}  // namespace

void run_instances(const Options& options) {
    const bvh::Mesh<float> mesh = load_scene<float>(options);
    bvh::BuildOptions build_options;
    build_options.threads = options.threads;
    auto start = std::chrono::steady_clock::now();
    const Tree bottom(mesh, build_options);
    const double bottom_ms = milliseconds_since(start);

    // One shared bottom tree; the instances hold a pointer to it and their transforms.
    const std::vector<glm::mat4> placements = examples::instance_placements(bottom.bounds(), options.instances);
    std::vector<bvh::Instance<Tree>> instances;
    instances.reserve(placements.size());
    for (std::size_t i = 0; i < placements.size(); ++i) instances.push_back({&bottom, placements[i], std::uint32_t(i)});
    start = std::chrono::steady_clock::now();
    const Top top(std::move(instances), build_options);
    const double top_ms = milliseconds_since(start);

    const bvh::Stats bottom_stats = bottom.stats(), top_stats = top.stats();
    std::cout << "tree     split sah, leaf <= 4, float, " << thread_count(options) << " thread(s)\n"
              << bottom_stats << "\n"
              << "build    bottom tree " << std::setprecision(1) << bottom_ms << " ms\n"
              << "top      " << options.instances
              << " instances (jittered grid, turned, scaled 0.75-1.25): " << top_stats.node_count << " nodes, depth "
              << top_stats.max_depth << ", SAH cost " << std::setprecision(2) << top_stats.sah_cost << ", built in "
              << std::setprecision(3) << top_ms << " ms\n"
              << "memory   bottom tree " << memory_text(bottom_stats.memory_bytes) << " + top tree "
              << memory_text(top_stats.memory_bytes) << " (" << std::setprecision(0)
              << double(top_stats.memory_bytes) / double(options.instances) << " bytes per instance; "
              << options.instances << " separate trees: " << memory_text(bottom_stats.memory_bytes * options.instances)
              << ")\n";

    const examples::Camera camera = camera_for(options, top.bounds());
    std::cout << "camera   " << camera.to_string() << "\n";
    render_to(top, camera, options, options.out, "render   ");
}

void run_animation(const Options& options) {
    const bvh::Mesh<float> rest = load_scene<float>(options);
    const bvh::Aabb<float> rest_box = examples::mesh_bounds(rest);
    bvh::BuildOptions build_options;
    build_options.threads = options.threads;
    auto start = std::chrono::steady_clock::now();
    Tree tree(rest, build_options);
    const double build_ms = milliseconds_since(start);
    std::cout << "tree     split sah, leaf <= 4, float, " << thread_count(options) << " thread(s)\n"
              << tree.stats() << "\n"
              << "build    " << std::setprecision(1) << build_ms << " ms (frame 0's pose)\n";

    // One camera for every frame, wide enough for the wave's whole reach.
    const examples::Camera camera = camera_for(options, examples::Wave::reach(rest_box));
    std::cout << "camera   " << camera.to_string() << "\n";

    double first_sah = 0, last_sah = 0, refit_total_ms = 0;
    bvh::Mesh<float> moved;
    for (std::size_t frame = 0; frame < options.frames; ++frame) {
        moved = examples::Wave::at(rest, rest_box, frame);
        start = std::chrono::steady_clock::now();
        tree.refit(moved);
        const double refit_ms = milliseconds_since(start);
        refit_total_ms += refit_ms;
        last_sah = tree.stats().sah_cost;
        if (frame == 0) first_sah = last_sah;
        std::cout << "frame " << std::setw(3) << frame << " refit " << std::setprecision(2) << refit_ms << " ms, SAH "
                  << last_sah / first_sah << "x frame 0's";
        if (frame % options.every == 0) {
            std::cout << ", ";
            render_to(tree, camera, options, examples::frame_path(options.out, frame), "render ");
        } else {
            std::cout << "\n";
        }
    }

    start = std::chrono::steady_clock::now();
    const Tree rebuilt(moved, build_options);
    const double rebuild_ms = milliseconds_since(start);
    const double rebuilt_sah = rebuilt.stats().sah_cost;
    const double mean_refit_ms = refit_total_ms / double(options.frames);
    std::cout << "SAH      frame 0 " << std::setprecision(2) << first_sah << ", frame " << options.frames - 1 << " "
              << last_sah << " refitted (" << std::setprecision(3) << last_sah / first_sah << "x), "
              << std::setprecision(2) << rebuilt_sah << " rebuilt (refitted / rebuilt " << std::setprecision(3)
              << last_sah / rebuilt_sah << ")\n"
              << "rebuild  frame " << options.frames - 1 << " in " << std::setprecision(2) << rebuild_ms
              << " ms; refit mean " << mean_refit_ms << " ms per frame (" << std::setprecision(1)
              << rebuild_ms / mean_refit_ms << "x faster)\n";
}

}  // namespace raycast
