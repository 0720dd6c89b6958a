#pragma once
/// \file vec3.hpp
/// The vector type of the library and the few floating-point helpers that the robust
/// box and triangle tests share.

#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <type_traits>

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include "bvh/platform.hpp"

namespace bvh {

/// A 3-vector of scalar `T` (`float` or `double`); all geometry is expressed in it. Packed
/// (three scalars, 12 bytes for float), which is glm::vec<3, T> itself unless the program
/// defines GLM_FORCE_DEFAULT_ALIGNED_GENTYPES: then glm::vec3 is 16 bytes and converts to
/// and from this type implicitly, and the tree's layouts keep their sizes.
template <class T>
using Vec3 = glm::vec<3, T, glm::packed_highp>;

/// Minimum that returns `b` when `a` is NaN. Put the value that may be NaN first: the
/// slab test relies on this to ignore 0 * inf = NaN from rays lying in a box's face plane.
template <class T>
constexpr T robust_min(T a, T b) {
    return a < b ? a : b;
}

/// Maximum that returns `b` when `a` is NaN (see robust_min).
template <class T>
constexpr T robust_max(T a, T b) {
    return a > b ? a : b;
}

/// Higham's gamma(n) = n u / (1 - n u), u the unit roundoff: the relative error bound of
/// n chained roundings. Used to pad box distances (Ize 2013, pbrt-v4).
template <class T>
constexpr T gamma_bound(int n) {
    constexpr T unit_roundoff = std::numeric_limits<T>::epsilon() / 2;
    return (T(n) * unit_roundoff) / (1 - T(n) * unit_roundoff);
}

/// True when every component is finite (neither NaN nor infinite).
template <class T>
inline bool is_finite(const Vec3<T>& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// Component k (0, 1, 2) of v as one indexed load. glm's operator[] is a switch on k, which
/// cost the per-triangle test a tenth of its instructions in branches. Copying the bytes of
/// the trivially copyable vector keeps the access well defined.
template <class T>
inline T component(const Vec3<T>& v, int k) {
    static_assert(sizeof(Vec3<T>) == 3 * sizeof(T) && std::is_trivially_copyable_v<Vec3<T>>,
                  "Vec3 must store x, y, z contiguously");
    T value;
    std::memcpy(&value, reinterpret_cast<const unsigned char*>(&v) + std::size_t(k) * sizeof(T), sizeof(T));
    return value;
}

/// Index (0, 1, 2) of the largest component; the first one on ties.
template <class T>
constexpr int largest_component(const Vec3<T>& v) {
    return v.x >= v.y ? (v.x >= v.z ? 0 : 2) : (v.y >= v.z ? 1 : 2);
}

}  // namespace bvh
