// The traversal tests both children of a node at once (PairRay, SIMD for float). Against the
// scalar BoxRay that test_robust_box.cpp holds to the numerical contract: entry distances are
// the same bit for bit; the hit decision is the same for rays with tmin < 0 (same arithmetic)
// and may differ otherwise only for a ray within rounding of grazing the box (float folds the
// exit pad into the reciprocal). Where the truth is known exactly, PairRay must give it.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh/pair_ray.hpp>

#include "bvh_support/robust_scenes.hpp"
#include "bvh_support/scenes.hpp"
#include "catch.hpp"

using bvh_support::effort;

namespace {

template <class T>
bool same_bits(T a, T b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

/// Entry and exit of `ray` in `box` in long double (exact for the small-integer cases).
template <class T>
std::array<long double, 2> slab(const bvh::Ray<T>& ray, const bvh::Aabb<T>& box) {
    long double enter = ray.tmin, exit = ray.tmax;
    for (int axis = 0; axis < 3; ++axis) {
        const long double o = ray.origin[axis], d = ray.direction[axis];
        const long double lo = box.min[axis], hi = box.max[axis];
        if (d == 0) {
            if (o < lo || o > hi) return {1, 0};
            continue;
        }
        long double t0 = (lo - o) / d, t1 = (hi - o) / d;
        if (t0 > t1) std::swap(t0, t1);
        enter = std::max(enter, t0);
        exit = std::min(exit, t1);
    }
    return {enter, exit};
}

enum class Truth { unknown, hit, miss };

/// Tallies PairRay on (a, b) against BoxRay and, where given, the exact answer.
template <class T>
struct Agreement {
    std::size_t tests = 0, wrong = 0, grazing_differences = 0;
    std::string first;

    void check(const bvh::PairRay<T>& pair_ray, const bvh::Ray<T>& ray, const bvh::Aabb<T>& a, const bvh::Aabb<T>& b,
               std::array<Truth, 2> truth = {Truth::unknown, Truth::unknown}) {
        bvh::NodePair<T> pair;
        pair.set(0, a, {});
        pair.set(1, b, {});
        T entries[2] = {};
        const unsigned hits = pair_ray.intersect(pair, entries);
        const bvh::BoxRay<T> box_ray(ray);
        for (int c = 0; c < 2; ++c) {
            const auto& box = c == 0 ? a : b;
            T entry = 0;
            const bool scalar = box_ray.intersect(box, entry);
            const bool got = (hits >> c) & 1u;
            ++tests;
            bool ok = !(got && scalar) || same_bits(entry, entries[c]);
            if (truth[c] != Truth::unknown) {
                ok = ok && got == (truth[c] == Truth::hit);
            } else if (got != scalar) {
                const auto s = slab(ray, box);
                const bool grazing = std::abs(s[1] - s[0]) <= 1e-5L * std::max(std::abs(s[0]), std::abs(s[1]));
                ok = ok && ray.tmin >= 0 && grazing;
                grazing_differences += ok;
            }
            if (ok) continue;
            if (wrong++ == 0) {
                std::ostringstream out;
                out.precision(std::numeric_limits<T>::max_digits10);
                out << "child " << c << ": BoxRay " << scalar << " entry " << entry << ", PairRay " << got
                    << " entry " << entries[c] << "; origin " << ray.origin.x << ' ' << ray.origin.y << ' '
                    << ray.origin.z << " direction " << ray.direction.x << ' ' << ray.direction.y << ' '
                    << ray.direction.z << " t " << ray.tmin << ".." << ray.tmax << " box " << box.min.x << ' '
                    << box.min.y << ' ' << box.min.z << " / " << box.max.x << ' ' << box.max.y << ' ' << box.max.z;
                first = out.str();
            }
        }
    }
    void check(const bvh::Ray<T>& ray, const bvh::Aabb<T>& a, const bvh::Aabb<T>& b,
               std::array<Truth, 2> truth = {Truth::unknown, Truth::unknown}) {
        check(bvh::PairRay<T>(ray), ray, a, b, truth);
    }
};

}  // namespace

TEMPLATE_TEST_CASE("pair test: rays that exactly touch a box enter it, with the scalar test's entry", "[robust][box][pair]",
                   float, double) {
    using T = TestType;
    bvh_support::Random random(20261212);
    Agreement<T> agreement;
    const std::size_t cases = effort(100000);
    for (std::size_t i = 0; i < cases; ++i) {
        const auto c = bvh_support::touching_case<T>(random, int(random.below(121)) - 60);
        const auto other = bvh_support::touching_case<T>(random, int(random.below(121)) - 60);
        bvh::Ray<T> ending = c.ray, starting = c.ray, from_behind = c.ray, backwards = c.ray;
        ending.tmax = c.touch_t;
        starting.tmin = c.touch_t;
        from_behind.tmin = -c.touch_t;  // the tmin < 0 path
        // Touching at t = -touch_t: a negative exit, which the pad must move towards zero.
        backwards.direction = -c.ray.direction;
        backwards.tmin = -std::numeric_limits<T>::infinity();
        backwards.tmax = 0;
        for (const auto& ray : {c.ray, ending, starting, from_behind, backwards}) {
            agreement.check(ray, c.box, other.box, {Truth::hit, Truth::unknown});
            agreement.check(ray, other.box, c.box, {Truth::unknown, Truth::hit});
        }
    }
    INFO(agreement.tests << " child tests, " << agreement.grazing_differences << " grazing differences; "
                         << agreement.first);
    CHECK(agreement.wrong == 0);
}

TEMPLATE_TEST_CASE("pair test: exact answers for signed zeros, origins on planes, edges and corners",
                   "[robust][box][pair]", float, double) {
    using T = TestType;
    const T inf = std::numeric_limits<T>::infinity();
    const std::array<T, 5> origins = {-1, 0, T(0.5), 1, 2};
    const std::array<T, 4> components = {-1, -T(0), T(0), 1};
    const std::array<std::array<T, 2>, 4> intervals = {{{0, inf}, {0, 1}, {1, inf}, {-inf, 0}}};
    const bvh::Aabb<T> solid{{0, 0, 0}, {1, 1, 1}}, flat{{0, 0, T(0.5)}, {1, 1, T(0.5)}};
    Agreement<T> agreement;
    const auto truth = [](const bvh::Ray<T>& ray, const bvh::Aabb<T>& box) {
        const auto s = slab(ray, box);
        return s[0] <= s[1] ? Truth::hit : Truth::miss;
    };
    for (T ox : origins)
        for (T oy : origins)
            for (T oz : origins)
                for (T dx : components)
                    for (T dy : components)
                        for (T dz : components) {
                            if (dx == 0 && dy == 0 && dz == 0) continue;
                            for (const auto& interval : intervals) {
                                const bvh::Ray<T> ray{{ox, oy, oz}, {dx, dy, dz}, interval[0], interval[1]};
                                agreement.check(ray, solid, flat, {truth(ray, solid), truth(ray, flat)});
                                agreement.check(ray, flat, solid, {truth(ray, flat), truth(ray, solid)});
                            }
                        }
    INFO(agreement.tests << " child tests; " << agreement.first);
    CHECK(agreement.wrong == 0);
}

TEMPLATE_TEST_CASE("pair test: agrees with the scalar box test on random boxes, rays and shortened tmax",
                   "[robust][box][pair]", float, double) {
    using T = TestType;
    bvh_support::Random random(7);
    Agreement<T> agreement;
    const auto box = [&](double scale) {
        bvh::Vec3<T> p(0), q(0);
        for (int axis = 0; axis < 3; ++axis) {
            p[axis] = T(random.uniform(-scale, scale));
            q[axis] = random.below(8) == 0 ? p[axis] : T(random.uniform(-scale, scale));
        }
        return bvh::Aabb<T>{glm::min(p, q), glm::max(p, q)};
    };
    for (std::size_t i = 0; i < effort(200000); ++i) {
        const double scale = std::ldexp(1.0, int(random.below(41)) - 20);
        const auto d = random.direction();
        bvh::Ray<T> ray{{T(random.uniform(-2 * scale, 2 * scale)), T(random.uniform(-2 * scale, 2 * scale)),
                         T(random.uniform(-2 * scale, 2 * scale))},
                        {T(d[0]), T(d[1]), T(d[2])}};
        if (random.below(4) == 0) ray.direction[int(random.below(3))] = random.below(2) ? T(0) : -T(0);
        if (random.below(2) == 0) ray.tmin = T(random.uniform(-scale, scale));
        if (random.below(2) == 0) ray.tmax = T(random.uniform(0, 4 * scale));
        if (!(ray.tmin <= ray.tmax)) std::swap(ray.tmin, ray.tmax);
        agreement.check(ray, box(scale), box(scale));
    }
    // tmax shortened after construction, as closest_hit does after each hit.
    for (std::size_t i = 0; i < effort(50000); ++i) {
        const auto d = random.direction();
        bvh::Ray<T> ray{{T(random.uniform(-2, 2)), T(random.uniform(-2, 2)), T(random.uniform(-2, 2))},
                        {T(d[0]), T(d[1]), T(d[2])}};
        if (random.below(2) == 0) ray.tmin = T(random.uniform(-1, 0));
        bvh::PairRay<T> pair_ray(ray);
        ray.tmax = T(random.uniform(0, 3));
        pair_ray.set_tmax(ray.tmax);
        agreement.check(pair_ray, ray, box(1), box(1));
    }
    INFO(agreement.tests << " child tests, " << agreement.grazing_differences << " grazing differences; "
                         << agreement.first);
    CHECK(agreement.wrong == 0);
}

TEMPLATE_TEST_CASE("pair layout: every pair holds the boxes and children of nodes()", "[pair][invariants]", float,
                   double) {
    using T = TestType;
    // Traversal reads only the pairs; a pair that disagreed with nodes() would make every
    // property test of nodes() vacuous. Checked through the public walk: the boxes a visitor
    // is offered are exactly the nodes' boxes, in depth-first order of first visit.
    const auto triangles = bvh_support::random_soup<T>(3000, 5, 1.0, 0.05);
    const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
    struct Collect {
        std::vector<bvh::Aabb<T>> boxes;
        std::size_t leaves = 0;
        bool enter(const bvh::Aabb<T>& box, T& key) {
            boxes.push_back(box);
            key = 0;
            return true;
        }
        T cutoff() const { return std::numeric_limits<T>::infinity(); }
        bool leaf(const bvh::Triangle<T>&, std::uint32_t) {
            ++leaves;
            return false;
        }
    } collect;
    tree.traverse_nodes(collect);
    const auto& nodes = tree.nodes();
    // Every inner node offers its two children; with keys all equal the left goes first.
    std::vector<bvh::Aabb<T>> expected;
    std::vector<std::uint32_t> stack = {0};
    expected.push_back(nodes[0].bounds);
    while (!stack.empty()) {
        const auto& n = nodes[stack.back()];
        stack.pop_back();
        if (n.is_leaf()) continue;
        expected.push_back(nodes[n.index].bounds);
        expected.push_back(nodes[n.index + 1].bounds);
        stack.push_back(n.index + 1);
        stack.push_back(n.index);
    }
    REQUIRE(collect.boxes.size() == expected.size());
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < expected.size(); ++i)
        mismatches += !(collect.boxes[i].min == expected[i].min && collect.boxes[i].max == expected[i].max);
    CHECK(mismatches == 0);
    CHECK(collect.leaves == triangles.size());
}
