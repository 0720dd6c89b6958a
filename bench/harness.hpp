#pragma once
/// \file bench/harness.hpp
/// What every benchmark shares: the run's options, the scenes (made lazily on first use,
/// with their ray sets and brute-force reference answers), a one-slot cache of the tree
/// under test, and the split of a ray array across threads.

#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include <bvh/ray.hpp>
#include <bvh/triangle.hpp>
#include <bvh_support/reference.hpp>

#include "moller.hpp"
#include "scenes.hpp"
#include "work.hpp"

namespace bench {

/// Run-wide settings, from the command line (see main.cpp).
struct Options {
    bool full = false;                 ///< the whole matrix instead of the quick subset
    std::size_t image_size = 128;      ///< primary rays: image_size^2; incoherent rays as many
    std::size_t error_rays = 512;      ///< closest-hit rays judged against the reference (half primary, half incoherent)
    unsigned threads = std::max(1u, std::thread::hardware_concurrency());  ///< "all cores"
};
Options& options();

enum class RaySet { primary, incoherent, shadow };
inline const char* name_of(RaySet set) {
    switch (set) {
        case RaySet::primary: return "primary";
        case RaySet::incoherent: return "incoherent";
        case RaySet::shadow: return "shadow";
    }
    return "?";
}

/// A scene and everything measured on it. Filled by prepare() on first use.
struct Scene {
    std::string name;
    std::function<Triangles()> make;
    bool prepared = false;
    Triangles triangles;                                   ///< input order = primitive index
    std::vector<bvh::Triangle<double>> triangles_double;  ///< the same values in double
    std::array<std::vector<bvh::Ray<float>>, 3> rays;      ///< indexed by RaySet
    std::array<std::vector<bvh::Ray<double>>, 3> rays_double;
    // Error measurement: closest-hit rays and shadow (any-hit) rays with reference answers.
    std::vector<bvh::Ray<float>> error_rays, error_shadow_rays;
    std::unique_ptr<bvh_support::Reference<float>> reference;
    std::vector<bvh_support::ReferenceHit> reference_hits;
    std::vector<bvh_support::ReferenceAnyHit> reference_shadow;
    bvh_support::Wide tolerance = 0;  ///< world units, for judging float answers
};

/// Registers a scene by name; its triangles are made only when a benchmark needs them.
void add_scene(const std::string& name, std::function<Triangles()> make);
/// The named scene, prepared (triangles, rays, shadow rays).
Scene& scene(const std::string& name);
/// The reference answers of the scene's error rays (brute force; computed once, in parallel).
Scene& scene_with_reference(const std::string& name);
/// Soup of `n` triangles for the scaling benchmark (cached).
const Triangles& scaling_soup(std::size_t n);

/// The scene's primitives as `Primitive` (Triangle or MollerTriangle, float or double).
template <class Primitive>
std::vector<Primitive> primitives_of(Scene& s) {
    using T = typename Primitive::Scalar;
    if constexpr (std::is_same_v<Primitive, bvh::Triangle<float>>) {
        return s.triangles;
    } else if constexpr (std::is_same_v<Primitive, bvh::Triangle<double>>) {
        return s.triangles_double;
    } else {
        std::vector<Primitive> result;
        if constexpr (std::is_same_v<T, float>) {
            for (const auto& t : s.triangles) result.emplace_back(t);
        } else {
            for (const auto& t : s.triangles_double) result.emplace_back(t);
        }
        return result;
    }
}

template <class T>
const std::vector<bvh::Ray<T>>& rays_of(const Scene& s, RaySet set) {
    if constexpr (std::is_same_v<T, float>)
        return s.rays[int(set)];
    else
        return s.rays_double[int(set)];
}

/// The one tree under test. Benchmarks of a configuration run one after the other, so one
/// slot suffices and big scenes never hold more than one tree per kind.
template <class Tree, class Build>
const Tree& cached_tree(const std::string& key, Build&& build) {
    static std::string current_key;
    static std::unique_ptr<Tree> current;
    if (!current || current_key != key) {
        current.reset();
        current = std::make_unique<Tree>(build());
        current_key = key;
    }
    return *current;
}

/// Work counts per (tree, ray set, query), computed once.
template <class Compute>
const Work& cached_work(const std::string& key, Compute&& compute) {
    static std::map<std::string, Work> cache;
    auto found = cache.find(key);
    if (found == cache.end()) found = cache.emplace(key, compute()).first;
    return found->second;
}

/// Calls f(begin, end) over [0, n), `copies` times over, in blocks of 256 handed out in order
/// from a shared counter to `threads` threads (the calling thread is one), and returns the
/// sum of the results. Rays are not equally costly (the sky rows of an image are cheap):
/// fixed halves left one thread idle and understated two-thread scaling (bunny primary: 1.15x).
template <class F>
std::size_t parallel_sum(std::size_t n, unsigned threads, F&& f, std::size_t copies = 1) {
    if (threads <= 1 || n < 2 * std::size_t(threads)) {
        std::size_t sum = 0;
        for (std::size_t c = 0; c < copies; ++c) sum += f(std::size_t(0), n);
        return sum;
    }
    constexpr std::size_t block = 256;
    const std::size_t blocks_per_copy = (n + block - 1) / block, blocks = blocks_per_copy * copies;
    std::atomic<std::size_t> next{0};
    std::vector<std::size_t> results(threads, 0);
    const auto work = [&](unsigned k) {
        std::size_t sum = 0;
        for (std::size_t b; (b = next.fetch_add(1)) < blocks;) {
            const std::size_t begin = b % blocks_per_copy * block;
            sum += f(begin, std::min(n, begin + block));
        }
        results[k] = sum;
    };
    std::vector<std::thread> workers;
    workers.reserve(threads - 1);
    for (unsigned k = 1; k < threads; ++k) workers.emplace_back(work, k);
    work(0);
    for (auto& w : workers) w.join();
    std::size_t sum = 0;
    for (const std::size_t r : results) sum += r;
    return sum;
}

/// Passes over a ray set per timed trace: at least 65,536 rays, so that starting and joining
/// the threads (tens of microseconds) stays small beside the work, as in a renderer's frame.
/// With one start per pass, two threads traced the bunny's 3,598 shadow rays at 1.7x one.
inline std::size_t trace_copies(std::size_t rays) {
    return std::max<std::size_t>(1, ((std::size_t(1) << 16) + rays - 1) / std::max<std::size_t>(rays, 1));
}

}  // namespace bench
