#pragma once
/// \file node.hpp
/// The node of the tree: a box and two indices, 32 bytes for float.

#include <cstdint>

#include "bvh/aabb.hpp"

namespace bvh {

/// A leaf holds primitives()[index, index + count); an inner node (count == 0) has its
/// children at nodes()[index] and nodes()[index + 1], so one index serves both.
template <class T>
struct BvhNode {
    Aabb<T> bounds;
    std::uint32_t index = 0;
    std::uint32_t count = 0;
    bool is_leaf() const { return count != 0; }
};

static_assert(sizeof(BvhNode<float>) == 32, "a float node is 32 bytes: two per cache line");

}  // namespace bvh
