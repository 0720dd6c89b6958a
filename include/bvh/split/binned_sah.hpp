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

#include "bvh/platform.hpp"
#if BVH_BASELINE_LEVEL >= BVH_LEVEL_SSE2
#include <emmintrin.h>
#endif

#include "bvh/split/block_partition.hpp"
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
        // (c - origin) * scale is exact under power-of-two scaling of the scene.
        // Clamped on both sides before the conversion, which keeps it in range: NaN (from a tiny
        // extent whose scale overflowed) goes to the last bin, and a centroid outside the
        // node's centroid box (a user policy's wrong child boxes) to the nearest end bin.
        const auto bin_of = [&](const PrimitiveRef<T>& ref, int axis) {
            const T position = (ref.centroid[axis] - origin[axis]) * scale[axis];
            const T below_last = position < T(B - 1) ? position : T(B - 1);
            return std::size_t(below_last > T(0) ? below_last : T(0));
        };
        // The same bins, three axes at once in 4 lanes. g++ does not vectorise this; for float
        // it is written with SSE2, the x86-64 baseline (min_ps also sends NaN to the last bin):
        // AVX2 would not widen 4 lanes, so the binning has no dispatched variant.
        const T lane_origin[4] = {origin.x, origin.y, origin.z, origin.z};
        const T lane_scale[4] = {scale.x, scale.y, scale.z, scale.z};
        const auto bins_of = [&](const PrimitiveRef<T>& ref, std::int32_t (&b)[4]) {
#if BVH_BASELINE_LEVEL >= BVH_LEVEL_SSE2
            if constexpr (std::is_same_v<T, float>) {
                static_assert(offsetof(PrimitiveRef<float>, index) == offsetof(PrimitiveRef<float>, centroid) + 12);
                __m128 c = _mm_loadu_ps(&ref.centroid.x);  // x y z and the index's bits
                c = _mm_shuffle_ps(c, c, _MM_SHUFFLE(2, 2, 1, 0));
                const __m128 position = _mm_mul_ps(_mm_sub_ps(c, _mm_loadu_ps(lane_origin)), _mm_loadu_ps(lane_scale));
                const __m128 clamped = _mm_max_ps(_mm_min_ps(position, _mm_set1_ps(T(B - 1))), _mm_setzero_ps());
                _mm_storeu_si128(reinterpret_cast<__m128i*>(b), _mm_cvttps_epi32(clamped));
                return;
            }
#endif
            const T c[4] = {ref.centroid.x, ref.centroid.y, ref.centroid.z, ref.centroid.z};
            for (int k = 0; k < 4; ++k) {
                const T position = (c[k] - lane_origin[k]) * lane_scale[k];
                const T below_last = position < T(B - 1) ? position : T(B - 1);
                b[k] = std::int32_t(below_last > T(0) ? below_last : T(0));
            }
        };
        const auto add = [&](BinSet<T, B>& set, const PrimitiveRef<T>& ref) {
            std::int32_t b[4];
            bins_of(ref, b);
            const LaneBox<T> box(ref.bounds);
            for (std::size_t axis = 0; axis < 3; ++axis) {
                set.boxes[axis][std::size_t(b[axis])].extend(box);
                ++set.counts[axis][std::size_t(b[axis])];
            }
        };
        BinSet<T, B> bins;
        const PrimitiveRef<T>* ref = task.begin;
        if (task.size() >= 128) {
            // Neighbouring primitives often fall into the same bins; two sets of bins, one
            // for even and one for odd positions, halve the chains of dependent updates.
            BinSet<T, B> odd;
            for (; ref + 1 < task.end; ref += 2) {
                add(bins, ref[0]);
                add(odd, ref[1]);
            }
            bins.merge(odd);
        }
        for (; ref != task.end; ++ref) add(bins, *ref);

        // The cost grows with the weighted child area: compare that, and divide once.
        double best_weighted = std::numeric_limits<double>::infinity();
        int best_axis = -1;
        std::size_t best_bin = 0;  // the left side holds bins 0..best_bin
        for (int axis = 0; axis < 3; ++axis) {
            if (!(scale[axis] > 0)) continue;
            std::array<double, B> right_weighted{};  // area * blocks of bins i+1..B-1
            LaneBox<T> right;
            std::size_t right_count = 0;
            for (std::size_t i = B - 1; i > 0; --i) {
                right.extend(bins.boxes[std::size_t(axis)][i]);
                right_count += bins.counts[std::size_t(axis)][i];
                right_weighted[i - 1] = sah.half_area(right) * sah.blocks(right_count);
            }
            LaneBox<T> left;
            std::size_t left_count = 0;
            for (std::size_t i = 0; i + 1 < B; ++i) {
                left.extend(bins.boxes[std::size_t(axis)][i]);
                left_count += bins.counts[std::size_t(axis)][i];
                if (left_count == 0 || left_count == task.size()) continue;
                const double weighted = sah.half_area(left) * sah.blocks(left_count) + right_weighted[i];
                if (weighted < best_weighted) {
                    best_weighted = weighted;
                    best_axis = axis;
                    best_bin = i;
                }
            }
        }
        if (best_axis < 0 || sah.prefers_leaf(task, sah.split_cost(best_weighted))) return std::nullopt;
        // Partition by bin index, not by a plane position, so that no centroid lands on the
        // other side of the plane than it was counted on. The children's boxes are the unions
        // of their bins; their centroid boxes are gathered by the partition.
        ChildBounds<T> left, right;
        LaneBox<T> left_box, right_box;
        for (std::size_t i = 0; i < B; ++i) (i <= best_bin ? left_box : right_box).extend(bins.boxes[std::size_t(best_axis)][i]);
        left.bounds = left_box.aabb();
        right.bounds = right_box.aabb();
        detail::SideBoxes<T> centroids;
        const PrimitiveRef<T>* middle = detail::block_partition(task.begin, task.end, centroids, [&](const PrimitiveRef<T>& r) {
            return bin_of(r, best_axis) <= best_bin;
        });
        left.centroid_bounds = centroids.left().aabb();
        right.centroid_bounds = centroids.right().aabb();
        const T position = origin[best_axis] + T(best_bin + 1) / scale[best_axis];
        return Split<T>{best_axis, position, std::size_t(middle - task.begin), {{left, right}}};
    }

    /// Per axis and bin: the union of the primitives' boxes and their count.
    template <class T, std::size_t B>
    struct BinSet {
        std::array<std::array<LaneBox<T>, B>, 3> boxes{};
        std::array<std::array<std::uint32_t, B>, 3> counts{};
        void merge(const BinSet& other) {
            for (std::size_t axis = 0; axis < 3; ++axis)
                for (std::size_t i = 0; i < B; ++i) {
                    boxes[axis][i].extend(other.boxes[axis][i]);
                    counts[axis][i] += other.counts[axis][i];
                }
        }
    };
};

template <std::size_t Bins, std::size_t LargeNodeBins>
struct is_trusted_policy<BinnedSahSplit<Bins, LargeNodeBins>> : std::true_type {};

}  // namespace bvh
