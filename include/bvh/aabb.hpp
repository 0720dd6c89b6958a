#pragma once
/// \file aabb.hpp
/// Axis-aligned bounding boxes, closed on every side.

#include <algorithm>
#include <limits>

#include "bvh/vec3.hpp"

namespace bvh {

/// An axis-aligned box [min, max] (closed). The default box is empty (min = +inf,
/// max = -inf), so extending it by any point gives that point's box.
template <class T>
struct Aabb {
    Vec3<T> min{std::numeric_limits<T>::infinity()};
    Vec3<T> max{-std::numeric_limits<T>::infinity()};

    /// The box of the single point `p`.
    static Aabb of_point(const Vec3<T>& p) { return {p, p}; }

    /// Grow to contain point `p`.
    void extend(const Vec3<T>& p) {
        min = glm::min(min, p);
        max = glm::max(max, p);
    }
    /// Grow to contain box `b` (an empty `b` changes nothing).
    void extend(const Aabb& b) {
        min = glm::min(min, b.min);
        max = glm::max(max, b.max);
    }
    /// True when the box holds no point (some min > max, or NaN).
    bool empty() const { return !(min.x <= max.x && min.y <= max.y && min.z <= max.z); }
    Vec3<T> center() const { return (min + max) * T(0.5); }
    /// max - min per axis (negative for an empty box).
    Vec3<T> extent() const { return max - min; }
    /// 2 (xy + yz + zx); 0 for an empty box. May overflow for huge boxes: the builders use
    /// the scale-free normalised_half_area instead.
    T surface_area() const {
        if (empty()) return 0;
        const Vec3<T> e = extent();
        return 2 * (e.x * e.y + e.y * e.z + e.z * e.x);
    }
    /// Axis (0, 1, 2) of the largest extent; the lowest on ties.
    int largest_axis() const { return largest_component(extent()); }
    /// True when `b` lies inside this box (faces may touch). An empty `b` is inside any box.
    bool contains(const Aabb& b) const {
        if (b.empty()) return true;
        return min.x <= b.min.x && min.y <= b.min.y && min.z <= b.min.z && b.max.x <= max.x &&
               b.max.y <= max.y && b.max.z <= max.z;
    }
    /// True when the closed boxes share at least one point.
    bool overlaps(const Aabb& b) const {
        return min.x <= b.max.x && b.min.x <= max.x && min.y <= b.max.y && b.min.y <= max.y &&
               min.z <= b.max.z && b.min.z <= max.z;
    }
    /// Union of two boxes.
    friend Aabb merge(Aabb a, const Aabb& b) {
        a.extend(b);
        return a;
    }
};

/// Half the surface area of `box` measured in units of `unit` (> 0): scaling a scene by a
/// power of two scales both alike, so SAH decisions are scale-invariant and never overflow
/// or underflow however large or small the coordinates are.
template <class T>
inline T normalised_half_area(const Aabb<T>& box, T unit) {
    if (box.empty()) return 0;
    const Vec3<T> e = box.extent() / unit;
    return e.x * e.y + e.y * e.z + e.z * e.x;
}

}  // namespace bvh
