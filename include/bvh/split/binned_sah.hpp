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

#include "bvh/split/lane_box.hpp"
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

        std::array<std::array<LaneBox<T>, Bins>, 3> bins{};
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
            const LaneBox<T> box(ref->bounds);
            for (int axis = 0; axis < 3; ++axis) {
                const std::size_t b = bin_of(*ref, axis);
                bins[axis][b].extend(box);
                ++counts[axis][b];
            }
        }

        double best_cost = std::numeric_limits<double>::infinity();
        int best_axis = -1;
        std::size_t best_bin = 0;  // the left side holds bins 0..best_bin
        for (int axis = 0; axis < 3; ++axis) {
            if (!(scale[axis] > 0)) continue;
            std::array<double, Bins> right_weighted{};  // area * count of bins i+1..Bins-1
            LaneBox<T> right;
            std::size_t right_count = 0;
            for (std::size_t i = Bins - 1; i > 0; --i) {
                right.extend(bins[axis][i]);
                right_count += counts[axis][i];
                right_weighted[i - 1] = sah.half_area(right) * double(right_count);
            }
            LaneBox<T> left;
            std::size_t left_count = 0;
            for (std::size_t i = 0; i + 1 < Bins; ++i) {
                left.extend(bins[axis][i]);
                left_count += counts[axis][i];
                if (left_count == 0 || left_count == task.size()) continue;
                const double cost =
                    sah.split_cost(sah.half_area(left) * double(left_count) + right_weighted[i]);
                if (cost < best_cost) {
                    best_cost = cost;
                    best_axis = axis;
                    best_bin = i;
                }
            }
        }
        if (best_axis < 0 || sah.prefers_leaf(task, best_cost)) return std::nullopt;
        // Partition by bin index, not by a plane position, so that no centroid lands on the
        // other side of the plane than it was counted on. The children's boxes are the unions
        // of their bins; their centroid boxes are gathered by the partition.
        ChildBounds<T> left, right;
        LaneBox<T> left_box, right_box;
        for (std::size_t i = 0; i < Bins; ++i) (i <= best_bin ? left_box : right_box).extend(bins[best_axis][i]);
        left.bounds = left_box.aabb();
        right.bounds = right_box.aabb();
        const PrimitiveRef<T>* middle = partition(task.begin, task.end, left.centroid_bounds, right.centroid_bounds,
                                                  [&](const PrimitiveRef<T>& ref) { return bin_of(ref, best_axis) <= best_bin; });
        const T position = origin[best_axis] + T(best_bin + 1) / scale[best_axis];
        return Split<T>{best_axis, position, std::size_t(middle - task.begin), {{left, right}}};
    }

private:
    /// std::partition as libstdc++ implements it (the same order, so the same trees as
    /// before), that also returns the centroid boxes of both sides: it reads every
    /// primitive anyway, and the builder need not read them again.
    template <class T, class GoesLeft>
    static PrimitiveRef<T>* partition(PrimitiveRef<T>* first, PrimitiveRef<T>* last, Aabb<T>& left_centroids,
                                      Aabb<T>& right_centroids, GoesLeft goes_left) {
        LaneBox<T> left, right;
        for (;;) {
            for (;; ++first) {
                if (first == last) return finish(first, left, right, left_centroids, right_centroids);
                if (!goes_left(*first)) break;
                left.extend(LaneBox<T>(first->centroid));
            }
            for (--last;; --last) {
                if (first == last) {  // *first goes right, and it is the last one
                    right.extend(LaneBox<T>(first->centroid));
                    return finish(first, left, right, left_centroids, right_centroids);
                }
                if (goes_left(*last)) break;
                right.extend(LaneBox<T>(last->centroid));
            }
            std::iter_swap(first, last);
            left.extend(LaneBox<T>(first->centroid));
            right.extend(LaneBox<T>(last->centroid));
            ++first;
        }
    }
    template <class T>
    static PrimitiveRef<T>* finish(PrimitiveRef<T>* middle, const LaneBox<T>& left, const LaneBox<T>& right,
                                   Aabb<T>& left_centroids, Aabb<T>& right_centroids) {
        left_centroids = left.aabb();
        right_centroids = right.aabb();
        return middle;
    }
};

}  // namespace bvh
