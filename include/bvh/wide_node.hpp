#pragma once
/// \file wide_node.hpp
/// The node of the traversal layout: the boxes of up to W children side by side, plane by
/// plane ("structure of arrays"), so that one SIMD pass tests all of them, with where each
/// child leads and the order in which a ray of each direction octant should visit them.

#include <cstddef>
#include <cstdint>
#include <limits>

#include "bvh/aabb.hpp"

namespace bvh {

/// Up to W (2, 4 or 8) children of one node of the traversal layout. Per axis, lo_* and hi_*
/// hold the children's box planes lane by lane; an unused lane holds the empty box (+inf,
/// -inf), which no ray enters. 256 bytes for float and W = 8, four cache lines, like
/// Embree's BVH8 nodes.
template <class T, int W>
struct alignas(64) WideNode {
    static_assert(W == 2 || W == 4 || W == 8, "wide nodes have 2, 4 or 8 children");
    static constexpr int width = W;
    /// Bits per octant of an order entry in meta (lanes 0..W-1).
    static constexpr int order_bits = W == 8 ? 3 : W == 4 ? 2 : 1;
    /// Leaf counts live in the top byte of meta: leaves hold at most this many primitives.
    static constexpr std::uint32_t max_leaf_count = 255;
    static constexpr std::size_t lanes = std::size_t(W);

    T lo_x[lanes], hi_x[lanes], lo_y[lanes], hi_y[lanes], lo_z[lanes], hi_z[lanes];
    /// Inner child: index of its node. Leaf child: its first entry in the leaf storage (a
    /// triangle pack, or a primitive in leaf order).
    std::uint32_t index[lanes];
    /// Bits 0..23: for each ray octant o (bit a set: direction negative along axis a), the
    /// lane of the child that comes (lane)-th in that octant's near-to-far order, order_bits
    /// per octant (entry of lane i at bits [order_bits * o, order_bits * (o + 1)) of meta[i]).
    /// Bits 24..31: the number of primitives of a leaf child, 0 for an inner or unused lane.
    std::uint32_t meta[lanes];

    static constexpr std::uint32_t count_of(std::uint32_t meta_word) { return meta_word >> 24; }
    std::uint32_t count(int lane) const { return count_of(meta[lane]); }
    bool is_leaf(int lane) const { return count(lane) != 0; }
    /// Lane of the child that is `position`-th in octant `octant`'s order.
    int ordered_lane(int octant, int position) const {
        return int(meta[position] >> (order_bits * octant)) & (W - 1);
    }

    Aabb<T> box(int lane) const {
        return {{lo_x[lane], lo_y[lane], lo_z[lane]}, {hi_x[lane], hi_y[lane], hi_z[lane]}};
    }
    bool used(int lane) const { return lo_x[lane] <= hi_x[lane]; }
    void set_box(int lane, const Aabb<T>& b) {
        lo_x[lane] = b.min.x, lo_y[lane] = b.min.y, lo_z[lane] = b.min.z;
        hi_x[lane] = b.max.x, hi_y[lane] = b.max.y, hi_z[lane] = b.max.z;
    }
    /// Every lane unused: empty boxes, no children, the identity order.
    void clear() {
        for (int lane = 0; lane < W; ++lane) {
            set_box(lane, Aabb<T>{});
            index[lane] = 0;
            meta[lane] = 0;
        }
    }
    /// Byte offset of the planes of `axis` (0, 1, 2), the max planes when `upper`.
    static constexpr std::size_t plane_offset(int axis, bool upper) {
        return (2 * std::size_t(axis) + (upper ? 1 : 0)) * W * sizeof(T);
    }
};

static_assert(sizeof(WideNode<float, 8>) == 256, "an 8-wide float node fills four cache lines");
static_assert(sizeof(WideNode<float, 4>) == 128, "a 4-wide float node fills two cache lines");
static_assert(sizeof(WideNode<float, 2>) == 64, "a binary float node fills one cache line");

}  // namespace bvh
