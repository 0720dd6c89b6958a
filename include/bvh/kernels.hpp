#pragma once
/// \file kernels.hpp
/// The traversal's kernel sets (see platform.hpp): detail/kernels.inl compiled once per
/// instruction set, each in its own namespace bvh::detail::{scalar, sse2, avx2}. The AVX2
/// set is compiled under a target pragma when the compiler's flags do not include AVX2, so
/// that a baseline build can still run it on a CPU that has it.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <new>
#include <optional>
#include <type_traits>

#include "bvh/aabb.hpp"
#include "bvh/hit.hpp"
#include "bvh/platform.hpp"
#include "bvh/ray.hpp"
#include "bvh/ray_box.hpp"
#include "bvh/triangle_pack.hpp"
#include "bvh/watertight.hpp"
#include "bvh/wide_node.hpp"

#if BVH_HAVE_SSE2_KERNELS || BVH_HAVE_AVX2_KERNELS
#include <immintrin.h>
#endif

namespace bvh::detail {

/// Work counters of the walk, compiled out (NoCounters) unless a debug query asks for them
/// (debug/traversal_cost.hpp): node(boxes) per traversal node visited, leaf(primitives) per
/// leaf reached.
struct NoCounters {
    static constexpr bool enabled = false;
    void node(unsigned /*boxes*/) {}
    void leaf(unsigned /*primitives*/) {}
};

/// The order in which the walk visits the children a node test entered.
enum class Order {
    octant,  ///< the node's precomputed near-to-far order for the ray's octant (closest hit)
    lanes,   ///< lane order (occlusion and region queries, where the order buys little)
    keys,    ///< ascending keys (entry distances for rays), ties in lane order
};

/// Node visitors may test all lanes of a traversal node at once.
template <class V, class Node, class T, class = void>
struct has_enter_wide : std::false_type {};
template <class V, class Node, class T>
struct has_enter_wide<V, Node, T,
                      std::void_t<decltype(std::declval<V&>().enter_wide(std::declval<const Node&>(), std::declval<T*>()))>>
    : std::true_type {};

}  // namespace bvh::detail

#define BVH_KERNEL_LEVEL BVH_LEVEL_SCALAR
#define BVH_KERNEL_NS scalar
#include "bvh/detail/kernels.inl"
#undef BVH_KERNEL_NS
#undef BVH_KERNEL_LEVEL

#if BVH_HAVE_SSE2_KERNELS
#define BVH_KERNEL_LEVEL BVH_LEVEL_SSE2
#define BVH_KERNEL_NS sse2
#include "bvh/detail/kernels.inl"
#undef BVH_KERNEL_NS
#undef BVH_KERNEL_LEVEL
#endif

#if BVH_HAVE_AVX2_KERNELS
BVH_BEGIN_AVX2_TARGET
#define BVH_KERNEL_LEVEL BVH_LEVEL_AVX2
#define BVH_KERNEL_NS avx2
#include "bvh/detail/kernels.inl"
#undef BVH_KERNEL_NS
#undef BVH_KERNEL_LEVEL
BVH_END_AVX2_TARGET
// Checked here, outside the AVX2 functions: the layouts must be the ones those functions use.
static_assert(alignof(bvh::detail::avx2::NodeRay<float, 8, false>) == 32 && alignof(bvh::detail::avx2::PackRay<float>) == 32,
              "AVX2 kernel types must keep their 32-byte alignment in baseline code");
#endif

namespace bvh::detail {

/// Calls f(Set{}) for every kernel set this program has and this CPU runs, scalar first.
template <class F>
void for_each_kernel_set(F&& f) {
    f(scalar::Set{});
#if BVH_HAVE_SSE2_KERNELS
    f(sse2::Set{});
#endif
#if BVH_HAVE_AVX2_KERNELS
    if (isa_available(Isa::avx2)) f(avx2::Set{});
#endif
}

/// Calls f(Set{}) with the entry points (a `Set` struct of static members) of kernel set
/// `isa`, which must be resolved and compiled in (isa_available). One switch per query on a
/// value fixed when the tree was built: a branch that always goes the same way.
template <class F>
BVH_ALWAYS_INLINE decltype(auto) with_kernels(Isa isa, F&& f) {
    switch (isa) {
#if BVH_HAVE_AVX2_KERNELS
        case Isa::avx2: return f(avx2::Set{});
#endif
#if BVH_HAVE_SSE2_KERNELS
        case Isa::sse2: return f(sse2::Set{});
#endif
        default: return f(scalar::Set{});
    }
}

}  // namespace bvh::detail
