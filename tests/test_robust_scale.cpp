// Numerical contract, clause "scale invariance": the scene scaled by any power of two in
// [2^-60, 2^60] builds the same tree (same node sequence, same leaf order, same Stats) and
// answers rays with the same primitives and exactly scaled distances; 1e-20 and 1e20 work.

#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <bvh/bvh.hpp>

#include "bvh_support/reference.hpp"
#include "bvh_support/robust_scenes.hpp"
#include "bvh_support/scenes.hpp"
#include "catch.hpp"

using bvh_support::effort;

namespace {

template <class T, class Policy>
struct Config {
    using Scalar = T;
    using Split = Policy;
};

template <class T>
std::vector<bvh::Triangle<T>> scale_test_scene() {
    // A closed sphere, a soup of mixed sizes, and a cluster of tiny triangles: the SAH sees
    // areas spanning many orders of magnitude.
    auto triangles = bvh_support::icosphere<T>(2, 1.0, {0.3, 0.1, -0.2});
    const auto soup = bvh_support::random_soup<T>(300, 11, 2.0, 0.1);
    const auto tiny = bvh_support::random_soup<T>(100, 12, 1e-3, 1e-5);
    triangles.insert(triangles.end(), soup.begin(), soup.end());
    triangles.insert(triangles.end(), tiny.begin(), tiny.end());
    return triangles;
}

}  // namespace

TEMPLATE_TEST_CASE("scale: a power-of-two scaled scene builds the same tree and gives the same hits", "[robust][scale]",
                   (Config<float, bvh::MidpointSplit>), (Config<float, bvh::MedianSplit>),
                   (Config<float, bvh::BinnedSahSplit<>>), (Config<float, bvh::SweepSahSplit>),
                   (Config<double, bvh::MidpointSplit>), (Config<double, bvh::MedianSplit>),
                   (Config<double, bvh::BinnedSahSplit<>>), (Config<double, bvh::SweepSahSplit>)) {
    using T = typename TestType::Scalar;
    using Tree = bvh::Bvh<bvh::Triangle<T>, typename TestType::Split>;
    const auto triangles = scale_test_scene<T>();
    const Tree base(triangles);
    const bvh::Stats base_stats = base.stats();
    auto rays = bvh_support::rays_from_shell<T>(base.bounds(), effort(600), 3);
    const auto inside = bvh_support::rays_from_inside<T>(base.bounds(), effort(600), 4);
    rays.insert(rays.end(), inside.begin(), inside.end());
    std::vector<std::optional<bvh::Hit<T>>> base_hits;
    for (const auto& ray : rays) base_hits.push_back(base.closest_hit(ray));

    std::size_t ray_count = 0;
    for (int exponent : {-60, -47, -30, -13, -1, 1, 9, 30, 47, 60}) {
        const double factor = std::ldexp(1.0, exponent);
        const Tree tree(bvh_support::scaled(triangles, factor));
        INFO("scale 2^" << exponent);
        REQUIRE(tree.nodes().size() == base.nodes().size());
        std::size_t different_nodes = 0;
        for (std::size_t i = 0; i < tree.nodes().size(); ++i) {
            const auto& a = base.nodes()[i];
            const auto& b = tree.nodes()[i];
            bool same = a.index == b.index && a.count == b.count;
            for (int axis = 0; axis < 3; ++axis)
                same = same && T(double(a.bounds.min[axis]) * factor) == b.bounds.min[axis] &&
                       T(double(a.bounds.max[axis]) * factor) == b.bounds.max[axis];
            different_nodes += !same;
        }
        CHECK(different_nodes == 0);
        std::size_t different_order = 0;
        for (std::size_t i = 0; i < tree.size(); ++i) different_order += tree.original_index(i) != base.original_index(i);
        CHECK(different_order == 0);
        const bvh::Stats stats = tree.stats();
        CHECK(stats.sah_cost == base_stats.sah_cost);
        CHECK(stats.max_depth == base_stats.max_depth);
        CHECK(stats.leaf_count == base_stats.leaf_count);

        std::size_t different_hits = 0;
        for (std::size_t r = 0; r < rays.size(); ++r) {
            const auto hit = tree.closest_hit(bvh_support::scaled(rays[r], factor));
            const auto& expected = base_hits[r];
            const bool same = bool(hit) == bool(expected) &&
                              (!hit || (hit->primitive == expected->primitive &&
                                        hit->t == T(double(expected->t) * factor) && hit->u == expected->u &&
                                        hit->v == expected->v));
            different_hits += !same;
        }
        ray_count += rays.size();
        CHECK(different_hits == 0);
    }
    INFO(ray_count << " scaled rays");
    SUCCEED();
}

TEMPLATE_TEST_CASE("scale: scenes scaled by 1e-20 and 1e20 build good trees and answer like the reference",
                   "[robust][scale]", float, double) {
    using T = TestType;
    const auto triangles = scale_test_scene<T>();
    const bvh::Bvh<bvh::Triangle<T>> base(triangles);
    for (double factor : {1e-20, 1e-7, 1e7, 1e20}) {
        INFO("scale " << factor);
        const auto scaled = bvh_support::scaled(triangles, factor);
        const bvh::Bvh<bvh::Triangle<T>> tree(scaled);
        const bvh::Stats stats = tree.stats();
        // Not bit-identical (1e20 is no power of two), but the same quality of tree.
        CHECK(std::isfinite(stats.sah_cost));
        CHECK(stats.sah_cost == Approx(base.stats().sah_cost).epsilon(0.05));
        const bvh_support::Wide tolerance = bvh_support::tolerance_for<T>(bvh_support::Wide(2 * factor));
        const bvh_support::Reference<T> reference(scaled, 4 * tolerance);
        auto rays = bvh_support::rays_from_shell<T>(tree.bounds(), effort(800), 21);
        const auto inside = bvh_support::rays_from_inside<T>(tree.bounds(), effort(800), 22);
        rays.insert(rays.end(), inside.begin(), inside.end());
        const auto tally = bvh_support::compare_with_reference(
            tree, reference, rays, [&](const bvh::Ray<T>&, const bvh_support::ReferenceHit&) { return tolerance; });
        INFO(tally.rays << " rays, " << tally.excused << " excused; " << tally.first_failure);
        CHECK(tally.failures() == 0);
        // Most rays are unambiguous: the comparison is not vacuous.
        CHECK(tally.agree > tally.rays * 9 / 10);
    }
}

TEST_CASE("scale: millimetre and micrometre triangles are hit like unit ones (no absolute epsilon)",
          "[robust][scale]") {
    using T = float;
    const auto mesh = bvh_support::icosphere_mesh<T>(3);
    for (double factor : {1e-3, 1e-6, 1e-9}) {
        const bvh::Bvh<bvh::Triangle<T>> tree(bvh_support::scaled(mesh.triangles(), factor));
        bvh_support::Random random(8);
        std::size_t misses = 0;
        const std::size_t count = effort(20000);
        for (std::size_t i = 0; i < count; ++i) {
            const auto d = random.direction();
            if (!tree.closest_hit({bvh::Vec3<T>(0), {T(d[0]), T(d[1]), T(d[2])}})) ++misses;
        }
        INFO("scale " << factor << ", " << count << " rays from the centre");
        CHECK(misses == 0);
    }
}

namespace {

template <class T>
bvh::Vec3<T> times_power_of_two(const bvh::Vec3<T>& v, int exponent) {
    return {std::ldexp(v.x, exponent), std::ldexp(v.y, exponent), std::ldexp(v.z, exponent)};
}

/// Triangles whose vertices are multiples of 2^-9 in [0, 1.25]: exact at every scale 2^s with
/// s in [-140, 127] for float (and the matching range for double), subnormal ones included.
template <class T>
std::vector<bvh::Triangle<T>> lattice_scene(std::size_t count) {
    bvh_support::Random random(17);
    const auto c = [&] { return T(int(random.below(129))) / T(128); };
    std::vector<bvh::Triangle<T>> out;
    for (std::size_t i = 0; i < count; ++i) {
        const bvh::Vec3<T> a(c(), c(), c());
        out.push_back({a, a + bvh::Vec3<T>(c(), 0, c()) / T(4), a + bvh::Vec3<T>(0, c(), c()) / T(4)});
    }
    return out;
}

/// Rays over the lattice scene: lattice origins, directions of lattice components, a quarter
/// of them with a component 2^-20 beside components of order 1 (subnormal at small scales,
/// while the others are not), a quarter with a zero component.
template <class T>
std::vector<bvh::Ray<T>> lattice_rays(std::size_t count) {
    bvh_support::Random random(23);
    std::vector<bvh::Ray<T>> rays;
    for (std::size_t i = 0; i < count; ++i) {
        bvh::Ray<T> ray{{T(int(random.below(129))) / 64 - T(0.5), T(int(random.below(129))) / 64 - T(0.5), -1},
                        {T(int(random.below(65)) - 32) / 64, T(int(random.below(65)) - 32) / 64, 1}};
        if (i % 4 == 1) ray.direction.y = std::ldexp(T(1), -20);
        if (i % 4 == 2) ray.direction.x = 0;
        if (i % 8 == 3) ray.tmax = T(1.5);
        rays.push_back(ray);
    }
    return rays;
}

}  // namespace

TEMPLATE_TEST_CASE("scale: every power of two at which the scene is exact gives the same answers, subnormal included",
                   "[robust][scale][subnormal]", float, double) {
    using T = TestType;
    using Tree = bvh::Bvh<bvh::Triangle<T>>;
    const auto triangles = lattice_scene<T>(300);
    const auto rays = lattice_rays<T>(effort(400));
    const Tree base(triangles);
    std::size_t base_hits = 0;
    for (const auto& ray : rays) base_hits += base.closest_hit(ray).has_value();
    REQUIRE(base_hits > rays.size() / 10);
    // float: every exponent the lattice survives; double: the same around both ends of its range.
    std::vector<int> exponents;
    if constexpr (std::is_same_v<T, float>) {
        for (int s = -140; s <= 127; ++s) exponents.push_back(s);
    } else {
        for (int s = -1065; s <= -900; ++s) exponents.push_back(s);
        for (int s = 900; s <= 1023; ++s) exponents.push_back(s);
        for (int s = -40; s <= 40; s += 8) exponents.push_back(s);
    }
    std::size_t scales = 0, compared = 0, tree_wrong = 0, triangle_wrong = 0, subnormal_directions = 0;
    std::string first;
    for (const int s : exponents) {
        std::vector<bvh::Triangle<T>> scaled;
        bool exact = true;
        for (const auto& t : triangles) {
            scaled.push_back({times_power_of_two(t.p0, s), times_power_of_two(t.p1, s), times_power_of_two(t.p2, s)});
            exact &= times_power_of_two(scaled.back().p0, -s) == t.p0 && times_power_of_two(scaled.back().p1, -s) == t.p1 &&
                     times_power_of_two(scaled.back().p2, -s) == t.p2;
        }
        REQUIRE(exact);  // the lattice is chosen to be
        ++scales;
        const Tree tree(scaled);
        if (tree.stats().node_count != base.stats().node_count && tree_wrong++ == 0)
            first = "tree shape at 2^" + std::to_string(s);
        for (const auto& ray : rays) {
            const bvh::Ray<T> r{times_power_of_two(ray.origin, s), times_power_of_two(ray.direction, s), ray.tmin, ray.tmax};
            if (times_power_of_two(r.origin, -s) != ray.origin || times_power_of_two(r.direction, -s) != ray.direction)
                continue;  // the scaled ray is not this ray scaled: nothing to compare
            ++compared;
            subnormal_directions += std::fpclassify(r.direction.y) == FP_SUBNORMAL;
            const auto a = base.closest_hit(ray), b = tree.closest_hit(r);
            const bool same = a.has_value() == b.has_value() &&
                              (!a || (a->primitive == b->primitive && a->t == b->t && a->u == b->u && a->v == b->v)) &&
                              base.any_hit(ray) == tree.any_hit(r);
            if (!same && tree_wrong++ == 0) first = "tree at 2^" + std::to_string(s);
            if (a) {
                const auto c = triangles[a->primitive].intersect(ray), d = scaled[a->primitive].intersect(r);
                const bool same_triangle = c.has_value() == d.has_value() && (!c || (c->t == d->t && c->u == d->u));
                if (!same_triangle && triangle_wrong++ == 0) first += "; Triangle::intersect at 2^" + std::to_string(s);
            }
        }
    }
    INFO(scales << " scales, " << compared << " rays compared (" << subnormal_directions
                << " with a subnormal direction component); first difference: " << first);
    CHECK(subnormal_directions > 0);
    CHECK(tree_wrong == 0);
    CHECK(triangle_wrong == 0);
}

TEST_CASE("scale: a double triangle far smaller than its scene is hit where its unit-size copy is, framed or not",
          "[robust][scale][double]") {
    // The small triangle near the origin is the unit one times 2^-(e + k), and so are the ray
    // origins (directions unchanged); the far triangle is of size 2^-e. At e = 0 the tree keeps
    // its frame at the identity: products of two and three coordinates lie below double's
    // normal range, and without scaling them up t came out 0 from about 2^-340 and the
    // triangle vanished below about 2^-540. At e = 440 the tree stores the scene in a frame,
    // which scales the rays' directions up with it: t and the sheared z are tiny at once, and
    // with z divided by the direction before the division by det, t's numerator underflowed
    // (a hit at t = 0) from about 2^-200 while det was still normal.
    using T = double;
    const bvh::Triangle<T> unit{{-1, -1, 0.25}, {1, -1, 0}, {0, 1, -0.25}};
    const bvh::Triangle<T> far_one{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    bvh_support::Random random(31);
    std::vector<bvh::Ray<T>> rays;
    for (std::size_t i = 0; i < effort(300); ++i) {
        const bvh::Vec3<T> origin(T(random.uniform(-2, 2)), T(random.uniform(-2, 2)), -2);
        const bvh::Vec3<T> target(T(random.uniform(-1.2, 1.2)), T(random.uniform(-1.2, 1.2)), 0);
        rays.push_back({origin, target - origin, 0, std::numeric_limits<T>::infinity()});
    }
    struct Scene {
        int exponent;            ///< e: the scene's size is 2^-e
        std::vector<int> ratios; ///< k: the small triangle is 2^-k of the scene
    };
    const Scene scenes[] = {{0, {60, 100, 200, 300, 340, 400, 500, 540, 600, 700, 800, 900, 1000}},
                            {440, {60, 100, 200, 220, 240, 260, 300, 400, 500, 540}}};
    std::size_t unit_hits = 0, wrong = 0, standalone_wrong = 0, any_wrong = 0, configurations = 0;
    std::string first;
    for (const bvh::Isa isa : {bvh::Isa::scalar, bvh::Isa::sse2, bvh::Isa::avx2}) {
        if (!bvh::isa_available(isa)) continue;
        bvh::BuildOptions options;
        options.isa = isa;
        for (const Scene& scene : scenes) {
            for (const int k : scene.ratios) {
                ++configurations;
                const int e = scene.exponent + k;
                const bvh::Triangle<T> small{times_power_of_two(unit.p0, -e), times_power_of_two(unit.p1, -e),
                                             times_power_of_two(unit.p2, -e)};
                const bvh::Triangle<T> far_scaled{times_power_of_two(far_one.p0, -scene.exponent),
                                                  times_power_of_two(far_one.p1, -scene.exponent),
                                                  times_power_of_two(far_one.p2, -scene.exponent)};
                const bvh::Bvh<bvh::Triangle<T>> tree(std::vector<bvh::Triangle<T>>{far_scaled, small}, options);
                REQUIRE((tree.frame_exponent() == 0) == (scene.exponent == 0));
                for (const auto& ray : rays) {
                    const auto expected = unit.intersect(ray);
                    const bvh::Ray<T> scaled{times_power_of_two(ray.origin, -e), ray.direction, 0, ray.tmax};
                    const auto hit = tree.closest_hit(scaled);
                    const auto alone = small.intersect(scaled);
                    unit_hits += expected.has_value();
                    const auto same = [&](const std::optional<bvh::Hit<T>>& h) {
                        return expected ? h && h->t == std::ldexp(expected->t, -e) && h->u == expected->u &&
                                              h->v == expected->v
                                        : !h || h->t > std::ldexp(T(1), -e + 8);  // a miss, or the far triangle
                    };
                    if (!(same(hit) && (!expected || hit->primitive == 1)) && wrong++ == 0)
                        first = std::string(bvh::to_string(isa)) + " tree of size 2^-" +
                                std::to_string(scene.exponent) + " at 2^-" + std::to_string(k) +
                                (hit ? ": t " + std::to_string(hit->t) : ": miss");
                    standalone_wrong += !(expected ? same(alone) : !alone);
                    bvh::Ray<T> shadow = scaled;
                    shadow.tmax = std::ldexp(T(4), -e);  // past the small triangle, short of the far one
                    any_wrong += tree.any_hit(shadow) != expected.has_value();
                }
            }
        }
    }
    INFO(unit_hits << " hits at unit size over " << configurations << " configurations; first wrong: " << first);
    CHECK(unit_hits * 4 > rays.size() * configurations);  // a quarter of the rays or more
    CHECK(wrong == 0);
    CHECK(standalone_wrong == 0);
    CHECK(any_wrong == 0);
}

TEST_CASE("scale: a small double triangle seen from just in front of its plane is hit where its unit-size copy is",
          "[robust][scale][double]") {
    // The unit triangle in z = 0 and ray origins 2^-g in front of it, all times 2^-k: t is
    // 2^-(g + k) exactly, and t's numerator (det times that distance) is about 2^-(3k + g),
    // below double's normal range while det (2^-2k) is not. Without scaling it up, t lost its
    // low bits from g = 450 (k = 200).
    using T = double;
    const bvh::Triangle<T> unit{{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};
    const bvh::Triangle<T> far_one{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    constexpr int k = 200;
    bvh_support::Random random(37);
    std::size_t hits = 0, wrong = 0, standalone_wrong = 0, sets = 0;
    std::string first;
    for (const bvh::Isa isa : {bvh::Isa::scalar, bvh::Isa::sse2, bvh::Isa::avx2}) {
        if (!bvh::isa_available(isa)) continue;
        ++sets;
        bvh::BuildOptions options;
        options.isa = isa;
        const bvh::Triangle<T> small{times_power_of_two(unit.p0, -k), times_power_of_two(unit.p1, -k),
                                     times_power_of_two(unit.p2, -k)};
        const bvh::Bvh<bvh::Triangle<T>> tree(std::vector<bvh::Triangle<T>>{far_one, small}, options);
        REQUIRE(tree.frame_exponent() == 0);
        for (const int g : {300, 450, 500, 600, 700, 790}) {
            for (std::size_t i = 0; i < effort(200); ++i) {
                const bvh::Vec3<T> origin(T(random.uniform(-0.3, 0.3)), T(random.uniform(-0.3, 0.3)), -std::ldexp(T(1), -g));
                const bvh::Vec3<T> direction(T(random.uniform(-0.2, 0.2)), T(random.uniform(-0.2, 0.2)), 1);
                const auto expected = unit.intersect({origin, direction, 0, std::numeric_limits<T>::infinity()});
                REQUIRE(expected);
                ++hits;
                const bvh::Ray<T> scaled{times_power_of_two(origin, -k), direction, 0, std::numeric_limits<T>::infinity()};
                const auto same = [&](const std::optional<bvh::Hit<T>>& h) {
                    return h && h->t == std::ldexp(expected->t, -k) && h->u == expected->u && h->v == expected->v;
                };
                const auto hit = tree.closest_hit(scaled);
                if (!(same(hit) && hit->primitive == 1) && wrong++ == 0)
                    first = std::string(bvh::to_string(isa)) + " at g = " + std::to_string(g) +
                            (hit ? ": t " + std::to_string(std::log2(double(hit->t))) : ": miss");
                standalone_wrong += !same(small.intersect(scaled));
            }
        }
    }
    INFO(hits << " rays over " << sets << " kernel sets; first wrong (log2 t): " << first);
    CHECK(hits > 0);
    CHECK(wrong == 0);
    CHECK(standalone_wrong == 0);
}

TEST_CASE("scale: double rays of a tiny direction reach triangles far off, as their unit-size copies do",
          "[robust][scale][double]") {
    // Triangles of size 2^250 at 2^250 from the origin (a scene of ordinary size for the
    // tree's frame), directions of length 2^-300, so t is about 2^550. Scaling the sheared z
    // by 1 / the direction before dividing by det overflowed t's numerator (about distance^3
    // / |direction|), and every such triangle was missed: an object ray of a double instance
    // scaled by 2^298 is such a ray.
    using T = double;
    const bvh::Triangle<T> unit{{-1, -1, 1}, {1, -1, 1.25}, {0, 1, 0.75}};
    constexpr int size = 250, length = -300;
    bvh_support::Random random(41);
    std::size_t hits = 0, wrong = 0, standalone_wrong = 0, sets = 0;
    for (const bvh::Isa isa : {bvh::Isa::scalar, bvh::Isa::sse2, bvh::Isa::avx2}) {
        if (!bvh::isa_available(isa)) continue;
        ++sets;
        bvh::BuildOptions options;
        options.isa = isa;
        const bvh::Triangle<T> big{times_power_of_two(unit.p0, size), times_power_of_two(unit.p1, size),
                                   times_power_of_two(unit.p2, size)};
        const bvh::Bvh<bvh::Triangle<T>> tree(std::vector<bvh::Triangle<T>>{big}, options);
        REQUIRE(tree.frame_exponent() == 0);
        for (std::size_t i = 0; i < effort(500); ++i) {
            const bvh::Vec3<T> direction(T(random.uniform(-0.5, 0.5)), T(random.uniform(-0.5, 0.5)), 1);
            const bvh::Ray<T> ray{bvh::Vec3<T>(0), direction, 0, std::numeric_limits<T>::infinity()};
            const auto expected = unit.intersect(ray);
            if (!expected) continue;
            ++hits;
            const bvh::Ray<T> far{bvh::Vec3<T>(0), times_power_of_two(direction, length), 0,
                                  std::numeric_limits<T>::infinity()};
            const auto same = [&](const std::optional<bvh::Hit<T>>& h) {
                return h && h->t == std::ldexp(expected->t, size - length) && h->u == expected->u && h->v == expected->v;
            };
            wrong += !same(tree.closest_hit(far)) || !tree.any_hit(far);
            standalone_wrong += !same(big.intersect(far));
        }
    }
    INFO(hits << " hits at unit size over " << sets << " kernel sets");
    CHECK(hits > effort(500) * sets / 4);
    CHECK(wrong == 0);
    CHECK(standalone_wrong == 0);
}
