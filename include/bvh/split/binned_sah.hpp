#pragma once
/// \file split/binned_sah.hpp
/// Binned SAH (Wald 2007, "On fast construction of SAH-based bounding volume hierarchies"):
/// centroids fall into `Bins` equal bins per axis; the SAH is evaluated on the Bins - 1
/// planes between bins. O(n) per node.

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <optional>

#include "bvh/split/sah.hpp"
#include "bvh/split/split.hpp"

namespace bvh {

template <std::size_t Bins = 16>
struct BinnedSahSplit {
    static_assert(Bins >= 2, "BinnedSahSplit needs at least 2 bins");
    static constexpr std::size_t bin_count = Bins;

    template <class T>
    std::optional<Split<T>> operator()(SplitTask<T>& task) const {
        const SahNode<T> sah(task);
        if (task.size() < 2 || !(sah.area > 0)) return std::nullopt;  // the builder falls back
        struct Bin {
            Aabb<T> bounds;
            std::size_t count = 0;
        };
        std::array<std::array<Bin, Bins>, 3> bins{};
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
            for (int axis = 0; axis < 3; ++axis) {
                Bin& bin = bins[axis][bin_of(*ref, axis)];
                bin.bounds.extend(ref->bounds);
                ++bin.count;
            }
        }

        double best_cost = std::numeric_limits<double>::infinity();
        int best_axis = -1;
        std::size_t best_bin = 0;  // the left side holds bins 0..best_bin
        for (int axis = 0; axis < 3; ++axis) {
            if (!(scale[axis] > 0)) continue;
            std::array<double, Bins> right_weighted{};  // area * count of bins i+1..Bins-1
            Aabb<T> right;
            std::size_t right_count = 0;
            for (std::size_t i = Bins - 1; i > 0; --i) {
                right.extend(bins[axis][i].bounds);
                right_count += bins[axis][i].count;
                right_weighted[i - 1] = sah.half_area(right) * double(right_count);
            }
            Aabb<T> left;
            std::size_t left_count = 0;
            for (std::size_t i = 0; i + 1 < Bins; ++i) {
                left.extend(bins[axis][i].bounds);
                left_count += bins[axis][i].count;
                if (left_count == 0 || left_count == task.size()) continue;
                const double cost = sah.split_cost(sah.half_area(left) * double(left_count) + right_weighted[i]);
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
};

}  // namespace bvh
