#pragma once
/// \file ray.hpp
/// A ray with a closed parameter interval [tmin, tmax].

#include <limits>

#include "bvh/vec3.hpp"

namespace bvh {

/// Points origin + t * direction for t in [tmin, tmax]. The direction need not be
/// normalised; t is measured in units of its length.
template <class T>
struct Ray {
    Vec3<T> origin{};
    Vec3<T> direction{};
    T tmin = 0;
    T tmax = std::numeric_limits<T>::infinity();
};

/// A ray that can hit anything: finite origin and direction, a non-zero direction and a
/// non-empty interval tmin < tmax. Queries answer "nothing" for any other ray instead of
/// producing NaN distances or looping (the numerical contract).
template <class T>
inline bool is_valid(const Ray<T>& ray) {
    const bool zero_direction = ray.direction.x == 0 && ray.direction.y == 0 && ray.direction.z == 0;
    // !(tmin < tmax) also rejects a NaN bound; tmax may be +inf.
    return is_finite(ray.origin) && is_finite(ray.direction) && !zero_direction && ray.tmin < ray.tmax &&
           !std::isnan(ray.tmin);
}

}  // namespace bvh
