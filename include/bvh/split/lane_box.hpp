#pragma once
/// \file split/lane_box.hpp
/// A box as two 4-lane arrays, for the builders' inner loops.

#include <algorithm>
#include <limits>

#include "bvh/aabb.hpp"

namespace bvh {

/// A box stored as lo[4], hi[4] (lane 3 repeats lane 2), so that g++ extends it with one
/// vector min and one vector max. Through glm's vec3 the same loops were most of the build
/// time (callgrind, bunny).
template <class T>
struct LaneBox {
    T lo[4] = {inf(), inf(), inf(), inf()};
    T hi[4] = {-inf(), -inf(), -inf(), -inf()};

    LaneBox() = default;
    explicit LaneBox(const Aabb<T>& box)
        : lo{box.min.x, box.min.y, box.min.z, box.min.z}, hi{box.max.x, box.max.y, box.max.z, box.max.z} {}
    explicit LaneBox(const Vec3<T>& point) : LaneBox(Aabb<T>{point, point}) {}

    void extend(const LaneBox& b) {
        for (int k = 0; k < 4; ++k) lo[k] = std::min(lo[k], b.lo[k]);
        for (int k = 0; k < 4; ++k) hi[k] = std::max(hi[k], b.hi[k]);
    }
    /// Half area with extents multiplied by `inverse_unit` (as normalised_half_area with
    /// unit = 1 / inverse_unit); 0 when empty.
    T half_area(T inverse_unit) const {
        const T x = (hi[0] - lo[0]) * inverse_unit, y = (hi[1] - lo[1]) * inverse_unit,
                z = (hi[2] - lo[2]) * inverse_unit;
        return x >= 0 ? x * y + y * z + z * x : T(0);
    }
    Aabb<T> aabb() const { return {Vec3<T>(lo[0], lo[1], lo[2]), Vec3<T>(hi[0], hi[1], hi[2])}; }

private:
    static constexpr T inf() { return std::numeric_limits<T>::infinity(); }
};

}  // namespace bvh
