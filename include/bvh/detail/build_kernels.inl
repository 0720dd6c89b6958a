// The builder's kernels for one instruction set: included by split/build_kernels.hpp once per
// set, inside namespace bvh::detail::BVH_BUILD_KERNEL_NS, with BVH_BUILD_KERNEL_LEVEL saying
// which instructions it may use. Every set computes exactly the same values (the same
// operations in the same order, no fused multiply-add): only the compiler's vectorisation and
// the encoding differ, so a tree does not depend on the set that built it.
// No include guard: this file is meant to be included once per kernel set.

/// The build's hot loops, as static members (see with_build_kernels).
struct BuildSet {
#if BVH_BUILD_KERNEL_LEVEL == BVH_LEVEL_AVX2
    static constexpr Isa isa = Isa::avx2;
#elif BVH_BUILD_KERNEL_LEVEL == BVH_LEVEL_SSE2
    static constexpr Isa isa = Isa::sse2;
#else
    static constexpr Isa isa = Isa::scalar;
#endif

    /// Box and centroid box of [first, last).
    template <class T>
    static ChildBounds<T> bounds(const PrimitiveRef<T>* first, const PrimitiveRef<T>* last) {
        LaneBox<T> lane_bounds, lane_centroids;
        for (; first != last; ++first) {
            lane_bounds.extend(LaneBox<T>(first->bounds));
            lane_centroids.extend(LaneBox<T>(first->centroid));
        }
        return {lane_bounds.aabb(), lane_centroids.aabb()};
    }

    /// Centroid box of [first, last), in two boxes (even and odd positions) for two chains of
    /// dependent min and max instead of one.
    template <class T>
    static Aabb<T> centroid_bounds(const PrimitiveRef<T>* first, const PrimitiveRef<T>* last) {
        LaneBox<T> even, odd;
        for (; last - first >= 2; first += 2) {
            even.extend(LaneBox<T>(first[0].centroid));
            odd.extend(LaneBox<T>(first[1].centroid));
        }
        if (first != last) even.extend(LaneBox<T>(first->centroid));
        even.extend(odd);
        return even.aabb();
    }

    /// Adds [first, last) to `bins`: on each axis, bin (c - origin) * scale, clamped to
    /// [0, B - 1] before the conversion (NaN goes to the last bin). Lane 3 repeats axis 2.
    template <std::size_t B, class T>
    static void bin(const PrimitiveRef<T>* first, const PrimitiveRef<T>* last, const T (&origin)[4],
                    const T (&scale)[4], BinSet<T, B>& bins) {
        if (last - first >= 128) {
            // Neighbouring primitives often fall into the same bins; two sets of bins, one
            // for even and one for odd positions, halve the chains of dependent updates.
            BinSet<T, B> odd;
            for (; first + 1 < last; first += 2) {
                add<B>(bins, first[0], origin, scale);
                add<B>(odd, first[1], origin, scale);
            }
            bins.merge(odd);
        }
        for (; first != last; ++first) add<B>(bins, *first, origin, scale);
    }

    /// The cheapest plane between bins over the axes whose scale is positive, for a node of
    /// `count` primitives: the weighted child area (see SahNode) and the last bin of the left
    /// side. The first plane wins ties. axis < 0 when no plane leaves both sides non-empty.
    template <std::size_t B, class T>
    static BinnedBest best_plane(const BinSet<T, B>& bins, const SahNode<T>& sah, const Vec3<T>& scale,
                                 std::size_t count) {
        BinnedBest best;
        for (int axis = 0; axis < 3; ++axis) {
            if (!(scale[axis] > 0)) continue;
            const auto& boxes = bins.boxes[std::size_t(axis)];
            const auto& counts = bins.counts[std::size_t(axis)];
            double right_weighted[B];  // area * blocks of bins i+1..B-1
            LaneBox<T> right;
            std::size_t right_count = 0;
            for (std::size_t i = B - 1; i > 0; --i) {
                right.extend(boxes[i]);
                right_count += counts[i];
                right_weighted[i - 1] = sah.half_area(right) * sah.blocks(right_count);
            }
            LaneBox<T> left;
            std::size_t left_count = 0;
            for (std::size_t i = 0; i + 1 < B; ++i) {
                left.extend(boxes[i]);
                left_count += counts[i];
                if (left_count == 0 || left_count == count) continue;
                const double weighted = sah.half_area(left) * sah.blocks(left_count) + right_weighted[i];
                if (weighted < best.weighted) best = {weighted, axis, i};
            }
        }
        return best;
    }

    /// block_partition of [first, last) by `goes_left` (inlined here, under this set's target).
    template <class T, class Boxes, class GoesLeft>
    static PrimitiveRef<T>* partition(PrimitiveRef<T>* first, PrimitiveRef<T>* last, Boxes& boxes,
                                      const GoesLeft& goes_left) {
        return block_partition(first, last, boxes, goes_left);
    }

    /// find_misplaced (block_partition.hpp), under this set's target.
    template <class T, class GoesLeft>
    static MisplacedCount find_misplaced(const PrimitiveRef<T>* first, std::size_t begin, std::size_t end,
                                         std::size_t left_total, const GoesLeft& goes_left, std::uint32_t* out) {
        return detail::find_misplaced(first, begin, end, left_total, goes_left, out);
    }

    /// sweep_axis for the large nodes' path, whose order is a sorted vector of keys.
    template <class T>
    static void sweep_keyed(const SahNode<T>& sah, std::size_t n, int axis, const KeyedBounds<T>& bounds_at,
                            double* right_weighted, SweepBest& best) {
        sweep_axis(sah, n, axis, bounds_at, right_weighted, best);
    }

    /// The sweep of a node of n <= Capacity primitives on each axis of positive centroid
    /// extent: order[axis] gets the primitives' order by (centroid[axis], index).
    template <std::size_t Capacity, class T>
    static void sweep_small(const SplitTask<T>& task, const SahNode<T>& sah, std::uint32_t (&order)[3][Capacity],
                            SweepBest& best) {
        const std::size_t n = task.size();
        const PrimitiveRef<T>* refs = task.begin;
        double right_weighted[Capacity];
        for (int axis = 0; axis < 3; ++axis) {
            if (!(task.centroid_bounds.extent()[axis] > 0)) continue;
            rank_sort<Capacity>(refs, n, axis, order[axis]);
            sweep_axis(sah, n, axis, IndexedBounds<T>{refs, order[axis]}, right_weighted, best);
        }
    }

    /// sorted[r] = index of the item of rank r by (centroid[axis], index), for n <= Capacity.
    /// For float the key and the index fit one 64-bit word, so a rank is one count of smaller
    /// words, and all ranks are counted at once in fixed-length loops (padded with the
    /// largest word, which no finite centroid takes) that g++ vectorises: cheaper than any
    /// comparison sort at these sizes.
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
            SweepKey<T> items[Capacity];
            for (std::size_t i = 0; i < n; ++i) {  // insertion sort; equal keys keep index order
                const SweepKey<T> item{sortable_bits(refs[i].centroid[axis]), std::uint32_t(i)};
                std::size_t j = i;
                for (; j > 0 && item.key < items[j - 1].key; --j) items[j] = items[j - 1];
                items[j] = item;
            }
            for (std::size_t i = 0; i < n; ++i) sorted[i] = items[i].position;
        }
    }

private:
    /// Every cut between neighbours of the n primitives of one axis in sorted order
    /// (`bounds_at(i)`: the box of the i-th), kept in `best` when strictly lower (the first
    /// cut wins ties, across axes too). `right_weighted` has room for n values. Inlined: the
    /// small sweep calls it on each axis of nodes of a few primitives.
    template <class T, class BoundsAt>
    static BVH_ALWAYS_INLINE void sweep_axis(const SahNode<T>& sah, std::size_t n, int axis, const BoundsAt& bounds_at,
                                             double* right_weighted, SweepBest& best) {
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

    template <std::size_t B, class T>
    static BVH_ALWAYS_INLINE void add(BinSet<T, B>& set, const PrimitiveRef<T>& ref, const T (&origin)[4],
                                      const T (&scale)[4]) {
        std::int32_t b[4];
#if BVH_BUILD_KERNEL_LEVEL >= BVH_LEVEL_SSE2
        if constexpr (std::is_same_v<T, float>) {
            // Three axes at once in 4 lanes (g++ does not vectorise the loop below); min_ps
            // also sends NaN to the last bin. 8 lanes would not help: there are 3 axes.
            static_assert(offsetof(PrimitiveRef<float>, index) == offsetof(PrimitiveRef<float>, centroid) + 12);
            __m128 c = _mm_loadu_ps(&ref.centroid.x);  // x y z and the index's bits
            c = _mm_shuffle_ps(c, c, _MM_SHUFFLE(2, 2, 1, 0));
            const __m128 position = _mm_mul_ps(_mm_sub_ps(c, _mm_loadu_ps(origin)), _mm_loadu_ps(scale));
            const __m128 clamped = _mm_max_ps(_mm_min_ps(position, _mm_set1_ps(T(B - 1))), _mm_setzero_ps());
            _mm_storeu_si128(reinterpret_cast<__m128i*>(b), _mm_cvttps_epi32(clamped));
        } else
#endif
        {
            const T c[4] = {ref.centroid.x, ref.centroid.y, ref.centroid.z, ref.centroid.z};
            for (int k = 0; k < 4; ++k) {
                const T position = (c[k] - origin[k]) * scale[k];
                const T below_last = position < T(B - 1) ? position : T(B - 1);
                b[k] = std::int32_t(below_last > T(0) ? below_last : T(0));
            }
        }
        const LaneBox<T> box(ref.bounds);
        for (std::size_t axis = 0; axis < 3; ++axis) {
            set.boxes[axis][std::size_t(b[axis])].extend(box);
            ++set.counts[axis][std::size_t(b[axis])];
        }
    }
};
