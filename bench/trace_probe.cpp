// bvh_trace_probe: one-thread trace speed of the default tree beside Embree, for any scene.
//
//   bvh_trace_probe <mesh.off | soupN | instanced16:mesh.off> [side] [repetitions]
//
// The benchmark's ray sets (side x side primary and incoherent rays, 128 x 128 by default as
// in the bench, and shadow rays from the primary hits), traced by closest_hit / any_hit, ours
// and Embree's (MEDIUM), in `repetitions` rounds that alternate the two (one-thread CPU
// time): the medians of each side's times and of the per-round ratios, so that a slow spell
// of the machine weighs on both. A small soup (soup2000) shows the ratios when both trees fit
// the caches. The last line is the cost of a ray that misses the scene's box: preparing the
// ray and one node test. Embree is timed twice: as built by default, and with
// RTC_SCENE_FLAG_ROBUST, its conservative mode (padded box test, watertight edge test), the
// nearer kin of our precision contract.

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include <bvh/bvh.hpp>

#include "cpu_time.hpp"
#include "rays.hpp"
#include "scene_arg.hpp"
#ifdef BVH_HAVE_EMBREE
#include "embree_scene.hpp"
#endif

namespace {

using bench::median;
using bench::thread_seconds;

using Rays = std::vector<bvh::Ray<float>>;

/// Time of trace(rays), which returns the hit count (kept, so the queries are not optimised away).
template <class Trace>
double seconds(const Rays& rays, Trace&& trace, std::size_t& hits) {
    const double start = thread_seconds();
    hits = trace(rays);
    return thread_seconds() - start;
}

template <class Tree>
std::size_t trace_closest(const Tree& tree, const Rays& rays) {
    std::size_t hits = 0;
    for (const auto& ray : rays) hits += tree.closest_hit(ray).has_value();
    return hits;
}

template <class Tree>
std::size_t trace_any(const Tree& tree, const Rays& rays) {
    std::size_t hits = 0;
    for (const auto& ray : rays) hits += tree.any_hit(ray);
    return hits;
}

}  // namespace

int main(int argc, char** argv) try {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s <mesh.off | soupN | instanced16:mesh.off> [side] [repetitions]\n", argv[0]);
        return 2;
    }
    const std::vector<bvh::Triangle<float>> triangles = bench::load_scene_arg(argv[1]);
    const std::size_t side = argc > 2 ? std::stoul(argv[2]) : 128;  // as the bench
    const int repetitions = std::max(1, argc > 3 ? std::stoi(argv[3]) : 15);
    bvh::BuildOptions options;
    options.threads = 1;
    const bvh::Bvh<bvh::Triangle<float>> tree(triangles, options);

    const auto bench_sets = bench::ray_sets(tree, side);
    Rays sets[4] = {bench_sets[0], bench_sets[1], bench_sets[2], bench_sets[1]};
    for (auto& ray : sets[3]) ray.direction = -ray.direction;  // from outside, away from the scene
    const char* names[4] = {"primary closest", "incoherent closest", "shadow any", "root miss closest"};
    const bool any[4] = {false, false, true, false};

#ifdef BVH_HAVE_EMBREE
    const bench::EmbreeDevice device("threads=1");
    bench::EmbreeScene embree(device, triangles, RTC_BUILD_QUALITY_MEDIUM);
    embree.commit();
    bench::EmbreeScene robust(device, triangles, RTC_BUILD_QUALITY_MEDIUM);
    robust.add_flags(RTC_SCENE_FLAG_ROBUST);
    robust.commit();
    std::printf("%s: %zu triangles, %zu x %zu rays, medians of %d alternating rounds, ours (default tree, %s "
                "kernels) vs Embree MEDIUM\n",
                argv[1], triangles.size(), side, side, repetitions, bvh::to_string(tree.isa()));
#else
    std::printf("%s: %zu triangles, %zu x %zu rays, medians of %d rounds, ours (default tree, %s kernels); no Embree\n",
                argv[1], triangles.size(), side, side, repetitions, bvh::to_string(tree.isa()));
#endif
    for (int set = 0; set < 4; ++set) {
        const Rays& rays = sets[set];
        if (rays.empty()) continue;
        std::size_t hits = 0, embree_hits = 0, robust_hits = 0;
        std::vector<double> ours, theirs, ratios, robust_times, robust_ratios;
        for (int round = 0; round < repetitions; ++round) {
            ours.push_back(seconds(rays, [&](const Rays& r) { return any[set] ? trace_any(tree, r) : trace_closest(tree, r); },
                                   hits));
#ifdef BVH_HAVE_EMBREE
            theirs.push_back(seconds(
                rays, [&](const Rays& r) { return any[set] ? trace_any(embree, r) : trace_closest(embree, r); }, embree_hits));
            ratios.push_back(theirs.back() / ours.back());
            robust_times.push_back(seconds(
                rays, [&](const Rays& r) { return any[set] ? trace_any(robust, r) : trace_closest(robust, r); }, robust_hits));
            robust_ratios.push_back(robust_times.back() / ours.back());
#endif
        }
        const double n = double(rays.size());
        std::printf("  %-19s %7zu rays %7zu hits  ours %7.2f Mrays/s %7.1f ns/ray", names[set], rays.size(), hits,
                    n / median(ours) * 1e-6, median(ours) / n * 1e9);
#ifdef BVH_HAVE_EMBREE
        std::printf("  Embree %7.2f Mrays/s %7.1f ns/ray  ratio %.2f (rounds %.2f..%.2f)%s", n / median(theirs) * 1e-6,
                    median(theirs) / n * 1e9, median(ratios), *std::min_element(ratios.begin(), ratios.end()),
                    *std::max_element(ratios.begin(), ratios.end()), embree_hits == hits ? "" : "  (hit counts differ)");
        std::printf("  robust Embree %7.2f Mrays/s ratio %.2f (rounds %.2f..%.2f)%s", n / median(robust_times) * 1e-6,
                    median(robust_ratios), *std::min_element(robust_ratios.begin(), robust_ratios.end()),
                    *std::max_element(robust_ratios.begin(), robust_ratios.end()),
                    robust_hits == hits ? "" : "  (hit counts differ)");
#endif
        std::printf("\n");
    }
    return 0;
} catch (const std::exception& e) {
    std::fprintf(stderr, "bvh_trace_probe: %s\n", e.what());
    return 1;
}
