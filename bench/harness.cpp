// Scenes and their ray sets and reference answers, made on first use.
#include "harness.hpp"

#include <chrono>
#include <cstdio>
#include <map>
#include <stdexcept>

#include <bvh/bvh.hpp>
#include <bvh_support/scenes.hpp>

#include "rays.hpp"

namespace bench {

Options& options() {
    static Options instance;
    return instance;
}

namespace {

std::map<std::string, Scene>& scenes() {
    static std::map<std::string, Scene> instance;
    return instance;
}

/// `count` rays spread evenly over `rays` (all of them if fewer).
std::vector<bvh::Ray<float>> spread(const std::vector<bvh::Ray<float>>& rays, std::size_t count) {
    if (rays.size() <= count) return rays;
    std::vector<bvh::Ray<float>> result;
    result.reserve(count);
    for (std::size_t i = 0; i < count; ++i) result.push_back(rays[i * rays.size() / count]);
    return result;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void prepare(Scene& s) {
    const auto start = std::chrono::steady_clock::now();
    s.triangles = s.make();
    if (s.triangles.empty()) throw std::runtime_error("bvh_bench: scene '" + s.name + "' has no triangles");
    s.triangles_double.reserve(s.triangles.size());
    for (const auto& t : s.triangles)
        s.triangles_double.push_back({bvh::Vec3<double>(t.p0), bvh::Vec3<double>(t.p1), bvh::Vec3<double>(t.p2)});
    // Shadow rays start where the primary rays hit (found with the default tree).
    s.rays = ray_sets(bvh::Bvh<bvh::Triangle<float>>(s.triangles), options().image_size);
    const auto& primary = s.rays[int(RaySet::primary)];
    for (int set = 0; set < 3; ++set) s.rays_double[set] = widen(s.rays[set]);
    const std::size_t half = options().error_rays / 2;
    s.error_rays = spread(primary, half);
    const auto incoherent = spread(s.rays[int(RaySet::incoherent)], half);
    s.error_rays.insert(s.error_rays.end(), incoherent.begin(), incoherent.end());
    s.error_shadow_rays = spread(s.rays[int(RaySet::shadow)], half);
    s.prepared = true;
    std::fprintf(stderr, "[bvh_bench] scene %s: %zu triangles, %zu/%zu/%zu primary/incoherent/shadow rays (%.1f s)\n",
                 s.name.c_str(), s.triangles.size(), primary.size(), s.rays[int(RaySet::incoherent)].size(),
                 s.rays[int(RaySet::shadow)].size(), seconds_since(start));
}

}  // namespace

void add_scene(const std::string& name, std::function<Triangles()> make) {
    Scene& s = scenes()[name];
    s.name = name;
    s.make = std::move(make);
}

Scene& scene(const std::string& name) {
    const auto found = scenes().find(name);
    if (found == scenes().end()) throw std::invalid_argument("bvh_bench: unknown scene '" + name + "'");
    if (!found->second.prepared) prepare(found->second);
    return found->second;
}

Scene& scene_with_reference(const std::string& name) {
    Scene& s = scene(name);
    if (s.reference) return s;
    const auto start = std::chrono::steady_clock::now();
    const bvh::Aabb<float> box = bvh_support::bounds_of(s.triangles);
    // Judge float answers with 64 ulps of the largest coordinate (the reference's own advice).
    s.tolerance = bvh_support::tolerance_for<float>(bvh_support::coordinate_scale(box));
    s.reference = std::make_unique<bvh_support::Reference<float>>(s.triangles, 4 * s.tolerance);
    s.reference_hits.assign(s.error_rays.size(), {});
    s.reference_shadow.assign(s.error_shadow_rays.size(), {});
    parallel_sum(s.error_rays.size(), options().threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) s.reference_hits[i] = s.reference->closest_hit(s.error_rays[i]);
        return std::size_t(0);
    });
    parallel_sum(s.error_shadow_rays.size(), options().threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) s.reference_shadow[i] = s.reference->any_hit(s.error_shadow_rays[i]);
        return std::size_t(0);
    });
    std::fprintf(stderr, "[bvh_bench] scene %s: reference for %zu + %zu rays (%.1f s)\n", s.name.c_str(),
                 s.error_rays.size(), s.error_shadow_rays.size(), seconds_since(start));
    return s;
}

const Triangles& scaling_soup(std::size_t n) {
    static std::map<std::size_t, Triangles> cache;
    auto found = cache.find(n);
    if (found == cache.end()) found = cache.emplace(n, soup(n, soup_seed)).first;
    return found->second;
}

}  // namespace bench
