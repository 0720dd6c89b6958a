// One kernel set of the traversal: the box test of a wide node, the test of a triangle pack,
// and the one front-to-back walk that every query runs. kernels.hpp includes this file once
// per set, each time in its own namespace (BVH_KERNEL_NS) and, for sets beyond the
// compiler's flags, under a target pragma; BVH_KERNEL_LEVEL says what the set may use.
// No include guard: this file is meant to be included once per kernel set.

namespace bvh::detail::BVH_KERNEL_NS {

/// opaque() for vector registers (see platform.hpp).
template <class V>
BVH_ALWAYS_INLINE V opaque_vector(V x) {
#if defined(__GNUC__) || defined(__clang__)
    __asm__("" : "+x"(x));
#endif
    return x;
}

#include "bvh/detail/simd.inl"

// ---------------------------------------------------------------------------------------
// Ray against the W boxes of a wide node: the slab test of ray_box.hpp lane by lane.

/// The direction's octant: bit a set when the direction is negative along axis a, by its sign
/// bit (a direction of -0 has the reciprocal -inf and counts as negative). Under SSE from
/// movemasks of the loads valid_ray makes (three sign tests and their offsets were about 30
/// instructions per ray). Loads that straddle those 16-byte halves would wait for the
/// caller's stores of the ray: a load across two stores is not forwarded (root misses 2.4x
/// slower).
template <class T>
BVH_ALWAYS_INLINE int direction_octant(const Ray<T>& ray) {
#if BVH_KERNEL_LEVEL >= BVH_LEVEL_SSE2
    if constexpr (std::is_same_v<T, float> && sizeof(Ray<float>) == 8 * sizeof(float)) {
        float f[8];
        std::memcpy(f, &ray, sizeof f);
        const int a = _mm_movemask_ps(_mm_loadu_ps(f)), b = _mm_movemask_ps(_mm_loadu_ps(f + 4));  // ox oy oz dx | dy dz tmin tmax
        return a >> 3 | (b & 3) << 1;
    } else if constexpr (std::is_same_v<T, double> && sizeof(Ray<double>) == 8 * sizeof(double)) {
        double f[8];
        std::memcpy(f, &ray, sizeof f);
        const int b = _mm_movemask_pd(_mm_loadu_pd(f + 2)), c = _mm_movemask_pd(_mm_loadu_pd(f + 4));  // oz dx | dy dz
        return b >> 1 | c << 1;
    } else
#endif
    {
        return int(std::signbit(ray.direction.x)) | int(std::signbit(ray.direction.y)) << 1 |
               int(std::signbit(ray.direction.z)) << 2;
    }
}

/// Byte offsets of the near planes of each axis for each octant (the far ones: see intersect).
template <class T, int W>
struct NearPlaneOffsets {
    std::size_t offset[8][3];
    constexpr NearPlaneOffsets() : offset{} {
        for (int octant = 0; octant < 8; ++octant)
            for (int axis = 0; axis < 3; ++axis)
                offset[octant][axis] = WideNode<T, W>::plane_offset(axis, (octant >> axis & 1) != 0);
    }
};
template <class T, int W>
inline constexpr NearPlaneOffsets<T, W> near_plane_offsets{};

template <class T, int W, bool SignedExits>
struct NodeRay {
    using V = vec<T, W>;
    static constexpr T pad = 1 + 2 * gamma_bound<T>(3);
    V origin_x, origin_y, origin_z;
    /// -1 / direction, for the near planes: (origin - plane) * (-1 / direction) is
    /// (plane - origin) / direction exactly (negation rounds nothing), and the plane can then
    /// be the memory operand of the subtraction.
    V negated_inverse_x, negated_inverse_y, negated_inverse_z;
    V negated_far_x, negated_far_y, negated_far_z;  ///< the same times pad (unless SignedExits), for the far planes
    V tmin, tfar;  ///< tfar: padded_far(tmax), or tmax when SignedExits
    std::size_t near_x, near_y, near_z;  ///< byte offsets of the near planes (the far ones: see intersect)
    int octant;

    /// SignedExits: the ray's tmin is below zero, so exits may be negative and the pad cannot be
    /// folded into the reciprocal (it would pull a negative exit towards the start); each exit
    /// is padded as BoxRay does. A template parameter, not a member: a branch per node cost 3
    /// instructions of about 40.
    BVH_ALWAYS_INLINE explicit NodeRay(const Ray<T>& ray) {
        const Vec3<T> inverse = T(1) / ray.direction;
        const Vec3<T> far = SignedExits ? inverse : inverse * pad;
        origin_x = splat_as<T, W>(ray.origin.x), origin_y = splat_as<T, W>(ray.origin.y);
        origin_z = splat_as<T, W>(ray.origin.z);
        negated_inverse_x = splat_as<T, W>(-inverse.x), negated_inverse_y = splat_as<T, W>(-inverse.y);
        negated_inverse_z = splat_as<T, W>(-inverse.z);
        negated_far_x = splat_as<T, W>(-far.x), negated_far_y = splat_as<T, W>(-far.y);
        negated_far_z = splat_as<T, W>(-far.z);
        tmin = splat_as<T, W>(ray.tmin);
        octant = direction_octant(ray);
        const std::size_t* near = near_plane_offsets<T, W>.offset[octant];
        near_x = near[0], near_y = near[1], near_z = near[2];
        set_tmax(ray.tmax);
    }

    BVH_ALWAYS_INLINE void set_tmax(T tmax) { tfar = splat_as<T, W>(SignedExits ? tmax : BoxRay<T>::padded_far(tmax)); }

    /// Bit i set when the ray meets child i's box within [tmin, tmax] (exit padded by
    /// 1 + 2 gamma(3), Ize 2013); entry holds the entry distances. Unused lanes hold the
    /// empty box, whose entry is +inf.
    BVH_ALWAYS_INLINE unsigned intersect(const WideNode<T, W>& node, V& entry) const {
        const char* base = reinterpret_cast<const char*>(&node);
        const V enter_x = (origin_x - load_at<T, W>(base, near_x)) * negated_inverse_x;
        const V enter_y = (origin_y - load_at<T, W>(base, near_y)) * negated_inverse_y;
        const V enter_z = (origin_z - load_at<T, W>(base, near_z)) * negated_inverse_z;
        // The far planes of an axis are the near ones' other half (lo <-> hi): one xor instead
        // of three more offsets held in registers.
        constexpr std::size_t other = W * sizeof(T);
        const V exit_x = (origin_x - load_at<T, W>(base, near_x ^ other)) * negated_far_x;
        const V exit_y = (origin_y - load_at<T, W>(base, near_y ^ other)) * negated_far_y;
        const V exit_z = (origin_z - load_at<T, W>(base, near_z ^ other)) * negated_far_z;
        // NaN-aware (0 * inf from an origin on a plane): the running bound is the second operand.
        entry = vmax(enter_z, vmax(enter_y, vmax(enter_x, tmin)));
        V exit = vmin(exit_z, vmin(exit_y, vmin(exit_x, tfar)));
        if constexpr (SignedExits) exit = vmax(exit * splat_as<T, W>(pad), exit * splat_as<T, W>(2 - pad));
        return bits(cmp_le(entry, exit));
    }
};

/// A box against the W boxes of a wide node: bit i set when they overlap (closed boxes).
template <class T, int W>
struct NodeRegion {
    using V = vec<T, W>;
    V min_x, min_y, min_z, max_x, max_y, max_z;
    /// The region is clamped to finite values: an unused lane's box is [+inf, -inf], which an
    /// infinite region would overlap (and its index 0, the root, would be entered again). Every
    /// used box is finite, so the clamp changes no answer.
    BVH_ALWAYS_INLINE explicit NodeRegion(const Aabb<T>& region)
        : min_x(splat_as<T, W>(finite(region.min.x))), min_y(splat_as<T, W>(finite(region.min.y))),
          min_z(splat_as<T, W>(finite(region.min.z))), max_x(splat_as<T, W>(finite(region.max.x))),
          max_y(splat_as<T, W>(finite(region.max.y))), max_z(splat_as<T, W>(finite(region.max.z))) {}
    static T finite(T x) {
        constexpr T largest = std::numeric_limits<T>::max();
        return x > largest ? largest : x < -largest ? -largest : x;  // NaN stays NaN: overlaps nothing
    }
    BVH_ALWAYS_INLINE unsigned intersect(const WideNode<T, W>& node) const {
        const auto m = cmp_le(load_as<T, W>(node.lo_x), max_x) & cmp_le(min_x, load_as<T, W>(node.hi_x)) &
                       cmp_le(load_as<T, W>(node.lo_y), max_y) & cmp_le(min_y, load_as<T, W>(node.hi_y)) &
                       cmp_le(load_as<T, W>(node.lo_z), max_z) & cmp_le(min_z, load_as<T, W>(node.hi_z));
        return bits(m);
    }
};

// ---------------------------------------------------------------------------------------
// Ray against the four triangles of a pack: WatertightRay's arithmetic, lane by lane.

template <class T>
struct PackRay {
    using V = vec<T, 4>;
    using D = vec<double, 4>;
    V origin_x, origin_y, origin_z, shear_x, shear_y;
    D shear_z;
    std::size_t offset_x, offset_y, offset_z;  ///< byte offsets of axes kx, ky, kz in a vertex's lanes
    WatertightRay<T> scalar;                   ///< the same ray, for the per-lane tail

    /// The tree scales the ray and its packs to the scene's frame itself (no rescale here).
    BVH_ALWAYS_INLINE explicit PackRay(const Ray<T>& ray) : scalar(ray, false) {
        origin_x = splat_as<T, 4>(scalar.origin_x), origin_y = splat_as<T, 4>(scalar.origin_y);
        origin_z = splat_as<T, 4>(scalar.origin_z);
        shear_x = splat_as<T, 4>(scalar.shear_x), shear_y = splat_as<T, 4>(scalar.shear_y);
        shear_z = splat_as<double, 4>(double(scalar.shear_z));
        offset_x = TrianglePack<T>::offset(0, scalar.kx), offset_y = TrianglePack<T>::offset(0, scalar.ky);
        offset_z = TrianglePack<T>::offset(0, scalar.kz);
    }

    /// The edge functions, determinant and t numerator of the four lanes in double;
    /// returns the lanes that pass the sign test (and, for double, those that hit() must test
    /// on the scalar path: Lanes::scaled).
    struct Lanes {
        alignas(32) double u[4], v[4], w[4], det[4], t[4];
        unsigned scaled = 0;  ///< double only: lanes that hit() tests on the scalar path, scaled up
    };
    BVH_ALWAYS_INLINE unsigned intersect(const TrianglePack<T>& pack, Lanes& out) const {
        // The first, second and third vertices of the four triangles, each axis four lanes.
        const char* a = reinterpret_cast<const char*>(&pack);
        const char* b = a + TrianglePack<T>::offset(1, 0);
        const char* c = a + TrianglePack<T>::offset(2, 0);
        const V akz = load_at<T, 4>(a, offset_z) - origin_z, bkz = load_at<T, 4>(b, offset_z) - origin_z,
                ckz = load_at<T, 4>(c, offset_z) - origin_z;
        const V ax = (load_at<T, 4>(a, offset_x) - origin_x) - shear_x * akz,
                ay = (load_at<T, 4>(a, offset_y) - origin_y) - shear_y * akz;
        const V bx = (load_at<T, 4>(b, offset_x) - origin_x) - shear_x * bkz,
                by = (load_at<T, 4>(b, offset_y) - origin_y) - shear_y * bkz;
        const V cx = (load_at<T, 4>(c, offset_x) - origin_x) - shear_x * ckz,
                cy = (load_at<T, 4>(c, offset_y) - origin_y) - shear_y * ckz;
        // Edge functions as WatertightRay::edge_function: exact in double for float input.
        const D Ax = to_double(ax), Ay = to_double(ay), Bx = to_double(bx), By = to_double(by),
                Cx = to_double(cx), Cy = to_double(cy);
        const D u = Cx * By - Cy * Bx, v = Ax * Cy - Ay * Cx, w = Bx * Ay - By * Ax;
        const D zero = splat_as<double, 4>(0.0);
        // Signs differ when the least edge function is below zero and the greatest above. A NaN
        // one (from an overflowed shear) makes det NaN, which cmp_nonzero rejects, so it does not
        // matter what min and max make of it: the lanes are those of WatertightRay::intersect.
        const auto signs_differ = cmp_lt(vmin(u, vmin(v, w)), zero) & cmp_gt(vmax(u, vmax(v, w)), zero);
        const D det = (u + v) + w;
        unsigned candidates = bits(and_not(cmp_nonzero(det), signs_differ));
        if constexpr (std::is_same_v<T, double>) {
            // Lanes whose products may have underflowed (WatertightRay::needs_scaling), whatever
            // their signs say (det = 0 among them): hit() tests them as the scalar test does.
            out.scaled = bits(below(det, WatertightRay<T>::smallest_unscaled_det));
            candidates |= out.scaled;
        }
        if (BVH_LIKELY(candidates == 0)) return 0;
        const D numerator = (u * to_double(akz) + v * to_double(bkz)) + w * to_double(ckz);
        store(out.t, numerator / det * shear_z);  // as WatertightRay::intersect_below
        if constexpr (std::is_same_v<T, double>) {
            // Candidates whose t numerator may have underflowed (needs_scaling_numerator), and
            // those with an edge function of zero, maybe a false one (edge_residual). A zero
            // in a lane the others reject stays a rejection after the scalar test's refining.
            const auto all_nonzero = cmp_nonzero(u) & cmp_nonzero(v) & cmp_nonzero(w);
            out.scaled |= candidates & (bits(below(numerator, WatertightRay<T>::smallest_unscaled_numerator)) |
                                        ~bits(all_nonzero));
        }
        store(out.det, det);
        store(out.v, v);
        store(out.w, w);
        return candidates;
    }

    /// Lanes of |x| below `bound`: WatertightRay::needs_scaling and needs_scaling_numerator four
    /// lanes at a time (those also flag NaN, which both paths reject anyway).
    static BVH_ALWAYS_INLINE auto below(const D& x, double bound) {
        return cmp_lt(x, splat_as<double, 4>(bound)) & cmp_gt(x, splat_as<double, 4>(-bound));
    }

    /// The hit of lane `lane`, after intersect() named it a candidate: the same checks and
    /// roundings as WatertightRay::intersect.
    BVH_ALWAYS_INLINE std::optional<Hit<T>> hit(const TrianglePack<T>& pack, const Lanes& lanes, int lane, T tmax) const {
        if constexpr (std::is_same_v<T, double>) {
            if (BVH_UNLIKELY(lanes.scaled >> lane & 1u)) {
                const Triangle<T> triangle = pack.triangle(lane);
                return scalar.intersect_below(triangle.p0, triangle.p1, triangle.p2, tmax);
            }
        }
        return scalar.finish(lanes.t[lane], lanes.det[lane], lanes.v[lane], lanes.w[lane], tmax,
                             [&] { return pack.triangle(lane); });
    }
};

// ---------------------------------------------------------------------------------------
// The walk.

/// Children waiting to be visited, with their keys (entry distance for rays). At most W - 1
/// per level of the current path (<= 64 levels) plus W written by one push.
template <class T, int W>
struct WalkStack {
    static constexpr int capacity = 64 * (W - 1) + W;
    std::uint32_t index[std::size_t(capacity)];
    std::uint32_t meta[std::size_t(capacity)];
    T key[std::size_t(capacity)];
};

/// Lanes of the set bits of an 8-bit mask, highest first, 3 bits each: the push order.
struct DescendingLanes {
    std::uint32_t packed[256];
    constexpr DescendingLanes() : packed{} {
        for (unsigned m = 0; m < 256; ++m) {
            std::uint32_t value = 0;
            int position = 0;
            for (int lane = 7; lane >= 0; --lane)
                if (m >> lane & 1u) value |= std::uint32_t(lane) << (3 * position++);
            packed[m] = value;
        }
    }
};
inline constexpr DescendingLanes descending_lanes{};

/// Pushes the children of `node` in `hits` (at least two) so that the first in visiting order
/// is popped first, then pops it into (index, meta). `octant_shift` = order_bits * octant.
template <Order order_by, class T, int W>
BVH_ALWAYS_INLINE void push_children(const WideNode<T, W>& node, unsigned hits, const vec<T, W>& keys, int octant_shift,
                                     WalkStack<T, W>& stack, int& size, std::uint32_t& index, std::uint32_t& meta) {
#if BVH_KERNEL_LEVEL >= BVH_LEVEL_AVX2
    if constexpr (W == 8 && order_by != Order::keys) {
        // All eight lanes are stored at once in push order; only the hit ones count.
        const __m256i meta_lanes = _mm256_load_si256(reinterpret_cast<const __m256i*>(node.meta));
        const __m256i shifts = _mm256_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21);
        const __m256i seven = _mm256_set1_epi32(7);
        __m256i order;
        int first_lane;  // the child popped first, taken from the node rather than reloaded from the stack
        if constexpr (order_by == Order::octant) {
            const __m256i by_octant = _mm256_and_si256(_mm256_srl_epi32(meta_lanes, _mm_cvtsi32_si128(octant_shift)), seven);
            const __m256i lane_bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
            const __m256i hit_lanes = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(int(hits)), lane_bits), lane_bits);
            const unsigned hits_in_order = unsigned(_mm256_movemask_ps(
                _mm256_castsi256_ps(_mm256_permutevar8x32_epi32(hit_lanes, by_octant))));
            const __m256i positions = _mm256_and_si256(
                _mm256_srlv_epi32(_mm256_set1_epi32(int(descending_lanes.packed[hits_in_order])), shifts), seven);
            order = _mm256_permutevar8x32_epi32(by_octant, positions);
            first_lane = int(node.meta[countr_zero(hits_in_order)] >> octant_shift) & 7;
        } else {
            order = _mm256_and_si256(_mm256_srlv_epi32(_mm256_set1_epi32(int(descending_lanes.packed[hits])), shifts), seven);
            first_lane = countr_zero(hits);
        }
        const __m256i index_lanes = _mm256_load_si256(reinterpret_cast<const __m256i*>(node.index));
        const int top = size;
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(stack.index + top), _mm256_permutevar8x32_epi32(index_lanes, order));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(stack.meta + top), _mm256_permutevar8x32_epi32(meta_lanes, order));
        if constexpr (std::is_same_v<T, float>) {
            _mm256_storeu_ps(stack.key + top, _mm256_permutevar8x32_ps(keys.v, order));
        } else {  // eight doubles in two registers: gathered by the same order
            alignas(32) double key[8];
            store(key, keys);
            // The masked form, with every lane on: g++ 12 warns that the plain one's source
            // register may be used uninitialised.
            const __m256d zero = _mm256_setzero_pd(), all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
            _mm256_storeu_pd(stack.key + top, _mm256_mask_i32gather_pd(zero, key, _mm256_castsi256_si128(order), all, 8));
            _mm256_storeu_pd(stack.key + top + 4,
                             _mm256_mask_i32gather_pd(zero, key, _mm256_extracti128_si256(order, 1), all, 8));
        }
        size = top + popcount(hits) - 1;
        index = node.index[first_lane];
        meta = node.meta[first_lane];
        return;
    }
#endif
    alignas(64) T key[std::size_t(W)];
    store(key, keys);
    int lanes[std::size_t(W)];  // visiting order
    int n = 0;
    for (int position = 0; position < W; ++position) {
        const int lane = order_by == Order::octant ? int(node.meta[position] >> octant_shift) & (W - 1) : position;
        if constexpr (order_by == Order::keys) {
            if (!(hits >> lane & 1u)) continue;
            int at = n++;
            for (; at > 0 && key[lanes[at - 1]] > key[lane]; --at) lanes[at] = lanes[at - 1];
            lanes[at] = lane;
        } else {
            // Written always, kept when hit: whether a lane is hit is a coin toss, and a branch
            // on it mispredicted about once per push.
            lanes[n] = lane;
            n += int(hits >> lane & 1u);
        }
    }
    int top = size;
    for (int i = n - 1; i >= 0; --i) {
        const int lane = lanes[i];
        stack.index[top] = node.index[lane];
        stack.meta[top] = node.meta[lane];
        stack.key[top] = key[lane];
        ++top;
    }
    size = top - 1;
    index = stack.index[size];
    meta = stack.meta[size];
}

/// Starts fetching what the entered children refer to: the wide node, or the leaf's first
/// entry (leaf.address(first)). The address is a select, not a branch: whether a child is a
/// leaf is a coin toss, and a branch here cost primary rays 5 % (bunny).
template <class T, int W, class Leaf>
BVH_ALWAYS_INLINE void prefetch_children(const WideNode<T, W>* nodes, const WideNode<T, W>& node, unsigned hits,
                                         const Leaf& leaf) {
    for (unsigned m = hits; m != 0; m &= m - 1) {
        const int lane = countr_zero(m);
        // Selected with a mask: g++ turns a ?: here into the branch this avoids.
        const auto inner = reinterpret_cast<std::uintptr_t>(nodes + node.index[lane]);
        const auto leaf_data = reinterpret_cast<std::uintptr_t>(leaf.address(node.index[lane]));
        const std::uintptr_t is_leaf = std::uintptr_t(0) - std::uintptr_t(node.is_leaf(lane));
        const char* p = reinterpret_cast<const char*>((leaf_data & is_leaf) | (inner & ~is_leaf));
        for (std::size_t line = 0; line < sizeof(WideNode<T, W>); line += 64) prefetch(p + line);
    }
}

/// The front-to-back walk every query runs, from the root (node 0). `test` gives the children
/// of a node that the walk enters (`unsigned intersect(const WideNode&, vec<T, W>& keys)`),
/// `cutoff()` the largest key still worth popping, `octant()` the order to use, and
/// `limit()` / `set_limit(t)` the ray's tmax (+inf and a no-op for tests of no ray). `leaf` is
/// called with (first entry, count, limit) for each leaf reached: it may lower the limit, and
/// returns true to stop; leaf.address(first entry) is prefetched. The walk returns
/// leaf.result() (not the leaf: a copy of its state per ray cost a pack leaf 8 % of its
/// instructions).
/// Test and leaf are taken by value: as locals of this (inlined) function they can stay in
/// registers, where through references every store to the stack made g++ reload them (13 %
/// more instructions per closest hit, and 5 % more time). Stack of WalkStack's fixed size, no
/// recursion or allocation.
template <Order order_by, class T, int W, class Test, class Leaf, class Counters>
BVH_ALWAYS_INLINE auto walk(const WideNode<T, W>* nodes, Test test, Leaf leaf, Counters& counters) {
    WalkStack<T, W> stack;
    const int octant_shift = WideNode<T, W>::order_bits * test.octant();
    int size = 0;  // a local, not a member: stores into the stack's arrays could alias it
    std::uint32_t index = 0, meta = 0;  // the root, an inner node
    for (;;) {
        while (WideNode<T, W>::count_of(meta) == 0) {
            const WideNode<T, W>& node = nodes[index];
            vec<T, W> keys;
            const unsigned hits = test.intersect(node, keys);
            counters.node(W);
            if (hits == 0) goto pop;
            if ((hits & (hits - 1)) == 0) {
                const int lane = countr_zero(hits);
                index = node.index[lane];
                meta = node.meta[lane];
                continue;
            }
            // Children fetched before they are needed: the walk of an incoherent ray is a chain
            // of cache misses otherwise (bunny incoherent rays: 4 % less time). The one visited
            // next is fetched too: these requests leave before the push, its own load after.
            prefetch_children(nodes, node, hits, leaf);
            push_children<order_by>(node, hits, keys, octant_shift, stack, size, index, meta);
        }
        {
            const std::uint32_t count = WideNode<T, W>::count_of(meta);
            counters.leaf(count);
            const T before = test.limit();
            T limit = before;
            if (leaf(index, count, limit)) return leaf.result();
            if (limit != before) test.set_limit(limit);
        }
    pop:
        if constexpr (Leaf::keeps_limit) {
            // No leaf lowers the limit, so no key pushed under it can exceed the cut-off.
            if (size == 0) return leaf.result();
            --size;
        } else {
            do {
                if (size == 0) return leaf.result();
                --size;
            } while (stack.key[size] > test.cutoff());
        }
        index = stack.index[size];
        meta = stack.meta[size];
    }
}

// ---------------------------------------------------------------------------------------
// Ray queries on triangle packs.

/// NodeRay as a walk test: cut-off at the padded tmax, like the box test itself.
template <class T, int W, bool SignedExits>
struct RayTest {
    NodeRay<T, W, SignedExits> node_ray;
    T cut;
    BVH_ALWAYS_INLINE explicit RayTest(const Ray<T>& ray) : node_ray(ray), cut(BoxRay<T>::padded_far(ray.tmax)), tmax(ray.tmax) {}
    BVH_ALWAYS_INLINE unsigned intersect(const WideNode<T, W>& node, vec<T, W>& keys) const {
        return node_ray.intersect(node, keys);
    }
    BVH_ALWAYS_INLINE T cutoff() const { return cut; }
    BVH_ALWAYS_INLINE int octant() const { return node_ray.octant; }
    BVH_ALWAYS_INLINE T limit() const { return tmax; }
    BVH_ALWAYS_INLINE void set_limit(T t) {
        tmax = t;
        node_ray.set_tmax(t);
        cut = BoxRay<T>::padded_far(t);
    }
    T tmax;
};

/// The nearest hit among the packs the walk reaches; the watertight set-up is made at the
/// first leaf (a ray that misses every leaf does not pay for it). The set-up lives in raw
/// storage: an std::optional of it cost 70 instructions per ray to initialise (callgrind).
template <class T, int W, bool Any>
class PackLeaf {
public:
    /// Any hit stops at its first hit, so the limit (and the walk's cut-off) never moves.
    static constexpr bool keeps_limit = Any;
    BVH_ALWAYS_INLINE PackLeaf(const TrianglePack<T>* packs, const Ray<T>& ray) : packs_(packs), ray_(ray) {}

    BVH_ALWAYS_INLINE const void* address(std::uint32_t first) const { return packs_ + first; }
    BVH_ALWAYS_INLINE bool operator()(std::uint32_t first, std::uint32_t count, T& tmax) {
        if (BVH_UNLIKELY(!prepared_)) {
            new (storage_) PackRay<T>(ray_);
            prepared_ = true;
        }
        const PackRay<T>& pack_ray = *std::launder(reinterpret_cast<const PackRay<T>*>(storage_));
        for (std::uint32_t p = first, last = first + packs_for(count); p < last; ++p) {
            typename PackRay<T>::Lanes lanes;
            unsigned candidates = pack_ray.intersect(packs_[p], lanes);
            for (; candidates != 0; candidates &= candidates - 1) {
                const int lane = countr_zero(candidates);
                const auto hit = pack_ray.hit(packs_[p], lanes, lane, tmax);
                if (!hit || (found_ && !(hit->t < best_.t))) continue;
                best_ = *hit;
                best_.primitive = packs_[p].id[lane];
                found_ = true;
                if constexpr (Any) return true;
                tmax = hit->t;
            }
        }
        return false;
    }
    /// The nearest hit (closest hit), or whether anything was hit (any hit).
    BVH_ALWAYS_INLINE auto result() const {
        if constexpr (Any)
            return found_;
        else
            return found_ ? std::optional<Hit<T>>(best_) : std::nullopt;
    }

private:
    const TrianglePack<T>* packs_;
    const Ray<T>& ray_;
    bool prepared_ = false, found_ = false;
    Hit<T> best_;
    alignas(PackRay<T>) unsigned char storage_[sizeof(PackRay<T>)];
};

/// A leaf callback held by reference, for walks whose caller reads the leaf's state afterwards.
template <class Leaf>
struct LeafByReference {
    static constexpr bool keeps_limit = false;
    Leaf& leaf;
    BVH_ALWAYS_INLINE const void* address(std::uint32_t first) const { return leaf.address(first); }
    template <class T>
    BVH_ALWAYS_INLINE bool operator()(std::uint32_t first, std::uint32_t count, T& limit) {
        return leaf(first, count, limit);
    }
    void result() const {}  // the caller reads its leaf
};

/// is_valid(ray). Under SSE, a few vector compares instead of six isfinite branches and more:
/// a sixth of a scene-missing ray's instructions, paid again at each visit of an instance's
/// tree (callgrind).
template <class T>
BVH_ALWAYS_INLINE bool valid_ray(const Ray<T>& ray) {
#if BVH_KERNEL_LEVEL >= BVH_LEVEL_SSE2
    if constexpr (std::is_same_v<T, float>) {
        static_assert(sizeof(Ray<float>) == 8 * sizeof(float), "Ray<float>: origin, direction, tmin, tmax, unpadded");
        float f[8];
        std::memcpy(f, &ray, sizeof f);
        const __m128 a = _mm_loadu_ps(f), b = _mm_loadu_ps(f + 4);  // ox oy oz dx | dy dz tmin tmax
        const __m128 zero = _mm_setzero_ps();
        // x - x is 0 for a finite x and NaN for an infinite or NaN one.
        const int finite = _mm_movemask_ps(_mm_cmpeq_ps(_mm_sub_ps(a, a), zero)) |
                           _mm_movemask_ps(_mm_cmpeq_ps(_mm_sub_ps(b, b), zero)) << 4;
        const int nonzero = _mm_movemask_ps(_mm_cmpneq_ps(a, zero)) | _mm_movemask_ps(_mm_cmpneq_ps(b, zero)) << 4;
        // tmin < tmax also rejects a NaN bound; tmax may be +inf.
        return (finite & 0x3f) == 0x3f && (nonzero & 0x38) != 0 && ray.tmin < ray.tmax;
    } else if constexpr (std::is_same_v<T, double>) {
        static_assert(sizeof(Ray<double>) == 8 * sizeof(double), "Ray<double>: origin, direction, tmin, tmax, unpadded");
        double f[8];
        std::memcpy(f, &ray, sizeof f);
        const __m128d a = _mm_loadu_pd(f), b = _mm_loadu_pd(f + 2), c = _mm_loadu_pd(f + 4);  // ox oy | oz dx | dy dz
        const __m128d zero = _mm_setzero_pd();
        const int finite = _mm_movemask_pd(_mm_cmpeq_pd(_mm_sub_pd(a, a), zero)) |
                           _mm_movemask_pd(_mm_cmpeq_pd(_mm_sub_pd(b, b), zero)) << 2 |
                           _mm_movemask_pd(_mm_cmpeq_pd(_mm_sub_pd(c, c), zero)) << 4;
        const int nonzero = _mm_movemask_pd(_mm_cmpneq_pd(b, zero)) << 2 | _mm_movemask_pd(_mm_cmpneq_pd(c, zero)) << 4;
        return finite == 0x3f && (nonzero & 0x38) != 0 && ray.tmin < ray.tmax;
    }
#endif
    return is_valid(ray);
}

/// The entry points of this kernel set, as static members so that a caller holding the set's
/// type (from with_kernels) reaches all of them. closest_hit and any_hit check the ray
/// themselves (valid_ray): an invalid one hits nothing.
struct Set {
#if BVH_KERNEL_LEVEL == BVH_LEVEL_AVX2
    static constexpr Isa isa = Isa::avx2;
#elif BVH_KERNEL_LEVEL == BVH_LEVEL_SSE2
    static constexpr Isa isa = Isa::sse2;
#else
    static constexpr Isa isa = Isa::scalar;
#endif

    template <class T, int W, class Counters>
    static std::optional<Hit<T>> closest_hit(const WideNode<T, W>* nodes, const TrianglePack<T>* packs,
                                             const Ray<T>& ray, Counters& counters) {
        if (!valid_ray(ray)) return std::nullopt;
        if (BVH_UNLIKELY(ray.tmin < 0))
            return walk<Order::octant>(nodes, RayTest<T, W, true>(ray), PackLeaf<T, W, false>(packs, ray), counters);
        return walk<Order::octant>(nodes, RayTest<T, W, false>(ray), PackLeaf<T, W, false>(packs, ray), counters);
    }

    /// Children in lane order: an occlusion ray stops at any hit, so sorting would buy little.
    template <class T, int W, class Counters>
    static bool any_hit(const WideNode<T, W>* nodes, const TrianglePack<T>* packs, const Ray<T>& ray,
                        Counters& counters) {
        if (!valid_ray(ray)) return false;
        if (BVH_UNLIKELY(ray.tmin < 0))
            return walk<Order::lanes>(nodes, RayTest<T, W, true>(ray), PackLeaf<T, W, true>(packs, ray), counters);
        return walk<Order::lanes>(nodes, RayTest<T, W, false>(ray), PackLeaf<T, W, true>(packs, ray), counters);
    }

    /// The walk for a ray with any leaf callback: `leaf(first, count, tmax)` may lower tmax
    /// (the current one, in and out) to cut off farther boxes, and returns true to stop.
    template <Order order_by, class T, int W, class Leaf, class Counters>
    static void walk_ray(const WideNode<T, W>* nodes, const Ray<T>& ray, Leaf& leaf, Counters& counters) {
        if (ray.tmin < 0)
            walk<order_by>(nodes, RayTest<T, W, true>(ray), LeafByReference<Leaf>{leaf}, counters);
        else
            walk<order_by>(nodes, RayTest<T, W, false>(ray), LeafByReference<Leaf>{leaf}, counters);
    }

    /// The walk for a region: every child whose box overlaps it, in lane order.
    template <class T, int W, class Leaf>
    static void walk_region(const WideNode<T, W>* nodes, const Aabb<T>& region, Leaf& leaf) {
        struct Test {
            NodeRegion<T, W> region;
            BVH_ALWAYS_INLINE unsigned intersect(const WideNode<T, W>& node, vec<T, W>& keys) const {
                keys = splat_as<T, W>(T(0));
                return region.intersect(node);
            }
            T cutoff() const { return std::numeric_limits<T>::infinity(); }
            int octant() const { return 0; }
            T limit() const { return std::numeric_limits<T>::infinity(); }
            void set_limit(T) {}
        } test{NodeRegion<T, W>(region)};
        ::bvh::detail::NoCounters counters;
        walk<Order::lanes>(nodes, test, LeafByReference<Leaf>{leaf}, counters);
    }

    /// The walk for a user's node visitor, box by box: enter(box, key) per used lane, children
    /// visited in the order of their keys (ties: lane order).
    template <class T, int W, class Visitor, class Leaf>
    static void walk_visitor(const WideNode<T, W>* nodes, Visitor& visitor, Leaf& leaf) {
        struct Test {
            Visitor& visitor;
            BVH_ALWAYS_INLINE unsigned intersect(const WideNode<T, W>& node, vec<T, W>& keys) const {
                alignas(64) T key[std::size_t(W)];
                unsigned hits = 0;
                if constexpr (has_enter_wide<Visitor, WideNode<T, W>, T>::value) {
                    for (int lane = 0; lane < W; ++lane) key[lane] = std::numeric_limits<T>::infinity();
                    hits = visitor.enter_wide(node, key) & ((1u << W) - 1);
                } else {
                    for (int lane = 0; lane < W; ++lane) {
                        key[lane] = std::numeric_limits<T>::infinity();
                        if (node.used(lane) && visitor.enter(node.box(lane), key[lane])) hits |= 1u << lane;
                    }
                }
                keys = load_as<T, W>(key);
                return hits;
            }
            T cutoff() const { return visitor.cutoff(); }
            int octant() const { return 0; }
            T limit() const { return std::numeric_limits<T>::infinity(); }
            void set_limit(T) {}
        } test{visitor};
        ::bvh::detail::NoCounters counters;
        walk<Order::keys>(nodes, test, LeafByReference<Leaf>{leaf}, counters);
    }

    /// The box test of one wide node on its own (for tests): the ray prepared as the walk
    /// prepares it, then tmax lowered to `tmax` as a hit would; entry distances into `entry`.
    template <class T, int W>
    static unsigned intersect_node(const Ray<T>& ray, T tmax, const WideNode<T, W>& node, T* entry) {
        const auto test = [&](auto node_ray) {
            if (tmax != ray.tmax) node_ray.set_tmax(tmax);
            vec<T, W> keys;
            const unsigned hits = node_ray.intersect(node, keys);
            store(entry, keys);
            return hits;
        };
        return ray.tmin < 0 ? test(NodeRay<T, W, true>(ray)) : test(NodeRay<T, W, false>(ray));
    }

    /// valid_ray on its own (for tests): is_valid(ray), computed as this set computes it.
    template <class T>
    static bool valid(const Ray<T>& ray) {
        return valid_ray(ray);
    }

    /// The pack test of one lane on its own (for tests): the hit the walk would take from it.
    template <class T>
    static std::optional<Hit<T>> intersect_pack(const Ray<T>& ray, const TrianglePack<T>& pack, int lane) {
        const PackRay<T> pack_ray(ray);
        typename PackRay<T>::Lanes lanes;
        const unsigned candidates = pack_ray.intersect(pack, lanes);
        if (!(candidates >> lane & 1u)) return std::nullopt;
        return pack_ray.hit(pack, lanes, lane, ray.tmax);
    }
};

}  // namespace bvh::detail::BVH_KERNEL_NS
