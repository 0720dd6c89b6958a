#pragma once
/// \file node_pair.hpp
/// The traversal layout of the tree: the two children of an inner node side by side, boxes
/// by axis ("structure of arrays"), with the references that say where each child leads.
/// One aligned 64-byte record per inner node for float: a ray tests both children from a
/// single cache line, and a child's leafness is known before its record is fetched.

#include <cstdint>

#include "bvh/aabb.hpp"

namespace bvh {

/// Where a child leads: a leaf of `count` (>= 1) primitives starting at primitives()[index],
/// or (count == 0) the inner node whose children are pairs[index]. Trivial (ChildRef{} is
/// zero), so that the traversal's stack of 64 entries is not zeroed per ray (64 stores).
struct ChildRef {
    std::uint32_t index;
    std::uint32_t count;
    bool is_leaf() const { return count != 0; }
};

/// Boxes of children 0 and 1 of one inner node. Per axis, lanes are
/// [min of child 0, min of child 1, max of child 0, max of child 1].
template <class T>
struct alignas(64) NodePair {
    T x[4], y[4], z[4];
    ChildRef child[2];

    Aabb<T> box(int c) const { return {{x[c], y[c], z[c]}, {x[2 + c], y[2 + c], z[2 + c]}}; }
    void set(int c, const Aabb<T>& box, ChildRef ref) {
        x[c] = box.min.x, y[c] = box.min.y, z[c] = box.min.z;
        x[2 + c] = box.max.x, y[2 + c] = box.max.y, z[2 + c] = box.max.z;
        child[c] = ref;
    }
};

static_assert(sizeof(NodePair<float>) == 64, "a float node pair fills one cache line");

}  // namespace bvh
