// Numerical contract, clause "conservative box test": a ray never skips a box it truly
// touches within [tmin, tmax] (Ize 2013); boxes are closed; +0 / -0 direction components
// and origins on box planes and corners work.

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <bvh/bvh.hpp>

#include "bvh_support/reference.hpp"
#include "bvh_support/robust_scenes.hpp"
#include "bvh_support/scenes.hpp"
#include "catch.hpp"

using bvh_support::effort;

TEMPLATE_TEST_CASE("box test: rays that exactly touch a box at a corner enter it", "[robust][box]", float, double) {
    using T = TestType;
    bvh_support::Random random(20240611);
    const std::size_t cases = effort(200000);
    std::size_t misses = 0, tests = 0;
    for (std::size_t i = 0; i < cases; ++i) {
        const int exponent = int(random.below(121)) - 60;
        const auto c = bvh_support::touching_case<T>(random, exponent);
        // The same contact seen four ways: unbounded ray, segment ending at the contact,
        // interval starting at it, and a ray whose origin is the contact point itself.
        bvh::Ray<T> unbounded = c.ray, ending = c.ray, starting = c.ray, from_corner = c.ray;
        ending.tmax = c.touch_t;
        starting.tmin = c.touch_t;
        for (int axis = 0; axis < 3; ++axis)
            from_corner.origin[axis] = c.ray.origin[axis] + c.touch_t * c.ray.direction[axis];  // exact
        for (const auto& ray : {unbounded, ending, starting, from_corner}) {
            T entry = 0;
            ++tests;
            if (!bvh::BoxRay<T>(ray).intersect(c.box, entry)) {
                if (misses == 0)
                    UNSCOPED_INFO("first miss: origin " << ray.origin.x << ' ' << ray.origin.y << ' ' << ray.origin.z
                                                        << " direction " << ray.direction.x << ' ' << ray.direction.y
                                                        << ' ' << ray.direction.z << " t " << ray.tmin << ".."
                                                        << ray.tmax << " box " << c.box.min.x << ' ' << c.box.min.y
                                                        << ' ' << c.box.min.z << " / " << c.box.max.x << ' '
                                                        << c.box.max.y << ' ' << c.box.max.z);
                ++misses;
            }
        }
    }
    INFO(tests << " exactly touching ray/box tests");
    CHECK(misses == 0);
}

namespace {

/// The exact answer for the small-integer cases below (every division is by +-1).
bool touches_exactly(const std::array<double, 3>& o, const std::array<double, 3>& d, const std::array<double, 3>& lo,
                     const std::array<double, 3>& hi, double tmin, double tmax) {
    double enter = tmin, exit = tmax;
    for (int axis = 0; axis < 3; ++axis) {
        if (d[axis] == 0) {
            if (o[axis] < lo[axis] || o[axis] > hi[axis]) return false;
            continue;
        }
        double t0 = (lo[axis] - o[axis]) / d[axis], t1 = (hi[axis] - o[axis]) / d[axis];
        if (t0 > t1) std::swap(t0, t1);
        enter = std::max(enter, t0);
        exit = std::min(exit, t1);
    }
    return enter <= exit;
}

}  // namespace

TEMPLATE_TEST_CASE("box test: signed zero directions, origins on planes, edges and corners", "[robust][box]", float,
                   double) {
    using T = TestType;
    const double inf = std::numeric_limits<double>::infinity();
    const std::array<double, 5> origins = {-1, 0, 0.5, 1, 2};
    const std::array<double, 4> components = {-1, -0.0, 0.0, 1};
    const std::array<std::array<double, 2>, 4> intervals = {{{0, inf}, {0, 1}, {1, inf}, {-inf, 0}}};
    // A solid box and a flat one (zero thickness in z, as the box of a z = const triangle).
    const std::array<std::array<std::array<double, 3>, 2>, 2> boxes = {{{{{0, 0, 0}, {1, 1, 1}}},
                                                                      {{{0, 0, 0.5}, {1, 1, 0.5}}}}};
    std::size_t tests = 0, wrong = 0;
    for (const auto& box : boxes)
        for (double ox : origins)
            for (double oy : origins)
                for (double oz : {-1.0, 0.0, 0.5, 1.0, 2.0})
                    for (double dx : components)
                        for (double dy : components)
                            for (double dz : components) {
                                if (dx == 0 && dy == 0 && dz == 0) continue;
                                for (const auto& interval : intervals) {
                                    const std::array<double, 3> o = {ox, oy, oz}, d = {dx, dy, dz};
                                    const bool expected =
                                        touches_exactly(o, d, box[0], box[1], interval[0], interval[1]);
                                    bvh::Ray<T> ray{{T(ox), T(oy), T(oz)}, {T(dx), T(dy), T(dz)}, T(interval[0]),
                                                    T(interval[1])};
                                    bvh::Aabb<T> aabb{{T(box[0][0]), T(box[0][1]), T(box[0][2])},
                                                      {T(box[1][0]), T(box[1][1]), T(box[1][2])}};
                                    T entry = 0;
                                    const bool got = bvh::BoxRay<T>(ray).intersect(aabb, entry);
                                    ++tests;
                                    if (got != expected) {
                                        if (wrong == 0)
                                            UNSCOPED_INFO("first wrong answer: origin " << ox << ' ' << oy << ' ' << oz
                                                                                        << " direction " << dx << ' '
                                                                                        << dy << ' ' << dz << " t "
                                                                                        << interval[0] << ".."
                                                                                        << interval[1] << " expected "
                                                                                        << expected);
                                        ++wrong;
                                    }
                                    // A hit never reports a NaN entry distance.
                                    if (got && std::isnan(entry)) ++wrong;
                                }
                            }
    INFO(tests << " small exact cases");
    CHECK(wrong == 0);
}

TEMPLATE_TEST_CASE("box test: rays from the corners and face centres of every node enter it and answer like the "
                   "reference",
                   "[robust][box]", float, double) {
    using T = TestType;
    auto triangles = bvh_support::icosphere<T>(3);
    const auto soup = bvh_support::random_soup<T>(400, 7, 1.5, 0.1);
    triangles.insert(triangles.end(), soup.begin(), soup.end());
    const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
    const bvh_support::Reference<T> reference(triangles, 1e-3);
    bvh_support::Random random(99);

    // Directions: the six axis directions with both signed zeros elsewhere, and random ones
    // with some components forced to +0 or -0.
    std::vector<bvh::Vec3<T>> directions;
    for (int axis = 0; axis < 3; ++axis)
        for (T sign : {T(1), T(-1)})
            for (T zero : {T(0), -T(0)}) {
                bvh::Vec3<T> d(zero);
                d[axis] = sign;
                directions.push_back(d);
            }
    for (int i = 0; i < 8; ++i) {
        const auto u = random.direction();
        bvh::Vec3<T> d{T(u[0]), T(u[1]), T(u[2])};
        d[int(random.below(3))] = random.below(2) ? T(0) : -T(0);
        directions.push_back(d);
    }

    std::size_t box_tests = 0, box_misses = 0;
    std::vector<bvh::Ray<T>> rays;
    const std::size_t every = bvh_support::slow_build ? 8 : 1;
    for (std::size_t n = 0; n < tree.nodes().size(); n += every) {
        const bvh::Aabb<T>& b = tree.nodes()[n].bounds;
        std::vector<bvh::Vec3<T>> points;
        for (int corner = 0; corner < 8; ++corner)
            points.emplace_back(corner & 1 ? b.max.x : b.min.x, corner & 2 ? b.max.y : b.min.y,
                                corner & 4 ? b.max.z : b.min.z);
        const bvh::Vec3<T> c = b.center();
        for (int axis = 0; axis < 3; ++axis) {
            bvh::Vec3<T> on_min = c, on_max = c;
            on_min[axis] = b.min[axis];
            on_max[axis] = b.max[axis];
            points.push_back(on_min);
            points.push_back(on_max);
        }
        for (const auto& p : points)
            for (const auto& d : directions) {
                const bvh::Ray<T> ray{p, d};
                T entry = 0;
                ++box_tests;
                if (!bvh::BoxRay<T>(ray).intersect(b, entry)) ++box_misses;
                if (random.below(16) == 0) rays.push_back(ray);
            }
    }
    INFO(box_tests << " rays from node corners and faces");
    CHECK(box_misses == 0);

    const auto tolerance = [](const bvh::Ray<T>&, const bvh_support::ReferenceHit&) {
        return bvh_support::tolerance_for<T>(2);
    };
    const auto tally = bvh_support::compare_with_reference(tree, reference, rays, tolerance);
    INFO(tally.rays << " rays against the reference: " << tally.agree << " agree, " << tally.excused
                    << " excused; " << tally.first_failure);
    CHECK(tally.failures() == 0);
}
