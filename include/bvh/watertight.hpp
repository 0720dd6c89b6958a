#pragma once
/// \file watertight.hpp
/// The watertight ray/triangle test of Woop, Benthin and Wald (JCGT 2013), prepared once per
/// ray and then applied to many triangles.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>
#include <utility>

#include "bvh/frame.hpp"
#include "bvh/platform.hpp"
#include "bvh/vec3.hpp"
#include "bvh/hit.hpp"
#include "bvh/ray.hpp"

namespace bvh {

/// The ray in the sheared frame of Woop et al.: its dominant axis becomes z and the direction
/// becomes (0, 0, 1). Prepare it once and test every triangle of a traversal against it.
template <class T>
struct WatertightRay {
    Vec3<T> origin;
    int kx = 0, ky = 1, kz = 2;
    T shear_x = 0, shear_y = 0, shear_z = 1;
    T tmin = 0, tmax = 0;
    T origin_x = 0, origin_y = 0, origin_z = 0;  ///< origin[kx], origin[ky], origin[kz], times `scale`
    /// A power of two that the origin, the direction and every vertex are multiplied by before
    /// the test (t is unchanged): 1 for directions of ordinary length; for a direction whose
    /// largest component lies outside [2^-e, 2^e] (e = 32 for float, 256 for double), the
    /// factor that brings it just inside, so
    /// that a ray and triangle scaled down to subnormal coordinates (or up near the maximum)
    /// are tested where every rounding is relative: the answer is then the one of the same ray
    /// and triangle at unit scale, bit for bit (power-of-two scaling commutes with rounding
    /// when nothing overflows or underflows).
    T scale = 1;

    /// `rescale` = false keeps scale at 1 (the tree scales its rays and packs itself).
    BVH_ALWAYS_INLINE explicit WatertightRay(const Ray<T>& ray, bool rescale = true) : origin(ray.origin), tmin(ray.tmin), tmax(ray.tmax) {
        if (rescale) scale = scale_for(ray.direction);
        const Vec3<T> d = ray.direction * scale;
        const T ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
        // Integer arithmetic on the compares, not branches: g++ branches on nested float ?:, and
        // the axis and sign of an incoherent ray are coin tosses (callgrind, bunny: 0.8 of 8.8
        // mispredicted branches per incoherent ray were these).
        const int x_first = int(ax >= ay), x_largest = x_first & int(ax >= az);
        const int y_largest = (x_first ^ 1) & int(ay >= az);
        kz = 2 - 2 * x_largest - y_largest;  // ax >= ay ? (ax >= az ? 0 : 2) : (ay >= az ? 1 : 2)
        const int next = (kz + 1) & -int(kz != 2), after = 3 - kz - next;
        // Swapping keeps the winding, hence the sign convention of the edge functions. The
        // largest component is not zero (a valid direction), so its sign bit is dz < 0.
        const T dz = component(d, kz);
        const int swap = -int(std::signbit(dz));
        kx = next ^ ((next ^ after) & swap);
        ky = after ^ ((next ^ after) & swap);
        shear_x = component(d, kx) / dz;
        shear_y = component(d, ky) / dz;
        shear_z = T(1) / dz;
        origin_x = component(ray.origin, kx) * scale, origin_y = component(ray.origin, ky) * scale;
        origin_z = component(ray.origin, kz) * scale;
    }

    /// The power of two that brings the largest component of `direction` into [2^-e, 2^e] (to an
    /// end of it), or 1 when it is inside already (or zero, or not finite). The factor itself
    /// stays representable: at most 2^117 for float, 2^818 for double (from the smallest
    /// subnormal).
    static T scale_for(const Vec3<T>& direction) {
        const T largest = std::max({std::abs(direction.x), std::abs(direction.y), std::abs(direction.z)});
        if (!detail::is_extraordinary(largest)) return T(1);
        constexpr int e = detail::ordinary_exponent<T>;
        const int exponent = std::ilogb(largest);
        return std::ldexp(T(1), exponent < 0 ? -e - exponent : e - exponent);
    }

    /// True when cross(p1 - p0, p2 - p0) is zero. Exact for float vertices (differences and
    /// products of floats are exact in double unless exponents differ by more than 29); for
    /// double vertices exact when the coordinates need at most 26 significant bits.
    static bool is_degenerate(const Vec3<T>& p0, const Vec3<T>& p1, const Vec3<T>& p2) {
        using W = double;
        W e[6] = {W(p1.x) - W(p0.x), W(p1.y) - W(p0.y), W(p1.z) - W(p0.z),
                  W(p2.x) - W(p0.x), W(p2.y) - W(p0.y), W(p2.z) - W(p0.z)};
        // Scaled by a power of two to unit size first: the products of subnormal differences
        // (a subnormal double scene) would underflow to zero and call every triangle degenerate.
        // Float differences lie within 2^-149..2^129, so their products in double neither
        // underflow nor overflow, and scaling would change no rounding: float skips it (two
        // library calls per hit).
        if constexpr (!std::is_same_v<T, float>) {
            W largest = 0;
            for (const W x : e) largest = std::max(largest, std::abs(x));
            if (!(largest > 0)) return true;
            const W scale = std::ldexp(W(1), -std::ilogb(largest));
            for (W& x : e) x *= scale;
        }
        return opaque(e[1] * e[5]) == opaque(e[2] * e[4]) && opaque(e[2] * e[3]) == opaque(e[0] * e[5]) &&
               opaque(e[0] * e[4]) == opaque(e[1] * e[3]);
    }

    /// a * b - c * d in double with each product rounded on its own (opaque: never fused into a
    /// multiply-add), so that swapping the two products negates the result exactly: the two
    /// triangles of a shared edge evaluate it with its vertices swapped, and opposite signs
    /// there are what makes the test watertight. Rounding is monotonic, so the sign is right
    /// or zero. For float vertices the products are exact in double, so the sign is exact.
    /// (A product fused into the subtraction, as g++ does by default with FMA, broke this for
    /// double: a ray through an edge of a sphere missed both triangles under -march=native.)
    static BVH_ALWAYS_INLINE double edge_function(T a, T b, T c, T d) {
        return opaque(double(a) * double(b)) - opaque(double(c) * double(d));
    }

    /// For double coordinates, where edge_function rounded a * b - c * d to zero: the two
    /// products rounded to the same double, so the exact difference is that of their rounding
    /// errors, which fma gives exactly (with or without an FMA unit). A false zero let a ray
    /// through a vertex or edge of a triangle it misses: for a triangle far smaller than its
    /// distance from the ray's origin (2^-54 of it), the sheared vertices lie within a few
    /// units in the last place of each other, and two edge functions rounded to zero for rays
    /// that passed the triangle at half the origin's distance (`make soak`). Exact while the
    /// products stay above 2^-969 (their errors then do not underflow). Swapping the products
    /// negates it exactly, as edge_function.
    static double edge_residual(T a, T b, T c, T d) {
        const double p = opaque(double(a) * double(b)), q = opaque(double(c) * double(d));
        return std::fma(double(a), double(b), -p) - std::fma(double(c), double(d), -q);
    }

    /// Hit of triangle (p0, p1, p2) with t in [tmin, tmax], or nothing. Zero-area triangles
    /// never hit. Watertightness comes from a shared edge getting exactly opposite edge
    /// functions in its two triangles (see edge_function). Evaluated in double for float
    /// input, they are exact: no false zeros, so the paper's float-then-double fallback is not
    /// needed, and no float coordinate overflows or underflows. The triangle packs of the tree
    /// run the same arithmetic four lanes at a time (detail/kernels.inl) and give the same bits.
    BVH_ALWAYS_INLINE std::optional<Hit<T>> intersect(const Vec3<T>& p0, const Vec3<T>& p1, const Vec3<T>& p2) const {
        return intersect_below(p0, p1, p2, tmax);
    }

    /// intersect() with t in [tmin, tmax_now] (the walk's current limit).
    BVH_ALWAYS_INLINE std::optional<Hit<T>> intersect_below(const Vec3<T>& p0, const Vec3<T>& p1, const Vec3<T>& p2,
                                                           T tmax_now) const {
        using W = double;  // wide type; for T = double it is T itself
        // Indexed loads straight from the vertices: a Vec3 temporary indexed by kx spilled to
        // the stack, and glm's operator[] branches. Same operations, same values.
        // Scaled before the subtraction: p * scale - o * scale is (p - o) * scale where both are
        // exact, and does not overflow where p - o would.
        const auto at = [this](const Vec3<T>& p, int k) { return opaque(component(p, k) * scale); };
        const T akz = at(p0, kz) - origin_z, bkz = at(p1, kz) - origin_z, ckz = at(p2, kz) - origin_z;
        T ax = (at(p0, kx) - origin_x) - opaque(shear_x * akz);
        T ay = (at(p0, ky) - origin_y) - opaque(shear_y * akz);
        T bx = (at(p1, kx) - origin_x) - opaque(shear_x * bkz);
        T by = (at(p1, ky) - origin_y) - opaque(shear_y * bkz);
        T cx = (at(p2, kx) - origin_x) - opaque(shear_x * ckz);
        T cy = (at(p2, ky) - origin_y) - opaque(shear_y * ckz);
        W u, v, w, det;
        const auto edge_functions = [&] {
            u = edge_function(cx, by, cy, bx), v = edge_function(ax, cy, ay, cx), w = edge_function(bx, ay, by, ax);
            if constexpr (std::is_same_v<T, double>) {
                // Rounded to zero maybe falsely (see edge_residual).
                if (BVH_UNLIKELY((u == 0) | (v == 0) | (w == 0))) {
                    if (u == 0) u = edge_residual(cx, by, cy, bx);
                    if (v == 0) v = edge_residual(ax, cy, ay, cx);
                    if (w == 0) w = edge_residual(bx, ay, by, ax);
                }
            }
            det = (u + v) + w;
        };
        // Outside when the signs differ; det 0 or NaN is no hit either. One branch, not six:
        // whether a ray passes a triangle is unpredictable, and each short-circuit test was a
        // branch of its own (bunny: 11 % less time per shadow ray, 8 % per incoherent one).
        const auto outside = [&] {
            const bool negative = (u < 0) | (v < 0) | (w < 0), positive = (u > 0) | (v > 0) | (w > 0);
            return (negative & positive) | !((det > 0) | (det < 0));
        };
        edge_functions();
        if constexpr (std::is_same_v<T, double>) {
            // A tiny projected triangle: its products may have underflowed (see needs_scaling).
            if (BVH_UNLIKELY(needs_scaling(det)) && scale_up(ax, ay, bx, by, cx, cy)) edge_functions();
        }
        if (outside()) return std::nullopt;
        // t = (u az + v bz + w cz) / det with z scaled by shear_z (1 / the direction's largest
        // component) only after the division: scaled first, a direction far from unit length
        // (2^-300: an object ray of an instance scaled by 2^298) overflowed the products.
        const auto t_numerator = [&] { return (opaque(u * W(akz)) + opaque(v * W(bkz))) + opaque(w * W(ckz)); };
        W numerator = t_numerator();
        if constexpr (std::is_same_v<T, double>) {
            // A small triangle's plane close to the origin: t's numerator may have
            // underflowed (see needs_scaling_numerator). Scaling changes no sign that had not underflowed.
            if (BVH_UNLIKELY(needs_scaling_numerator(numerator)) && scale_up(ax, ay, bx, by, cx, cy)) {
                edge_functions();
                if (outside()) return std::nullopt;
                numerator = t_numerator();
            }
        }
        const W t = numerator / det * W(shear_z);
        return finish(t, det, v, w, tmax_now, [&] { return Triangle3{p0, p1, p2}; });
    }

    /// For double triangles: |det| (twice the projected area) below 2^-510, or zero. Products of
    /// sheared coordinates below 2^-256 are then possible, and they underflow: a triangle of
    /// size 1e-110 near the origin of a unit-size scene had its t numerator flushed to 0 (a hit
    /// at t = 0), one of 1e-170 its edge functions (a miss). The tree's frame does not help: it
    /// scales by the scene's largest coordinate, not the triangle's. Float triangles never need
    /// it: their products in double stay above 2^-447. The pack test flags the same lanes.
    static constexpr double smallest_unscaled_det = 0x1p-510;
    static BVH_ALWAYS_INLINE bool needs_scaling(double det) { return !(std::abs(det) >= smallest_unscaled_det); }

    /// For double triangles: |t numerator| (det times the hit's sheared z distance) below
    /// 2^-900, or zero: a small triangle whose plane passes very close to the ray's origin has
    /// products of three coordinates below double's normal range although det is not (size
    /// 2^-200, origin 2^-700 in front of it: t lost its low bits). The pack test flags the same
    /// lanes, among those that pass the sign test.
    static constexpr double smallest_unscaled_numerator = 0x1p-900;
    static BVH_ALWAYS_INLINE bool needs_scaling_numerator(double numerator) {
        return !(std::abs(numerator) >= smallest_unscaled_numerator);
    }

    /// The sheared x and y of the three vertices times the power of two that brings the largest
    /// to [1, 2), when it is below 1 (and not zero); returns whether it scaled. Exact, so the
    /// edge functions are those of the same triangle at unit size, bit for bit, and t (whose
    /// numerator and det both scale by the square) and the barycentrics do not change: a
    /// triangle whose products did not underflow gets the same bits either way. A scaled edge
    /// function has the sign it would have without underflow, an unscaled one that underflowed
    /// that sign or zero (rounding is monotonic): the two triangles of a shared edge cannot
    /// both reject a ray through it.
    static bool scale_up(T& ax, T& ay, T& bx, T& by, T& cx, T& cy) {
        const T largest = std::max({std::abs(ax), std::abs(ay), std::abs(bx), std::abs(by), std::abs(cx), std::abs(cy)});
        if (!(largest > 0 && largest < T(1))) return false;
        const T factor = std::ldexp(T(1), -std::ilogb(largest));
        ax *= factor, ay *= factor, bx *= factor, by *= factor, cx *= factor, cy *= factor;
        return true;
    }

    /// The vertices of a triangle, for finish().
    struct Triangle3 {
        Vec3<T> p0, p1, p2;
    };

    /// The end of the test once the signs agree: t (in double) within [tmin, tmax_now], its
    /// rounding to T, and the degeneracy check, which needs the vertices (`vertices()`, only
    /// called on this rare path). Shared with the SIMD pack test so both give the same bits.
    template <class Vertices>
    BVH_ALWAYS_INLINE std::optional<Hit<T>> finish(double t, double det, double v, double w, T tmax_now,
                                                   Vertices&& vertices) const {
        if (!(t >= double(tmin) && t <= double(tmax_now))) return std::nullopt;
        const T t_out = T(t);
        // Rounding to T may step just outside the interval; keep the promise t in [tmin, tmax].
        // An infinite t (tiny direction, huge distance: t overflows T) is no hit either.
        if (!(t_out >= tmin && t_out <= tmax_now) || std::isinf(t_out)) return std::nullopt;
        // The shear's rounding can give a zero-area triangle (exactly collinear vertices) a tiny
        // non-zero det; its exact 3D cross product rejects it. Checked only on the rare hit path.
        const auto p = vertices();
        if (is_degenerate(p.p0, p.p1, p.p2)) return std::nullopt;
        return Hit<T>{0, t_out, T(v / det), T(w / det)};
    }
};

}  // namespace bvh
