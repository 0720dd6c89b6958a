// closest_hit, any_hit, query and traverse of every configuration against the brute-force
// long-double reference (bvh_support/reference.hpp), on the generated scenes and on the real
// meshes of the scenes directory. The reference answers of a scene are computed once per
// test case and shared by all configurations: ctest runs each test case in a process of its
// own, so the loop over configurations lives inside the test case.

#include <algorithm>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <bvh/io/off.hpp>

#include "bvh_support/robust_scenes.hpp"
#include "test_support.hpp"

namespace {

template <class T>
void check_all_configurations(const test::Scene<T>& scene) {
    test::for_each_config<T>([&](auto config) {
        using Config = decltype(config);
        const typename Config::Tree tree(scene.triangles);
        test::check_queries(tree, scene, Config::name());
    });
}

/// The same scene in double: float values convert exactly, so the reference answers carry
/// over unchanged and the brute force runs once for both scalars.
std::unique_ptr<test::Scene<double>> to_double(const test::Scene<float>& scene) {
    auto out = std::make_unique<test::Scene<double>>();
    out->name = scene.name;
    const auto vec = [](const bvh::Vec3<float>& v) { return bvh::Vec3<double>(v); };
    for (const auto& t : scene.triangles) out->triangles.push_back({vec(t.p0), vec(t.p1), vec(t.p2)});
    const auto ray = [&](const bvh::Ray<float>& r) {
        return bvh::Ray<double>{vec(r.origin), vec(r.direction), double(r.tmin), double(r.tmax)};
    };
    for (const auto& r : scene.rays) out->rays.push_back(ray(r));
    for (const auto& r : scene.occlusion_rays) out->occlusion_rays.push_back(ray(r));
    for (const auto& b : scene.boxes) out->boxes.push_back({vec(b.min), vec(b.max)});
    out->tolerance = bvh_support::tolerance_for<double>(bvh_support::coordinate_scale(bvh_support::bounds_of(scene.triangles)) * 2);
    out->reference = std::make_unique<bvh_support::Reference<double>>(out->triangles, scene.reference->cull_distance());
    out->closest = scene.closest;
    out->any = scene.any;
    out->inside = scene.inside;
    return out;
}

/// Real meshes above this size are checked with the leaf size 4 configurations only, to keep
/// the suite's run time small (building all 40 trees of a 90k-triangle mesh takes seconds).
constexpr std::size_t all_configurations_limit = 40000;

void check_real_mesh(const std::filesystem::path& path) {
    const auto mesh = bvh::io::load_off<float>(path.string());
    auto scene = test::make_scene(path.filename().string(), bvh::triangles(mesh), bvh_support::effort(1000),
                                  bvh_support::effort(200), 7);
    const auto scene_double = to_double(*scene);
    const bool all = scene->triangles.size() <= all_configurations_limit;
    const auto check = [&](const auto& s) {
        using T = typename std::decay_t<decltype(s.triangles)>::value_type::Scalar;
        test::for_each_config<T>([&](auto config) {
            using Config = decltype(config);
            if (!all && Config::leaf_size != 4) return;
            const typename Config::Tree tree(s.triangles);
            INFO(Config::name() << " on " << s.name);
            test::check_invariants(tree, s.triangles);
            test::check_queries(tree, s, Config::name());
        });
    };
    check(*scene);
    check(*scene_double);
}

/// Runs check_real_mesh on scenes_dir()/name, or warns and skips when it is not there.
void check_real_mesh_if_present(const std::string& name) {
    const auto path = test::scenes_dir() / name;
    if (!std::filesystem::exists(path)) {
        WARN("skipped: real mesh " << path.string() << " not found (set BVH_SCENES_DIR)");
        return;
    }
    check_real_mesh(path);
}

const std::set<std::string> named_meshes = {"tetrahedron.off", "fandisk_large.off", "stanford-bunny.off",
                                            "armadillo.off", "refined_elephant.off"};

}  // namespace

TEMPLATE_TEST_CASE("queries agree with the reference on the random soup", "[queries]", float, double) {
    check_all_configurations(test::generated_scene<TestType>("soup"));
}

TEMPLATE_TEST_CASE("queries agree with the reference on the closed sphere", "[queries]", float, double) {
    check_all_configurations(test::generated_scene<TestType>("sphere"));
}

TEMPLATE_TEST_CASE("queries agree with the reference on the grid", "[queries]", float, double) {
    check_all_configurations(test::generated_scene<TestType>("grid"));
}

TEST_CASE("real mesh tetrahedron.off: invariants and queries", "[queries][real]") {
    check_real_mesh_if_present("tetrahedron.off");
}
TEST_CASE("real mesh fandisk_large.off: invariants and queries", "[queries][real]") {
    check_real_mesh_if_present("fandisk_large.off");
}
TEST_CASE("real mesh stanford-bunny.off: invariants and queries", "[queries][real]") {
    check_real_mesh_if_present("stanford-bunny.off");
}
TEST_CASE("real mesh armadillo.off: invariants and queries", "[queries][real]") {
    check_real_mesh_if_present("armadillo.off");
}
TEST_CASE("real mesh refined_elephant.off: invariants and queries", "[queries][real]") {
    check_real_mesh_if_present("refined_elephant.off");
}

TEST_CASE("real meshes: every other .off file of the scenes directory", "[queries][real]") {
    const auto dir = test::scenes_dir();
    if (!std::filesystem::is_directory(dir)) {
        WARN("skipped: scenes directory " << dir.string() << " not found (set BVH_SCENES_DIR)");
        return;
    }
    std::vector<std::filesystem::path> others;
    for (const auto& entry : std::filesystem::directory_iterator(dir))
        if (entry.path().extension() == ".off" && !named_meshes.count(entry.path().filename().string()))
            others.push_back(entry.path());
    std::sort(others.begin(), others.end());
    if (others.empty()) WARN("no further .off files in " << dir.string());
    for (const auto& path : others) {
        INFO(path.string());
        check_real_mesh(path);
    }
}
