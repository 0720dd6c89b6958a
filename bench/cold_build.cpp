// bvh_cold_build: the first builds of a fresh process, with their page faults.
//
//   bvh_cold_build <mesh.off | soupN | instanced16:mesh.off> [threads] [builds] [new | rebuild]
//
// Google Benchmark repeats a build until its time settles, by when the allocator hands back
// memory the previous build already touched. A program builds its tree once, on memory the
// kernel has to fault in first; on the project's VM that costs about 10 us per 4 KiB page.
// This prints, per build, the wall time and the minor page faults it caused: for a new tree
// each time (default), or for one tree built once and then rebuilt (Bvh::rebuild).

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <bvh/bvh.hpp>

#include "scene_arg.hpp"

namespace {

long minor_faults() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_minflt;
}

}  // namespace

int main(int argc, char** argv) try {
    const bool usage_ok = argc >= 2 && (argc < 5 || std::string(argv[4]) == "new" || std::string(argv[4]) == "rebuild");
    if (!usage_ok) {
        std::fprintf(stderr, "usage: %s <mesh.off | soupN | instanced16:mesh.off> [threads] [builds] [new | rebuild]\n", argv[0]);
        return 2;
    }
    const std::vector<bvh::Triangle<float>> triangles = bench::load_scene_arg(argv[1]);
    bvh::BuildOptions options;
    options.threads = argc > 2 ? std::stoul(argv[2]) : 1;
    const int builds = argc > 3 ? std::stoi(argv[3]) : 4;
    const bool rebuild = argc > 4 && std::string(argv[4]) == "rebuild";
    std::printf("%s: %zu triangles, %zu thread(s), default tree (binned SAH 16/32 bins, leaf 4), %s\n", argv[1],
                triangles.size(), options.threads, rebuild ? "one tree rebuilt" : "a new tree each time");
    bvh::Bvh<bvh::Triangle<float>> kept;  // rebuild: built once, then rebuilt in its storage
    for (int k = 0; k < builds; ++k) {
        std::vector<bvh::Triangle<float>> copy = triangles;  // the tree takes its input by value
        const long faults_before = minor_faults();
        const auto start = std::chrono::steady_clock::now();
        std::optional<bvh::Bvh<bvh::Triangle<float>>> fresh;  // destroyed after the timing
        if (!rebuild) fresh.emplace(std::move(copy), options);
        else if (k == 0) kept = bvh::Bvh<bvh::Triangle<float>>(std::move(copy), options);
        else kept.rebuild(std::move(copy));
        const std::chrono::duration<double, std::milli> elapsed = std::chrono::steady_clock::now() - start;
        const long faults = minor_faults() - faults_before;
        std::printf("build %d: %8.2f ms, %6ld page faults, %zu nodes\n", k + 1, elapsed.count(), faults,
                    (fresh ? *fresh : kept).nodes().size());
    }
    return 0;
} catch (const std::exception& error) {
    std::fprintf(stderr, "bvh_cold_build: %s\n", error.what());
    return 1;
}
