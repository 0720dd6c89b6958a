#pragma once
/// \file ray_box.hpp
/// The conservative ray/box slab test (Ize 2013, "Robust BVH Ray Traversal").

#include <algorithm>

#include "bvh/aabb.hpp"
#include "bvh/config.hpp"
#include "bvh/ray.hpp"

namespace bvh {

/// A ray prepared for many box tests: the reciprocal direction and, per axis, which face of
/// a box is met first are computed once. A zero component gives +-inf (the sign of the zero
/// is kept), and 0 * inf = NaN for an origin on a slab plane is ignored by robust_min/max,
/// so a ray inside a face plane still enters the (closed) box.
template <class T>
struct BoxRay {
    Vec3<T> origin;
    /// -1 / direction: (origin - plane) * (-1 / direction) is (plane - origin) / direction
    /// exactly, and the same operations as the wide node test (which wants the plane as the
    /// second operand of the subtraction), down to the sign of a zero entry.
    Vec3<T> negated_inverse_direction;
    T tmin, tmax;
    /// Per axis, the face of a box the ray meets first (min, or max for a negative
    /// direction) and the other one, as member pointers: one load each, no branch per box.
    Vec3<T> Aabb<T>::*near_x, Aabb<T>::*near_y, Aabb<T>::*near_z;
    Vec3<T> Aabb<T>::*far_x, Aabb<T>::*far_y, Aabb<T>::*far_z;

    explicit BoxRay(const Ray<T>& ray)
        : origin(ray.origin), tmin(ray.tmin), tmax(ray.tmax) {
        const Vec3<T> inverse = T(1) / ray.direction;
        negated_inverse_direction = -inverse;
        // signbit, not < 0: a direction of -0 gives -inf and must be treated as negative.
        const auto near_face = [](T reciprocal) { return std::signbit(reciprocal) ? &Aabb<T>::max : &Aabb<T>::min; };
        const auto far_face = [](T reciprocal) { return std::signbit(reciprocal) ? &Aabb<T>::min : &Aabb<T>::max; };
        near_x = near_face(inverse.x), far_x = far_face(inverse.x);
        near_y = near_face(inverse.y), far_y = far_face(inverse.y);
        near_z = near_face(inverse.z), far_z = far_face(inverse.z);
    }

    /// Entry distance into `box` when the ray meets it within [tmin, tmax], else false.
    /// The exit distance is padded by 1 + 2 gamma(3): the three roundings of
    /// (bound - origin) * inverse could otherwise make the test miss a box the ray truly
    /// touches (Ize 2013, pbrt-v4). The pad is applied once to the smallest exit distance,
    /// which is the same as padding each (multiplication by a positive constant is monotone).
    BVH_ALWAYS_INLINE bool intersect(const Aabb<T>& box, T& entry) const {
        const T enter_x = (origin.x - (box.*near_x).x) * negated_inverse_direction.x;
        const T enter_y = (origin.y - (box.*near_y).y) * negated_inverse_direction.y;
        const T enter_z = (origin.z - (box.*near_z).z) * negated_inverse_direction.z;
        const T exit_x = (origin.x - (box.*far_x).x) * negated_inverse_direction.x;
        const T exit_y = (origin.y - (box.*far_y).y) * negated_inverse_direction.y;
        const T exit_z = (origin.z - (box.*far_z).z) * negated_inverse_direction.z;
        // NaN-aware: a NaN distance (first argument) leaves the running bound unchanged.
        const T t_enter = robust_max(enter_z, robust_max(enter_y, robust_max(enter_x, tmin)));
        const T t_exit = robust_min(exit_z, robust_min(exit_y, robust_min(exit_x, std::numeric_limits<T>::infinity())));
        entry = t_enter;
        return t_enter <= padded_far(robust_min(t_exit, tmax));
    }

    /// `t` moved away from the ray's start by 2 gamma(3) |t|: multiplying a negative exit
    /// (tmin < 0) by 1 + 2 gamma(3) would shrink the interval instead. tmax is padded too, so a
    /// segment ending exactly on a box (t = tmax) still enters it; primitives check tmax exactly.
    static BVH_ALWAYS_INLINE T padded_far(T t) {
        constexpr T pad = 1 + 2 * gamma_bound<T>(3);
        return std::max(t * pad, t * (2 - pad));
    }
};

}  // namespace bvh
