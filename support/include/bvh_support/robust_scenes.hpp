#pragma once
/// \file bvh_support/robust_scenes.hpp
/// Scenes and rays for the robustness tests (the numerical contract) beyond the shared
/// generators of scenes.hpp: exactly touching ray/box configurations, degenerate and
/// pathological triangle sets, exact scaling and translation, and a knob that shrinks the
/// ray counts in slow (Debug or sanitizer) builds.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include <bvh/aabb.hpp>
#include <bvh/ray.hpp>
#include <bvh/triangle.hpp>

#include "bvh_support/reference.hpp"
#include "bvh_support/scenes.hpp"

namespace bvh_support {

/// True in builds where the suite runs 10-50x slower: sanitizers or no optimisation.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__) || !defined(NDEBUG)
inline constexpr bool slow_build = true;
#else
inline constexpr bool slow_build = false;
#endif

/// `count` in an optimised build, a tenth of it (at least 1) in a slow build: the property
/// tests keep their shape but fit the sanitizer run's time budget.
constexpr std::size_t effort(std::size_t count) { return slow_build ? (count + 9) / 10 : count; }

/// A ray and a box that touch exactly (in real arithmetic): the ray passes through a corner
/// of the box at t = touch_t. Every value is a small integer times 2^-12 (times a power of two
/// for the whole case), so all are exact in float and double and "touching" is a fact, not a
/// rounding accident; but (corner - origin) / direction is not computed exactly, because
/// 1 / direction rounds and touch_t has 12 significant bits.
template <class T>
struct TouchingCase {
    bvh::Ray<T> ray;
    bvh::Aabb<T> box;
    T touch_t;
};

/// A random exactly-touching case. Per axis the box lies on either side of the corner the ray
/// passes through (so the ray may only graze it at the corner, an edge or a face, or cross
/// it); direction components are zero with probability 1/4 (+0 or -0), and the box may be
/// flat. The whole case is scaled by 2^exponent.
template <class T>
TouchingCase<T> touching_case(Random& random, int exponent) {
    const auto integer = [&](std::int32_t range) { return double(std::int32_t(random.below(2 * range + 1)) - range); };
    const double unit = std::ldexp(1.0, -12);
    // touch_t = p / 2^12 with p in [2^11, 2^12): t in [0.5, 1) with 12 significant bits.
    const double t = double((1 << 11) + random.below(1 << 11)) * unit;
    std::array<double, 3> corner{}, direction{}, lo{}, hi{};
    for (int axis = 0; axis < 3; ++axis) {
        corner[axis] = integer(1 << 21) * unit;  // |corner| * 2^12 < 2^22
        direction[axis] = random.below(4) == 0 ? (random.below(2) ? 0.0 : -0.0) : integer(1 << 11);
        const double extent = random.below(8) == 0 ? 0.0 : double(1 + random.below(1 << 20)) * unit;
        const bool box_above = random.below(2) != 0;
        lo[axis] = box_above ? corner[axis] : corner[axis] - extent;
        hi[axis] = box_above ? corner[axis] + extent : corner[axis];
    }
    if (direction[0] == 0 && direction[1] == 0 && direction[2] == 0) direction[0] = 1;
    const double scale = std::ldexp(1.0, exponent);
    TouchingCase<T> c;
    for (int axis = 0; axis < 3; ++axis) {
        // origin * 2^12 = corner * 2^12 - p * direction: below 2^24 in magnitude, exact in float.
        c.ray.origin[axis] = T((corner[axis] - t * direction[axis]) * scale);
        c.ray.direction[axis] = T(direction[axis]);
        c.box.min[axis] = T(lo[axis] * scale);
        c.box.max[axis] = T(hi[axis] * scale);
    }
    c.touch_t = T(t * scale);
    return c;
}

/// Every triangle scaled by `factor` (about the origin), rounded to T once per coordinate.
template <class T>
std::vector<bvh::Triangle<T>> scaled(const std::vector<bvh::Triangle<T>>& triangles, double factor) {
    std::vector<bvh::Triangle<T>> result;
    result.reserve(triangles.size());
    const auto s = [factor](const bvh::Vec3<T>& p) {
        return bvh::Vec3<T>(T(double(p.x) * factor), T(double(p.y) * factor), T(double(p.z) * factor));
    };
    for (const auto& t : triangles) result.push_back({s(t.p0), s(t.p1), s(t.p2)});
    return result;
}

/// The ray scaled about the origin: origin and interval scaled, direction kept.
template <class T>
bvh::Ray<T> scaled(const bvh::Ray<T>& ray, double factor) {
    bvh::Ray<T> r = ray;
    for (int axis = 0; axis < 3; ++axis) r.origin[axis] = T(double(ray.origin[axis]) * factor);
    r.tmin = T(double(ray.tmin) * factor);
    r.tmax = T(double(ray.tmax) * factor);
    return r;
}

/// `n` unit right triangles in the plane z = 0 whose corners sit at x = base^i (i < n): the
/// midpoint split peels off one triangle per level, a tree as deep as the input is long.
template <class T>
std::vector<bvh::Triangle<T>> exponential_strip(std::size_t n, double base = 1.5) {
    std::vector<bvh::Triangle<T>> triangles;
    triangles.reserve(n);
    double x = 1;
    for (std::size_t i = 0; i < n; ++i, x *= base) {
        const T x0 = T(x);
        triangles.push_back({{x0, T(0), T(0)}, {x0, T(1), T(0)}, {x0, T(0), T(1)}});
    }
    return triangles;
}

/// Zero-area triangles around `p` with step `e` (exact small multiples, so collinearity is
/// exact): all three vertices equal, two equal, and three collinear along an axis, a face
/// diagonal and a space diagonal.
template <class T>
std::vector<bvh::Triangle<T>> degenerate_triangles(const bvh::Vec3<T>& p, T e) {
    const bvh::Vec3<T> x(e, 0, 0), xy(e, e, 0), xyz(e, e, e), yz(0, e, -e);
    return {
        {p, p, p},
        {p, p, p + x},
        {p, p + xy, p + xy},
        {p + xyz, p, p + xyz},
        {p, p + x, p + T(2) * x},
        {p, p + T(2) * xy, p + xy},
        {p + T(3) * xyz, p, p + xyz},
        {p - yz, p + yz, p},
        {p, p + T(4) * xyz, p + T(2) * xyz},
    };
}

/// Verdicts of a tree's closest hits against the brute-force reference over a ray set.
struct Tally {
    std::size_t rays = 0, agree = 0, excused = 0, missed = 0, spurious = 0, wrong_primitive = 0, wrong_t = 0;
    std::string first_failure;  ///< description of the first failing ray, for the test log

    std::size_t failures() const { return missed + spurious + wrong_primitive + wrong_t; }
};

/// Judges tree.closest_hit(ray) for every ray; `tolerance(ray, reference_hit)` gives the
/// world-unit tolerance for that ray.
template <class Tree, class T, class Tolerance>
Tally compare_with_reference(const Tree& tree, const Reference<T>& reference, const std::vector<bvh::Ray<T>>& rays,
                             Tolerance&& tolerance) {
    Tally tally;
    for (const auto& ray : rays) {
        const ReferenceHit expected = reference.closest_hit(ray);
        const auto hit = tree.closest_hit(ray);
        const Verdict verdict = reference.judge(ray, expected, hit, tolerance(ray, expected));
        ++tally.rays;
        switch (verdict) {
            case Verdict::agree: ++tally.agree; break;
            case Verdict::excused: ++tally.excused; break;
            case Verdict::missed: ++tally.missed; break;
            case Verdict::spurious: ++tally.spurious; break;
            case Verdict::wrong_primitive: ++tally.wrong_primitive; break;
            case Verdict::wrong_t: ++tally.wrong_t; break;
        }
        if (verdict != Verdict::agree && verdict != Verdict::excused && tally.first_failure.empty()) {
            std::ostringstream out;
            out.precision(9);
            out << to_string(verdict) << ": origin (" << ray.origin.x << ", " << ray.origin.y << ", " << ray.origin.z
                << ") direction (" << ray.direction.x << ", " << ray.direction.y << ", " << ray.direction.z
                << "), reference ";
            if (expected.hit)
                out << expected.primitive << " at t " << double(expected.t) << " (cosine " << double(expected.cosine)
                    << ", margin " << double(expected.margin()) << ")";
            else
                out << "miss";
            out << ", tree ";
            if (hit)
                out << hit->primitive << " at t " << hit->t;
            else
                out << "miss";
            out << ", tolerance " << double(tolerance(ray, expected));
            tally.first_failure = out.str();
        }
    }
    return tally;
}

}  // namespace bvh_support
