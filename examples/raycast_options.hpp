#pragma once
/// \file raycast_options.hpp
/// The command line of the raycast example and the entry point of its render, which
/// raycast.cpp dispatches to (instances compiled in separate files, see CMakeLists.txt).

#include <cstddef>
#include <stdexcept>
#include <string>
#include <tuple>

#include "camera.hpp"
#include "cli.hpp"
#include "dispatch.hpp"

#ifndef BVH_DEFAULT_SCENE
#define BVH_DEFAULT_SCENE "scenes/stanford-bunny.off"
#endif

namespace raycast {

inline constexpr const char* usage = R"(usage: raycast [scene.off] [options]
Renders scene.off (default: the bundled Stanford bunny) through the BVH.
  --split midpoint|median|sah|sweep  split policy (default sah: binned SAH, 16 bins)
  --leaf 1|2|4|8|16                  most triangles per leaf (default 4)
  --scalar float|double              precision of the tree and the rays (default float)
  --size WxH                         image size in pixels (default 800x800)
  --threads N                        render and build threads, 0 = all cores (default 0)
  --camera ex,ey,ez,tx,ty,tz[,fov]   eye, target and vertical field of view in degrees
                                     (default: a 3/4 view framing the scene's bounds)
  --out image.pgm                    shaded image, grey ~ |N.V|^2 (default raycast.pgm)
  --heatmap cost.pgm                 nodes visited per pixel, scaled to the 99th percentile
                                     (default: not written)
  --instances N                      N copies of the scene on a ground plane, as instances of
                                     one tree under a top-level tree
  --animate F                        F frames of the scene swaying in a wave, the tree refitted
                                     each frame; frame k goes to --out with -kkk before .pgm
  --every K                          with --animate: write every K-th frame (default 1)
  --help                             this text
--instances and --animate run the default tree (float, sah, leaf 4), without --heatmap.
)";

struct Options {
    std::string scene = BVH_DEFAULT_SCENE;
    examples::SplitChoice split = examples::SplitChoice::sah;
    std::size_t leaf = 4;
    examples::ScalarChoice scalar = examples::ScalarChoice::single;
    std::size_t width = 800, height = 800;
    std::size_t threads = 0;
    std::string camera;  // empty: frame the bounds
    std::string out = "raycast.pgm";
    std::string heatmap;
    std::size_t instances = 0;  // 0: the plain scene
    std::size_t frames = 0;     // 0: no animation
    std::size_t every = 1;
    bool help = false;
};

inline Options parse_options(int argc, const char* const* argv) {
    using examples::UsageError;
    const auto args = examples::split_arguments(argc, argv,
                                                {"--split", "--leaf", "--scalar", "--size", "--threads", "--camera",
                                                 "--out", "--heatmap", "--instances", "--animate", "--every"},
                                                {"--help"});
    Options options;
    options.help = args.has("--help");
    if (args.positional.size() > 1) throw UsageError("more than one scene given ('" + args.positional[1] + "')");
    if (!args.positional.empty()) options.scene = args.positional[0];
    options.split = examples::parse_split(args.get("--split", "sah"));
    options.leaf = examples::parse_leaf(args.get("--leaf", "4"));
    options.scalar = examples::parse_scalar(args.get("--scalar", "float"));
    std::tie(options.width, options.height) = examples::parse_size(args.get("--size", "800x800"));
    options.threads = examples::parse_count(args.get("--threads", "0"), "--threads", 0, 1024);
    options.camera = args.get("--camera", "");
    options.out = args.get("--out", options.out);
    options.heatmap = args.get("--heatmap", "");
    if (options.out.empty()) throw UsageError("--out needs a file name");
    if (args.has("--instances"))
        options.instances = examples::parse_count(args.get("--instances", ""), "--instances", 1, 1000000);
    if (args.has("--animate"))
        options.frames = examples::parse_count(args.get("--animate", ""), "--animate", 1, 100000);
    if (args.has("--every")) {
        if (options.frames == 0) throw UsageError("--every needs --animate");
        options.every = examples::parse_count(args.get("--every", ""), "--every", 1, 100000);
    }
    if (options.instances != 0 || options.frames != 0) {
        const char* which = options.instances != 0 ? "--instances" : "--animate";
        if (options.instances != 0 && options.frames != 0)
            throw UsageError("--instances and --animate are separate scenes: give one");
        if (!options.heatmap.empty()) throw UsageError(std::string(which) + " writes no heatmap: drop --heatmap");
        if (options.split != examples::SplitChoice::sah || options.leaf != 4 ||
            options.scalar != examples::ScalarChoice::single)
            throw UsageError(std::string(which) + " runs the default tree only (--scalar float --split sah --leaf 4)");
    }
    try {
        if (!options.camera.empty()) examples::Camera::parse(options.camera);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    return options;
}

/// Loads the scene, builds a `Tree`, renders and prints; defined in raycast_run.hpp.
template <class Tree>
void run(const Options& options);

/// --instances and --animate, for the default tree; defined in raycast_scenes.cpp.
void run_instances(const Options& options);
void run_animation(const Options& options);

}  // namespace raycast
