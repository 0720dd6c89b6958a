#pragma once
/// \file ray_box.hpp
/// The conservative ray/box slab test (Ize 2013, "Robust BVH Ray Traversal").

#include "bvh/aabb.hpp"
#include "bvh/ray.hpp"

namespace bvh {

/// A ray prepared for many box tests: the reciprocal direction is computed once.
/// A zero component gives +-inf (the sign of the zero is kept), and 0 * inf = NaN for an
/// origin on a slab plane is ignored by robust_min/max, so a ray inside a face plane still
/// enters the (closed) box.
template <class T>
struct BoxRay {
    Vec3<T> origin;
    Vec3<T> inverse_direction;
    T tmin, tmax;

    explicit BoxRay(const Ray<T>& ray)
        : origin(ray.origin), inverse_direction(T(1) / ray.direction), tmin(ray.tmin), tmax(ray.tmax) {}

    /// Entry distance into `box` when the ray meets it within [tmin, tmax], else false.
    /// The exit distance is padded by 1 + 2 gamma(3): the three roundings of
    /// (bound - origin) * inverse can only make the test miss a box it truly touches
    /// without the pad (Ize 2013, pbrt-v4).
    bool intersect(const Aabb<T>& box, T& entry) const {
        constexpr T pad = 1 + 2 * gamma_bound<T>(3);
        T t_enter = tmin, t_exit = tmax;
        for (int axis = 0; axis < 3; ++axis) {
            T t0 = (box.min[axis] - origin[axis]) * inverse_direction[axis];
            T t1 = (box.max[axis] - origin[axis]) * inverse_direction[axis];
            if (inverse_direction[axis] < 0) std::swap(t0, t1);
            t_enter = robust_max(t0, t_enter);
            t_exit = robust_min(t1 * pad, t_exit);
        }
        entry = t_enter;
        return t_enter <= t_exit;
    }
};

}  // namespace bvh
