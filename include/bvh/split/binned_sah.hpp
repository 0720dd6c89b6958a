#pragma once
/// \file split/binned_sah.hpp
/// Binned SAH (Wald 2007, "On fast construction of SAH-based bounding volume hierarchies"):
/// centroids fall into equal bins per axis; the SAH is evaluated on the planes between bins.
/// O(n) per node. Nodes of at most `Bins` primitives are split by the exact sweep instead: it
/// is both cheaper there and better. Nodes of more than `large_node` primitives get
/// `LargeNodeBins` bins (twice as many by default): their splits shape most of the tree, and
/// there the bins cost little beside the primitives (16 / 32 bins: SAH 1.025 -> 1.018x the
/// sweep's on the bunny, 1.027 -> 1.017x on a 1.1M-triangle scene, for ~1 % more build time).

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>

#include "bvh/split/block_partition.hpp"
#include "bvh/split/build_kernels.hpp"
#include "bvh/split/lane_box.hpp"
#include "bvh/split/sah.hpp"
#include "bvh/split/split.hpp"
#include "bvh/split/sweep_sah.hpp"

namespace bvh {

template <std::size_t Bins = 16, std::size_t LargeNodeBins = 2 * Bins>
struct BinnedSahSplit {
    static_assert(Bins >= 2 && LargeNodeBins >= 2, "BinnedSahSplit needs at least 2 bins");
    static constexpr std::size_t bin_count = Bins;
    static constexpr std::size_t large_node_bin_count = LargeNodeBins;
    /// Nodes of more primitives than this are binned with LargeNodeBins bins.
    static constexpr std::size_t large_node = 128;

    template <class T>
    std::optional<Split<T>> operator()(SplitTask<T>& task) const {
        if (task.size() <= Bins) return SweepSahSplit{}(task);
        if (task.size() > large_node) return split_binned<LargeNodeBins>(task);
        return split_binned<Bins>(task);
    }

private:
    /// The binned split of `task` with `B` bins per axis.
    template <std::size_t B, class T>
    static std::optional<Split<T>> split_binned(SplitTask<T>& task) {
        const SahNode<T> sah(task);
        if (!(sah.area > 0)) return std::nullopt;  // all primitives at one point: the builder falls back

        const Vec3<T> origin = task.centroid_bounds.min;
        const Vec3<T> extent = task.centroid_bounds.extent();
        Vec3<T> scale(0);
        for (int axis = 0; axis < 3; ++axis)
            if (extent[axis] > 0) scale[axis] = T(B) / extent[axis];
        // The binning, the plane search and the partition run in the build's kernel set
        // (build_kernels.hpp). (c - origin) * scale is exact under power-of-two scaling of the scene.
        const T lane_origin[4] = {origin.x, origin.y, origin.z, origin.z};
        const T lane_scale[4] = {scale.x, scale.y, scale.z, scale.z};
        detail::BinSet<T, B> bins;
        const detail::BinnedBest best = detail::with_build_kernels(task.options.isa, [&](auto set) {
            decltype(set)::template bin<B>(task.begin, task.end, lane_origin, lane_scale, bins);
            return decltype(set)::template best_plane<B>(bins, sah, scale, task.size());
        });
        const int best_axis = best.axis;
        const std::size_t best_bin = best.bin;
        const double best_weighted = best.weighted;
        if (best_axis < 0 || sah.prefers_leaf(task, sah.split_cost(best_weighted))) return std::nullopt;
        // The children's boxes are the unions of their bins; their centroid boxes are gathered
        // by the partition.
        ChildBounds<T> left, right;
        LaneBox<T> left_box, right_box;
        for (std::size_t i = 0; i < B; ++i) (i <= best_bin ? left_box : right_box).extend(bins.boxes[std::size_t(best_axis)][i]);
        left.bounds = left_box.aabb();
        right.bounds = right_box.aabb();
        // Partition by bin index, as binned (BinSide): no centroid lands on the other side of the
        // plane than it was counted on.
        detail::SideBoxes<T> centroids;
        const detail::BinSide<T, B> goes_left{origin[best_axis], scale[best_axis], best_axis, best_bin};
        const PrimitiveRef<T>* middle = detail::with_build_kernels(
            task.options.isa, [&](auto set) { return decltype(set)::partition(task.begin, task.end, centroids, goes_left); });
        left.centroid_bounds = centroids.left().aabb();
        right.centroid_bounds = centroids.right().aabb();
        const T position = origin[best_axis] + T(best_bin + 1) / scale[best_axis];
        return Split<T>{best_axis, position, std::size_t(middle - task.begin), {{left, right}}};
    }
};

template <std::size_t Bins, std::size_t LargeNodeBins>
struct is_trusted_policy<BinnedSahSplit<Bins, LargeNodeBins>> : std::true_type {};

}  // namespace bvh
