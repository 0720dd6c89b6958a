#pragma once
/// \file split/sweep_sah.hpp
/// Full-sweep SAH: the primitives are sorted by centroid on each axis and the SAH is
/// evaluated between every pair of neighbours (MacDonald & Booth 1990). The best tree of
/// the four policies, O(n log n) per node.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <utility>
#include <limits>
#include <optional>
#include <vector>

#include "bvh/config.hpp"
#include "bvh/split/build_kernels.hpp"
#include "bvh/split/lane_box.hpp"
#include "bvh/split/sah.hpp"
#include "bvh/split/split.hpp"

namespace bvh {

struct SweepSahSplit {
    template <class T>
    std::optional<Split<T>> operator()(SplitTask<T>& task) const {
        const SahNode<T> sah(task);
        const std::size_t n = task.size();
        if (n < 2 || !(sah.area > 0) || sah.leaf_is_certain(task)) return std::nullopt;
        if (n <= small_size) return split_small(task, sah);
        // Centroids are sorted as (key, position) pairs by an LSD radix sort: O(n) per node,
        // so O(n log n) for the tree. Scratch is reused per thread.
        thread_local std::vector<detail::SweepKey<T>> order[3], scratch;
        thread_local std::vector<double> right_weighted;
        right_weighted.resize(n);
        const PrimitiveRef<T>* refs = task.begin;
        detail::SweepBest best;
        for (int axis = 0; axis < 3; ++axis) {
            if (!(task.centroid_bounds.extent()[axis] > 0)) continue;
            std::vector<detail::SweepKey<T>>& sorted = order[axis];
            sorted.resize(n);
            bool in_order = true;
            for (std::size_t i = 0; i < n; ++i) {
                sorted[i] = {detail::sortable_bits(refs[i].centroid[axis]), std::uint32_t(i)};
                in_order &= i == 0 || sorted[i - 1].key <= sorted[i].key;
            }
            // A child comes in its parent's order along the parent's axis: already sorted.
            if (!in_order) radix_sort(sorted, scratch);
            detail::with_build_kernels(task.options.isa, [&](auto set) {
                decltype(set)::sweep_keyed(sah, n, axis, detail::KeyedBounds<T>{refs, sorted.data()},
                                           right_weighted.data(), best);
            });
        }
        if (best.axis < 0 || sah.prefers_leaf(task, sah.split_cost(best.weighted))) return std::nullopt;
        // Reorder the references into the best axis' order.
        thread_local std::vector<PrimitiveRef<T>> copy;
        copy.assign(task.begin, task.end);
        const std::vector<detail::SweepKey<T>>& sorted = order[best.axis];
        for (std::size_t i = 0; i < n; ++i) task.begin[i] = copy[sorted[i].position];
        return Split<T>{best.axis, task.begin[best.count].centroid[best.axis], best.count};
    }

private:
    /// Nodes up to this size are split with arrays on the stack: the binned SAH hands every
    /// node of <= Bins primitives here, and the vectors and sorts of the general path were a
    /// fifth of its build time (perf, 1M soup).
    static constexpr std::size_t small_size = 32;

    /// The same split as the general path (same order, same ties), for n <= small_size.
    template <class T>
    static std::optional<Split<T>> split_small(SplitTask<T>& task, const SahNode<T>& sah) {
        // The rank sort's loops run over the whole capacity, so a node of a few primitives (most
        // nodes of a tree of one primitive per leaf) counts over 8 lanes, not 16 or 32.
        if (task.size() == 2) return split_pair(task, sah);
        if (task.size() <= small_size / 4) return split_small<small_size / 4>(task, sah);
        return task.size() <= small_size / 2 ? split_small<small_size / 2>(task, sah)
                                             : split_small<small_size>(task, sah);
    }

    /// The sweep's split of two primitives, without its sorts: every axis of positive centroid
    /// extent offers the one cut at the same cost (a sum of two areas, which commutes), and the
    /// sweep keeps the first such axis. Trees of one primitive per leaf (instances) have a
    /// node of two for every other leaf.
    template <class T>
    static std::optional<Split<T>> split_pair(SplitTask<T>& task, const SahNode<T>& sah) {
        const Vec3<T> extent = task.centroid_bounds.extent();
        int axis = 0;
        while (axis < 3 && !(extent[axis] > 0)) ++axis;
        if (axis == 3) return std::nullopt;
        // Each box as the sweep makes it, an empty LaneBox extended (which also drops a NaN).
        const auto half_area = [&](const PrimitiveRef<T>& ref) {
            LaneBox<T> box;
            box.extend(LaneBox<T>(ref.bounds));
            return sah.half_area(box);
        };
        const double weighted = half_area(task.begin[0]) * sah.blocks(1) + half_area(task.begin[1]) * sah.blocks(1);
        if (!(weighted < detail::SweepBest{}.weighted) || sah.prefers_leaf(task, sah.split_cost(weighted)))
            return std::nullopt;
        if (detail::sortable_bits(task.begin[1].centroid[axis]) < detail::sortable_bits(task.begin[0].centroid[axis]))
            std::swap(task.begin[0], task.begin[1]);
        return Split<T>{axis, task.begin[1].centroid[axis], 1};
    }

    /// The sorts (by rank, see BuildSet::rank_sort) and sweeps run in the build's kernel set.
    template <std::size_t Capacity, class T>
    static std::optional<Split<T>> split_small(SplitTask<T>& task, const SahNode<T>& sah) {
        const std::size_t n = task.size();
        std::uint32_t order[3][Capacity];
        detail::SweepBest best;
        detail::with_build_kernels(task.options.isa,
                                   [&](auto set) { decltype(set)::template sweep_small<Capacity>(task, sah, order, best); });
        if (best.axis < 0 || sah.prefers_leaf(task, sah.split_cost(best.weighted))) return std::nullopt;
        permute(task.begin, order[best.axis], n);
        return Split<T>{best.axis, task.begin[best.count].centroid[best.axis], best.count};
    }

    /// items[i] = old items[sorted[i]] for i < n <= 32, in place, cycle by cycle.
    template <class T>
    static void permute(PrimitiveRef<T>* items, const std::uint32_t* sorted, std::size_t n) {
        std::uint32_t done = 0;
        for (std::uint32_t start = 0; start < n; ++start) {
            if ((done >> start & 1) || sorted[start] == start) continue;
            const PrimitiveRef<T> carried = items[start];
            std::uint32_t i = start;
            for (;;) {
                done |= std::uint32_t(1) << i;
                const std::uint32_t from = sorted[i];
                if (from == start) break;
                items[i] = items[from];
                i = from;
            }
            items[i] = carried;
        }
    }

    /// Stable sort on `key` (LSD radix, 11 bits a pass, for large inputs); equal keys keep their
    /// order, which the build determines, so the tree does not depend on the thread count.
    template <class T>
    static void radix_sort(std::vector<detail::SweepKey<T>>& items, std::vector<detail::SweepKey<T>>& scratch) {
        if (items.size() < 1024) {  // the histograms cost more than a comparison sort here
            std::sort(items.begin(), items.end(), [](const detail::SweepKey<T>& a, const detail::SweepKey<T>& b) {
                return a.key < b.key || (a.key == b.key && a.position < b.position);
            });
            return;
        }
        constexpr int digit_bits = 11;
        constexpr std::size_t buckets = std::size_t(1) << digit_bits;
        scratch.resize(items.size());
        for (int shift = 0; shift < int(8 * sizeof(detail::SortableBits<T>)); shift += digit_bits) {
            std::size_t offsets[buckets] = {};
            for (const auto& item : items) ++offsets[(item.key >> shift) & (buckets - 1)];
            if (offsets[items[0].key >> shift & (buckets - 1)] == items.size()) continue;  // one digit value
            std::size_t sum = 0;
            for (std::size_t& offset : offsets) sum += std::exchange(offset, sum);
            for (const auto& item : items) scratch[offsets[(item.key >> shift) & (buckets - 1)]++] = item;
            items.swap(scratch);
        }
    }
};

template <>
struct is_trusted_policy<SweepSahSplit> : std::true_type {};

}  // namespace bvh
