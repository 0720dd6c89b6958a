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
        thread_local std::vector<Keyed<T>> order[3], scratch;
        thread_local std::vector<double> right_weighted;
        right_weighted.resize(n);
        const PrimitiveRef<T>* refs = task.begin;
        Best best;
        for (int axis = 0; axis < 3; ++axis) {
            if (!(task.centroid_bounds.extent()[axis] > 0)) continue;
            std::vector<Keyed<T>>& sorted = order[axis];
            sorted.resize(n);
            bool in_order = true;
            for (std::size_t i = 0; i < n; ++i) {
                sorted[i] = {sortable_bits(refs[i].centroid[axis]), std::uint32_t(i)};
                in_order &= i == 0 || sorted[i - 1].key <= sorted[i].key;
            }
            // A child comes in its parent's order along the parent's axis: already sorted.
            if (!in_order) radix_sort(sorted, scratch);
            sweep_axis(sah, n, axis, [&](std::size_t i) -> const Aabb<T>& { return refs[sorted[i].position].bounds; },
                       right_weighted.data(), best);
        }
        if (best.axis < 0 || sah.prefers_leaf(task, sah.split_cost(best.weighted))) return std::nullopt;
        // Reorder the references into the best axis' order.
        thread_local std::vector<PrimitiveRef<T>> copy;
        copy.assign(task.begin, task.end);
        const std::vector<Keyed<T>>& sorted = order[best.axis];
        for (std::size_t i = 0; i < n; ++i) task.begin[i] = copy[sorted[i].position];
        return Split<T>{best.axis, task.begin[best.count].centroid[best.axis], best.count};
    }

private:
    /// The best cut so far. The cost grows with the weighted child area: compare that, and
    /// divide once.
    struct Best {
        double weighted = std::numeric_limits<double>::infinity();
        int axis = -1;
        std::size_t count = 0;  ///< primitives left of the cut
    };

    /// Every cut between neighbours of the n primitives of one axis in sorted order
    /// (`bounds_at(i)`: the box of the i-th), kept in `best` when strictly lower (the first
    /// cut wins ties, across axes too). `right_weighted` has room for n values.
    template <class T, class BoundsAt>
    static BVH_ALWAYS_INLINE void sweep_axis(const SahNode<T>& sah, std::size_t n, int axis, BoundsAt&& bounds_at,
                                             double* right_weighted, Best& best) {
        LaneBox<T> right;
        for (std::size_t i = n - 1; i > 0; --i) {
            right.extend(LaneBox<T>(bounds_at(i)));
            right_weighted[i] = sah.half_area(right) * sah.blocks(n - i);
        }
        LaneBox<T> left;
        for (std::size_t i = 1; i < n; ++i) {
            left.extend(LaneBox<T>(bounds_at(i - 1)));
            const double weighted = sah.half_area(left) * sah.blocks(i) + right_weighted[i];
            if (weighted < best.weighted) best = {weighted, axis, i};
        }
    }

    /// Nodes up to this size are split with arrays on the stack: the binned SAH hands every
    /// node of <= Bins primitives here, and the vectors and sorts of the general path were a
    /// fifth of its build time (perf, 1M soup).
    static constexpr std::size_t small_size = 32;

    /// The same split as the general path (same order, same ties), for n <= small_size.
    template <class T>
    static std::optional<Split<T>> split_small(SplitTask<T>& task, const SahNode<T>& sah) {
        return task.size() <= small_size / 2 ? split_small<small_size / 2>(task, sah)
                                             : split_small<small_size>(task, sah);
    }

    /// Sorts by rank: the rank of item i is the number of items ordered before it by
    /// (key, index). The inner loop has a fixed length (keys are padded with the largest
    /// value, which no finite centroid takes), so g++ vectorises it: cheaper than any
    /// comparison sort at these sizes.
    template <std::size_t Capacity, class T>
    static std::optional<Split<T>> split_small(SplitTask<T>& task, const SahNode<T>& sah) {
        const std::size_t n = task.size();
        const PrimitiveRef<T>* refs = task.begin;
        std::uint32_t order[3][Capacity];
        double right_weighted[Capacity];
        Best best;
        for (int axis = 0; axis < 3; ++axis) {
            if (!(task.centroid_bounds.extent()[axis] > 0)) continue;
            std::uint32_t* sorted = order[axis];
            rank_sort<Capacity>(refs, n, axis, sorted);
            sweep_axis(sah, n, axis, [&](std::size_t i) -> const Aabb<T>& { return refs[sorted[i]].bounds; },
                       right_weighted, best);
        }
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

    /// sorted[r] = index of the item of rank r by (centroid[axis], index), for n <= Capacity.
    /// For float the key and the index fit one 64-bit word, so a rank is one count of smaller
    /// words, and all ranks are counted at once in fixed-length loops (padded with the
    /// largest word) that g++ vectorises.
    template <std::size_t Capacity, class T>
    static void rank_sort(const PrimitiveRef<T>* refs, std::size_t n, int axis, std::uint32_t* sorted) {
        std::size_t in_order = 1;  // a child comes in its parent's order along the parent's axis
        while (in_order < n &&
               sortable_bits(refs[in_order - 1].centroid[axis]) <= sortable_bits(refs[in_order].centroid[axis]))
            ++in_order;
        if (in_order >= n) {
            for (std::size_t k = 0; k < n; ++k) sorted[k] = std::uint32_t(k);
            return;
        }
        if constexpr (sizeof(T) == 4) {
            std::uint64_t words[Capacity];
            for (std::size_t i = 0; i < Capacity; ++i)
                words[i] = i < n ? std::uint64_t(sortable_bits(refs[i].centroid[axis])) << 32 | i : ~std::uint64_t(0);
            std::uint64_t ranks[Capacity] = {};
            for (std::size_t j = 0; j < n; ++j)  // the inner loop is a vector compare and add
                for (std::size_t i = 0; i < Capacity; ++i) ranks[i] += words[j] < words[i];
            for (std::size_t i = 0; i < n; ++i) sorted[ranks[i]] = std::uint32_t(i);
        } else {
            Keyed<T> items[Capacity];
            for (std::size_t i = 0; i < n; ++i) {  // insertion sort; equal keys keep index order
                const Keyed<T> item{sortable_bits(refs[i].centroid[axis]), std::uint32_t(i)};
                std::size_t j = i;
                for (; j > 0 && item.key < items[j - 1].key; --j) items[j] = items[j - 1];
                items[j] = item;
            }
            for (std::size_t i = 0; i < n; ++i) sorted[i] = items[i].position;
        }
    }

    template <class T>
    using Bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;

    template <class T>
    struct Keyed {
        Bits<T> key;
        std::uint32_t position;
    };

    /// The bits of `x` as an unsigned integer that orders like x (-0 just below +0).
    template <class T>
    static Bits<T> sortable_bits(T x) {
        Bits<T> bits;
        std::memcpy(&bits, &x, sizeof bits);
        constexpr Bits<T> sign = Bits<T>(1) << (8 * sizeof(T) - 1);
        return (bits & sign) ? ~bits : bits | sign;
    }

    /// Stable sort on `key` (LSD radix, 11 bits a pass, for large inputs); equal keys keep their
    /// order, which the build determines, so the tree does not depend on the thread count.
    template <class T>
    static void radix_sort(std::vector<Keyed<T>>& items, std::vector<Keyed<T>>& scratch) {
        if (items.size() < 1024) {  // the histograms cost more than a comparison sort here
            std::sort(items.begin(), items.end(), [](const Keyed<T>& a, const Keyed<T>& b) {
                return a.key < b.key || (a.key == b.key && a.position < b.position);
            });
            return;
        }
        constexpr int digit_bits = 11;
        constexpr std::size_t buckets = std::size_t(1) << digit_bits;
        scratch.resize(items.size());
        for (int shift = 0; shift < int(8 * sizeof(Bits<T>)); shift += digit_bits) {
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
