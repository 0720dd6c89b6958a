#pragma once
/// \file builder.hpp
/// Top-down construction: asks the split policy for each node's split, enforces the leaf cap
/// and the depth bound, falls back to a median split, and builds large subtrees in parallel
/// without changing the result.

#include <algorithm>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "bvh/build_options.hpp"
#include "bvh/error.hpp"
#include "bvh/executor.hpp"
#include "bvh/huge_pages.hpp"
#include "bvh/node.hpp"
#include "bvh/parallel.hpp"
#include "bvh/split/block_partition.hpp"
#include "bvh/split/build_kernels.hpp"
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

    /// Reorders `refs` into leaf order and returns the nodes, root first, built on the workers
    /// of `executor`. `leaf_block`: primitives a leaf tests at once (SplitTask::leaf_block).
    static std::vector<Node> build(HugePageVector<Ref>& refs, const BuildOptions& options, const Policy& policy,
                                   Executor& executor, std::size_t leaf_block = 1) {
        if (refs.empty()) return {};
        Builder builder(refs, options, policy, leaf_block);
        const ChildBounds<T> root = builder.root_bounds(executor);
        if (executor.size() > 1 && refs.size() >= 2 * std::max<std::size_t>(options.parallel_threshold, 1))
            return builder.build_parallel(executor, root);
        std::vector<Node> nodes;
        reserve_huge(nodes, expected_nodes(refs.size()));
        nodes.emplace_back();
        builder.build_node(nodes, 0, 0, refs.size(), 0, root);
        // Not copied to an exact fit: a copy cost a cold bunny build 390 page faults, while the
        // reserve's untouched tail occupies address space only.
        return nodes;
    }

private:
    /// Leaves average about half the cap (SAH stops early): reserve for that, within the
    /// 2n - 1 nodes of a tree of single-primitive leaves.
    static std::size_t expected_nodes(std::size_t count) {
        return std::min(2 * count - 1, 4 * (count / MaxLeafSize) + 1);
    }

    Builder(HugePageVector<Ref>& refs, const BuildOptions& options, const Policy& policy, std::size_t leaf_block)
        : refs_(refs), options_(options), policy_(policy), leaf_block_(leaf_block) {
        // The policies (SplitTask::options) and bounds_of run the kernel set this names.
        options_.isa = resolve_isa(options.isa);
        // The invariant depth + levels_to_leaves(count) <= max_depth holds at the root and is
        // kept by every split, so no leaf is deeper than max_depth (<= 64, the traversal stack).
        max_depth_ = std::clamp<std::size_t>(options.max_depth, levels_to_leaves(refs.size(), MaxLeafSize), 64);
    }

    /// Box and centroid box of all refs; in parallel chunks (unions do not depend on the order).
    ChildBounds<T> root_bounds(Executor& executor) const {
        LaneBox<T> lane_bounds, lane_centroids;
        std::mutex merge;
        for_each_chunk(executor, refs_.size(), std::size_t(1) << 16, [&](std::size_t begin, std::size_t end) {
            const ChildBounds<T> chunk = bounds_of(begin, end);
            const std::lock_guard<std::mutex> lock(merge);
            lane_bounds.extend(LaneBox<T>(chunk.bounds));
            lane_centroids.extend(LaneBox<T>(chunk.centroid_bounds));
        });
        return {lane_bounds.aabb(), lane_centroids.aabb()};
    }

    /// Box and centroid box of refs_[begin, end).
    ChildBounds<T> bounds_of(std::size_t begin, std::size_t end) const {
        return with_build_kernels(options_.isa, [&](auto set) {
            return decltype(set)::bounds(refs_.data() + begin, refs_.data() + end);
        });
    }

    /// How a node is split: the left child's size (0 = make it a leaf) and both children's boxes.
    struct Decision {
        std::size_t left_count = 0;
        std::array<ChildBounds<T>, 2> children;
    };

    /// Asks the policy, enforces the leaf cap and the depth bound, falls back to the median;
    /// reorders refs_[begin, end) so that the left child comes first. `executor`: the workers
    /// the policy may use (SplitTask::executor).
    Decision decide(std::size_t begin, std::size_t end, std::size_t depth, const ChildBounds<T>& boxes,
                    Executor* executor = nullptr) {
        const std::size_t count = end - begin;
        Decision decision;
        if (count == 1) return decision;
        std::size_t left_count = 0;
        std::optional<std::array<ChildBounds<T>, 2>> children;
        const bool at_depth_limit = depth + levels_to_leaves(count, MaxLeafSize) >= max_depth_;
        if (at_depth_limit) {
            if (count <= MaxLeafSize) return decision;
        } else {
            SplitTask<T> task{refs_.data() + begin,
                              refs_.data() + end,
                              boxes.bounds,
                              boxes.centroid_bounds,
                              depth,
                              MaxLeafSize,
                              options_,
                              leaf_block_,
                              executor};
            auto split = policy_(task);
            if (split) {
                if (split->left_count) {
                    left_count = split->left_count;
                    // A user policy's boxes are not trusted: recomputed below (children unset).
                    if constexpr (is_trusted_policy_v<Policy>) children = split->children;
                } else {
                    if constexpr (!is_trusted_policy_v<Policy>) check_axis(split->axis);
                    left_count = partition(begin, end, *split, children);
                }
            }
            if (left_count == 0 || left_count >= count) {
                left_count = 0;
                if (count <= MaxLeafSize) return decision;  // no usable split, and a leaf is allowed
            }
        }
        if (left_count == 0) {
            left_count = median_split(begin, end, boxes.centroid_bounds);
            children.reset();
        }
        decision.left_count = left_count;
        decision.children = children ? *children
                                     : std::array<ChildBounds<T>, 2>{bounds_of(begin, begin + left_count),
                                                                     bounds_of(begin + left_count, end)};
        return decision;
    }

    /// Builds the subtree of refs_[begin, end), whose boxes are `boxes`, into nodes[node],
    /// depth first: a node's two children are appended, then the left subtree, then the right.
    template <class Nodes>
    void build_node(Nodes& nodes, std::uint32_t node, std::size_t begin, std::size_t end,
                    std::size_t depth, const ChildBounds<T>& boxes) {
        nodes[node].bounds = boxes.bounds;
        const Decision decision = decide(begin, end, depth, boxes);
        if (decision.left_count == 0) {
            nodes[node].index = std::uint32_t(begin);
            nodes[node].count = std::uint32_t(end - begin);
            return;
        }
        const auto first_child = std::uint32_t(nodes.size());
        nodes[node].index = first_child;
        nodes[node].count = 0;
        nodes.emplace_back();
        nodes.emplace_back();
        const std::size_t middle = begin + decision.left_count;
        build_node(nodes, first_child, begin, middle, depth + 1, decision.children[0]);
        build_node(nodes, first_child + 1, middle, end, depth + 1, decision.children[1]);
    }

    // ---- Parallel build -----------------------------------------------------------------
    // Nodes of at least `cut` primitives ("top" nodes) are split as tasks of their own; smaller
    // ones are built whole, as subtree tasks, into the arena of the worker that took them.
    // Workers always take the largest pending task (top nodes first, then the subtrees longest
    // first), so no worker waits on another until the last subtrees. The nodes are then laid
    // out exactly as the serial build lays them out, so the tree does not depend on the threads.

    struct TopNode {
        Aabb<T> bounds;
        std::size_t begin = 0, end = 0;
        std::uint32_t left = 0;      ///< inner top node: children in top_ (right = left + 1)
        bool is_leaf = false;        ///< a top node may be a leaf (depth bound, policy)
        bool is_subtree = false;     ///< built whole, into arenas_[worker][offset, offset + size)
        std::size_t worker = 0, offset = 0, size = 0;
    };
    struct Task {
        std::uint32_t top;
        std::size_t depth;
        ChildBounds<T> boxes;
    };

    /// The workers need not run at once: one that finds nothing to do while others are busy
    /// waits, but a worker alone takes every task in turn.
    std::vector<Node> build_parallel(Executor& executor, const ChildBounds<T>& root) {
        const std::size_t threads = executor.size();
        const std::size_t n = refs_.size();
        cut_ = std::max({options_.parallel_threshold, n / (8 * threads), std::size_t(2)});
        top_.reserve(64);
        top_.push_back({root.bounds, 0, n});
        pending_.push_back({0, 0, root});
        busy_ = 0;
        arenas_.resize(threads);
        // Reserved here, not by the workers: a buffer a worker allocates comes from its own
        // malloc arena, which glibc often hands back to the kernel when it is freed, and the
        // next build then faults the memory in again, page by page.
        for (HugePageVector<Node>& arena : arenas_) arena.reserve(expected_nodes(n));
        // While fewer nodes are pending than there are workers, the largest is split by all of
        // them (through a policy that can use them), not by one while the others wait: at the
        // root, one worker's split would be a tenth of a two-thread build.
        while (uses_split_executor_v<Policy> && !pending_.empty() && pending_.size() < threads) {
            const auto largest = std::max_element(pending_.begin(), pending_.end(), [&](const Task& a, const Task& b) {
                return size_of(a) < size_of(b);
            });
            if (size_of(*largest) < cut_) break;
            const Task task = *largest;
            *largest = pending_.back();
            pending_.pop_back();
            run_task(0, task, &executor);
        }
#if BVH_EXCEPTIONS
        std::vector<std::exception_ptr> failures(threads);
        const auto work = [&](std::size_t worker) {
            try {
                run_tasks(worker);
            } catch (...) {
                failures[worker] = std::current_exception();
                const std::lock_guard<std::mutex> lock(mutex_);
                failed_ = true;
                wake_.notify_all();
            }
        };
        executor.run(work);
        for (auto& failure : failures)
            if (failure) std::rethrow_exception(failure);
#else
        executor.run([&](std::size_t worker) { run_tasks(worker); });  // a failure aborts (error.hpp)
#endif
        return assemble(executor);
    }

    void run_tasks(std::size_t worker) {
        for (;;) {
            Task task{};
            {
                std::unique_lock<std::mutex> lock(mutex_);
                wake_.wait(lock, [&] { return failed_ || !pending_.empty() || busy_ == 0; });
                if (failed_ || pending_.empty()) return;  // failed, or nothing pending and nobody busy
                const auto largest = std::max_element(pending_.begin(), pending_.end(), [&](const Task& a, const Task& b) {
                    return size_of(a) < size_of(b);
                });
                task = *largest;
                *largest = pending_.back();
                pending_.pop_back();
                ++busy_;
            }
            run_task(worker, task);
            const std::lock_guard<std::mutex> lock(mutex_);
            --busy_;
            wake_.notify_all();
        }
    }

    std::size_t size_of(const Task& task) const { return top_[task.top].end - top_[task.top].begin; }

    void run_task(std::size_t worker, const Task& task, Executor* executor = nullptr) {
        std::size_t begin, end;
        {
            const std::lock_guard<std::mutex> lock(mutex_);  // top_ may grow (and move) meanwhile
            begin = top_[task.top].begin;
            end = top_[task.top].end;
        }
        if (end - begin < cut_) {
            HugePageVector<Node>& arena = arenas_[worker];
            const std::size_t offset = arena.size();
            arena.emplace_back();
            build_node(arena, std::uint32_t(offset), begin, end, task.depth, task.boxes);
            const std::lock_guard<std::mutex> lock(mutex_);
            TopNode& top = top_[task.top];
            top.is_subtree = true;
            top.worker = worker;
            top.offset = offset;
            top.size = arena.size() - offset;
            return;
        }
        const Decision decision = decide(begin, end, task.depth, task.boxes, executor);
        const std::lock_guard<std::mutex> lock(mutex_);
        if (decision.left_count == 0) {
            top_[task.top].is_leaf = true;
            return;
        }
        const auto left = std::uint32_t(top_.size());
        const std::size_t middle = begin + decision.left_count;
        top_[task.top].left = left;
        top_.push_back({decision.children[0].bounds, begin, middle});
        top_.push_back({decision.children[1].bounds, middle, end});
        pending_.push_back({left, task.depth + 1, decision.children[0]});
        pending_.push_back({left + 1, task.depth + 1, decision.children[1]});
    }

    /// Lays the top nodes and the subtrees out depth first, as build_node would have.
    std::vector<Node> assemble(Executor& executor) {
        std::vector<Node> nodes;
        struct Copy {
            const TopNode* subtree;
            std::size_t base;  ///< where the subtree's nodes after its root go
        };
        std::vector<Copy> copies;
        std::size_t total = 1;
        for (const TopNode& top : top_) {
            if (top.is_subtree) total += top.size - 1;
            else if (!top.is_leaf) total += 2;
        }
        reserve_huge(nodes, total, true);
        nodes.resize(total);
        std::size_t next = 1;
        // Explicit stack, right child pushed first: the order of a recursive depth-first walk.
        std::vector<std::pair<std::uint32_t, std::size_t>> stack{{0u, std::size_t(0)}};  // (top, slot)
        while (!stack.empty()) {
            const auto [index, slot] = stack.back();
            stack.pop_back();
            const TopNode& top = top_[index];
            if (top.is_subtree) {
                const std::size_t base = next;
                next += top.size - 1;
                nodes[slot] = relocated(arenas_[top.worker][top.offset], top.offset, base);
                copies.push_back({&top, base});
            } else if (top.is_leaf) {
                nodes[slot].bounds = top.bounds;
                nodes[slot].index = std::uint32_t(top.begin);
                nodes[slot].count = std::uint32_t(top.end - top.begin);
            } else {
                nodes[slot].bounds = top.bounds;
                nodes[slot].index = std::uint32_t(next);
                nodes[slot].count = 0;
                stack.push_back({top.left + 1, next + 1});
                stack.push_back({top.left, next});
                next += 2;
            }
        }
        for_each_chunk(executor, copies.size(), 2, [&](std::size_t first, std::size_t last) {
            for (std::size_t c = first; c < last; ++c) {
                const TopNode& top = *copies[c].subtree;
                const Node* from = arenas_[top.worker].data() + top.offset;
                for (std::size_t i = 1; i < top.size; ++i)
                    nodes[copies[c].base + i - 1] = relocated(from[i], top.offset, copies[c].base);
            }
        });
        return nodes;
    }

    /// An arena node of the subtree at `offset`, with its child index moved to the final layout
    /// (the subtree's node at offset + k, k >= 1, goes to base + k - 1).
    static Node relocated(Node node, std::size_t offset, std::size_t base) {
        if (!node.is_leaf()) node.index = std::uint32_t(base + (node.index - offset) - 1);
        return node;
    }

    /// A plane split's axis indexes the centroid: anything but 0, 1, 2 is a policy's mistake.
    static void check_axis(int axis) {
        if (axis < 0 || axis > 2)
            detail::throw_error(std::invalid_argument("bvh::Bvh: the split policy returned a plane on axis " +
                                                      std::to_string(axis) + " (expected 0, 1 or 2)"));
    }

    /// Partitions by (axis, position) in std::partition's order, gathering both children's
    /// boxes on the way: the separate pass over each child was a fifth of a midpoint build.
    std::size_t partition(std::size_t begin, std::size_t end, const Split<T>& split,
                          std::optional<std::array<ChildBounds<T>, 2>>& children) {
        SideBounds<T> sides;
        const int axis = split.axis;
        const T position = split.position;
        const auto* middle = block_partition(refs_.data() + begin, refs_.data() + end, sides, [axis, position](const Ref& ref) {
            return component(ref.centroid, axis) < position;
        });
        children = std::array<ChildBounds<T>, 2>{sides.child(0), sides.child(1)};
        return std::size_t(middle - (refs_.data() + begin));
    }

    /// Half of the primitives each side along the longest centroid axis; by input index when
    /// all centroids coincide. Always leaves both sides non-empty (count >= 2). Ordered by the
    /// bits of the coordinate (a total order, NaN included: a user policy may have written one),
    /// which for finite values is the numeric order.
    std::size_t median_split(std::size_t begin, std::size_t end, const Aabb<T>& centroid_bounds) {
        const int axis = centroid_bounds.largest_axis();
        Ref* first = refs_.data() + begin;
        Ref* middle = first + (end - begin) / 2;
        std::nth_element(first, middle, refs_.data() + end, [axis](const Ref& a, const Ref& b) {
            const auto ka = total_order(component(a.centroid, axis)), kb = total_order(component(b.centroid, axis));
            return ka < kb || (ka == kb && a.index < b.index);
        });
        return (end - begin) / 2;
    }

    /// An unsigned key whose order is the numeric order of finite values (-0 before +0).
    static auto total_order(T x) {
        using Bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
        Bits bits;
        std::memcpy(&bits, &x, sizeof bits);
        constexpr Bits sign = Bits(1) << (8 * sizeof(T) - 1);
        return (bits & sign) ? Bits(~bits) : Bits(bits | sign);
    }

    HugePageVector<Ref>& refs_;
    BuildOptions options_;  ///< with isa resolved
    const Policy& policy_;
    std::size_t leaf_block_ = 1;
    std::size_t max_depth_ = 64;
    // Parallel build only; top_, pending_, busy_ and failed_ are guarded by mutex_.
    std::size_t cut_ = 0;
    std::vector<TopNode> top_;
    std::vector<Task> pending_;
    std::size_t busy_ = 0;
    bool failed_ = false;
    std::vector<HugePageVector<Node>> arenas_;  ///< per worker; private, so on huge pages
    std::mutex mutex_;
    std::condition_variable wake_;
};

}  // namespace bvh::detail
