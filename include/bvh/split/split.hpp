#pragma once
/// \file split/split.hpp
/// The split policy interface: what the builder hands a policy and what it gets back.
///
/// A split policy is a copyable type with
///   template <class T> std::optional<Split<T>> operator()(SplitTask<T>& task) const;
/// It looks at the primitives of one node and either names a split or returns
/// std::nullopt for "make this node a leaf". The builder owns everything else: recursion,
/// the MaxLeafTriangles cap (a leaf request for a larger node is overruled), the depth
/// bound, and the fallback when a split would leave a side empty. A policy may reorder
/// [task.begin, task.end) freely, e.g. to sort or select a median.
///
/// A whole policy can be as short as this (alternate the axis with the depth):
///   struct AlternatingSplit {
///       template <class T> std::optional<Split<T>> operator()(SplitTask<T>& task) const {
///           if (task.size() <= task.max_leaf_size) return std::nullopt;
///           const int axis = int(task.depth % 3);
///           return Split<T>{axis, task.centroid_bounds.center()[axis]};
///       }
///   };

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <type_traits>

#include "bvh/aabb.hpp"
#include "bvh/build_options.hpp"

namespace bvh {

/// True for the library's own policies, whose results the builder takes as they are. What any
/// other policy returns is checked: a plane's axis must be 0, 1 or 2 (else std::invalid_argument
/// naming it), the children's boxes it hands back are recomputed, and after the build the
/// references must still be a permutation of the input (else std::invalid_argument) and every
/// box of the tree is recomputed from the primitives. A user policy can make a tree slow, but
/// never wrong.
template <class Policy>
struct is_trusted_policy : std::false_type {};
template <class Policy>
inline constexpr bool is_trusted_policy_v = is_trusted_policy<Policy>::value;

/// True for policies that use SplitTask::executor (the binned SAH). Only they are handed the
/// largest nodes of a parallel build with the workers; for the others those nodes are tasks of
/// one worker each, as all nodes are. Specialise it for a policy of your own that uses it.
template <class Policy>
struct uses_split_executor : std::false_type {};
template <class Policy>
inline constexpr bool uses_split_executor_v = uses_split_executor<Policy>::value;

/// What the builder knows of one primitive: its box, its centroid, its input index.
template <class T>
struct PrimitiveRef {
    Aabb<T> bounds;
    Vec3<T> centroid;
    std::uint32_t index;
};

/// One node to split: its primitives [begin, end), their boxes' union and their centroids'
/// box, the node's depth (root = 0), the leaf cap, the build options (SAH costs) and how
/// many primitives a leaf tests at once (4 for triangles, which are tested four at a time in
/// SIMD lanes; 1 otherwise): the SAH counts a leaf's cost in such blocks. The builder hands
/// over options.isa resolved: the kernel set of the tree, which the library's policies build with.
/// `executor`, when set, offers the build's workers for this node's passes over its primitives
/// (Executor::run, not reentrant: only from the policy's own thread): the builder sets it for
/// the largest nodes of a parallel build, while the other workers would wait, if the policy
/// says it uses it (uses_split_executor). The binned SAH bins and partitions on it; the tree
/// must not depend on it.
template <class T>
struct SplitTask {
    PrimitiveRef<T>* begin;
    PrimitiveRef<T>* end;
    Aabb<T> bounds;
    Aabb<T> centroid_bounds;
    std::size_t depth;
    std::size_t max_leaf_size;
    const BuildOptions& options;
    std::size_t leaf_block = 1;
    Executor* executor = nullptr;

    std::size_t size() const { return std::size_t(end - begin); }
};

/// The box and the centroid box of one child of a split.
template <class T>
struct ChildBounds {
    Aabb<T> bounds;
    Aabb<T> centroid_bounds;
};

/// A split: primitives whose centroid[axis] < position go left, the others right. A policy
/// that has already ordered the primitives (left ones first) sets left_count instead, and the
/// builder then takes the first left_count primitives as the left child.
template <class T>
struct Split {
    int axis = 0;
    T position = 0;
    std::size_t left_count = 0;  ///< 0: partition by (axis, position)
    /// Optional, with left_count: the exact boxes of the left and the right child, for a policy
    /// that has them anyway (the binned SAH does). The builder then skips its own pass over
    /// each child's primitives. Policies that leave it empty lose nothing.
    std::optional<std::array<ChildBounds<T>, 2>> children = std::nullopt;
};

}  // namespace bvh
