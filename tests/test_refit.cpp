// Bvh::refit: after the primitives move, every box is recomputed and the topology kept, so
// queries agree with the brute force on the moved geometry, the stats describe the moved tree,
// and a refit to the build's own primitives gives back the built tree bit for bit.

#include <cmath>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>

#include "bvh_support/robust_scenes.hpp"
#include "test_support.hpp"

namespace {

using bvh_support::Random;

/// A smooth deformation plus a per-vertex jitter: neighbours move alike (as an animated mesh's
/// do), and no two vertices move exactly alike. `amount` is relative to the scene's size.
template <class T>
std::vector<bvh::Triangle<T>> moved(const std::vector<bvh::Triangle<T>>& input, double amount, std::uint32_t seed) {
    const bvh::Aabb<T> box = bvh_support::bounds_of(input);
    const double size = std::max({double(box.extent().x), double(box.extent().y), double(box.extent().z)});
    Random random(seed);
    const double phase = random.uniform(0, 6.28), jitter = amount * 0.05 * size;
    const auto move = [&](const bvh::Vec3<T>& p) {
        const double x = double(p.x), y = double(p.y), z = double(p.z);
        const double wave = amount * size * std::sin(phase + 4 * y / size);
        return bvh::Vec3<T>{T(x + wave + random.uniform(-jitter, jitter)), T(y + random.uniform(-jitter, jitter)),
                            T(z + 0.5 * wave + random.uniform(-jitter, jitter))};
    };
    std::vector<bvh::Triangle<T>> out;
    out.reserve(input.size());
    for (const auto& t : input) out.push_back({move(t.p0), move(t.p1), move(t.p2)});
    return out;
}

/// The input order of the leaves and the shape of the binary tree (not its boxes).
template <class Tree>
bool same_topology(const Tree& a, const Tree& b) {
    if (a.nodes().size() != b.nodes().size() || a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.nodes().size(); ++i)
        if (a.nodes()[i].index != b.nodes()[i].index || a.nodes()[i].count != b.nodes()[i].count) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (a.original_index(i) != b.original_index(i)) return false;
    return true;
}

/// Builds over `input`, refits to each motion in turn, and checks the tree against the brute
/// force on the moved triangles each time; the last refit returns to `input`, which must give
/// the built tree back exactly.
template <class Config>
void check_refits(const std::vector<bvh::Triangle<typename Config::scalar>>& input, const std::string& name,
                  std::size_t rays, const std::vector<std::vector<bvh::Triangle<typename Config::scalar>>>& motions) {
    using Tree = typename Config::Tree;
    INFO(Config::name() << " on " << name);
    Tree tree(input);
    const Tree built = tree;
    for (std::size_t m = 0; m < motions.size(); ++m) {
        INFO("motion " << m);
        tree.refit(motions[m]);
        CHECK(same_topology(tree, built));
        test::check_invariants(tree, motions[m]);
        const auto scene = test::make_scene(name + " moved", motions[m], rays, 60, 31 + std::uint32_t(m));
        test::check_queries(tree, *scene, Config::name());
    }
    tree.refit(input);
    CHECK(test::same_tree(tree, built));
    CHECK(tree.frame_exponent() == built.frame_exponent());
    CHECK(tree.stats().sah_cost == built.stats().sah_cost);
}

}  // namespace

TEMPLATE_TEST_CASE("refit to moved triangles agrees with the brute force", "[refit]", float, double) {
    for (const char* name : {"soup", "sphere", "grid"}) {
        const auto input = test::generated_triangles<TestType>(name);
        const std::vector<std::vector<bvh::Triangle<TestType>>> motions = {moved(input, 0.01, 1), moved(input, 0.3, 2),
                                                                           moved(input, 2.0, 3)};
        test::for_each_config<TestType>([&](auto config) { check_refits<decltype(config)>(input, name, 1000, motions); });
    }
}

TEMPLATE_TEST_CASE("refit through a collapse to one point and an explosion past the frame", "[refit]", float, double) {
    using T = TestType;
    const auto input = test::generated_triangles<T>("sphere");
    // Every vertex at one point: zero-area triangles (never hit), one point box for every leaf.
    std::vector<bvh::Triangle<T>> collapsed(input.size(), bvh::Triangle<T>{{T(0.5), T(-2), T(3)}, {T(0.5), T(-2), T(3)}, {T(0.5), T(-2), T(3)}});
    // Beyond 2^32 (double: 2^256) the tree moves to a scaled frame (frame.hpp) and must answer
    // as at unit size.
    const T scale = std::is_same_v<T, float> ? T(1e30) : T(1e90);
    std::vector<bvh::Triangle<T>> exploded;
    for (const auto& t : input) exploded.push_back({t.p0 * scale, t.p1 * scale, t.p2 * scale});
    test::for_each_config<T>([&](auto config) {
        using Config = decltype(config);
        check_refits<Config>(input, "sphere", 2000, {collapsed, exploded, moved(input, 0.3, 4)});
        typename Config::Tree tree(input);
        tree.refit(exploded);
        CHECK(tree.frame_exponent() != 0);
        tree.refit(collapsed);
        const bvh::Aabb<T> point = bvh::Aabb<T>::of_point(collapsed[0].p0);
        CHECK(test::same_box(tree.bounds(), point));
        std::size_t found = 0;
        tree.query(point, [&](const auto&, std::uint32_t) { ++found; });
        CHECK(found == input.size());
        CHECK(!tree.closest_hit(bvh::Ray<T>{{T(0.5), T(-2), T(0)}, {T(0), T(0), T(1)}}));
    });
}

TEST_CASE("refit of real meshes agrees with the brute force", "[refit]") {
    for (const char* file : {"stanford-bunny.off", "fandisk_large.off"}) {
        const auto path = test::scenes_dir() / file;
        if (!std::filesystem::exists(path)) {
            WARN("skipped: real mesh " << path.string() << " not found (set BVH_SCENES_DIR)");
            continue;
        }
        const auto input = bvh::triangles(bvh::io::load_off<float>(path.string()));
        check_refits<test::Config<bvh::BinnedSahSplit<>, 4, float>>(input, file, bvh_support::effort(1000),
                                                                      {moved(input, 0.05, 5)});
    }
}

TEMPLATE_TEST_CASE("refit rejects bad input and leaves the tree as it was", "[refit]", float, double) {
    using T = TestType;
    const auto input = test::generated_triangles<T>("soup");
    const bvh::Bvh<bvh::Triangle<T>> built(input);
    auto tree = built;
    const auto check_unchanged = [&] {
        CHECK(test::same_tree(tree, built));
        test::check_queries(tree, test::generated_scene<T>("soup"), "after a rejected refit");
    };

    std::vector<bvh::Triangle<T>> fewer(input.begin(), input.end() - 1);
    CHECK_THROWS_WITH(tree.refit(fewer), Catch::Contains("1999 primitives, but the tree holds 2000"));
    check_unchanged();

    auto bad = moved(input, 0.3, 6);
    bad[1234].p1.y = std::numeric_limits<T>::quiet_NaN();
    bad[1500].p2.x = std::numeric_limits<T>::infinity();
    CHECK_THROWS_WITH(tree.refit(bad), Catch::Contains("primitive 1234 has a non-finite bound"));
    check_unchanged();

    // The empty tree refits to nothing, and to nothing else.
    bvh::Bvh<bvh::Triangle<T>> empty;
    empty.refit({});
    CHECK(empty.empty());
    CHECK_THROWS_AS(empty.refit(input), std::invalid_argument);
}

TEST_CASE("refit of a tree of spheres agrees with the brute force", "[refit]") {
    struct Ball {
        using Scalar = double;
        bvh::Vec3<double> center;
        double radius;
        bvh::Aabb<double> bounds() const { return {center - radius, center + radius}; }
        bvh::Vec3<double> centroid() const { return center; }
    };
    Random random(77);
    const auto scatter = [&](std::size_t n, double spread) {
        std::vector<Ball> balls;
        for (std::size_t i = 0; i < n; ++i) {
            const auto p = random.point({-spread, -spread, -spread}, {spread, spread, spread});
            balls.push_back({{p[0], p[1], p[2]}, random.uniform(0.001, 0.05)});
        }
        return balls;
    };
    const auto input = scatter(3000, 1);
    bvh::Bvh<Ball, bvh::BinnedSahSplit<>, 4> tree(input);
    const auto moved_balls = scatter(3000, 5);  // each ball far from where it was
    tree.refit(moved_balls);
    test::check_invariants(tree, moved_balls);
    for (int q = 0; q < 200; ++q) {
        const auto c = random.point({-5, -5, -5}, {5, 5, 5});
        const double r = random.uniform(0.01, 1);
        const bvh::Aabb<double> region{{c[0] - r, c[1] - r, c[2] - r}, {c[0] + r, c[1] + r, c[2] + r}};
        std::vector<std::uint32_t> found, expected;
        tree.query(region, [&](const Ball& ball, std::uint32_t id) {
            found.push_back(id);
            CHECK(ball.center == moved_balls[id].center);
        });
        for (std::uint32_t i = 0; i < moved_balls.size(); ++i)
            if (moved_balls[i].bounds().overlaps(region)) expected.push_back(i);
        std::sort(found.begin(), found.end());
        CHECK(found == expected);
    }
}
