#pragma once
/// \file watertight.hpp
/// The watertight ray/triangle test of Woop, Benthin and Wald (JCGT 2013), prepared once per
/// ray and then applied to many triangles.

#include <cmath>
#include <optional>
#include <type_traits>
#include <utility>

#include "bvh/config.hpp"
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
    T origin_x = 0, origin_y = 0, origin_z = 0;  ///< origin[kx], origin[ky], origin[kz]

    explicit WatertightRay(const Ray<T>& ray) : origin(ray.origin), tmin(ray.tmin), tmax(ray.tmax) {
        const Vec3<T> a = glm::abs(ray.direction);
        kz = largest_component(a);
        kx = (kz + 1) % 3;
        ky = (kx + 1) % 3;
        // Swapping keeps the winding, hence the sign convention of the edge functions.
        if (ray.direction[kz] < 0) std::swap(kx, ky);
        shear_x = ray.direction[kx] / ray.direction[kz];
        shear_y = ray.direction[ky] / ray.direction[kz];
        shear_z = T(1) / ray.direction[kz];
        origin_x = ray.origin[kx], origin_y = ray.origin[ky], origin_z = ray.origin[kz];
    }

    /// Hit of triangle (p0, p1, p2) with t in [tmin, tmax], or nothing. Zero-area
    /// triangles never hit. Watertightness comes from a shared edge getting exactly opposite
    /// edge functions in its two triangles. Evaluating them in double makes them exact for
    /// float input (a product of two floats is exact there), so there are no false zeros and
    /// the paper's float-then-double fallback is not needed, and no float coordinate overflows
    /// or underflows.
    /// True when cross(p1 - p0, p2 - p0) is zero. Exact for float vertices (differences and
    /// products of floats are exact in double unless exponents differ by more than 29); for
    /// double vertices exact when the coordinates need at most 26 significant bits.
    static bool is_degenerate(const Vec3<T>& p0, const Vec3<T>& p1, const Vec3<T>& p2) {
        using W = double;
        const W e1x = W(p1.x) - W(p0.x), e1y = W(p1.y) - W(p0.y), e1z = W(p1.z) - W(p0.z);
        const W e2x = W(p2.x) - W(p0.x), e2y = W(p2.y) - W(p0.y), e2z = W(p2.z) - W(p0.z);
        return e1y * e2z == e1z * e2y && e1z * e2x == e1x * e2z && e1x * e2y == e1y * e2x;
    }

    /// a * b - c * d in double, such that swapping the two products negates the result exactly:
    /// the two triangles of a shared edge evaluate it with its vertices swapped, and opposite
    /// signs there are what makes the test watertight. For float vertices the products are
    /// exact in double, so any evaluation is. For double vertices on a machine with fused
    /// multiply-add, compilers fuse one product into the subtraction (g++ by default, clang
    /// within an expression), leaving the other rounded: the two triangles would then round
    /// differently and a ray through the edge could miss both (seen with -march=native). There
    /// each product is split into its rounded value and its exact error, and swapping the
    /// products swaps and negates every term.
    static BVH_ALWAYS_INLINE double edge_function(T a, T b, T c, T d) {
#if defined(FP_FAST_FMA) || defined(__FP_FAST_FMA)
        if constexpr (std::is_same_v<T, double>) {
            // ab and cd also feed the fma calls, so the compiler cannot fuse them into ab - cd.
            const double ab = a * b, cd = c * d;
            const double ab_error = std::fma(a, b, -ab), cd_error = std::fma(c, d, -cd);
            return (ab - cd) + (ab_error - cd_error);
        }
#endif
        return double(a) * double(b) - double(c) * double(d);
    }

    BVH_ALWAYS_INLINE std::optional<Hit<T>> intersect(const Vec3<T>& p0, const Vec3<T>& p1, const Vec3<T>& p2) const {
        using W = double;  // wide type; for T = double it is T itself
        // Indexed loads straight from the vertices: a Vec3 temporary indexed by kx spilled to
        // the stack, and glm's operator[] branches. Same operations, same values.
        const T akz = component(p0, kz) - origin_z, bkz = component(p1, kz) - origin_z, ckz = component(p2, kz) - origin_z;
        const T ax = (component(p0, kx) - origin_x) - shear_x * akz, ay = (component(p0, ky) - origin_y) - shear_y * akz;
        const T bx = (component(p1, kx) - origin_x) - shear_x * bkz, by = (component(p1, ky) - origin_y) - shear_y * bkz;
        const T cx = (component(p2, kx) - origin_x) - shear_x * ckz, cy = (component(p2, ky) - origin_y) - shear_y * ckz;
        const W u = edge_function(cx, by, cy, bx);
        const W v = edge_function(ax, cy, ay, cx);
        const W w = edge_function(bx, ay, by, ax);
        // Outside when the signs differ; det 0 or NaN is no hit either. One branch, not six:
        // whether a ray passes a triangle is unpredictable, and each short-circuit test was a
        // branch of its own (bunny: 11 % less time per shadow ray, 8 % per incoherent one).
        const bool negative = (u < 0) | (v < 0) | (w < 0), positive = (u > 0) | (v > 0) | (w > 0);
        const W det = u + v + w;
        if ((negative & positive) | !((det > 0) | (det < 0))) return std::nullopt;
        const W az = W(shear_z) * W(akz), bz = W(shear_z) * W(bkz), cz = W(shear_z) * W(ckz);
        const W t = (u * az + v * bz + w * cz) / det;
        if (!(t >= W(tmin) && t <= W(tmax))) return std::nullopt;
        const T t_out = T(t);
        // Rounding to T may step just outside the interval; keep the promise t in [tmin, tmax].
        // An infinite t (tiny direction, huge distance: t overflows T) is no hit either.
        if (!(t_out >= tmin && t_out <= tmax) || std::isinf(t_out)) return std::nullopt;
        // The shear's rounding can give a zero-area triangle (exactly collinear vertices) a tiny
        // non-zero det; its exact 3D cross product rejects it. Checked only on the rare hit path.
        if (is_degenerate(p0, p1, p2)) return std::nullopt;
        return Hit<T>{0, t_out, T(v / det), T(w / det)};
    }
};

}  // namespace bvh
