#pragma once
/// \file triangle.hpp
/// The triangle primitive.

#include <cmath>
#include <optional>

#include <glm/geometric.hpp>

#include "bvh/aabb.hpp"
#include "bvh/hit.hpp"
#include "bvh/ray.hpp"
#include "bvh/watertight.hpp"

namespace bvh {

/// A triangle with vertices p0, p1, p2; counter-clockwise seen from the side its normal
/// points to. Models the Primitive concept (see primitive.hpp).
template <class T>
struct Triangle {
    using Scalar = T;
    Vec3<T> p0, p1, p2;

    /// The box of the vertices in one expression: built with Aabb::extend, g++ copied it
    /// through the stack (4 % of a refit's validation).
    Aabb<T> bounds() const { return {glm::min(glm::min(p0, p1), p2), glm::max(glm::max(p0, p1), p2)}; }
    /// Mean of the vertices; each is divided first so that huge coordinates do not overflow.
    Vec3<T> centroid() const { return p0 / T(3) + p1 / T(3) + p2 / T(3); }
    /// normalize(cross(p1 - p0, p2 - p0)), or the zero vector for a degenerate triangle.
    /// The edges are scaled to unit size first, so the cross product of huge or tiny
    /// triangles neither overflows nor underflows.
    Vec3<T> normal() const {
        Vec3<T> e1 = p1 - p0, e2 = p2 - p0;
        const Vec3<T> m = glm::max(glm::abs(e1), glm::abs(e2));
        const T scale = glm::max(m.x, glm::max(m.y, m.z));
        if (!(scale > 0) || !std::isfinite(scale)) return Vec3<T>(0);
        e1 /= scale;
        e2 /= scale;
        const Vec3<T> n = glm::cross(e1, e2);
        const T length = glm::length(n);
        return length > 0 ? n / length : Vec3<T>(0);
    }
    /// Watertight hit with t in [ray.tmin, ray.tmax] (Woop et al. 2013), or nothing; invalid
    /// rays (see is_valid) never hit. `Hit::primitive` is left 0 for the caller to fill in.
    std::optional<Hit<T>> intersect(const Ray<T>& ray) const {
        if (!is_valid(ray)) return std::nullopt;
        return WatertightRay<T>(ray).intersect(p0, p1, p2);
    }
    /// The same test with a ray prepared once for many triangles (used by the tree).
    std::optional<Hit<T>> intersect(const WatertightRay<T>& ray) const { return ray.intersect(p0, p1, p2); }
};

}  // namespace bvh
