#pragma once
/// \file frame.hpp
/// The power-of-two frame of a tree's traversal layout. A scene whose coordinates are all tiny
/// (subnormal floats, say) or huge is stored scaled to unit size, and each ray is scaled alike
/// when a query starts, so that every rounding of the box and triangle tests happens where it
/// is relative to the values: the answers are then those of the same scene at unit scale, bit
/// for bit. t, u and v do not change under the scaling (origin and direction scale together).
/// The tree is built in the frame too (the SAH of subnormal boxes would overflow), so it is the
/// same tree at every scale. Scenes of ordinary size are stored as they are; queries pay one
/// branch.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "bvh/aabb.hpp"
#include "bvh/ray.hpp"

namespace bvh::detail {

/// Magnitudes within [2^-e, 2^e], e a quarter of the exponent range (float: 2^+-32, double:
/// 2^+-256), are ordinary: scaled by a power of two anywhere in that window, the arithmetic of
/// the tests neither overflows nor leaves the normal range.
template <class T>
inline constexpr int ordinary_exponent = std::numeric_limits<T>::max_exponent / 4;

/// True for a magnitude that needs scaling: positive, finite and outside the ordinary window.
template <class T>
bool is_extraordinary(T magnitude) {
    return magnitude > 0 && std::isfinite(magnitude) &&
           (magnitude < std::ldexp(T(1), -ordinary_exponent<T>) || magnitude > std::ldexp(T(1), ordinary_exponent<T>));
}

template <class T>
class Frame {
public:
    /// The identity.
    Frame() = default;

    /// The frame for a scene whose box is `bounds`: the identity when its largest |coordinate|
    /// is ordinary (or the scene is one point at the origin), else the power of two that brings
    /// it into [1, 2).
    explicit Frame(const Aabb<T>& bounds) {
        const T largest = std::max({std::abs(bounds.min.x), std::abs(bounds.min.y), std::abs(bounds.min.z),
                                    std::abs(bounds.max.x), std::abs(bounds.max.y), std::abs(bounds.max.z)});
        if (!is_extraordinary(largest)) return;
        exponent_ = -std::ilogb(largest);
        // In two factors: 2^149 (for a scene of the smallest subnormals) is not a float; its
        // halves are.
        up_[0] = std::ldexp(T(1), exponent_ / 2), up_[1] = std::ldexp(T(1), exponent_ - exponent_ / 2);
        down_[0] = T(1) / up_[0], down_[1] = T(1) / up_[1];
    }

    bool identity() const { return exponent_ == 0; }
    int exponent() const { return exponent_; }

    /// Into the frame (exact unless a value underflows on the way down: huge scenes only).
    T to(T x) const { return x * up_[0] * up_[1]; }
    Vec3<T> to(const Vec3<T>& v) const { return v * up_[0] * up_[1]; }
    /// Back out of it (exact for values that came in through to()).
    T from(T x) const { return x * down_[0] * down_[1]; }
    Vec3<T> from(const Vec3<T>& v) const { return v * down_[0] * down_[1]; }
    Aabb<T> from(const Aabb<T>& box) const { return {from(box.min), from(box.max)}; }

    /// A box into the frame, rounded outwards where the scaling is inexact, so that it still
    /// contains everything the scaled original contains.
    Aabb<T> to_outward(const Aabb<T>& box) const {
        Aabb<T> out{to(box.min), to(box.max)};
        if (exponent_ >= 0) return out;  // scaling up is exact
        for (int axis = 0; axis < 3; ++axis) {
            T& lo = axis == 0 ? out.min.x : axis == 1 ? out.min.y : out.min.z;
            T& hi = axis == 0 ? out.max.x : axis == 1 ? out.max.y : out.max.z;
            if (from(lo) > (axis == 0 ? box.min.x : axis == 1 ? box.min.y : box.min.z))
                lo = std::nextafter(lo, -std::numeric_limits<T>::infinity());
            if (from(hi) < (axis == 0 ? box.max.x : axis == 1 ? box.max.y : box.max.z))
                hi = std::nextafter(hi, std::numeric_limits<T>::infinity());
        }
        return out;
    }

    /// A ray in the frame, and how its t maps back to the caller's: t = offset + t_frame * 2^shift.
    /// offset = 0 and shift = 0 (t unchanged, the ray scaled exactly) unless scaling overflowed.
    struct FramedRay {
        Ray<T> ray;
        bool moved = false;  ///< offset and shift apply (a flag, so ordinary queries test no long double)
        long double offset = 0;
        int shift = 0;
        T to_caller(T t) const { return moved ? T(offset + std::ldexp(static_cast<long double>(t), shift)) : t; }
        T to_frame(T t) const { return moved ? T(std::ldexp(static_cast<long double>(t) - offset, -shift)) : t; }
    };

    /// The ray in the frame: origin and direction scaled alike, t unchanged. A ray that would
    /// overflow there (a direction of ordinary length, or an origin far off, against a scene of
    /// subnormals) is first moved along itself to where it enters the scene's box `scene`, and
    /// its direction scaled to unit size: the move is exact for axis-parallel rays, and rounds
    /// by one unit of |origin| otherwise. A ray that misses the box comes out invalid.
    FramedRay to(const Ray<T>& ray, const Aabb<T>& scene) const {
        FramedRay framed{{to(ray.origin), to(ray.direction), ray.tmin, ray.tmax}};
        if (identity() || (is_finite(framed.ray.origin) && is_finite(framed.ray.direction))) return framed;
        using L = long double;
        const T largest = std::max({std::abs(ray.direction.x), std::abs(ray.direction.y), std::abs(ray.direction.z)});
        if (!(largest > 0) || !std::isfinite(largest)) return framed;  // invalid already
        L enter = -std::numeric_limits<L>::infinity(), leave = std::numeric_limits<L>::infinity();
        for (int axis = 0; axis < 3; ++axis) {
            const L o = ray.origin[axis], d = ray.direction[axis], lo = scene.min[axis], hi = scene.max[axis];
            if (d == 0) {
                if (o < lo || o > hi) return invalid(framed);
                continue;
            }
            const L t0 = (lo - o) / d, t1 = (hi - o) / d;
            enter = std::max(enter, std::min(t0, t1));
            leave = std::min(leave, std::max(t0, t1));
        }
        if (!(enter <= leave) || leave < ray.tmin || enter > ray.tmax) return invalid(framed);
        framed.moved = true;
        framed.offset = is_finite(framed.ray.origin) ? 0 : enter;
        Vec3<T> start;
        for (int axis = 0; axis < 3; ++axis)
            start[axis] = T(L(ray.origin[axis]) + framed.offset * L(ray.direction[axis]));
        const int direction_exponent = -std::ilogb(largest);
        framed.shift = direction_exponent - exponent_;
        framed.ray = {to(start), ray.direction * std::ldexp(T(1), direction_exponent), framed.to_frame(ray.tmin),
                      framed.to_frame(ray.tmax)};
        return framed;
    }

private:
    static FramedRay invalid(FramedRay framed) {
        framed.ray.tmin = framed.ray.tmax = 0;
        return framed;
    }

    int exponent_ = 0;
    T up_[2] = {1, 1}, down_[2] = {1, 1};
};

}  // namespace bvh::detail
