#pragma once
/// \file split/binned_sah.hpp
/// Binned SAH (Wald 2007, "On fast construction of SAH-based bounding volume hierarchies"):
/// centroids fall into `Bins` equal bins per axis; the SAH is evaluated on the Bins - 1
/// planes between bins. O(n) per node. Nodes of at most `Bins` primitives are split by the
/// exact sweep instead: it is both cheaper there and better.

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <optional>

#include "bvh/split/sah.hpp"
#include "bvh/split/split.hpp"
#include "bvh/split/sweep_sah.hpp"

namespace bvh {

template <std::size_t Bins = 16>
struct BinnedSahSplit {
    static_assert(Bins >= 2, "BinnedSahSplit needs at least 2 bins");
    static constexpr std::size_t bin_count = Bins;

    template <class T>
    std::optional<Split<T>> operator()(SplitTask<T>& task) const {
        if (task.size() <= Bins) return SweepSahSplit{}(task);
        const SahNode<T> sah(task);
        if (!(sah.area > 0)) return std::nullopt;  // all primitives at one point: the builder falls back

        std::array<std::array<Box4<T>, Bins>, 3> bins{};
        std::array<std::array<std::size_t, Bins>, 3> counts{};
        const Vec3<T> origin = task.centroid_bounds.min;
        const Vec3<T> extent = task.centroid_bounds.extent();
        Vec3<T> scale(0);
        for (int axis = 0; axis < 3; ++axis)
            if (extent[axis] > 0) scale[axis] = T(Bins) / extent[axis];
        // (c - origin) * scale is exact under power-of-two scaling of the scene.
        const auto bin_of = [&](const PrimitiveRef<T>& ref, int axis) {
            const auto b = std::size_t((ref.centroid[axis] - origin[axis]) * scale[axis]);
            return std::min(b, Bins - 1);
        };
        for (const PrimitiveRef<T>* ref = task.begin; ref != task.end; ++ref) {
            const Box4<T> box(ref->bounds);
            for (int axis = 0; axis < 3; ++axis) {
                const std::size_t b = bin_of(*ref, axis);
                bins[axis][b].extend(box);
                ++counts[axis][b];
            }
        }

        const T inverse_unit = T(1) / sah.unit;
        double best_cost = std::numeric_limits<double>::infinity();
        int best_axis = -1;
        std::size_t best_bin = 0;  // the left side holds bins 0..best_bin
        for (int axis = 0; axis < 3; ++axis) {
            if (!(scale[axis] > 0)) continue;
            std::array<double, Bins> right_weighted{};  // area * count of bins i+1..Bins-1
            Box4<T> right;
            std::size_t right_count = 0;
            for (std::size_t i = Bins - 1; i > 0; --i) {
                right.extend(bins[axis][i]);
                right_count += counts[axis][i];
                right_weighted[i - 1] = double(right.half_area(inverse_unit)) * double(right_count);
            }
            Box4<T> left;
            std::size_t left_count = 0;
            for (std::size_t i = 0; i + 1 < Bins; ++i) {
                left.extend(bins[axis][i]);
                left_count += counts[axis][i];
                if (left_count == 0 || left_count == task.size()) continue;
                const double cost =
                    sah.split_cost(double(left.half_area(inverse_unit)) * double(left_count) + right_weighted[i]);
                if (cost < best_cost) {
                    best_cost = cost;
                    best_axis = axis;
                    best_bin = i;
                }
            }
        }
        if (best_axis < 0 || sah.prefers_leaf(task, best_cost)) return std::nullopt;
        // Partition by bin index, not by a plane position, so that no centroid lands on the
        // other side of the plane than it was counted on.
        const PrimitiveRef<T>* middle = std::partition(task.begin, task.end, [&](const PrimitiveRef<T>& ref) {
            return bin_of(ref, best_axis) <= best_bin;
        });
        const T position = origin[best_axis] + T(best_bin + 1) / scale[best_axis];
        return Split<T>{best_axis, position, std::size_t(middle - task.begin)};
    }

private:
    /// A box as two 4-lane arrays (lane 3 copies lane 2), so that g++ extends it with one
    /// vector min and one max; with glm's vec3 the bin sweeps were most of the build time.
    template <class T>
    struct Box4 {
        T lo[4] = {inf<T>(), inf<T>(), inf<T>(), inf<T>()};
        T hi[4] = {-inf<T>(), -inf<T>(), -inf<T>(), -inf<T>()};

        Box4() = default;
        explicit Box4(const Aabb<T>& box)
            : lo{box.min.x, box.min.y, box.min.z, box.min.z}, hi{box.max.x, box.max.y, box.max.z, box.max.z} {}
        void extend(const Box4& b) {
            for (int k = 0; k < 4; ++k) lo[k] = std::min(lo[k], b.lo[k]);
            for (int k = 0; k < 4; ++k) hi[k] = std::max(hi[k], b.hi[k]);
        }
        /// Half area in units of 1 / inverse_unit (as normalised_half_area); 0 when empty.
        T half_area(T inverse_unit) const {
            const T x = (hi[0] - lo[0]) * inverse_unit, y = (hi[1] - lo[1]) * inverse_unit,
                    z = (hi[2] - lo[2]) * inverse_unit;
            return x >= 0 ? x * y + y * z + z * x : T(0);
        }
    };
    template <class T>
    static constexpr T inf() {
        return std::numeric_limits<T>::infinity();
    }
};

}  // namespace bvh
