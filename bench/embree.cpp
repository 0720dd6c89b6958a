// Embree 3 measured on the same scenes and rays as our trees (when CMake found it).
#include "embree.hpp"

#ifdef BVH_HAVE_EMBREE

#include <memory>
#include <optional>
#include <string>

#include <benchmark/benchmark.h>

#include "configs.hpp"
#include "embree_scene.hpp"

namespace bench {

namespace {

// The all-cores device exists only inside the all-cores build benchmark: while one is alive,
// Embree (TBB) runs the "threads=1" device's builds on every core too, and the benchmark
// thread's CPU time then counted about half the work (soup1M, quick run: 321 ms with both
// devices alive, 463 ms in bench/results/ since).
EmbreeDevice& single_thread_device() {
    static EmbreeDevice device("threads=1");
    return device;
}

RTCBuildQuality quality_of(const std::string& name) {
    return name == "high" ? RTC_BUILD_QUALITY_HIGH : name == "low" ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_MEDIUM;
}

/// The Embree scene under test, one at a time (built on one thread; traced from any).
const EmbreeScene& cached_embree(const std::string& key, const Scene& s, RTCBuildQuality quality) {
    static std::string current_key;
    static std::unique_ptr<EmbreeScene> current;
    if (!current || current_key != key) {
        current.reset();
        current = std::make_unique<EmbreeScene>(single_thread_device(), s.triangles, quality);
        current->commit();
        current_key = key;
    }
    return *current;
}

}  // namespace

bool embree_available() { return true; }

void register_embree(const std::string& scene_name, const std::string& quality_name, const Plan& plan) {
    const std::string impl = "embree-" + quality_name;
    const std::string key = scene_name + "/" + impl;
    const RTCBuildQuality quality = quality_of(quality_name);
    const unsigned all = options().threads;
    const auto build = [scene_name, quality](bool one_thread) {
        return [scene_name, quality, one_thread](benchmark::State& state) {
            Scene& s = scene(scene_name);
            std::optional<EmbreeDevice> all_cores;
            if (!one_thread) all_cores.emplace(nullptr);
            EmbreeDevice& device = one_thread ? single_thread_device() : *all_cores;
            // One untimed build first, as for our trees (see timed_builds).
            auto embree = std::make_unique<EmbreeScene>(device, s.triangles, quality);
            embree->commit();
            std::int64_t bytes = 0;
            for (auto _ : state) {
                state.PauseTiming();
                embree.reset();
                const std::int64_t before = device.bytes();
                embree = std::make_unique<EmbreeScene>(device, s.triangles, quality);
                state.ResumeTiming();
                embree->commit();
                state.PauseTiming();
                bytes = device.bytes() - before;  // BVH and leaves; the vertex and index buffers are shared
                state.ResumeTiming();
            }
            state.counters["triangles"] = double(s.triangles.size());
            state.counters["bytes"] = double(bytes);
        };
    };
    if (plan.build_one_thread) registered("build/" + key + "/threads:1", 1, build(true))->Unit(benchmark::kMillisecond);
    if (plan.build_all_cores && all > 1)
        registered("build/" + key + "/threads:" + std::to_string(all), all, build(false))->Unit(benchmark::kMillisecond);
    if (plan.errors)
        registered("error/" + key, 1,
                   [scene_name, key, quality](benchmark::State& state) {
                       Scene& s = scene_with_reference(scene_name);
                       const EmbreeScene& embree = cached_embree(key, s, quality);
                       count_errors(
                           state, key, s,
                           [&](std::size_t i) -> std::optional<bvh::Hit<double>> {
                               const auto hit = embree.closest_hit(s.error_rays[i]);
                               if (!hit) return std::nullopt;
                               return bvh::Hit<double>{hit->primitive, double(hit->t), double(hit->u), double(hit->v)};
                           },
                           [&](std::size_t i) { return embree.any_hit(s.error_shadow_rays[i]); });
                   })
            ->Iterations(1)
            ->Repetitions(1)
            ->Unit(benchmark::kMillisecond);
    const auto trace = [scene_name, key, quality](Query query, unsigned threads) {
        return [scene_name, key, quality, query, threads](benchmark::State& state) {
            Scene& s = scene(scene_name);
            const EmbreeScene& embree = cached_embree(key, s, quality);
            const auto& rays = s.rays[int(query.rays)];
            const std::size_t copies = trace_copies(rays.size());
            for (auto _ : state) {
                benchmark::DoNotOptimize(parallel_sum(rays.size(), threads, [&](std::size_t begin, std::size_t end) {
                    std::size_t hits = 0;
                    if (query.any) {
                        for (std::size_t i = begin; i < end; ++i) hits += embree.any_hit(rays[i]);
                    } else {
                        for (std::size_t i = begin; i < end; ++i) hits += embree.closest_hit(rays[i]).has_value();
                    }
                    return hits;
                }, copies));
            }
            state.counters["Mrays/s"] = benchmark::Counter(double(rays.size() * copies) * double(state.iterations()) / 1e6,
                                                           benchmark::Counter::kIsRate);
        };
    };
    for (const Query& q : plan.trace_one_thread)
        registered("trace/" + key + "/" + q.name() + "/threads:1", 1, trace(q, 1))->Unit(benchmark::kMillisecond);
    for (const Query& q : all > 1 ? plan.trace_all_cores : std::vector<Query>{})
        registered("trace/" + key + "/" + q.name() + "/threads:" + std::to_string(all), all, trace(q, all))
            ->Unit(benchmark::kMillisecond);
}

}  // namespace bench

#else

namespace bench {
bool embree_available() { return false; }
void register_embree(const std::string&, const std::string&, const Plan&) {}
}  // namespace bench

#endif
