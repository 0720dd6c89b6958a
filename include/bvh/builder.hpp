#pragma once
/// \file builder.hpp
/// Top-down construction: asks the split policy for each node's split, enforces the leaf cap
/// and the depth bound, falls back to a median split, and builds large subtrees in parallel
/// without changing the result.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "bvh/build_options.hpp"
#include "bvh/huge_pages.hpp"
#include "bvh/node.hpp"
#include "bvh/parallel.hpp"
#include "bvh/split/lane_box.hpp"
#include "bvh/split/split.hpp"

namespace bvh::detail {

/// Levels of halving needed before `count` primitives fit in leaves of `max_leaf_size`.
constexpr std::size_t levels_to_leaves(std::size_t count, std::size_t max_leaf_size) {
    std::size_t levels = 0;
    for (std::size_t capacity = max_leaf_size; capacity < count; capacity *= 2) ++levels;
    return levels;
}

template <class T, class Policy, std::size_t MaxLeafSize>
class Builder {
public:
    using Ref = PrimitiveRef<T>;
    using Node = BvhNode<T>;

    /// Reorders `refs` into leaf order and returns the nodes, root first.
    static std::vector<Node> build(std::vector<Ref>& refs, const BuildOptions& options, const Policy& policy) {
        std::vector<Node> nodes;
        if (refs.empty()) return nodes;
        Builder builder(refs, options, policy);
        reserve_huge(nodes, expected_nodes(refs.size()));
        nodes.emplace_back();
        builder.build_node(nodes, 0, 0, refs.size(), 0, builder.root_bounds());
        // An exact copy, also on huge pages (the caller's shrink_to_fit then has nothing to do).
        std::vector<Node> exact;
        reserve_huge(exact, nodes.size());
        exact.insert(exact.end(), nodes.begin(), nodes.end());
        return exact;
    }

private:
    /// Leaves average about half the cap (SAH stops early): reserve for that, within the
    /// 2n - 1 nodes of a tree of single-primitive leaves.
    static std::size_t expected_nodes(std::size_t count) {
        return std::min(2 * count - 1, 4 * (count / MaxLeafSize) + 1);
    }

    Builder(std::vector<Ref>& refs, const BuildOptions& options, const Policy& policy)
        : refs_(refs), options_(options), policy_(policy) {
        spare_threads_ = resolve_threads(options.threads) - 1;
        // The invariant depth + levels_to_leaves(count) <= max_depth holds at the root and is
        // kept by every split, so no leaf is deeper than max_depth (<= 64, the traversal stack).
        max_depth_ = std::clamp<std::size_t>(options.max_depth, levels_to_leaves(refs.size(), MaxLeafSize), 64);
    }

    /// Box and centroid box of all refs; in parallel chunks (unions do not depend on the order).
    ChildBounds<T> root_bounds() const {
        LaneBox<T> lane_bounds, lane_centroids;
        std::mutex merge;
        for_each_chunk(refs_.size(), spare_threads_.load() + 1, std::size_t(1) << 16, [&](std::size_t begin, std::size_t end) {
            const ChildBounds<T> chunk = bounds_of(begin, end);
            const std::lock_guard<std::mutex> lock(merge);
            lane_bounds.extend(LaneBox<T>(chunk.bounds));
            lane_centroids.extend(LaneBox<T>(chunk.centroid_bounds));
        });
        return {lane_bounds.aabb(), lane_centroids.aabb()};
    }

    /// Box and centroid box of refs_[begin, end).
    ChildBounds<T> bounds_of(std::size_t begin, std::size_t end) const {
        LaneBox<T> lane_bounds, lane_centroids;
        for (std::size_t i = begin; i < end; ++i) {
            lane_bounds.extend(LaneBox<T>(refs_[i].bounds));
            lane_centroids.extend(LaneBox<T>(refs_[i].centroid));
        }
        return {lane_bounds.aabb(), lane_centroids.aabb()};
    }

    /// Builds the subtree of refs_[begin, end), whose boxes are `boxes`, into nodes[node].
    void build_node(std::vector<Node>& nodes, std::uint32_t node, std::size_t begin, std::size_t end,
                    std::size_t depth, const ChildBounds<T>& boxes) {
        const Aabb<T>& bounds = boxes.bounds;
        const Aabb<T>& centroid_bounds = boxes.centroid_bounds;
        nodes[node].bounds = bounds;
        const std::size_t count = end - begin;
        const auto make_leaf = [&] {
            nodes[node].index = std::uint32_t(begin);
            nodes[node].count = std::uint32_t(count);
        };
        if (count == 1) return make_leaf();

        std::size_t left_count = 0;
        std::optional<std::array<ChildBounds<T>, 2>> children;
        const bool at_depth_limit = depth + levels_to_leaves(count, MaxLeafSize) >= max_depth_;
        if (at_depth_limit) {
            if (count <= MaxLeafSize) return make_leaf();
        } else {
            SplitTask<T> task{refs_.data() + begin, refs_.data() + end, bounds, centroid_bounds,
                              depth,                MaxLeafSize,         options_};
            auto split = policy_(task);
            if (split) {
                if (split->left_count) {
                    left_count = split->left_count;
                    children = split->children;
                } else {
                    left_count = partition(begin, end, *split);
                }
            }
            if (left_count == 0 || left_count >= count) {
                left_count = 0;
                if (count <= MaxLeafSize) return make_leaf();  // no usable split, and a leaf is allowed
            }
        }
        if (left_count == 0) {
            left_count = median_split(begin, end, centroid_bounds);
            children.reset();
        }
        const std::size_t middle = begin + left_count;
        if (!children) children = {{bounds_of(begin, middle), bounds_of(middle, end)}};

        const auto first_child = std::uint32_t(nodes.size());
        nodes[node].index = first_child;
        nodes[node].count = 0;
        nodes.emplace_back();
        nodes.emplace_back();
        if (end - middle >= options_.parallel_threshold && acquire_thread()) {
            build_in_parallel(nodes, first_child, begin, middle, end, depth + 1, *children);
        } else {
            const ChildBounds<T> right = (*children)[1];  // build_node may reuse `children`'s storage
            build_node(nodes, first_child, begin, middle, depth + 1, (*children)[0]);
            build_node(nodes, first_child + 1, middle, end, depth + 1, right);
        }
    }

    /// Builds the right subtree on another thread into nodes of its own, then appends them
    /// after the left subtree's: the same depth-first layout as the serial build.
    void build_in_parallel(std::vector<Node>& nodes, std::uint32_t left, std::size_t begin, std::size_t middle,
                           std::size_t end, std::size_t depth, const std::array<ChildBounds<T>, 2>& children) {
        std::vector<Node> right_nodes;
        reserve_huge(right_nodes, expected_nodes(end - middle));
        right_nodes.emplace_back();
        std::exception_ptr failure;
        std::thread worker([&] {
            try {
                build_node(right_nodes, 0, middle, end, depth, children[1]);
            } catch (...) {
                failure = std::current_exception();
            }
            spare_threads_.fetch_add(1);
        });
        try {
            build_node(nodes, left, begin, middle, depth, children[0]);
        } catch (...) {
            worker.join();
            throw;
        }
        worker.join();
        if (failure) std::rethrow_exception(failure);
        const auto base = std::uint32_t(nodes.size());
        const auto relocate = [base](Node n) {
            if (!n.is_leaf()) n.index = base + n.index - 1;  // local index 0 is the subtree root
            return n;
        };
        nodes[left + 1] = relocate(right_nodes[0]);
        for (std::size_t i = 1; i < right_nodes.size(); ++i) nodes.push_back(relocate(right_nodes[i]));
    }

    bool acquire_thread() {
        std::size_t spare = spare_threads_.load();
        while (spare > 0)
            if (spare_threads_.compare_exchange_weak(spare, spare - 1)) return true;
        return false;
    }

    std::size_t partition(std::size_t begin, std::size_t end, const Split<T>& split) {
        const auto* middle = std::partition(refs_.data() + begin, refs_.data() + end, [&](const Ref& ref) {
            return ref.centroid[split.axis] < split.position;
        });
        return std::size_t(middle - (refs_.data() + begin));
    }

    /// Half of the primitives each side along the longest centroid axis; by input index when
    /// all centroids coincide. Always leaves both sides non-empty (count >= 2).
    std::size_t median_split(std::size_t begin, std::size_t end, const Aabb<T>& centroid_bounds) {
        const int axis = centroid_bounds.largest_axis();
        Ref* first = refs_.data() + begin;
        Ref* middle = first + (end - begin) / 2;
        std::nth_element(first, middle, refs_.data() + end, [axis](const Ref& a, const Ref& b) {
            return a.centroid[axis] < b.centroid[axis] || (a.centroid[axis] == b.centroid[axis] && a.index < b.index);
        });
        return (end - begin) / 2;
    }

    std::vector<Ref>& refs_;
    const BuildOptions& options_;
    const Policy& policy_;
    std::atomic<std::size_t> spare_threads_{0};
    std::size_t max_depth_ = 64;
};

}  // namespace bvh::detail
