#pragma once
/// \file bench/configs.hpp
/// Registration of the benchmarks of one configuration (primitive type x split policy x
/// leaf size): build time and tree statistics, ray throughput with work counts, and the
/// error of the answers against the brute-force reference.
///
/// Benchmark names (parsed by plot.py):
///   build/<scene>/<impl>/threads:<n>
///   trace/<scene>/<impl>/<primary|incoherent|shadow>-<closest|any>/threads:<n>
///   error/<scene>/<impl>
///   scaling/<impl>/n:<triangles>/threads:<n>
/// with impl = <policy>-L<leaf>-<float|double>-<wt|mt> (wt: the library's watertight test,
/// mt: bench-local Möller–Trumbore), or embree-<medium|high>.

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include <bvh/bvh.hpp>

#include "harness.hpp"

namespace bench {

/// A ray query of the throughput benchmarks.
struct Query {
    RaySet rays;
    bool any;
    std::string name() const { return std::string(name_of(rays)) + (any ? "-any" : "-closest"); }
};

/// What to measure for one configuration.
struct Plan {
    bool build_one_thread = true;
    bool build_all_cores = false;
    std::vector<Query> trace_one_thread;
    std::vector<Query> trace_all_cores;
    bool errors = true;
    bool rebuild = false;  ///< also time Bvh::rebuild of one tree (1 thread and all cores)
};

/// Registers a benchmark. Work on several threads is timed by the wall clock; work on one
/// thread by that thread's CPU time, which the other jobs of a shared machine disturb far
/// less (plot.py reads the matching column).
inline benchmark::internal::Benchmark* registered(const std::string& name, unsigned threads,
                                                  std::function<void(benchmark::State&)> body) {
    auto* b = benchmark::RegisterBenchmark(name.c_str(), [body](benchmark::State& state) { body(state); });
    return threads > 1 ? b->UseRealTime() : b;
}

/// Builds a `Tree` over `primitives` once per benchmark iteration on `threads` threads and
/// returns the last one. Only the construction is timed: copying the input (the constructor
/// takes it by value) and releasing the previous tree happen with the timer paused. One
/// untimed build comes first, as for Embree: whether the first timed build finds its memory
/// already faulted in depended on which benchmark ran before (bunny midpoint: 8 to 17 ms in
/// three runs); bvh_cold_build measures fresh-process builds. With `rebuild`, one tree is
/// rebuilt in its own storage instead (Bvh::rebuild), as a program that rebuilds every frame.
template <class Tree, class Primitive>
std::optional<Tree> timed_builds(benchmark::State& state, const std::vector<Primitive>& primitives,
                                 unsigned threads, bool rebuild = false) {
    bvh::BuildOptions build_options;
    build_options.threads = threads;
    std::optional<Tree> tree;
    tree.emplace(primitives, build_options);
    for (auto _ : state) {
        state.PauseTiming();
        if (!rebuild) tree.reset();
        std::vector<Primitive> copy = primitives;
        state.ResumeTiming();
        if (rebuild)
            tree->rebuild(std::move(copy));
        else
            tree.emplace(std::move(copy), build_options);
    }
    return tree;
}

/// Counts rays that hit: keeps the queries from being optimised away.
template <class Tree, class Scalar>
std::size_t trace_rays(const Tree& tree, const std::vector<bvh::Ray<Scalar>>& rays, bool any, unsigned threads,
                       std::size_t copies = 1) {
    return parallel_sum(rays.size(), threads, [&](std::size_t begin, std::size_t end) {
        std::size_t hits = 0;
        if (any) {
            for (std::size_t i = begin; i < end; ++i) hits += tree.any_hit(rays[i]);
        } else {
            for (std::size_t i = begin; i < end; ++i) hits += tree.closest_hit(rays[i]).has_value();
        }
        return hits;
    }, copies);
}

/// Error counters shared by our trees and Embree: `closest(i)` answers error ray i,
/// `occluded(i)` shadow error ray i.
template <class Closest, class Occluded>
void count_errors(benchmark::State& state, const std::string& label, Scene& s, Closest&& closest,
                  Occluded&& occluded) {
    using bvh_support::Verdict;
    std::vector<std::optional<bvh::Hit<double>>> hits(s.error_rays.size());
    std::vector<char> occluded_answers(s.error_shadow_rays.size());
    for (auto _ : state) {
        for (std::size_t i = 0; i < hits.size(); ++i) hits[i] = closest(i);
        for (std::size_t i = 0; i < occluded_answers.size(); ++i) occluded_answers[i] = occluded(i);
    }
    std::size_t verdicts[6] = {};
    double max_relative = 0, sum_relative = 0;
    std::size_t compared = 0;
    for (std::size_t i = 0; i < hits.size(); ++i) {
        const auto& ref = s.reference_hits[i];
        std::optional<bvh::Hit<float>> narrow;
        if (hits[i]) narrow = bvh::Hit<float>{hits[i]->primitive, float(hits[i]->t), float(hits[i]->u), float(hits[i]->v)};
        const Verdict verdict = s.reference->judge(s.error_rays[i], ref, narrow, s.tolerance);
        ++verdicts[int(verdict)];
        // Name the first few unexcused disagreements, so that a counted error can be reproduced.
        if (verdict != Verdict::agree && verdict != Verdict::excused && verdicts[int(verdict)] <= 3) {
            const bvh::Ray<float>& r = s.error_rays[i];
            std::fprintf(stderr,
                         "[bvh_bench] %s: %s on error ray %zu (origin %.9g %.9g %.9g, direction %.9g %.9g %.9g): "
                         "reference %s primitive %u t %.17Lg, ours %s primitive %u t %.17g\n",
                         label.c_str(), bvh_support::to_string(verdict), i, double(r.origin.x),
                         double(r.origin.y), double(r.origin.z), double(r.direction.x), double(r.direction.y),
                         double(r.direction.z), ref.hit ? "hit" : "miss", unsigned(ref.primitive), ref.t,
                         hits[i] ? "hit" : "miss", hits[i] ? unsigned(hits[i]->primitive) : 0u,
                         hits[i] ? hits[i]->t : 0.0);
        }
        if (ref.hit && hits[i] && hits[i]->primitive == ref.primitive && ref.t > 0) {
            const double relative = double(std::fabs((bvh_support::Wide(hits[i]->t) - ref.t) / ref.t));
            max_relative = std::max(max_relative, relative);
            sum_relative += relative;
            ++compared;
        }
    }
    std::size_t shadow_verdicts[6] = {};
    for (std::size_t i = 0; i < occluded_answers.size(); ++i)
        ++shadow_verdicts[int(bvh_support::Reference<float>::judge(s.reference_shadow[i], occluded_answers[i] != 0,
                                                                     s.tolerance))];
    auto& c = state.counters;
    c["rays"] = double(hits.size());
    c["shadow_rays"] = double(occluded_answers.size());
    c["missed"] = double(verdicts[int(Verdict::missed)]);
    c["spurious"] = double(verdicts[int(Verdict::spurious)]);
    c["wrong_primitive"] = double(verdicts[int(Verdict::wrong_primitive)]);
    c["wrong_t"] = double(verdicts[int(Verdict::wrong_t)]);
    c["excused"] = double(verdicts[int(Verdict::excused)]);
    c["shadow_wrong"] = double(shadow_verdicts[int(Verdict::missed)] + shadow_verdicts[int(Verdict::spurious)]);
    c["shadow_excused"] = double(shadow_verdicts[int(Verdict::excused)]);
    c["max_rel_dt"] = max_relative;
    c["mean_rel_dt"] = compared ? sum_relative / double(compared) : 0.0;
}

template <class Tree, class Scalar>
void report_throughput(benchmark::State& state, std::size_t rays, const Work& work) {
    state.counters["Mrays/s"] = benchmark::Counter(double(rays) * double(state.iterations()) / 1e6,
                                                   benchmark::Counter::kIsRate);
    state.counters["nodes/ray"] = work.nodes_per_ray;
    state.counters["boxes/ray"] = work.boxes_per_ray;
    state.counters["leaves/ray"] = work.leaves_per_ray;
    state.counters["prims/ray"] = work.primitives_per_ray;
    state.counters["hit_fraction"] = work.hit_fraction;
}

template <class Primitive, class Policy, std::size_t Leaf, int Width = bvh::default_width<typename Primitive::Scalar>>
void register_config(const std::string& scene_name, const std::string& impl, const Plan& plan) {
    using Tree = bvh::Bvh<Primitive, Policy, Leaf, Width>;
    using T = typename Primitive::Scalar;
    const std::string key = scene_name + "/" + impl;
    const auto tree_of = [key](Scene& s) -> const Tree& {
        return cached_tree<Tree>(key, [&] { return Tree(primitives_of<Primitive>(s)); });
    };
    const auto build = [scene_name](unsigned threads, bool rebuild = false) {
        return [scene_name, threads, rebuild](benchmark::State& state) {
            Scene& s = scene(scene_name);
            const std::vector<Primitive> primitives = primitives_of<Primitive>(s);
            const bvh::Stats stats = timed_builds<Tree>(state, primitives, threads, rebuild)->stats();
            auto& c = state.counters;
            c["triangles"] = double(primitives.size());
            c["sah"] = stats.sah_cost;
            c["nodes"] = double(stats.node_count);
            c["depth"] = double(stats.max_depth);
            c["bytes"] = double(stats.memory_bytes);
            c["mean_leaf"] = stats.mean_leaf_size;
        };
    };
    const auto trace = [scene_name, key, tree_of](Query query, unsigned threads) {
        return [scene_name, key, tree_of, query, threads](benchmark::State& state) {
            Scene& s = scene(scene_name);
            const Tree& tree = tree_of(s);
            const auto& rays = rays_of<T>(s, query.rays);
            const Work& work = cached_work(key + "/" + query.name(), [&] { return count_work(tree, rays, query.any); });
            const std::size_t copies = trace_copies(rays.size());
            for (auto _ : state) benchmark::DoNotOptimize(trace_rays(tree, rays, query.any, threads, copies));
            report_throughput<Tree, T>(state, rays.size() * copies, work);
        };
    };
    const unsigned all = options().threads;
    const std::string prefix_build = "build/" + key + "/threads:";
    if (plan.build_one_thread)
        registered(prefix_build + "1", 1, build(1))->Unit(benchmark::kMillisecond);
    if (plan.build_all_cores && all > 1)
        registered(prefix_build + std::to_string(all), all, build(all))->Unit(benchmark::kMillisecond);
    if (plan.rebuild) {
        registered("rebuild/" + key + "/threads:1", 1, build(1, true))->Unit(benchmark::kMillisecond);
        if (all > 1)
            registered("rebuild/" + key + "/threads:" + std::to_string(all), all, build(all, true))
                ->Unit(benchmark::kMillisecond);
    }
    if (plan.errors)
        registered("error/" + key, 1,
                   [scene_name, key, tree_of](benchmark::State& state) {
                       Scene& s = scene_with_reference(scene_name);
                       const Tree& tree = tree_of(s);
                       count_errors(
                           state, key, s,
                           [&](std::size_t i) -> std::optional<bvh::Hit<double>> {
                               const bvh::Ray<float>& r = s.error_rays[i];
                               const auto hit = tree.closest_hit(
                                   {bvh::Vec3<T>(r.origin), bvh::Vec3<T>(r.direction), T(r.tmin), T(r.tmax)});
                               if (!hit) return std::nullopt;
                               return bvh::Hit<double>{hit->primitive, double(hit->t), double(hit->u), double(hit->v)};
                           },
                           [&](std::size_t i) {
                               const bvh::Ray<float>& r = s.error_shadow_rays[i];
                               return tree.any_hit(
                                   {bvh::Vec3<T>(r.origin), bvh::Vec3<T>(r.direction), T(r.tmin), T(r.tmax)});
                           });
                   })
            ->Iterations(1)
            ->Repetitions(1)
            ->Unit(benchmark::kMillisecond);
    for (const Query& q : plan.trace_one_thread)
        registered("trace/" + key + "/" + q.name() + "/threads:1", 1, trace(q, 1))->Unit(benchmark::kMillisecond);
    for (const Query& q : all > 1 ? plan.trace_all_cores : std::vector<Query>{})
        registered("trace/" + key + "/" + q.name() + "/threads:" + std::to_string(all), all, trace(q, all))
            ->Unit(benchmark::kMillisecond);
}

/// Build time and memory of `Policy` (leaf 4, float, watertight) on soups of each size.
template <class Policy>
void register_scaling(const std::string& policy_name, const std::vector<std::size_t>& sizes, unsigned threads) {
    using Tree = bvh::Bvh<bvh::Triangle<float>, Policy, 4>;
    for (const std::size_t n : sizes) {
        registered("scaling/" + policy_name + "-L4-float-wt/n:" + std::to_string(n) + "/threads:" +
                       std::to_string(threads),
                   threads, [n, threads](benchmark::State& state) {
                       const bvh::Stats stats = timed_builds<Tree>(state, scaling_soup(n), threads)->stats();
                       state.counters["triangles"] = double(n);
                       state.counters["bytes"] = double(stats.memory_bytes);
                       state.counters["sah"] = stats.sah_cost;
                   })
            ->Unit(benchmark::kMillisecond);
    }
}

/// Runtime choice of the template configuration; defined per scalar in configs_<scalar>.cpp.
/// `policy` is one of midpoint, median, binned8, binned16, binned32, sweep; `leaf` one of
/// 1, 2, 4, 8, 16; `moller` picks the Möller–Trumbore triangle (leaf 4 only); `width` the
/// traversal layout (0: the default; 2, 4 or 8 for binned16, leaf 4, watertight).
void register_float(const std::string& scene, const std::string& policy, std::size_t leaf, bool moller,
                    const Plan& plan, int width = 0);
void register_double(const std::string& scene, const std::string& policy, std::size_t leaf, bool moller,
                     const Plan& plan, int width = 0);
void register_scaling_all(const std::vector<std::size_t>& sizes, unsigned threads);

}  // namespace bench
