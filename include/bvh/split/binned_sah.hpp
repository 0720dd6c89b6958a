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
#include <vector>

#include "bvh/parallel.hpp"
#include "bvh/split/block_partition.hpp"
#include "bvh/split/build_kernels.hpp"
#include "bvh/split/lane_box.hpp"
#include "bvh/split/parallel_partition.hpp"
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
        // On the build's workers (task.executor) for the largest nodes: bins of pieces, merged
        // (unions and sums, so the same bins), and the partition in the same order.
        Executor* const executor = task.executor;
        const std::size_t min_parallel = std::max<std::size_t>(task.options.parallel_threshold, 2);
        const std::size_t piece_count = executor ? detail::pieces_for(*executor, task.size(), min_parallel) : 1;
        const bool parallel = piece_count > 1;
        detail::BinSet<T, B> bins;
        if (parallel) {
            std::vector<detail::BinSet<T, B>> pieces(piece_count);
            detail::for_each_piece(*executor, task.size(), min_parallel,
                                   [&](std::size_t p, std::size_t begin, std::size_t end) {
                                       detail::with_build_kernels(task.options.isa, [&](auto set) {
                                           decltype(set)::template bin<B>(task.begin + begin, task.begin + end,
                                                                          lane_origin, lane_scale, pieces[p]);
                                       });
                                   });
            for (const detail::BinSet<T, B>& piece : pieces) bins.merge(piece);
        } else {
            detail::with_build_kernels(task.options.isa, [&](auto set) {
                decltype(set)::template bin<B>(task.begin, task.end, lane_origin, lane_scale, bins);
            });
        }
        const detail::BinnedBest best = detail::with_build_kernels(task.options.isa, [&](auto set) {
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
        const detail::BinSide<T, B> goes_left{origin[best_axis], scale[best_axis], best_axis, best_bin};
        PrimitiveRef<T>* middle = nullptr;
        if (parallel) {
            std::size_t left_total = 0;
            for (std::size_t i = 0; i <= best_bin; ++i) left_total += bins.counts[std::size_t(best_axis)][i];
            middle = detail::parallel_partition(task.options.isa, task.begin, task.end, left_total, goes_left,
                                                *executor, min_parallel);
        }
        if (!middle) {
            detail::NoBoxes no_boxes;
            middle = detail::with_build_kernels(task.options.isa, [&](auto set) {
                return decltype(set)::partition(task.begin, task.end, no_boxes, goes_left);
            });
        }
        // The children's centroid boxes: unions, the same values in any grouping (up to the
        // sign of a zero, on which no split depends: bins clamp (c - origin) * scale at 0).
        const auto centroid_bounds = [&](const PrimitiveRef<T>* first, const PrimitiveRef<T>* last) {
            return detail::with_build_kernels(task.options.isa,
                                              [&](auto set) { return decltype(set)::centroid_bounds(first, last); });
        };
        if (parallel) {
            std::vector<std::array<LaneBox<T>, 2>> pieces(piece_count);
            detail::for_each_piece(
                *executor, task.size(), min_parallel, [&](std::size_t p, std::size_t begin, std::size_t end) {
                    PrimitiveRef<T>* const split = std::clamp(middle, task.begin + begin, task.begin + end);
                    pieces[p][0] = LaneBox<T>(centroid_bounds(task.begin + begin, split));
                    pieces[p][1] = LaneBox<T>(centroid_bounds(split, task.begin + end));
                });
            LaneBox<T> left_centroids, right_centroids;
            for (const auto& piece : pieces) {
                left_centroids.extend(piece[0]);
                right_centroids.extend(piece[1]);
            }
            left.centroid_bounds = left_centroids.aabb();
            right.centroid_bounds = right_centroids.aabb();
        } else {
            left.centroid_bounds = centroid_bounds(task.begin, middle);
            right.centroid_bounds = centroid_bounds(middle, task.end);
        }
        const T position = origin[best_axis] + T(best_bin + 1) / scale[best_axis];
        return Split<T>{best_axis, position, std::size_t(middle - task.begin), {{left, right}}};
    }
};

template <std::size_t Bins, std::size_t LargeNodeBins>
struct is_trusted_policy<BinnedSahSplit<Bins, LargeNodeBins>> : std::true_type {};
template <std::size_t Bins, std::size_t LargeNodeBins>
struct uses_split_executor<BinnedSahSplit<Bins, LargeNodeBins>> : std::true_type {};

}  // namespace bvh
