#pragma once
/// \file split/build_kernels.hpp
/// The builder's kernel sets, as the traversal's (kernels.hpp): detail/build_kernels.inl
/// compiled once per instruction set, as bvh::detail::{scalar, sse2, avx2}::BuildSet, the AVX2
/// one under a target pragma when the compiler's flags lack AVX2. The bounds pass, the binning
/// and its plane search, and the small nodes' sorts and sweeps run in the kernel set of the
/// build (SplitTask::options.isa, resolved by the builder): a program compiled for baseline
/// x86-64 builds with AVX2 on a CPU that has it. Helpers the kernels call (LaneBox, SahNode,
/// block_partition, the types below) are defined outside them and inlined into each. Every set builds the same tree,
/// bit for bit.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "bvh/aabb.hpp"
#include "bvh/platform.hpp"
#include "bvh/split/block_partition.hpp"
#include "bvh/split/lane_box.hpp"
#include "bvh/split/sah.hpp"
#include "bvh/split/split.hpp"

#if BVH_HAVE_SSE2_KERNELS || BVH_HAVE_AVX2_KERNELS
#include <immintrin.h>
#endif

namespace bvh::detail {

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

/// The binned SAH's best plane: the cost grows with the weighted child area, so that is
/// compared, and divided once.
struct BinnedBest {
    double weighted = std::numeric_limits<double>::infinity();
    int axis = -1;
    std::size_t bin = 0;  ///< the left side holds bins 0..bin
};

/// The sweep's best cut so far (as BinnedBest).
struct SweepBest {
    double weighted = std::numeric_limits<double>::infinity();
    int axis = -1;
    std::size_t count = 0;  ///< primitives left of the cut
};

template <class T>
using SortableBits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;

/// The bits of `x` as an unsigned integer that orders like x (-0 just below +0).
template <class T>
BVH_ALWAYS_INLINE SortableBits<T> sortable_bits(T x) {
    SortableBits<T> bits;
    std::memcpy(&bits, &x, sizeof bits);
    constexpr SortableBits<T> sign = SortableBits<T>(1) << (8 * sizeof(T) - 1);
    return (bits & sign) ? SortableBits<T>(~bits) : SortableBits<T>(bits | sign);
}

/// A sort key of the sweep and the position of its primitive.
template <class T>
struct SweepKey {
    SortableBits<T> key;
    std::uint32_t position;
};

/// The binned partition's side of a primitive: true (left) when its bin on `axis` is at most
/// `last_left`. The bin as BuildSet::bin computes it: clamped on both sides before the
/// conversion, which keeps it in range: NaN (from a tiny extent whose scale overflowed) goes to
/// the last bin, and a centroid outside the node's centroid box (a user policy's wrong child
/// boxes) to the nearest end bin.
template <class T, std::size_t B>
struct BinSide {
    T origin, scale;
    int axis;
    std::size_t last_left;
    BVH_ALWAYS_INLINE bool operator()(const PrimitiveRef<T>& ref) const {
        const T position = (ref.centroid[axis] - origin) * scale;
        const T below_last = position < T(B - 1) ? position : T(B - 1);
        return std::size_t(below_last > T(0) ? below_last : T(0)) <= last_left;
    }
};

// The sweeps' views of primitives in sorted order. Types, not lambdas, defined here: a kernel
// inlines them under its own target (a lambda written in a kernel would carry the kernel's
// target and could not be inlined back into code outside it).

/// Box of the i-th in order, with `order` holding indices into refs.
template <class T>
struct IndexedBounds {
    const PrimitiveRef<T>* refs;
    const std::uint32_t* order;
    BVH_ALWAYS_INLINE const Aabb<T>& operator()(std::size_t i) const { return refs[order[i]].bounds; }
};

/// Box of the i-th in order, with `order` holding sort keys and positions.
template <class T>
struct KeyedBounds {
    const PrimitiveRef<T>* refs;
    const SweepKey<T>* order;
    BVH_ALWAYS_INLINE const Aabb<T>& operator()(std::size_t i) const { return refs[order[i].position].bounds; }
};

}  // namespace bvh::detail

#define BVH_BUILD_KERNEL_LEVEL BVH_LEVEL_SCALAR
namespace bvh::detail::scalar {
#include "bvh/detail/build_kernels.inl"
}
#undef BVH_BUILD_KERNEL_LEVEL

#if BVH_HAVE_SSE2_KERNELS
#define BVH_BUILD_KERNEL_LEVEL BVH_LEVEL_SSE2
namespace bvh::detail::sse2 {
#include "bvh/detail/build_kernels.inl"
}
#undef BVH_BUILD_KERNEL_LEVEL
#endif

#if BVH_HAVE_AVX2_KERNELS
BVH_BEGIN_AVX2_TARGET
#define BVH_BUILD_KERNEL_LEVEL BVH_LEVEL_AVX2
namespace bvh::detail::avx2 {
#include "bvh/detail/build_kernels.inl"
}
#undef BVH_BUILD_KERNEL_LEVEL
BVH_END_AVX2_TARGET
#endif

namespace bvh::detail {

/// Calls f(BuildSet{}) with the build kernels of `isa` (Isa::automatic: the best available),
/// which must be available (isa_available). Once per node or pass, never per primitive.
template <class F>
BVH_ALWAYS_INLINE decltype(auto) with_build_kernels(Isa isa, F&& f) {
    switch (isa == Isa::automatic ? resolve_isa(isa) : isa) {
#if BVH_HAVE_AVX2_KERNELS
        case Isa::avx2:
            return f(avx2::BuildSet{});
#endif
#if BVH_HAVE_SSE2_KERNELS
        case Isa::sse2:
            return f(sse2::BuildSet{});
#endif
        default:
            return f(scalar::BuildSet{});
    }
}

}  // namespace bvh::detail
