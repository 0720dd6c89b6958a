// bvh_soak: random scenes at random scales and offsets, every query of four tree types against
// the long double brute force (bvh_support::Reference), for as long as asked. The suite's
// tests fix their scenes; this explores: it found a reference t that had lost 11 digits,
// double triangles far smaller than their scene that were hit at t = 0, and double edge
// functions falsely rounded to zero.
//
//   bvh_soak [--seconds S | --rounds N] [--seed K]
//
// Each round makes one scene (a soup, a closed sphere, a grid, a soup with duplicate and
// degenerate triangles, or a soup around a small closed sphere), float and double in turn,
// scales it by a random power of ten and moves it off the origin, then checks closest hit, any
// hit and region queries, on four tree types built from it and on one built from its triangles
// shuffled and at another scale, then refitted to it; then closest and any hit through up to
// six instances of it under random transforms. Rays from the small sphere's centre must hit it (or a soup triangle
// the reference puts in front). Prints each disagreement with the ray and triangle in hex
// floats; exits 1 if there was any. The same seed gives the same rounds.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <bvh/bvh.hpp>

#include "bvh_support/instances.hpp"
#include "bvh_support/reference.hpp"
#include "bvh_support/robust_scenes.hpp"
#include "bvh_support/scenes.hpp"

namespace {

using bvh_support::Random;
using bvh_support::Reference;
using bvh_support::Verdict;
using bvh_support::Wide;

template <class T>
struct SoakScene {
    std::string name;
    std::vector<bvh::Triangle<T>> triangles;
    std::size_t sphere_first = 0;  ///< index of the small sphere's first triangle (0: no sphere)
    double sphere_radius = 0;
};

/// The scale's exponent range keeps the scene, its rays and the reference's products finite.
template <class T>
SoakScene<T> random_scene(Random& random) {
    constexpr bool is_float = std::is_same_v<T, float>;
    SoakScene<T> scene;
    const double scale = std::pow(10.0, std::round(random.uniform(is_float ? -30 : -200, is_float ? 30 : 200)));
    const double offset = random.below(3) == 0 ? 0 : std::pow(10.0, random.uniform(0, is_float ? 5 : 12));
    const std::uint32_t seed = random.below(1u << 30);
    char what[160];
    bool is_soup = false;  // moved off the origin below (the sphere and the grid are placed as they are made)
    switch (random.below(5)) {
        case 0: {
            const std::size_t n = 20 + random.below(3000);
            scene.triangles = bvh_support::random_soup<T>(n, seed, scale, scale * std::pow(10.0, random.uniform(-3, 0)));
            std::snprintf(what, sizeof what, "soup of %zu", n);
            is_soup = true;
            break;
        }
        case 1: {
            const unsigned subdivisions = 1 + random.below(4);
            scene.triangles =
                bvh_support::icosphere<T>(subdivisions, scale, {offset * scale, -0.5 * offset * scale, 0.25 * offset * scale});
            std::snprintf(what, sizeof what, "sphere of %zu", scene.triangles.size());
            break;
        }
        case 2: {
            const std::size_t nx = 2 + random.below(60), ny = 2 + random.below(60);
            scene.triangles = bvh_support::grid<T>(nx, ny, scale);
            for (auto& t : scene.triangles)
                for (bvh::Vec3<T>* p : {&t.p0, &t.p1, &t.p2}) p->x = T(double(p->x) + offset * scale);
            std::snprintf(what, sizeof what, "grid %zu x %zu", nx, ny);
            break;
        }
        case 3: {
            const std::size_t n = 20 + random.below(1000);
            scene.triangles = bvh_support::random_soup<T>(n, seed, scale, scale * 0.3);
            for (std::size_t i = 0; i < n / 4; ++i) {
                bvh::Triangle<T> copy = scene.triangles[random.below(std::uint32_t(n))];
                const std::uint32_t kind = random.below(3);
                if (kind == 1) copy.p2 = copy.p1;                                       // two equal vertices
                if (kind == 2) copy.p2 = copy.p0 + (copy.p1 - copy.p0) * T(0.5);         // collinear, up to rounding
                scene.triangles.push_back(copy);                                        // kind 0: a duplicate
            }
            std::snprintf(what, sizeof what, "soup of %zu with duplicates and degenerates", scene.triangles.size());
            is_soup = true;
            break;
        }
        default: {
            // The sphere's size is relative to the scene's: the frame follows the scene, so the
            // sphere is tested where it lies.
            scene.triangles = bvh_support::random_soup<T>(200 + random.below(800), seed, scale, scale * 0.05);
            // Up to 10^-150 of the scene in double, but kept 10^10 above its smallest normal.
            const double smallest_ratio = is_float ? 6 : std::min(150.0, std::log10(scale) + 297);
            scene.sphere_radius = scale * std::pow(10.0, -random.uniform(1, smallest_ratio));
            const auto sphere = bvh_support::icosphere<T>(1 + random.below(3), scene.sphere_radius);
            scene.sphere_first = scene.triangles.size();
            scene.triangles.insert(scene.triangles.end(), sphere.begin(), sphere.end());
            std::snprintf(what, sizeof what, "soup around a sphere of radius %g", scene.sphere_radius);
            break;
        }
    }
    // The soup around the small sphere stays at the origin, where the sphere's rays start.
    if (is_soup && offset > 0) {
        const double shift = (random.below(2) ? 1 : -1) * offset * scale;
        for (auto& t : scene.triangles)
            for (bvh::Vec3<T>* p : {&t.p0, &t.p1, &t.p2}) p->x = T(double(p->x) + shift), p->y = T(double(p->y) - 0.5 * shift);
    }
    char name[300];
    std::snprintf(name, sizeof name, "%s %s, scale %g, offset %g", is_float ? "float" : "double", what, scale,
                  scene.sphere_first == 0 ? offset : 0.0);
    scene.name = name;
    return scene;
}

template <class T>
void print_case(const bvh::Ray<T>& ray, const std::vector<bvh::Triangle<T>>& triangles, std::optional<std::uint32_t> a,
                std::optional<std::uint32_t> b) {
    std::printf("  ray origin %a %a %a direction %a %a %a tmin %a tmax %a\n", double(ray.origin.x), double(ray.origin.y),
                double(ray.origin.z), double(ray.direction.x), double(ray.direction.y), double(ray.direction.z),
                double(ray.tmin), double(ray.tmax));
    for (const auto index : {a, b}) {
        if (!index || *index >= triangles.size()) continue;
        const auto& t = triangles[*index];
        std::printf("  triangle %u: %a %a %a | %a %a %a | %a %a %a\n", *index, double(t.p0.x), double(t.p0.y),
                    double(t.p0.z), double(t.p1.x), double(t.p1.y), double(t.p1.z), double(t.p2.x), double(t.p2.y),
                    double(t.p2.z));
    }
}

struct Counts {
    std::size_t queries = 0, wrong = 0;
};

/// The tree checked: built from the scene, or (when `built_from` is given) built from other
/// triangles and refitted to the scene's.
template <class Tree, class T>
void check_tree(const char* tree_name, const SoakScene<T>& scene, const Reference<T>& reference,
                const std::vector<bvh::Ray<T>>& rays, const std::vector<bvh::Ray<T>>& occlusion_rays,
                const std::vector<bvh::Aabb<T>>& regions, Wide tolerance, Counts& counts,
                const std::vector<bvh::Triangle<T>>* built_from = nullptr) {
    bvh::BuildOptions options;
    options.threads = 1;
    Tree tree(built_from ? *built_from : scene.triangles, options);
    if (built_from) tree.refit(scene.triangles);
    const auto report = [&](const char* query, const std::string& detail) {
        if (counts.wrong++ < 50) std::printf("WRONG %s, %s tree, %s: %s\n", query, tree_name, scene.name.c_str(), detail.c_str());
    };
    for (const auto& ray : rays) {
        const auto expected = reference.closest_hit(ray);
        const auto hit = tree.closest_hit(ray);
        const Verdict verdict = reference.judge(ray, expected, hit, tolerance);
        ++counts.queries;
        if (verdict == Verdict::agree || verdict == Verdict::excused) continue;
        char detail[200];
        std::snprintf(detail, sizeof detail, "%s: reference %s %u at t %.17Lg, tree %s %u at t %.17g", to_string(verdict),
                      expected.hit ? "hit" : "miss", expected.primitive, static_cast<long double>(expected.t),
                      hit ? "hit" : "miss", hit ? hit->primitive : 0u, hit ? double(hit->t) : 0.0);
        report("closest hit", detail);
        print_case(ray, scene.triangles, expected.hit ? std::optional<std::uint32_t>(expected.primitive) : std::nullopt,
                   hit ? std::optional<std::uint32_t>(hit->primitive) : std::nullopt);
    }
    for (const auto& ray : occlusion_rays) {
        const auto expected = reference.any_hit(ray);
        const bool hit = tree.any_hit(ray);
        ++counts.queries;
        const Verdict verdict = Reference<T>::judge(expected, hit, tolerance);
        if (verdict == Verdict::agree || verdict == Verdict::excused) continue;
        report("any hit", std::string("reference ") + (expected.hit ? "hit" : "miss") + ", tree " + (hit ? "hit" : "miss"));
        print_case(ray, scene.triangles, std::nullopt, std::nullopt);
    }
    std::vector<std::uint32_t> found;
    for (const auto& region : regions) {
        found.clear();
        tree.query(region, [&](const auto&, std::uint32_t id) { found.push_back(id); });
        std::sort(found.begin(), found.end());
        ++counts.queries;
        if (found != reference.query(region))
            report("region", std::to_string(found.size()) + " found, " + std::to_string(reference.query(region).size()) +
                                 " expected");
    }
    if (scene.sphere_first == 0) return;
    // From the small sphere's centre every ray meets the sphere between its faces' distance
    // (at least 3/4 of the radius at these subdivisions) and the radius.
    Random directions(7);
    for (std::size_t i = 0; i < bvh_support::effort(300); ++i) {
        const bvh::Vec3<T> direction(T(directions.uniform(-1, 1)), T(directions.uniform(-1, 1)), T(directions.uniform(-1, 1)));
        const bvh::Ray<T> ray{bvh::Vec3<T>(0), direction, 0, std::numeric_limits<T>::infinity()};
        const double length = std::sqrt(double(direction.x) * double(direction.x) + double(direction.y) * double(direction.y) +
                                        double(direction.z) * double(direction.z));
        const double radius_t = scene.sphere_radius / length;
        const auto hit = tree.closest_hit(ray);
        bool right;
        if (hit && hit->primitive < scene.sphere_first) {  // a soup triangle in front: the reference decides
            const Verdict verdict = reference.judge(ray, reference.closest_hit(ray), hit, tolerance);
            right = verdict == Verdict::agree || verdict == Verdict::excused;
        } else {
            right = hit && double(hit->t) > 0.75 * radius_t && double(hit->t) <= radius_t * (1 + 1e-5);
        }
        bvh::Ray<T> shadow = ray;
        shadow.tmax = T(radius_t * 1.01);
        const bool occluded = tree.any_hit(shadow);
        counts.queries += 2;
        if (right && occluded) continue;
        char detail[160];
        std::snprintf(detail, sizeof detail, "%s %u at t %.9g (radius at t %.9g), shadow ray %s", hit ? "hit" : "miss",
                      hit ? hit->primitive : 0u, hit ? double(hit->t) : 0.0, radius_t, occluded ? "occluded" : "free");
        report("ray from the sphere's centre", detail);
        print_case(ray, scene.triangles, std::nullopt, hit ? std::optional<std::uint32_t>(hit->primitive) : std::nullopt);
    }
}

/// What a refitted tree starts from: the scene's triangles shuffled (the topology then fits
/// none of the final geometry) and moved to another random scale, so that refit has to change
/// the layout's frame as well as every box.
template <class T>
std::vector<bvh::Triangle<T>> refit_start(const std::vector<bvh::Triangle<T>>& triangles, Wide scene_scale,
                                          Random& random) {
    constexpr bool is_float = std::is_same_v<T, float>;
    const double exponent = std::round(random.uniform(is_float ? -30 : -200, is_float ? 30 : 200));
    const Wide factor = std::pow(Wide(10), Wide(exponent)) / scene_scale;
    std::vector<bvh::Triangle<T>> start(triangles.size());
    for (std::size_t i = 0; i < triangles.size(); ++i) {
        const bvh::Triangle<T>& from = triangles[random.below(std::uint32_t(triangles.size()))];
        const auto scaled = [&](const bvh::Vec3<T>& p) {
            return bvh::Vec3<T>(T(Wide(p.x) * factor), T(Wide(p.y) * factor), T(Wide(p.z) * factor));
        };
        start[i] = {scaled(from.p0), scaled(from.p1), scaled(from.p2)};
    }
    return start;
}

/// Up to six instances of the scene, centred in object space (the object ray is rounded where
/// the mesh lies there: docs/precision.md, "Instances"), under random rotations, scales by
/// 10^[-10, 10] (float) or 10^[-100, 100] (double), mirrors, and translations within ten
/// instance sizes, judged against the brute force over the world-space triangles.
template <class T>
void check_instances(const SoakScene<T>& scene, Random& random, Counts& counts) {
    constexpr bool is_float = std::is_same_v<T, float>;
    const bvh::Aabb<T> box = bvh_support::bounds_of(scene.triangles);
    const bvh::Vec3<T> centre = box.center();
    std::vector<bvh::Triangle<T>> centred;
    for (const auto& t : scene.triangles) centred.push_back({t.p0 - centre, t.p1 - centre, t.p2 - centre});
    bvh_support::World<T> world({centred});
    const double size = double(bvh_support::coordinate_scale(bvh_support::bounds_of(centred)));
    // The world's coordinates stay within 10^+-33 (float) or 10^+-280 (double).
    const double log_size = std::log10(size), limit = is_float ? 33 : 280, range = is_float ? 10 : 100;
    const double log_scale =
        std::round(random.uniform(std::max(-range, -limit - log_size), std::min(range, limit - 1 - log_size)));
    const double scale = std::pow(10.0, log_scale);
    const double spread = size * scale * std::pow(10.0, random.uniform(0, 1));
    const std::uint32_t count = 1 + random.below(6);
    for (std::uint32_t i = 0; i < count; ++i)
        world.add(0, bvh_support::random_placement<T>(random, spread, scale / 2, scale * 2));
    bvh::BuildOptions options;
    options.threads = 1;
    const bvh_support::TopTree<T> top(world.instances, options);
    const std::uint32_t seed = random.below(1u << 30);
    auto rays = bvh_support::rays_from_shell(top.bounds(), bvh_support::effort(400), seed);
    const auto inside = bvh_support::rays_from_inside(top.bounds(), bvh_support::effort(400), seed + 1);
    rays.insert(rays.end(), inside.begin(), inside.end());
    const bvh_support::Agreement agreement = bvh_support::judge_rays(world, top, rays, 64);
    counts.queries += 2 * agreement.rays;
    const std::size_t wrong = agreement.wrong_closest + agreement.wrong_any + agreement.wrong_index;
    if (wrong == 0) return;
    if (counts.wrong < 50)
        std::printf("WRONG instances, %s, %u instances scaled by 1e%.0f, spread %.3g: %zu closest, %zu any, %zu ids of %zu rays\n",
                    scene.name.c_str(), unsigned(count), log_scale, spread, agreement.wrong_closest, agreement.wrong_any,
                    agreement.wrong_index, agreement.rays);
    counts.wrong += wrong;
}

template <class T>
void soak_round(Random& random, Counts& counts) {
    const SoakScene<T> scene = random_scene<T>(random);
    const bvh::Aabb<T> box = bvh_support::bounds_of(scene.triangles);
    const std::uint32_t seed = random.below(1u << 30);
    std::vector<bvh::Ray<T>> rays;
    using bvh_support::effort;  // a tenth in sanitizer and unoptimised builds
    for (const auto& set : {bvh_support::rays_from_shell(box, effort(600), seed),
                            bvh_support::random_rays(box, effort(400), seed + 1),
                            bvh_support::rays_from_inside(box, effort(400), seed + 2)})
        rays.insert(rays.end(), set.begin(), set.end());
    // Occlusion rays: the same rays cut at a random length up to 1.5 scene sizes. Their own
    // generator, so that the rounds a seed makes do not depend on the ray counts (effort).
    const double size = std::max({double(box.extent().x), double(box.extent().y), double(box.extent().z), 1e-300});
    Random lengths(seed + 3);
    std::vector<bvh::Ray<T>> occlusion_rays;
    for (auto ray : rays) {
        const double length = std::sqrt(double(ray.direction.x) * double(ray.direction.x) +
                                        double(ray.direction.y) * double(ray.direction.y) +
                                        double(ray.direction.z) * double(ray.direction.z));
        ray.tmax = T(lengths.uniform(0, 1.5) * size / length);
        occlusion_rays.push_back(ray);
    }
    const auto regions = bvh_support::random_boxes(box, effort(60), seed + 4);
    const Wide tolerance = bvh_support::tolerance_for<T>(bvh_support::coordinate_scale(box) * 2);
    const Reference<T> reference(scene.triangles, 4 * tolerance);
    using bvh::Triangle;
    check_tree<bvh::Bvh<Triangle<T>>>("default", scene, reference, rays, occlusion_rays, regions, tolerance, counts);
    check_tree<bvh::Bvh<Triangle<T>, bvh::SweepSahSplit, 1>>("sweep, leaf 1", scene, reference, rays, occlusion_rays,
                                                             regions, tolerance, counts);
    check_tree<bvh::Bvh<Triangle<T>, bvh::MedianSplit, 16>>("median, leaf 16", scene, reference, rays, occlusion_rays,
                                                            regions, tolerance, counts);
    check_tree<bvh::Bvh<Triangle<T>, bvh::MidpointSplit, 2>>("midpoint, leaf 2", scene, reference, rays, occlusion_rays,
                                                             regions, tolerance, counts);
    // Its own generator, so that the scenes a seed makes are those it made before refit was soaked.
    Random refit_random(seed + 5);
    const auto start = refit_start(scene.triangles, bvh_support::coordinate_scale(box), refit_random);
    check_tree<bvh::Bvh<Triangle<T>>>("default, refitted", scene, reference, rays, occlusion_rays, regions, tolerance,
                                      counts, &start);
    Random instance_random(seed + 6);
    check_instances(scene, instance_random, counts);
}

}  // namespace

int main(int argc, char** argv) {
    double seconds = 60;
    long rounds = -1;
    std::uint32_t seed = 1;
    for (int i = 1; i < argc; ++i) {
        const bool has_value = i + 1 < argc;
        if (!std::strcmp(argv[i], "--seconds") && has_value) {
            seconds = std::atof(argv[++i]);
        } else if (!std::strcmp(argv[i], "--rounds") && has_value) {
            rounds = std::atol(argv[++i]);
        } else if (!std::strcmp(argv[i], "--seed") && has_value) {
            seed = std::uint32_t(std::strtoul(argv[++i], nullptr, 10));
        } else {
            std::fprintf(stderr, "usage: %s [--seconds S | --rounds N] [--seed K]\n", argv[0]);
            return 2;
        }
    }
    Random random(seed);
    Counts counts;
    const auto start = std::chrono::steady_clock::now();
    const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    long round = 0;
    for (; rounds >= 0 ? round < rounds : elapsed() < seconds; ++round) {
        if (round % 2 == 0)
            soak_round<float>(random, counts);
        else
            soak_round<double>(random, counts);
        if ((round + 1) % 50 == 0) {
            std::printf("%ld rounds, %zu queries, %zu wrong, %.0f s\n", round + 1, counts.queries, counts.wrong, elapsed());
            std::fflush(stdout);
        }
    }
    std::printf("bvh_soak: seed %u, %ld rounds, %zu queries, %zu wrong\n", unsigned(seed), round, counts.queries,
                counts.wrong);
    return counts.wrong == 0 ? 0 : 1;
}
