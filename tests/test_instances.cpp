// Instancing (instance.hpp): a top-level tree over instances of shared bottom trees, checked
// against a brute force over every instance's triangles transformed to world space in long
// double; watertightness inside an instance; rejected transforms; memory per instance.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "bvh_support/instances.hpp"
#include "bvh_support/robust_scenes.hpp"
#include "test_support.hpp"

namespace {

using bvh_support::Agreement;
using bvh_support::judge_rays;
using bvh_support::place;
using bvh_support::Placement;
using bvh_support::random_placement;
using bvh_support::to_world;
using bvh_support::Wide;
using bvh_support::widen;
using bvh_support::World;
template <class T>
using Tree = bvh_support::BottomTree<T>;
template <class T>
using Top = bvh_support::TopTree<T>;

/// Rays from a shell around the scene at its centre, some with a cut interval.
template <class T>
std::vector<bvh::Ray<T>> test_rays(const bvh::Aabb<T>& box, std::size_t count, std::uint32_t seed) {
    auto rays = bvh_support::rays_from_shell(box, count / 2, seed);
    const auto inside = bvh_support::rays_from_inside(box, count - count / 2, seed + 1);
    rays.insert(rays.end(), inside.begin(), inside.end());
    // The shell's directions reach the aim point at t = 1: cut some before, start some after.
    for (std::size_t i = 0; i < rays.size(); i += 3) rays[i].tmax = T(0.9);
    for (std::size_t i = 1; i < rays.size(); i += 5) rays[i].tmin = T(0.3);
    return rays;
}

template <class T>
void report(const char* what, const Agreement& a) {
    INFO(what << ": " << a.rays << " rays, " << a.hits << " reference hits, max t error " << double(a.max_t_error)
              << " u");
    CHECK(a.hits > a.rays / 5);
    CHECK(a.wrong_index == 0);
    CHECK(a.wrong_closest == 0);
    CHECK(a.wrong_any == 0);
    // Measured figures for docs/precision.md (t error relative to |o - c| + extent).
    std::printf("[instances] %s %s: max |t - t_ref| |d| |cos| = %.2f u (|o - c| + extent)\n", test::scalar_name<T>(),
                what, double(a.max_t_error));
}

/// The four placements of the contract: rotation, non-uniform scale, mirror, far translation.
template <class T>
std::vector<std::pair<const char*, Placement<T>>> contract_placements() {
    return {{"rotation", place<T>({0.9, 0.3, -0.2, 0.4}, {1, 1, 1}, {0.5, -0.25, 2})},
            {"non-uniform scale", place<T>({0.7, -0.1, 0.5, 0.3}, {3, 0.5, 1.5}, {-1, 2, 0.5})},
            {"mirror", place<T>({0.2, 0.8, 0.1, -0.5}, {-1.25, 1, 1}, {0, 0, -3})},
            {"translation 1e6", place<T>({0.6, 0.2, 0.7, -0.1}, {1, 1, 1}, {1e6, -1e6, 1e6})}};
}

/// Unique undirected edges of an indexed mesh.
template <class T>
std::vector<std::pair<std::uint32_t, std::uint32_t>> edges_of(const bvh_support::IndexedMesh<T>& mesh) {
    std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
    for (const auto& f : mesh.faces)
        for (int k = 0; k < 3; ++k) edges.insert(std::minmax(f[k], f[(k + 1) % 3]));
    return {edges.begin(), edges.end()};
}

template <class T>
std::string build_error(const std::vector<bvh::Instance<Tree<T>>>& instances) {
    try {
        const Top<T> top(instances);
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEMPLATE_TEST_CASE(
    "instances: a closed mesh under rotation, non-uniform scale, mirror and a 1e6 translation agrees "
    "with a long-double brute force",
    "[instances]", float, double) {
    using T = TestType;
    for (const auto& [name, placement] : contract_placements<T>()) {
        World<T> world({bvh_support::icosphere<T>(3, 1.0, {0.1, -0.2, 0.3})});
        world.add(0, placement);
        // A second, plain copy beside it, so the top level has a tree to walk.
        auto beside = placement;
        beside.transform[3] += glm::vec<4, T>(T(2.5), T(0), T(0), T(0));
        world.add(0, beside);
        const Top<T> top(world.instances);
        REQUIRE(top.size() == 2);
        report<T>(name, judge_rays(world, top, test_rays(top.bounds(), bvh_support::effort(3000), 11), 64));
    }
}

TEMPLATE_TEST_CASE("instances: many instances of two meshes with random transforms agree with a brute force",
                   "[instances]", float, double) {
    using T = TestType;
    World<T> world({bvh_support::icosphere<T>(2, 1.0), bvh_support::random_soup<T>(300, 3, 1.0, 0.3)});
    bvh_support::Random random(23);
    for (std::uint32_t i = 0; i < 150; ++i) world.add(i % 2, random_placement<T>(random, 12, 0.3, 1.5, i % 3 == 0));
    const Top<T> top(world.instances);
    test::check_invariants(top, world.instances);
    report<T>("150 random instances",
              judge_rays(world, top, test_rays(top.bounds(), bvh_support::effort(3000), 5), 64));

    // Region queries report the instances whose world box overlaps the region; every world box
    // holds its instance's transformed triangles (so no instance with a triangle in the
    // region is left out).
    std::size_t loose = 0, wrong_sets = 0, missing = 0;
    const auto triangles = world.world_triangles();
    const auto shift = world.shift();
    for (std::size_t i = 0; i < world.instances.size(); ++i) {
        const bvh::Aabb<T> box = world.instances[i].bounds();
        for (std::uint32_t k = world.first[i]; k < world.first[i] + world.meshes[world.mesh_of[i]].size(); ++k)
            for (const auto& p : {triangles[k].p0, triangles[k].p1, triangles[k].p2})
                for (int a = 0; a < 3; ++a)
                    if (p[a] + shift[a] < Wide(box.min[a]) || p[a] + shift[a] > Wide(box.max[a])) ++loose;
    }
    const bvh_support::Reference<Wide> reference(triangles, 1);
    for (const auto& region : bvh_support::random_boxes(top.bounds(), 300, 8)) {
        std::set<std::uint32_t> found, expected, touched;
        top.query(region, [&](const bvh::Instance<Tree<T>>& instance, std::uint32_t index) {
            found.insert(index);
            CHECK(instance.id == 1000 + index);
        });
        for (std::uint32_t i = 0; i < world.instances.size(); ++i)
            if (world.instances[i].bounds().overlaps(region)) expected.insert(i);
        const bvh::Aabb<Wide> wide_region{widen(region.min) - world.shift(), widen(region.max) - world.shift()};
        for (const std::uint32_t k : reference.query(bvh::Aabb<Wide>{wide_region}))
            touched.insert(
                std::uint32_t(std::upper_bound(world.first.begin(), world.first.end(), k) - world.first.begin() - 1));
        wrong_sets += found != expected;
        for (const std::uint32_t i : touched) missing += !found.count(i);
    }
    CHECK(loose == 0);
    CHECK(wrong_sets == 0);
    CHECK(missing == 0);
}

TEMPLATE_TEST_CASE("instances: rays through every vertex and edge of a closed mesh's instance hit it", "[instances]",
                   float, double) {
    using T = TestType;
    const auto mesh = bvh_support::icosphere_mesh<T>(3, 1.0, {0.1, -0.2, 0.3});
    const Tree<T> tree(mesh.triangles());
    std::size_t rays = 0, misses = 0;
    for (const auto& [name, placement] : contract_placements<T>()) {
        const std::vector<bvh::Instance<Tree<T>>> instances = {{&tree, placement.transform, 0}};
        const Top<T> top(instances);
        const bvh::Vec3<Wide> centre = to_world(placement.transform, bvh::Vec3<Wide>(0.1L, -0.2L, 0.3L));
        std::vector<bvh::Vec3<Wide>> targets;
        for (const auto& v : mesh.vertices) targets.push_back(widen(v));
        for (const auto& [a, b] : edges_of(mesh)) {
            const auto pa = widen(mesh.vertices[a]), pb = widen(mesh.vertices[b]);
            targets.push_back((pa + pb) * 0.5L);
            targets.push_back(pa + (pb - pa) * 0.25L);
        }
        bvh_support::Random random(7);
        std::size_t case_misses = 0;
        for (const auto& object_target : targets) {
            const bvh::Vec3<Wide> target = to_world(placement.transform, object_target), out = target - centre;
            const auto to_t = [](const bvh::Vec3<Wide>& p) { return bvh::Vec3<T>(T(p.x), T(p.y), T(p.z)); };
            // Outwards from the centre through the target, and inwards from outside through it:
            // both cross the closed surface, whatever the rounding of the ray's transform.
            for (const bvh::Ray<T>& ray :
                 {bvh::Ray<T>{to_t(centre), to_t(out)}, bvh::Ray<T>{to_t(centre + out * 3.0L), to_t(-out)}}) {
                ++rays;
                if (!top.closest_hit(ray) || !top.any_hit(ray)) ++case_misses;
            }
        }
        for (int i = 0; i < 4000; ++i) {  // random directions from inside
            const auto d = random.direction();
            const bvh::Ray<T> ray{bvh::Vec3<T>(T(centre.x), T(centre.y), T(centre.z)), {T(d[0]), T(d[1]), T(d[2])}};
            ++rays;
            if (!top.closest_hit(ray)) ++case_misses;
        }
        INFO(name);
        CHECK(case_misses == 0);
        misses += case_misses;
    }
    INFO(rays << " rays");
    CHECK(misses == 0);
}

TEMPLATE_TEST_CASE(
    "instances: singular, non-finite and non-affine transforms are rejected at build, naming the "
    "instance",
    "[instances]", float, double) {
    using T = TestType;
    const Tree<T> tree(bvh_support::icosphere<T>(1));
    const Tree<T> empty;
    const glm::mat<4, 4, T> identity(T(1));
    const auto with = [&](glm::mat<4, 4, T> bad, const Tree<T>* bad_tree = nullptr) {
        std::vector<bvh::Instance<Tree<T>>> instances(4, {&tree, identity, 0});
        instances[2] = {bad_tree ? bad_tree : &tree, bad, 0};
        return build_error<T>(instances);
    };
    CHECK(with(identity).empty());
    auto m = identity;
    m[1] = glm::vec<4, T>(0);  // a zero column
    CHECK(with(m) == "bvh::Bvh: primitive 2: the transform is not invertible");
    m = identity;
    m[2] = m[0] + m[1];  // dependent columns
    m[2][3] = 0;
    CHECK(with(m) == "bvh::Bvh: primitive 2: the transform is not invertible");
    for (const T bad : {std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity()}) {
        m = identity;
        m[3][1] = bad;
        CHECK(with(m) == "bvh::Bvh: primitive 2: the transform has a non-finite entry");
        m = identity;
        m[0][0] = bad;
        CHECK(with(m) == "bvh::Bvh: primitive 2: the transform has a non-finite entry");
    }
    m = identity;
    m[2][3] = T(0.5);  // projective
    CHECK(with(m) == "bvh::Bvh: primitive 2: the transform is not affine (its last row must be 0 0 0 1)");
    m = identity;
    m[3][3] = 2;
    CHECK(with(m) == "bvh::Bvh: primitive 2: the transform is not affine (its last row must be 0 0 0 1)");
    CHECK(with(identity, &empty) == "bvh::Bvh: primitive 2: the instance's tree is empty");
    std::vector<bvh::Instance<Tree<T>>> null_tree = {{nullptr, identity, 0}};
    CHECK(build_error<T>(null_tree) == "bvh::Bvh: primitive 0: the instance has no tree");

    // refit rejects alike and keeps the tree.
    std::vector<bvh::Instance<Tree<T>>> instances(3, {&tree, identity, 0});
    instances[1].transform[3] = glm::vec<4, T>(5, 0, 0, 1);
    Top<T> top(instances);
    auto moved = instances;
    moved[1].transform[0][0] = 0;
    moved[1].transform[0][1] = 0;
    moved[1].transform[0][2] = 0;
    CHECK_THROWS_AS(top.refit(moved), std::invalid_argument);
    const bvh::Ray<T> ray{{5, 0, -5}, {0, 0, 1}};
    REQUIRE(top.closest_hit(ray));
    CHECK(top.closest_hit(ray)->instance == 1);
}

TEMPLATE_TEST_CASE("instances: refit moves instances, and each query follows the new transforms", "[instances]", float,
                   double) {
    using T = TestType;
    World<T> world({bvh_support::icosphere<T>(2, 1.0)});
    bvh_support::Random random(31);
    for (int i = 0; i < 40; ++i) world.add(0, random_placement<T>(random, 6, 0.5, 1.2));
    Top<T> top(world.instances);
    for (auto& instance : world.instances)
        instance = {instance.tree, random_placement<T>(random, 6, 0.5, 1.2).transform, instance.id};
    top.refit(world.instances);
    report<T>("40 instances after refit", judge_rays(world, top, test_rays(top.bounds(), 1500, 9), 64));
}

TEMPLATE_TEST_CASE("instances: one bottom tree shared by many instances; the top tree costs O(instances)",
                   "[instances]", float, double) {
    using T = TestType;
    const Tree<T> tree(bvh_support::icosphere<T>(5));  // 20480 triangles
    const std::size_t bottom = tree.stats().memory_bytes;
    std::vector<double> per_instance;
    for (const std::size_t n : {1000u, 4000u, 16000u}) {
        std::vector<bvh::Instance<Tree<T>>> instances;
        for (std::size_t i = 0; i < n; ++i) {
            glm::mat<4, 4, T> m(T(1));
            m[3] = glm::vec<4, T>(T(3 * (i % 100)), T(3 * (i / 100)), 0, 1);
            instances.push_back({&tree, m, std::uint32_t(i)});
        }
        const Top<T> top(instances);
        const std::size_t bytes = top.stats().memory_bytes;
        per_instance.push_back(double(bytes) / double(n));
        INFO(n << " instances: " << bytes << " bytes, bottom tree " << bottom);
        if (n == 1000) CHECK(bytes < bottom);  // the bottom tree is not counted (nor copied)
        // Every instance answers, under its own index.
        std::size_t wrong = 0;
        for (std::size_t i = 0; i < n; i += 7) {
            const bvh::Ray<T> ray{{T(3 * (i % 100)), T(3 * (i / 100)), T(-5)}, {0, 0, 1}};
            const auto hit = top.closest_hit(ray);
            wrong += !hit || hit->instance != i || !(std::abs(hit->t - T(4)) < T(1e-3));
        }
        CHECK(wrong == 0);
    }
    INFO("bytes per instance: " << per_instance[0] << ", " << per_instance[1] << ", " << per_instance[2]);
    // Linear: the same cost per instance (within 25 %) at 1000 and 16000 instances; a bottom
    // tree counted once would add bottom / 1000 bytes per instance at 1000.
    CHECK(per_instance[2] < 1.25 * per_instance[0]);
    CHECK(per_instance[0] < 1.25 * per_instance[2]);
    CHECK(per_instance[2] < 4 * sizeof(bvh::Instance<Tree<T>>));
}

TEMPLATE_TEST_CASE("instances: the object-space ray is the same bit for bit whichever instructions compute it",
                   "[instances]", float, double) {
    using T = TestType;
    const Tree<T> tree(bvh_support::icosphere<T>(1, 1.0));
    bvh_support::Random random(31);
    std::size_t rays = 0, different = 0, interval_changed = 0;
    for (int i = 0; i < 200; ++i) {
        const double spread = i % 4 == 0 ? 0.0 : i % 4 == 1 ? 10.0 : i % 4 == 2 ? 1e6 : 1e-3;
        const double scale = std::pow(10.0, random.uniform(-3, 3));
        bvh::Instance<Tree<T>> instance{
            &tree, random_placement<T>(random, spread, scale, 2 * scale, i % 5 == 0).transform, std::uint32_t(i)};
        instance.prepare();
        for (int k = 0; k < 50; ++k) {
            bvh::Ray<T> ray;
            for (int a = 0; a < 3; ++a) {
                ray.origin[a] = T(random.uniform(-2, 2) * (spread + 1));
                // Some axis-parallel rays: zero components, as renderers' shadow and probe rays have.
                ray.direction[a] = k % 7 == a ? T(0) : T(random.uniform(-1, 1));
            }
            ray.tmin = k % 3 == 0 ? T(0) : T(random.uniform(0, 1));
            ray.tmax = k % 2 == 0 ? std::numeric_limits<T>::infinity() : T(random.uniform(1, 100));
            const bvh::Ray<T> fast = instance.to_object(ray), reference = instance.to_object_scalar(ray);
            const T got[8] = {fast.origin.x,    fast.origin.y,    fast.origin.z, fast.direction.x,
                              fast.direction.y, fast.direction.z, fast.tmin,     fast.tmax};
            const T want[8] = {reference.origin.x,    reference.origin.y,    reference.origin.z, reference.direction.x,
                               reference.direction.y, reference.direction.z, reference.tmin,     reference.tmax};
            ++rays;
            different += std::memcmp(got, want, sizeof got) != 0;
            interval_changed += !(reference.tmin == ray.tmin && reference.tmax == ray.tmax);
        }
    }
    INFO(rays << " rays, " << different << " object rays differ from the one-lane reference");
    CHECK(different == 0);
    CHECK(interval_changed == 0);  // t carries over: [tmin, tmax] as given
}

#if BVH_HAVE_AVX2_KERNELS
// Only float instances over 8-wide trees have a vector kernel for their box, on CPUs with
// AVX2 (elsewhere bounds() is bounds_scalar()).
TEST_CASE("instances: the instance's box is the same bit for bit whichever instructions compute it",
          "[instances]") {
    using T = float;
    if (!bvh::isa_available(bvh::Isa::avx2)) {
        WARN("no AVX2 on this CPU: bounds() is bounds_scalar() here");
        return;
    }
    // Trees whose root uses 2 to 8 lanes (the unused ones must not count), of unit and of 1e5
    // size, placed near the origin, 1e6 away and scaled from 1e-2 to 1e2.
    std::vector<Tree<T>> trees;
    trees.emplace_back(bvh_support::icosphere<T>(2, 1.0));
    trees.emplace_back(bvh_support::random_soup<T>(3, 5, 1.0, 0.3));
    trees.emplace_back(bvh_support::random_soup<T>(40, 6, 1e5, 0.1));
    bvh_support::Random random(41);
    std::size_t boxes = 0, different = 0;
    for (const Tree<T>& tree : trees)
        for (int i = 0; i < 300; ++i) {
            const double spread = i % 3 == 0 ? 1.0 : i % 3 == 1 ? 1e6 : 1e-3;
            const bvh::Instance<Tree<T>> instance{
                &tree, random_placement<T>(random, spread, 1e-2, 1e2, i % 7 == 0).transform, std::uint32_t(i)};
            const bvh::Aabb<T> fast = instance.bounds(), reference = instance.bounds_scalar();
            ++boxes;
            different += std::memcmp(&fast, &reference, sizeof fast) != 0;
        }
    INFO(boxes << " boxes, " << different << " differ from the one-lane reference");
    CHECK(different == 0);
}
#endif

TEMPLATE_TEST_CASE(
    "instances: an instance's box holds every transformed triangle and is no looser than the "
    "image of its tree's box",
    "[instances]", float, double) {
    using T = TestType;
    bvh_support::Random random(37);
    // Ordinary coordinates (the box from the root's children) and coordinates in the scaled frame
    // (above 2^32 for float, 2^256 for double: the box from the tree's own box).
    for (const double size : {1.0, std::is_same_v<T, float> ? 1e30 : 1e90}) {
        // A rod of small triangles along the diagonal: its box is a cube, its root's children
        // are small cubes along the diagonal.
        std::vector<bvh::Triangle<T>> mesh;
        for (int i = 0; i < 400; ++i) {
            const double s = 1 + i / 40.0;
            const auto at = [&](double dx, double dy, double dz) {
                return bvh::Vec3<T>(T((s + dx) * size), T((s + dy) * size), T((s + dz) * size));
            };
            mesh.push_back({at(0, 0, 0), at(0.05, 0, 0.02), at(0, 0.05, 0.03)});
        }
        const Tree<T> tree(mesh);
        INFO("mesh scale " << size << ", frame exponent " << tree.frame_exponent());
        CHECK((tree.frame_exponent() != 0) == (size > 1));
        const bvh::Aabb<T> local = tree.bounds();
        std::size_t tighter = 0, outside = 0, looser = 0;
        for (int i = 0; i < 100; ++i) {
            const auto placement = random_placement<T>(random, 10 * size, 0.5, 2);
            const bvh::Instance<Tree<T>> instance{&tree, placement.transform, 0};
            const bvh::Aabb<T> box = instance.bounds();
            // The image of the tree's box in long double, as corners: the loosest box allowed.
            bvh::Aabb<Wide> image{bvh::Vec3<Wide>(std::numeric_limits<Wide>::infinity()),
                                  bvh::Vec3<Wide>(-std::numeric_limits<Wide>::infinity())};
            for (int corner = 0; corner < 8; ++corner) {
                const bvh::Vec3<Wide> p(Wide(corner & 1 ? local.max.x : local.min.x),
                                        Wide(corner & 2 ? local.max.y : local.min.y),
                                        Wide(corner & 4 ? local.max.z : local.min.z));
                image.extend(to_world(placement.transform, p));
            }
            const Wide slack = 1e-5L * size * 40;  // the box's outward rounding, in T
            for (int a = 0; a < 3; ++a)
                looser += Wide(box.min[a]) < image.min[a] - slack || Wide(box.max[a]) > image.max[a] + slack;
            Wide box_extent = 0, image_extent = 0;
            for (int a = 0; a < 3; ++a)
                box_extent += Wide(box.max[a]) - Wide(box.min[a]), image_extent += image.max[a] - image.min[a];
            tighter += box_extent < image_extent * 0.995L;
            for (const auto& t : mesh)
                for (const auto& p : {t.p0, t.p1, t.p2}) {
                    const bvh::Vec3<Wide> w = to_world(placement.transform, widen(p));
                    for (int a = 0; a < 3; ++a) outside += w[a] < Wide(box.min[a]) || w[a] > Wide(box.max[a]);
                }
        }
        CHECK(outside == 0);
        CHECK(looser == 0);
        // Rotated, the children's images hug the rod better than its whole box's image does.
        if (size == 1.0) CHECK(tighter >= 90);
    }
    // A scale that takes the image past the scalar's range (and, for double, past the range of
    // the double arithmetic of the children's union, which then leaves it to long double): the
    // box must still hold everything, with infinite sides, not NaN.
    const std::vector<bvh::Triangle<T>> far_mesh{{{-50, 0, 0}, {1, 60, 0}, {0, 1, 70}},
                                                 {{80, -90, 30}, {20, 0, -40}, {0, 50, 100}}};
    const Tree<T> far_tree(far_mesh);
    REQUIRE(far_tree.frame_exponent() == 0);
    const double huge = std::is_same_v<T, float> ? 1e37 : 1e307;
    const auto spread = place<T>({1, 0.3, 0.2, 0.1}, {huge, huge, huge}, {0, 0, 0});
    const bvh::Aabb<T> far_box = bvh::Instance<Tree<T>>{&far_tree, spread.transform, 0}.bounds();
    for (int a = 0; a < 3; ++a) {
        CHECK(!std::isnan(far_box.min[a]));
        CHECK(!std::isnan(far_box.max[a]));
    }
    for (const auto& t : far_mesh)
        for (const auto& p : {t.p0, t.p1, t.p2}) {
            const bvh::Vec3<Wide> w = to_world(spread.transform, widen(p));
            for (int a = 0; a < 3; ++a) CHECK((Wide(far_box.min[a]) <= w[a] && w[a] <= Wide(far_box.max[a])));
        }
    if constexpr (std::is_same_v<T, double>) {
        // Double's own arithmetic at its edges: one child's image overflows (inf - inf: a NaN
        // side that must not be dropped from the union), or the image is subnormal (where the
        // relative padding rounds to nothing).
        const auto holds_every_vertex = [](const std::vector<bvh::Triangle<T>>& mesh, const glm::mat<4, 4, T>& m) {
            const Tree<T> edge_tree(mesh);
            const bvh::Aabb<T> box = bvh::Instance<Tree<T>>{&edge_tree, m, 0}.bounds();
            std::size_t escaped = 0;
            for (const auto& t : mesh)
                for (const auto& p : {t.p0, t.p1, t.p2}) {
                    const bvh::Vec3<Wide> w = to_world(m, widen(p));
                    for (int a = 0; a < 3; ++a) escaped += !(Wide(box.min[a]) <= w[a] && w[a] <= Wide(box.max[a]));
                }
            return escaped;
        };
        std::vector<bvh::Triangle<T>> split;  // 16 triangles near the origin, 16 near x = 1e77
        for (int i = 0; i < 16; ++i) split.push_back({{T(i), 0, 0}, {T(i) + 0.5, 0.5, 0}, {T(i), 0.5, 0.5}});
        for (int i = 0; i < 16; ++i) {
            const T x = 1e77 + i * 1e60, y = 1e77 - 1e67;
            split.push_back({{x, y, 0}, {x + 1e59, y + 1e59, 0}, {x, y + 1e59, 1}});
        }
        glm::mat<4, 4, T> shear(T(1));
        shear[0][0] = 1e240, shear[1][0] = -1e240;  // x' = 1e240 (x - y)
        CHECK(holds_every_vertex(split, shear) == 0);
        const T k = std::ldexp(1.0, -76);
        glm::mat<4, 4, T> shrink(T(1));
        shrink[0][0] = shrink[1][1] = shrink[2][2] = 5 * std::ldexp(1.0, -998);
        CHECK(holds_every_vertex({{{k, k, k}, {2 * k, 2 * k, k}, {k, 2 * k, 2 * k}}}, shrink) == 0);
    }
}
