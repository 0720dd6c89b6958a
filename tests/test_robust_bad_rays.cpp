// Numerical contract, clause "bad rays and bad input": NaN or infinite origins or
// directions, a zero direction, tmin > tmax, tmin = tmax or NaN bounds answer "nothing" and
// never crash or hang; non-finite primitive coordinates are rejected at build time under
// every split policy.

#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <bvh/bvh.hpp>

#include "bvh_support/robust_scenes.hpp"
#include "bvh_support/scenes.hpp"
#include "catch.hpp"

namespace {

template <class T>
std::vector<bvh::Ray<T>> bad_rays() {
    const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
    const bvh::Ray<T> good{{T(0.1), T(0.2), T(-3)}, {T(0), T(0), T(1)}};
    std::vector<bvh::Ray<T>> rays;
    for (int axis = 0; axis < 3; ++axis)
        for (T value : {nan, -nan, inf, -inf}) {
            bvh::Ray<T> r = good;
            r.origin[axis] = value;
            rays.push_back(r);
            r = good;
            r.direction[axis] = value;
            rays.push_back(r);
        }
    for (T x : {T(0), -T(0)})
        for (T y : {T(0), -T(0)})
            for (T z : {T(0), -T(0)}) rays.push_back({good.origin, {x, y, z}});
    const std::vector<std::pair<T, T>> intervals = {{T(5), T(1)}, {T(3), T(3)}, {T(0), T(0)}, {nan, T(10)},
                                                    {T(0), nan},  {nan, nan},   {inf, inf},   {-inf, -inf},
                                                    {inf, -inf},  {T(4), -inf}, {T(3), T(2.9999)}};
    for (const auto& [tmin, tmax] : intervals) {
        bvh::Ray<T> r = good;
        r.tmin = tmin;
        r.tmax = tmax;
        rays.push_back(r);
    }
    return rays;
}

template <class T, class Policy>
struct Config {
    using Scalar = T;
    using Split = Policy;
};

}  // namespace

#define BVH_ROBUST_POLICIES                                                                                     \
    (Config<float, bvh::MidpointSplit>), (Config<float, bvh::MedianSplit>), (Config<float, bvh::BinnedSahSplit<>>), \
        (Config<float, bvh::SweepSahSplit>), (Config<double, bvh::MidpointSplit>),                                    \
        (Config<double, bvh::MedianSplit>), (Config<double, bvh::BinnedSahSplit<>>),                                  \
        (Config<double, bvh::SweepSahSplit>)

TEMPLATE_TEST_CASE("bad rays: non-finite, zero-direction and empty-interval rays hit nothing", "[robust][bad_rays]",
                   BVH_ROBUST_POLICIES) {
    using T = typename TestType::Scalar;
    using Tree = bvh::Bvh<bvh::Triangle<T>, typename TestType::Split>;
    // A scene the good version of each ray hits (a big triangle in z = 0 and a sphere).
    auto triangles = bvh_support::icosphere<T>(2, 0.5, {0.1, 0.2, 1});
    triangles.push_back({{T(-10), T(-10), T(0)}, {T(10), T(-10), T(0)}, {T(0), T(10), T(0)}});
    const Tree tree(triangles);
    const Tree empty_tree;
    REQUIRE(tree.closest_hit({{T(0.1), T(0.2), T(-3)}, {T(0), T(0), T(1)}}));
    // Each kernel set checks the rays it traces itself (SSE and AVX2 with vector compares).
    std::vector<Tree> per_isa;
    for (const bvh::Isa isa : {bvh::Isa::scalar, bvh::Isa::sse2, bvh::Isa::avx2}) {
        if (!bvh::isa_available(isa)) continue;
        bvh::BuildOptions options;
        options.isa = isa;
        per_isa.emplace_back(triangles, options);
        REQUIRE(per_isa.back().closest_hit({{T(0.1), T(0.2), T(-3)}, {T(0), T(0), T(1)}}));
    }
    const auto rays = bad_rays<T>();
    for (const auto& ray : rays) {
        CHECK_FALSE(bvh::is_valid(ray));
        CHECK_FALSE(tree.closest_hit(ray));
        CHECK_FALSE(tree.any_hit(ray));
        CHECK_FALSE(empty_tree.closest_hit(ray));
        for (const Tree& t : per_isa) {
            INFO(bvh::to_string(t.isa()));
            CHECK_FALSE(t.closest_hit(ray));
            CHECK_FALSE(t.any_hit(ray));
        }
        std::size_t visits = 0;
        tree.traverse(ray, [&](const bvh::Triangle<T>&, std::uint32_t, bvh::Ray<T>&) { return ++visits, false; });
        CHECK(visits == 0);
        std::size_t triangle_hits = 0;
        for (const auto& t : triangles) triangle_hits += t.intersect(ray).has_value();
        CHECK(triangle_hits == 0);
    }
}

TEMPLATE_TEST_CASE("bad rays: every kernel set's own validity check agrees with is_valid", "[robust][bad_rays][isa]",
                   float, double) {
    using T = TestType;
    const T specials[] = {T(0),
                          -T(0),
                          T(1),
                          T(-2.5),
                          std::numeric_limits<T>::denorm_min(),
                          -std::numeric_limits<T>::min(),
                          std::numeric_limits<T>::max(),
                          -std::numeric_limits<T>::max(),
                          std::numeric_limits<T>::infinity(),
                          -std::numeric_limits<T>::infinity(),
                          std::numeric_limits<T>::quiet_NaN()};
    bvh_support::Random random(515);
    std::size_t checked = 0, valid = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        // Each of the eight values special with probability 1/4, else ordinary.
        T v[8];
        for (T& x : v)
            x = random.below(4) == 0 ? specials[random.below(std::uint32_t(std::size(specials)))] : T(random.uniform(-10, 10));
        const bvh::Ray<T> ray{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}, v[6], v[7]};
        const bool expected = bvh::is_valid(ray);
        valid += expected;
        bvh::detail::for_each_kernel_set([&](auto set) {
            ++checked;
            if (decltype(set)::valid(ray) != expected) {
                FAIL_CHECK(bvh::to_string(decltype(set)::isa)
                           << ": origin " << v[0] << ' ' << v[1] << ' ' << v[2] << " direction " << v[3] << ' ' << v[4]
                           << ' ' << v[5] << " interval " << v[6] << ' ' << v[7] << ": expected " << expected);
            }
        });
    }
    CHECK(valid > 1000);  // both answers are well represented
    CHECK(valid < 19000);
    CHECK(checked >= 20000);
}

TEMPLATE_TEST_CASE("bad rays: extreme but valid rays give finite answers inside their interval",
                   "[robust][bad_rays]", float, double) {
    using T = TestType;
    const T inf = std::numeric_limits<T>::infinity(), tiny = std::numeric_limits<T>::denorm_min();
    const T huge = std::numeric_limits<T>::max();
    auto triangles = bvh_support::icosphere<T>(2, 0.5, {0.1, 0.2, 1});
    triangles.push_back({{T(-10), T(-10), T(0)}, {T(10), T(-10), T(0)}, {T(0), T(10), T(0)}});
    const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
    const std::vector<bvh::Ray<T>> rays = {
        {{T(0.1), T(0.2), T(-3)}, {tiny, tiny, tiny}},
        {{T(0.1), T(0.2), T(-3)}, {T(0), T(0), tiny}},
        {{T(0.1), T(0.2), T(-3)}, {T(1e-30), T(0), T(1e-20)}},
        {{T(0.1), T(0.2), T(-3)}, {T(0), T(0), huge}},
        {{T(0.1), T(0.2), T(-3)}, {huge, huge, huge}},
        {{T(0.1), T(0.2), T(-3)}, {T(0), T(0), T(1)}, -inf, inf},
        {{T(0.1), T(0.2), T(3)}, {T(0), T(0), T(1)}, -inf, T(0)},
        {{huge, huge, huge}, {T(-1), T(-1), T(-1)}},
        {{T(0.1), T(0.2), T(-3)}, {T(0), T(0), T(1)}, T(3), T(3) * (1 + std::numeric_limits<T>::epsilon())},
    };
    for (const auto& ray : rays) {
        REQUIRE(bvh::is_valid(ray));
        const auto hit = tree.closest_hit(ray);
        tree.any_hit(ray);
        if (hit) {
            CHECK(std::isfinite(hit->t));
            CHECK(hit->t >= ray.tmin);
            CHECK(hit->t <= ray.tmax);
            CHECK(std::isfinite(hit->u));
            CHECK(std::isfinite(hit->v));
        }
    }
    // The line query (tmin = -inf) from above the plane finds the plane behind its origin.
    CHECK(tree.closest_hit(rays[6]));
}

TEMPLATE_TEST_CASE("bad input: a non-finite coordinate is rejected under every policy, naming the primitive",
                   "[robust][bad_rays]", BVH_ROBUST_POLICIES) {
    using T = typename TestType::Scalar;
    using Tree = bvh::Bvh<bvh::Triangle<T>, typename TestType::Split>;
    const auto good = bvh_support::random_soup<T>(20, 91);
    std::size_t rejected = 0, attempts = 0;
    for (T value : {std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity(),
                    -std::numeric_limits<T>::infinity()})
        for (int vertex = 0; vertex < 3; ++vertex)
            for (int axis = 0; axis < 3; ++axis) {
                auto triangles = good;
                bvh::Vec3<T>* p[3] = {&triangles[13].p0, &triangles[13].p1, &triangles[13].p2};
                (*p[vertex])[axis] = value;
                ++attempts;
                try {
                    const Tree tree(triangles);
                } catch (const std::invalid_argument& error) {
                    if (std::string(error.what()).find("primitive 13") != std::string::npos) ++rejected;
                }
            }
    CHECK(rejected == attempts);
    // Finite extremes are accepted: no overflow in centroids or SAH areas. float: the whole
    // range; double: up to 1e100 (the edge functions and t are products of up to three
    // coordinates, see docs/precision.md).
    auto extreme = good;
    const T big = sizeof(T) == 4 ? std::numeric_limits<T>::max() / 4 : T(1e100);
    extreme.push_back({{-big, -big, T(0)}, {big, -big, T(0)}, {T(0), big, T(0)}});
    const Tree tree(extreme);
    CHECK(tree.size() == extreme.size());
    CHECK(tree.closest_hit({{T(0), T(0), T(-1)}, {T(0), T(0), T(1)}}));
}
