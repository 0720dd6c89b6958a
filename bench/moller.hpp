#pragma once
/// \file bench/moller.hpp
/// A bench-local Möller–Trumbore triangle (JGT 1997), epsilon-free, in the primitive's own
/// scalar: the classic fast test that is *not* watertight. It exists only so that the
/// error-vs-run-time report has a second triangle test to set against the library's
/// watertight one; the library itself does not ship it.

#include <optional>

#include <glm/geometric.hpp>

#include <bvh/aabb.hpp>
#include <bvh/hit.hpp>
#include <bvh/ray.hpp>
#include <bvh/triangle.hpp>

namespace bench {

template <class T>
struct MollerTriangle {
    using Scalar = T;
    bvh::Vec3<T> p0, p1, p2;

    MollerTriangle() = default;
    explicit MollerTriangle(const bvh::Triangle<T>& t) : p0(t.p0), p1(t.p1), p2(t.p2) {}

    bvh::Aabb<T> bounds() const {
        bvh::Aabb<T> box = bvh::Aabb<T>::of_point(p0);
        box.extend(p1);
        box.extend(p2);
        return box;
    }
    bvh::Vec3<T> centroid() const { return p0 / T(3) + p1 / T(3) + p2 / T(3); }

    /// Hit with t in [tmin, tmax]. No epsilon: only an exactly zero determinant (ray in the
    /// plane, or a degenerate triangle) is rejected, so every miss or spurious hit it makes
    /// is rounding, which the error report counts. The tree checks the ray's validity.
    std::optional<bvh::Hit<T>> intersect(const bvh::Ray<T>& ray) const {
        const bvh::Vec3<T> e1 = p1 - p0, e2 = p2 - p0;
        const bvh::Vec3<T> p = glm::cross(ray.direction, e2);
        const T det = glm::dot(e1, p);
        if (det == 0) return std::nullopt;
        const T inverse = T(1) / det;
        const bvh::Vec3<T> s = ray.origin - p0;
        const T u = glm::dot(s, p) * inverse;
        if (!(u >= 0 && u <= 1)) return std::nullopt;
        const bvh::Vec3<T> q = glm::cross(s, e1);
        const T v = glm::dot(ray.direction, q) * inverse;
        if (!(v >= 0 && u + v <= 1)) return std::nullopt;
        const T t = glm::dot(e2, q) * inverse;
        if (!(t >= ray.tmin && t <= ray.tmax)) return std::nullopt;
        return bvh::Hit<T>{0, t, u, v};
    }
};

}  // namespace bench
