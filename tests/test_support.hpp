#pragma once
// Test-only helpers of the core unit suite: the configuration list (policy x leaf size x
// scalar), the tree invariant checker, cached scenes with their reference answers, and the
// comparison of a tree's queries with those answers.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh_support/reference.hpp>
#include <bvh_support/robust_scenes.hpp>
#include <bvh_support/scenes.hpp>

#include "catch.hpp"

namespace test {

using bvh_support::Wide;

// ---------------------------------------------------------------------------------------
// Configurations

template <class Policy>
const char* policy_name() {
    if constexpr (std::is_same_v<Policy, bvh::MidpointSplit>) return "MidpointSplit";
    else if constexpr (std::is_same_v<Policy, bvh::MedianSplit>) return "MedianSplit";
    else if constexpr (std::is_same_v<Policy, bvh::BinnedSahSplit<>>) return "BinnedSahSplit";
    else if constexpr (std::is_same_v<Policy, bvh::SweepSahSplit>) return "SweepSahSplit";
    else return "custom policy";
}

template <class T>
const char* scalar_name() {
    return std::is_same_v<T, float> ? "float" : "double";
}

/// One point of the configuration space: a tree type over Triangle<T>.
template <class Policy, std::size_t Leaf, class T>
struct Config {
    using policy = Policy;
    using scalar = T;
    static constexpr std::size_t leaf_size = Leaf;
    using Tree = bvh::Bvh<bvh::Triangle<T>, Policy, Leaf>;
    static std::string name() {
        return std::string(policy_name<Policy>()) + " leaf " + std::to_string(Leaf) + " " + scalar_name<T>();
    }
};

template <class Policy, class T>
using LeafConfigs = std::tuple<Config<Policy, 1, T>, Config<Policy, 2, T>, Config<Policy, 4, T>,
                               Config<Policy, 8, T>, Config<Policy, 16, T>>;
template <class T>
using PolicyConfigs = decltype(std::tuple_cat(LeafConfigs<bvh::MidpointSplit, T>{}, LeafConfigs<bvh::MedianSplit, T>{},
                                              LeafConfigs<bvh::BinnedSahSplit<>, T>{},
                                              LeafConfigs<bvh::SweepSahSplit, T>{}));
#ifndef BVH_TEST_FEW_CONFIGS
/// All 40 configurations, for TEMPLATE_LIST_TEST_CASE.
using AllConfigs = decltype(std::tuple_cat(PolicyConfigs<float>{}, PolicyConfigs<double>{}));
static_assert(std::tuple_size_v<AllConfigs> == 40);
#else
// Quick local builds (e.g. trying deliberate breaks of the library): four configurations.
using AllConfigs = std::tuple<Config<bvh::MidpointSplit, 1, float>, Config<bvh::MedianSplit, 2, double>,
                              Config<bvh::BinnedSahSplit<>, 4, float>, Config<bvh::SweepSahSplit, 16, double>>;
#endif

template <class Policy, class T, class F>
void for_each_leaf_size(F& f) {
    f(Config<Policy, 1, T>{});
    f(Config<Policy, 2, T>{});
    f(Config<Policy, 4, T>{});
    f(Config<Policy, 8, T>{});
    f(Config<Policy, 16, T>{});
}

/// Calls f(Config<...>{}) for the 20 configurations of scalar T (every policy x leaf size):
/// used where one process must compare many trees against one cached reference (ctest
/// runs each test case in its own process, so a cache does not outlive a test case).
template <class T, class F>
void for_each_config(F&& f) {
#ifndef BVH_TEST_FEW_CONFIGS
    for_each_leaf_size<bvh::MidpointSplit, T>(f);
    for_each_leaf_size<bvh::MedianSplit, T>(f);
    for_each_leaf_size<bvh::BinnedSahSplit<>, T>(f);
    for_each_leaf_size<bvh::SweepSahSplit, T>(f);
#else
    f(Config<bvh::MidpointSplit, 1, T>{});
    f(Config<bvh::BinnedSahSplit<>, 4, T>{});
    f(Config<bvh::SweepSahSplit, 16, T>{});
#endif
}

// ---------------------------------------------------------------------------------------
// Primitive comparison

template <class T>
bool same_vec(const bvh::Vec3<T>& a, const bvh::Vec3<T>& b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}
template <class T>
bool same_box(const bvh::Aabb<T>& a, const bvh::Aabb<T>& b) {
    return same_vec(a.min, b.min) && same_vec(a.max, b.max);
}
/// Bitwise equality of two primitives as far as the tree can see them (bounds and centroid),
/// and of the vertices for triangles.
template <class P>
bool same_primitive(const P& a, const P& b) {
    if constexpr (std::is_same_v<P, bvh::Triangle<typename P::Scalar>>)
        return same_vec(a.p0, b.p0) && same_vec(a.p1, b.p1) && same_vec(a.p2, b.p2);
    else
        return same_box(a.bounds(), b.bounds()) && same_vec(a.centroid(), b.centroid());
}

// ---------------------------------------------------------------------------------------
// Tree invariants

/// Surface area in double, computed here rather than by the library.
template <class T>
double area_of(const bvh::Aabb<T>& box) {
    if (box.empty()) return 0;
    const double x = double(box.max.x) - double(box.min.x), y = double(box.max.y) - double(box.min.y),
                 z = double(box.max.z) - double(box.min.z);
    return x * y + y * z + z * x;
}

/// Checks every structural invariant of `tree` built from `input` with `options`; one
/// CHECK per invariant (not per node) so that a broken tree reports a few clear lines.
template <class Tree, class P>
void check_invariants(const Tree& tree, const std::vector<P>& input, const bvh::BuildOptions& options = {}) {
    using T = typename Tree::Scalar;
    const auto& nodes = tree.nodes();
    const std::size_t n = input.size();
    CHECK(tree.size() == n);
    CHECK(tree.primitives().size() == n);
    CHECK(tree.empty() == (n == 0));
    if (n == 0) {
        CHECK(nodes.empty());
        CHECK(tree.bounds().empty());
        const bvh::Stats s = tree.stats();
        CHECK(s.node_count == 0);
        CHECK(s.leaf_count == 0);
        CHECK(s.primitive_count == 0);
        return;
    }
    REQUIRE(!nodes.empty());

    // Walk from the root with an explicit stack; count what the tree claims and what it is.
    struct Entry {
        std::uint32_t node;
        std::size_t depth;
    };
    std::vector<int> node_visits(nodes.size(), 0);
    std::vector<int> primitive_leaves(n, 0);
    std::size_t leaves = 0, inner = 0, max_depth = 0, min_leaf = SIZE_MAX, max_leaf = 0, primitives_in_leaves = 0;
    std::size_t bad_child_index = 0, child_box_outside = 0, primitive_box_outside = 0, oversized_leaves = 0,
                bad_leaf_range = 0;
    double sah = 0;
    const double root_area = area_of(nodes[0].bounds);
    const auto relative_area = [&](const bvh::Aabb<T>& box) { return root_area > 0 ? area_of(box) / root_area : 1.0; };
    std::vector<Entry> stack{{0, 0}};
    while (!stack.empty()) {
        const Entry e = stack.back();
        stack.pop_back();
        if (++node_visits[e.node] > 1) continue;  // reached twice: reported below
        const auto& node = nodes[e.node];
        max_depth = std::max(max_depth, e.depth);
        if (node.is_leaf()) {
            ++leaves;
            min_leaf = std::min<std::size_t>(min_leaf, node.count);
            max_leaf = std::max<std::size_t>(max_leaf, node.count);
            if (node.count > Tree::max_leaf_triangles) ++oversized_leaves;
            sah += options.intersection_cost * node.count * relative_area(node.bounds);
            if (std::size_t(node.index) + node.count > n) {
                ++bad_leaf_range;
                continue;
            }
            primitives_in_leaves += node.count;
            for (std::uint32_t i = node.index; i < node.index + node.count; ++i) {
                ++primitive_leaves[i];
                if (!node.bounds.contains(tree.primitives()[i].bounds())) ++primitive_box_outside;
            }
        } else {
            ++inner;
            sah += options.traversal_cost * relative_area(node.bounds);
            if (node.index == 0 || std::size_t(node.index) + 1 >= nodes.size()) {
                ++bad_child_index;
                continue;
            }
            for (std::uint32_t child = node.index; child <= node.index + 1; ++child) {
                if (!node.bounds.contains(nodes[child].bounds)) ++child_box_outside;
                stack.push_back({child, e.depth + 1});
            }
        }
    }
    const auto unreached = std::size_t(std::count(node_visits.begin(), node_visits.end(), 0));
    const auto reached_twice =
        std::size_t(std::count_if(node_visits.begin(), node_visits.end(), [](int v) { return v > 1; }));
    const auto primitives_not_once =
        std::size_t(std::count_if(primitive_leaves.begin(), primitive_leaves.end(), [](int v) { return v != 1; }));

    CHECK(bad_child_index == 0);
    CHECK(bad_leaf_range == 0);
    CHECK(unreached == 0);
    CHECK(reached_twice == 0);
    CHECK(oversized_leaves == 0);
    CHECK(min_leaf >= 1);
    CHECK(child_box_outside == 0);
    CHECK(primitive_box_outside == 0);
    CHECK(primitives_not_once == 0);
    CHECK(primitives_in_leaves == n);
    CHECK(inner + 1 == leaves);
    CHECK(nodes.size() == inner + leaves);
    // The depth bound: options.max_depth, raised to the levels n primitives need, at most 64.
    std::size_t levels_needed = 0;
    for (std::size_t capacity = Tree::max_leaf_triangles; capacity < n; capacity *= 2) ++levels_needed;
    CHECK(max_depth <= std::clamp<std::size_t>(options.max_depth, levels_needed, 64));

    // The leaf order is a permutation of the input, and primitives()[i] is input[original_index(i)].
    std::vector<int> index_seen(n, 0);
    std::size_t wrong_primitive = 0, bad_original_index = 0;
    bvh::Aabb<T> all;
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t original = tree.original_index(i);
        if (original >= n) {
            ++bad_original_index;
            continue;
        }
        ++index_seen[original];
        if (!same_primitive(tree.primitives()[i], input[original])) ++wrong_primitive;
        all.extend(input[i].bounds());
    }
    CHECK(bad_original_index == 0);
    CHECK(std::count(index_seen.begin(), index_seen.end(), 1) == std::ptrdiff_t(n));
    CHECK(wrong_primitive == 0);
    CHECK(nodes[0].bounds.contains(all));
    CHECK(same_box(tree.bounds(), nodes[0].bounds));

    // Stats agree with the recount.
    const bvh::Stats s = tree.stats();
    CHECK(s.node_count == nodes.size());
    CHECK(s.inner_count == inner);
    CHECK(s.leaf_count == leaves);
    CHECK(s.primitive_count == n);
    CHECK(s.max_depth == max_depth);
    CHECK(s.min_leaf_size == min_leaf);
    CHECK(s.max_leaf_size == max_leaf);
    CHECK(s.mean_leaf_size == Approx(double(n) / double(leaves)));
    CHECK(s.sah_cost == Approx(sah).epsilon(1e-6));
    CHECK(s.memory_bytes >= nodes.size() * sizeof(typename Tree::Node) + n * sizeof(P));
}

/// Bitwise equality of two trees (of one primitive type; the policies may differ): nodes
/// (boxes, indices, counts) and leaf order.
template <class TreeA, class TreeB>
bool same_tree(const TreeA& a, const TreeB& b) {
    if (a.nodes().size() != b.nodes().size() || a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.nodes().size(); ++i) {
        const auto &x = a.nodes()[i], &y = b.nodes()[i];
        if (!same_box(x.bounds, y.bounds) || x.index != y.index || x.count != y.count) return false;
    }
    for (std::size_t i = 0; i < a.size(); ++i)
        if (a.original_index(i) != b.original_index(i)) return false;
    // The traversal layout too: the binary view is the same for any grouping into wide nodes.
    // Field by field: a node of doubles may have padding.
    const auto &wide_a = a.traversal_nodes(), &wide_b = b.traversal_nodes();
    if (wide_a.size() != wide_b.size()) return false;
    const auto same = [](const auto& x, const auto& y) { return std::memcmp(&x, &y, sizeof x) == 0; };
    for (std::size_t i = 0; i < wide_a.size(); ++i) {
        const auto &x = wide_a[i], &y = wide_b[i];
        if (!same(x.lo_x, y.lo_x) || !same(x.hi_x, y.hi_x) || !same(x.lo_y, y.lo_y) || !same(x.hi_y, y.hi_y) ||
            !same(x.lo_z, y.lo_z) || !same(x.hi_z, y.hi_z) || !same(x.index, y.index) || !same(x.meta, y.meta))
            return false;
    }
    return true;
}

/// A user's executor that runs the workers one after the other on the calling thread: the
/// builder must not depend on its workers running at once.
struct OneByOne final : bvh::Executor {
    std::size_t workers;
    std::size_t runs = 0;
    explicit OneByOne(std::size_t n) : workers(n) {}
    std::size_t size() const override { return workers; }
    void run(bvh::WorkerJob job) override {
        ++runs;
        for (std::size_t w = workers; w-- > 0;) job(w);  // last worker first, for good measure
    }
};

// ---------------------------------------------------------------------------------------
// Scenes with cached reference answers

/// A scene, its query sets and the brute-force answers to them, computed once per process.
template <class T>
struct Scene {
    std::string name;
    std::vector<bvh::Triangle<T>> triangles;
    std::vector<bvh::Ray<T>> rays;            ///< closest-hit rays (tmax = inf)
    std::vector<bvh::Ray<T>> occlusion_rays;  ///< any-hit rays with finite tmax (about half hit)
    std::vector<bvh::Aabb<T>> boxes;          ///< region queries
    Wide tolerance = 0;                       ///< world units allowed for rounding (64 ulps of the scene)
    std::unique_ptr<bvh_support::Reference<T>> reference;
    std::vector<bvh_support::ReferenceHit> closest;
    std::vector<bvh_support::ReferenceAnyHit> any;
    std::vector<std::vector<std::uint32_t>> inside;
};

/// Builds the query sets of `triangles` (`ray_count` rays split over the three kinds of
/// ray of scenes.hpp, plus as many occlusion rays) and computes the reference answers.
template <class T>
std::unique_ptr<Scene<T>> make_scene(std::string name, std::vector<bvh::Triangle<T>> triangles,
                                     std::size_t ray_count, std::size_t box_count, std::uint32_t seed) {
    auto scene = std::make_unique<Scene<T>>();
    scene->name = std::move(name);
    scene->triangles = std::move(triangles);
    const bvh::Aabb<T> box = bvh_support::bounds_of(scene->triangles);
    const std::size_t shell = ray_count * 4 / 10, random = ray_count * 3 / 10, inside = ray_count - shell - random;
    for (const auto& rays : {bvh_support::rays_from_shell(box, shell, seed), bvh_support::random_rays(box, random, seed + 1),
                             bvh_support::rays_from_inside(box, inside, seed + 2)})
        scene->rays.insert(scene->rays.end(), rays.begin(), rays.end());
    // Occlusion rays: the same rays cut at a random length up to the scene's size.
    bvh_support::Random random_length(seed + 3);
    double size = 1;
    if (!box.empty()) size = std::max({double(box.extent().x), double(box.extent().y), double(box.extent().z), 1e-30});
    for (auto ray : scene->rays) {
        const double length = std::sqrt(double(ray.direction.x) * ray.direction.x +
                                        double(ray.direction.y) * ray.direction.y +
                                        double(ray.direction.z) * ray.direction.z);
        ray.tmax = T(random_length.uniform(0, 1.5) * size / length);
        scene->occlusion_rays.push_back(ray);
    }
    scene->boxes = bvh_support::random_boxes(box, box_count, seed + 4);
    // Point boxes at vertices test that boxes are closed.
    for (std::size_t i = 0; i < scene->triangles.size() && i < box_count / 8; i += std::max<std::size_t>(1, scene->triangles.size() / (box_count / 8 + 1)))
        scene->boxes.push_back(bvh::Aabb<T>::of_point(scene->triangles[i].p1));

    scene->tolerance = bvh_support::tolerance_for<T>(bvh_support::coordinate_scale(box) * 2);
    scene->reference = std::make_unique<bvh_support::Reference<T>>(scene->triangles, 4 * scene->tolerance);
    for (const auto& ray : scene->rays) scene->closest.push_back(scene->reference->closest_hit(ray));
    for (const auto& ray : scene->occlusion_rays) scene->any.push_back(scene->reference->any_hit(ray));
    for (const auto& region : scene->boxes) scene->inside.push_back(scene->reference->query(region));
    return scene;
}

/// Number of rays per generated scene (>= 10k closest-hit rays, as many occlusion rays; a
/// tenth under the sanitizers, where the brute force over them was most of the suite's time,
/// and the memory-safety paths are the same for every ray).
constexpr std::size_t generated_ray_count = bvh_support::effort(10000);
constexpr std::size_t box_count = 240;

/// The triangles of the generated scenes by name: "soup" (2000 random triangles), "sphere"
/// (closed icosphere, 1280 triangles), "grid" (32 x 32 cells, 2048 triangles).
template <class T>
std::vector<bvh::Triangle<T>> generated_triangles(const std::string& name) {
    if (name == "soup") return bvh_support::random_soup<T>(2000, 17);
    if (name == "sphere") return bvh_support::icosphere<T>(3, 1.5, {0.25, -0.5, 0.125});
    if (name == "grid") return bvh_support::grid<T>(32, 32, 0.125);
    FAIL("unknown generated scene " << name);
    return {};
}

/// A generated scene with its query sets and reference answers, computed once per process.
template <class T>
const Scene<T>& generated_scene(const std::string& name) {
    static std::map<std::string, std::unique_ptr<Scene<T>>> cache;
    auto& entry = cache[name];
    if (!entry) entry = make_scene(name, generated_triangles<T>(name), generated_ray_count, box_count, 101);
    return *entry;
}

inline const char* const generated_scene_names[] = {"soup", "sphere", "grid"};

/// Where the real meshes are: $BVH_SCENES_DIR if set, else the build's BVH_SCENES_DIR.
inline std::filesystem::path scenes_dir() {
    if (const char* env = std::getenv("BVH_SCENES_DIR"); env && *env) return env;
#ifdef BVH_SCENES_DIR
    return BVH_SCENES_DIR;
#else
    return {};
#endif
}

// ---------------------------------------------------------------------------------------
// Queries against the reference

/// Counts of verdicts, and the first bad ray for the report.
struct Tally {
    std::size_t agree = 0, excused = 0, bad = 0;
    std::string first_bad;
    void add(bvh_support::Verdict v, std::size_t ray, const std::string& detail) {
        if (v == bvh_support::Verdict::agree) {
            ++agree;
        } else if (v == bvh_support::Verdict::excused) {
            ++excused;
        } else {
            if (bad++ == 0) first_bad = "ray " + std::to_string(ray) + ": " + bvh_support::to_string(v) + " " + detail;
        }
    }
};

template <class T>
std::string describe(const bvh_support::ReferenceHit& ref, const std::optional<bvh::Hit<T>>& hit) {
    std::ostringstream out;
    out.precision(17);
    out << "(reference ";
    if (ref.hit) out << "primitive " << ref.primitive << " t " << double(ref.t) << " margin " << double(ref.margin());
    else out << "miss";
    out << "; tree ";
    if (hit) out << "primitive " << hit->primitive << " t " << hit->t;
    else out << "miss";
    return out.str() + ")";
}

/// Checks the front-to-back order of traverse() on `ray`: of any two leaves visited one
/// after the other, the first lies in the sibling subtree that the ray enters no later.
/// Also returns the visited ids so the caller can check that nothing was skipped.
/// For each input id, the path from the root of the traversal layout to its leaf, as
/// (traversal node, lane) pairs. Leaves come in lane order depth first, which is leaf order.
template <class Tree>
std::vector<std::vector<std::pair<std::uint32_t, int>>> traversal_paths(const Tree& tree) {
    const auto& nodes = tree.traversal_nodes();
    std::vector<std::vector<std::pair<std::uint32_t, int>>> paths(tree.size());
    if (nodes.empty()) return paths;
    std::vector<std::pair<std::uint32_t, int>> path;
    std::uint32_t next_first = 0;
    const auto visit = [&](auto& self, std::uint32_t n) -> void {
        for (int lane = 0; lane < Tree::width; ++lane) {
            if (!nodes[n].used(lane)) continue;
            path.emplace_back(n, lane);
            if (nodes[n].is_leaf(lane)) {
                for (std::uint32_t k = 0; k < nodes[n].count(lane); ++k) paths[tree.original_index(next_first + k)] = path;
                next_first += nodes[n].count(lane);
            } else {
                self(self, nodes[n].index[lane]);
            }
            path.pop_back();
        }
    };
    visit(visit, 0);
    return paths;
}

/// Runs tree.traverse(ray) and checks that it visits leaves front to back: of two leaves
/// visited one after the other, the one reached through the child (of their lowest common
/// traversal node) whose box the ray enters first comes first. Fills `visited` with the ids
/// in visiting order (UINT32_MAX for an id that does not name its primitive).
template <class Tree>
bool traversal_is_front_to_back(const Tree& tree, const bvh::Ray<typename Tree::Scalar>& ray,
                                const std::vector<std::vector<std::pair<std::uint32_t, int>>>& paths,
                                const std::vector<bvh::Triangle<typename Tree::Scalar>>& input,
                                std::vector<std::uint32_t>& visited) {
    using T = typename Tree::Scalar;
    visited.clear();
    tree.traverse(ray, [&](const auto& primitive, std::uint32_t id, bvh::Ray<T>&) {
        // An id that does not name this primitive is recorded as out of range.
        const bool named = id < input.size() && same_primitive(primitive, input[id]);
        visited.push_back(named ? id : UINT32_MAX);
        return false;
    });
    const bvh::BoxRay<T> box_ray(ray);
    const auto entry = [&](std::pair<std::uint32_t, int> lane) {
        T t = 0;
        box_ray.intersect(tree.traversal_nodes()[lane.first].box(lane.second), t);
        return t;
    };
    std::uint32_t previous = UINT32_MAX;
    for (std::uint32_t id : visited) {
        if (id == UINT32_MAX) continue;
        if (previous != UINT32_MAX && paths[id] != paths[previous]) {
            const auto& a = paths[previous];
            const auto& b = paths[id];
            std::size_t i = 0;
            while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
            if (i == a.size() || i == b.size() || a[i].first != b[i].first) return false;  // not a tree
            if (entry(a[i]) > entry(b[i])) return false;
        }
        previous = id;
    }
    return true;
}

/// Compares closest_hit, any_hit, query and traverse of `tree` with the reference answers
/// of `scene`. `label` names the configuration in failure messages.
template <class Tree>
void check_queries(const Tree& tree, const Scene<typename Tree::Scalar>& scene, const std::string& label) {
    using T = typename Tree::Scalar;
    INFO(label << " on " << scene.name << " (" << scene.triangles.size() << " triangles)");
    const auto& reference = *scene.reference;

    Tally closest;
    for (std::size_t i = 0; i < scene.rays.size(); ++i) {
        const auto hit = tree.closest_hit(scene.rays[i]);
        const auto verdict = reference.judge(scene.rays[i], scene.closest[i], hit, scene.tolerance);
        if (verdict != bvh_support::Verdict::agree) closest.add(verdict, i, describe(scene.closest[i], hit));
        else ++closest.agree;
    }
    INFO("closest hit: " << closest.agree << " agree, " << closest.excused << " excused, " << closest.bad
                         << " wrong; first wrong " << closest.first_bad);
    CHECK(closest.bad == 0);
    CHECK(closest.excused * 100 <= scene.rays.size());  // excuses are rare, or something is off

    Tally any;
    for (std::size_t i = 0; i < scene.occlusion_rays.size(); ++i) {
        const bool hit = tree.any_hit(scene.occlusion_rays[i]);
        any.add(bvh_support::Reference<T>::judge(scene.any[i], hit, scene.tolerance), i,
                std::string("(reference ") + (scene.any[i].hit ? "hit" : "miss") + ", tree " + (hit ? "hit" : "miss") +
                    ")");
    }
    INFO("any hit: " << any.agree << " agree, " << any.excused << " excused, " << any.bad << " wrong; first wrong "
                     << any.first_bad);
    CHECK(any.bad == 0);
    CHECK(any.excused * 100 <= scene.occlusion_rays.size());

    std::size_t wrong_queries = 0, stop_failures = 0;
    std::string first_wrong_query;
    std::vector<std::uint32_t> found;
    for (std::size_t i = 0; i < scene.boxes.size(); ++i) {
        found.clear();
        tree.query(scene.boxes[i], [&](const auto& primitive, std::uint32_t id) {
            found.push_back(id);
            if (id >= scene.triangles.size() || !same_primitive(primitive, scene.triangles[id])) found.push_back(UINT32_MAX);
        });
        std::sort(found.begin(), found.end());  // duplicates stay and make the comparison fail
        if (found != scene.inside[i] && wrong_queries++ == 0)
            first_wrong_query = "box " + std::to_string(i) + ": " + std::to_string(found.size()) + " found, " +
                                std::to_string(scene.inside[i].size()) + " expected";
        // A query whose callback returns true stops at the first primitive.
        std::size_t calls = 0;
        tree.query(scene.boxes[i], [&](const auto&, std::uint32_t) { return ++calls, true; });
        if (calls != std::min<std::size_t>(1, scene.inside[i].size())) ++stop_failures;
    }
    INFO("region queries: " << wrong_queries << " of " << scene.boxes.size() << " wrong; first " << first_wrong_query);
    CHECK(wrong_queries == 0);
    CHECK(stop_failures == 0);

    // traverse(): ids name the right primitive, leaves come front to back, and every
    // triangle the reference hits robustly is visited (a visitor that never shortens the ray).
    const auto paths = traversal_paths(tree);
    std::size_t out_of_order = 0, skipped = 0, wrong_ids = 0, repeated = 0;
    std::vector<std::uint32_t> visited;
    const std::size_t traversal_rays = std::min<std::size_t>(scene.rays.size(), 300);
    for (std::size_t i = 0; i < traversal_rays; ++i) {
        if (!traversal_is_front_to_back(tree, scene.rays[i], paths, scene.triangles, visited)) ++out_of_order;
        std::vector<std::uint32_t> sorted = visited;
        std::sort(sorted.begin(), sorted.end());
        if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) ++repeated;
        for (std::uint32_t id : visited)
            if (id >= scene.triangles.size()) ++wrong_ids;
        const auto& ref = scene.closest[i];
        if (ref.hit && ref.edge_margin > scene.tolerance && !std::binary_search(sorted.begin(), sorted.end(), ref.primitive))
            ++skipped;
    }
    INFO("traverse over " << traversal_rays << " rays");
    CHECK(out_of_order == 0);
    CHECK(skipped == 0);
    CHECK(wrong_ids == 0);
    CHECK(repeated == 0);
}

}  // namespace test
