#pragma once
/// \file collapse.hpp
/// The traversal layout is a conversion of the binary tree, and the binary tree can be read
/// back from it. Each wide node stands for a binary node and the binary nodes below it down
/// to at most W children ("a treelet"), grouped to minimise the SAH cost of the wide tree;
/// the treelet's shape is kept (15 bits), so that the binary view is rebuilt exactly, node for
/// node, when asked for (materialize_binary).

#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "bvh/aabb.hpp"
#include "bvh/executor.hpp"
#include "bvh/frame.hpp"
#include "bvh/huge_pages.hpp"
#include "bvh/node.hpp"
#include "bvh/parallel.hpp"
#include "bvh/platform.hpp"
#include "bvh/wide_node.hpp"

namespace bvh::detail {

/// The binary nodes a wide node stands for: its children left to right, and the treelet's
/// shape as preorder bits from bit 0 (1: a binary inner node inside the treelet, 0: a child).
template <int W>
struct Treelet {
    std::array<std::uint32_t, std::size_t(W)> child{};
    std::size_t size = 0;
    std::uint16_t shape = 0;
    int shape_bits = 0;
};

/// The SAH-optimal grouping of binary nodes into wide nodes (Ylitie, Karras & Laine 2017,
/// "Efficient incoherent ray traversal on GPUs through compressed wide BVHs", section 4.1).
/// cost[n][i - 1] is the least SAH cost of the subtree of binary node n when it may take i
/// child slots of its wide parent: as one child (a leaf, or a wide node of its own) or spread
/// over its descendants. Leaves stay the binary tree's leaves; a leaf costs one test per
/// pack of 4 primitives, a wide node one test for all its boxes.
template <class T, int W>
class SahGrouping {
    static constexpr std::size_t lanes = std::size_t(W);
    using Costs = std::array<float, lanes>;

public:
    /// With more than one worker and at least `min_parallel` binary nodes, subtrees below the
    /// root are costed in parallel (the same values: each node's costs depend on its children's
    /// only).
    SahGrouping(const std::vector<BvhNode<T>>& binary, double node_cost, double leaf_cost, std::size_t leaf_block,
                Executor& executor, std::size_t min_parallel)
        : binary_(binary), cost_(binary.size()), choice_(binary.size()), own_split_(binary.size()),
          node_cost_(node_cost), leaf_cost_(leaf_cost), leaf_block_(leaf_block) {
        // Areas relative to the root's extent: scale-free, never overflowing (normalised_half_area).
        const Vec3<T> e = binary[0].bounds.extent();
        unit_ = std::max({e.x, e.y, e.z, std::numeric_limits<T>::min()});
        if (executor.size() == 1 || binary.size() < std::max<std::size_t>(min_parallel, 2)) {
            // Children come after their parent (depth first, children adjacent): visit backwards.
            for (std::size_t n = binary.size(); n-- > 0;) cost(n);
            return;
        }
        // The descendants of a node are one contiguous range (its two children, then the left
        // subtree, then the right), so the largest subtrees are split until there are a few per
        // worker; each is a task, and the nodes split are costed after them, children first.
        std::vector<std::uint32_t> tasks{0}, split;
        const std::size_t wanted = 8 * executor.size();
        while (tasks.size() < wanted) {
            const auto largest = std::max_element(tasks.begin(), tasks.end(), [&](std::uint32_t a, std::uint32_t b) {
                return subtree_size(a) < subtree_size(b);
            });
            if (subtree_size(*largest) < min_parallel / 4) break;
            const std::uint32_t n = *largest;
            split.push_back(n);
            *largest = binary[n].index;
            tasks.push_back(binary[n].index + 1);
        }
        std::sort(tasks.begin(), tasks.end(), [&](std::uint32_t a, std::uint32_t b) { return subtree_size(a) > subtree_size(b); });
        std::atomic<std::size_t> next{0};
        executor.run([&](std::size_t) {
            for (std::size_t t; (t = next.fetch_add(1, std::memory_order_relaxed)) < tasks.size();) {
                const std::uint32_t root = tasks[t];
                if (!binary[root].is_leaf())
                    for (std::size_t n = last_descendant(root) + 1; n-- > binary[root].index;) cost(n);
                cost(root);
            }
        });
        for (std::size_t i = split.size(); i-- > 0;) cost(split[i]);
    }

    /// The treelet of the wide node that inner binary node n becomes.
    Treelet<W> treelet(std::uint32_t n) const {
        Treelet<W> t;
        add_bit(t, 1);
        const std::size_t k = own_split_[n];
        expand(binary_[n].index, k, t);
        expand(binary_[n].index + 1, lanes - k, t);
        return t;
    }

private:
    /// Fills cost_[n] and choice_[n] from the costs of n's children.
    void cost(std::size_t n) {
        const BvhNode<T>& node = binary_[n];
        const double area = double(normalised_half_area(node.bounds, unit_));
        Costs& c = cost_[n];
        if (node.is_leaf()) {
            c.fill(float(leaf_cost_ * area * double((node.count + leaf_block_ - 1) / leaf_block_)));
            return;
        }
        const Costs& left = cost_[node.index];
        const Costs& right = cost_[node.index + 1];
        Costs spread{};  // spread[j - 1]: both children within j slots, j >= 2
        std::array<std::uint8_t, lanes> split{};
        // Selects, not branches: which k wins depends on the data, and the branches' misses made
        // the grouping a tenth of a top-level build's time (perf, 10,000 instances).
        for (std::size_t j = 2; j <= lanes; ++j) {
            float best = std::numeric_limits<float>::infinity();
            std::uint8_t best_k = 0;
            for (std::size_t k = 1; k < j; ++k) {
                const float v = left[k - 1] + right[j - k - 1];
                const bool better = v < best;
                best = better ? v : best;
                best_k = better ? std::uint8_t(k) : best_k;
            }
            spread[j - 1] = best;
            split[j - 1] = best_k;
        }
        c[0] = float(node_cost_ * area) + spread[lanes - 1];  // a wide node of its own
        choice_[n][0] = 0;
        for (std::size_t i = 2; i <= lanes; ++i) {
            const bool spread_wins = spread[i - 1] < c[i - 2];
            c[i - 1] = spread_wins ? spread[i - 1] : c[i - 2];
            choice_[n][i - 1] = spread_wins ? split[i - 1] : 0;
        }
        own_split_[n] = split[lanes - 1];
    }

    /// The last of the descendants of inner node n: in the right subtree if that has any,
    /// else in the left one, else n's right child.
    std::size_t last_descendant(std::uint32_t n) const {
        for (;;) {
            const std::uint32_t left = binary_[n].index;
            if (!binary_[left + 1].is_leaf()) n = left + 1;
            else if (!binary_[left].is_leaf()) n = left;
            else return left + 1;
        }
    }
    std::size_t subtree_size(std::uint32_t n) const {
        return binary_[n].is_leaf() ? 1 : last_descendant(n) - binary_[n].index + 2;
    }

    static void add_bit(Treelet<W>& t, int bit) { t.shape |= std::uint16_t(bit << t.shape_bits++); }

    void expand(std::uint32_t n, std::size_t slots, Treelet<W>& t) const {
        while (slots > 1 && choice_[n][slots - 1] == 0) --slots;
        if (slots == 1 || binary_[n].is_leaf()) {
            add_bit(t, 0);
            t.child[t.size++] = n;
            return;
        }
        add_bit(t, 1);
        const std::size_t k = choice_[n][slots - 1];
        expand(binary_[n].index, k, t);
        expand(binary_[n].index + 1, slots - k, t);
    }

    const std::vector<BvhNode<T>>& binary_;
    std::vector<Costs> cost_;
    /// For i >= 2 slots: 0 when i - 1 are as good, else the slots given to the left child.
    std::vector<std::array<std::uint8_t, lanes>> choice_;
    std::vector<std::uint8_t> own_split_;  ///< slots of the left child when n is a wide node of its own
    double node_cost_, leaf_cost_;
    std::size_t leaf_block_;
    T unit_ = 1;
};

/// Calls f(std::integral_constant<int, i>{}) for each i in I..., unrolled by construction: g++
/// unrolls the nested loops of set_octant_orders only in part, and their loop branches then
/// cost more than the bodies (2.4 times the instructions on the bunny).
template <class F, int... I>
BVH_ALWAYS_INLINE void unrolled_for_each(F& f, std::integer_sequence<int, I...>) {
    (f(std::integral_constant<int, I>{}), ...);
}

/// The centre of [lo, hi] along one axis in double, as lo / 2 + hi / 2 with each half rounded
/// on its own (no overflow for any finite box), whatever -ffp-contract says: a half fused into
/// the sum would change the keys of subnormal double boxes and with them the orders.
template <class T>
BVH_ALWAYS_INLINE double box_centre(T lo, T hi) {
    // Halves of floats are exact in double, and so is halving their sum: the same value, and
    // no product to fuse.
    if constexpr (std::is_same_v<T, float>) return (double(lo) + double(hi)) * 0.5;
    else return opaque(double(lo) / 2) + opaque(double(hi) / 2);
}

/// `value` where `keep` is all ones, `other` where it is 0: a select g++ cannot turn into a
/// branch (scalar double selects have no conditional move on x86).
BVH_ALWAYS_INLINE double select_bits(std::uint64_t keep, double value, double other) {
    std::uint64_t v, o;
    std::memcpy(&v, &value, sizeof v);
    std::memcpy(&o, &other, sizeof o);
    v = (v & keep) | (o & ~keep);
    std::memcpy(&value, &v, sizeof v);
    return value;
}

/// Writes the octant orders into `node.meta` (its counts must be set already): for octant o
/// the used lanes sorted by the centre of their box projected on the octant's diagonal
/// (+1 or -1 per axis, the sign of the ray direction), unused lanes last. The opposite octant
/// (7 - o) takes the reverse order, so four sorts serve all eight.
template <class T, int W>
void set_octant_orders(WideNode<T, W>& node) {
    constexpr int bits = WideNode<T, W>::order_bits;
    constexpr std::size_t lanes = std::size_t(W);
    // Every loop runs over all W lanes, so that no branch depends on how many are used; the
    // keys of unused lanes (NaN: their boxes are empty) decide nothing.
    int used = 0;
    for (int lane = 0; lane < W; ++lane) used += node.used(lane);
    double key[lanes][4];  // octants innermost: one vector compare serves four sorts
    double unused[lanes];  // 1 for an unused lane, else 0
    for (int lane = 0; lane < W; ++lane) {
        const double x = box_centre(node.lo_x[lane], node.hi_x[lane]);
        const double y = box_centre(node.lo_y[lane], node.hi_y[lane]);
        const double z = box_centre(node.lo_z[lane], node.hi_z[lane]);
        key[lane][0] = (x + y) + z;
        key[lane][1] = (-x + y) + z;
        key[lane][2] = (x + -y) + z;
        key[lane][3] = (-x + -y) + z;
        unused[lane] = select_bits(std::uint64_t(0) - std::uint64_t(lane >= used), 1.0, 0.0);
    }
    // A stable sort by counting, without branches on the keys: one compare per pair of lanes
    // a < b says which of the two goes first: a on equal keys, and always when b is unused
    // (used lanes come first: the collapse fills them in order). Counted in doubles, which
    // g++ vectorises at baseline x86-64 too (64-bit integer counts stay scalar there: 1.4
    // times the instructions).
    double rank[lanes][4];
    for (int a = 0; a < W; ++a)
        for (int octant = 0; octant < 4; ++octant) rank[a][octant] = double(W - 1 - a);
    const auto count_pair = [&](auto pair) {
        constexpr int a = decltype(pair)::value / W, b = decltype(pair)::value % W;
        if constexpr (a < b)
            for (int octant = 0; octant < 4; ++octant) {
                const double a_first = std::max(key[a][octant] <= key[b][octant] ? 1.0 : 0.0, unused[b]);
                rank[b][octant] += a_first;
                rank[a][octant] -= a_first;
            }
    };
    unrolled_for_each(count_pair, std::make_integer_sequence<int, W * W>{});
    // Unused lanes keep their positions (rank = lane); the reverse order reverses the used ones.
    int forward[lanes][4], backward[lanes][4];
    for (int lane = 0; lane < W; ++lane)
        for (int octant = 0; octant < 4; ++octant) {
            const int position = int(rank[lane][octant]);
            const int is_used = -int(lane < used);
            forward[lane][octant] = position;
            backward[lane][octant] = position + (is_used & (used - 1 - 2 * position));
        }
    std::uint32_t orders[lanes] = {};
    const auto place = [&](auto entry) {
        constexpr int lane = decltype(entry)::value / 4, octant = decltype(entry)::value % 4;
        orders[forward[lane][octant]] |= std::uint32_t(lane) << (bits * octant);
        orders[backward[lane][octant]] |= std::uint32_t(lane) << (bits * (7 - octant));
    };
    unrolled_for_each(place, std::make_integer_sequence<int, W * 4>{});
    for (int lane = 0; lane < W; ++lane) node.meta[lane] = (node.meta[lane] & 0xff000000u) | orders[lane];
}

/// The wide tree of a binary tree: nodes, root first, each node's inner children adjacent,
/// and each node's treelet shape.
template <class T, int W>
struct WideTree {
    HugePageVector<WideNode<T, W>> nodes;
    std::vector<std::uint16_t> shapes;

    void clear() {
        nodes.clear();
        shapes.clear();
    }
    std::size_t memory_bytes() const {
        return HugePageAllocator<WideNode<T, W>>::allocated_bytes(nodes.capacity()) +
               shapes.capacity() * sizeof(std::uint16_t);
    }
};

/// Converts the binary tree `binary` (root first, children adjacent, as the builder makes it)
/// into `out`. A leaf child gets index `leaf_index(binary node index)` and its primitive
/// count (<= 255). `node_cost` and `leaf_cost` weigh a wide node test against a leaf block's.
/// The costing and the octant orders run on `executor` for trees of at least `min_parallel`
/// binary nodes; the result is the same on any executor.
template <class T, int W, class LeafIndex>
void collapse(const std::vector<BvhNode<T>>& binary, WideTree<T, W>& out, double node_cost, double leaf_cost,
              std::size_t leaf_block, Executor& executor, std::size_t min_parallel, LeafIndex&& leaf_index) {
    out.clear();
    if (binary.empty()) return;
    if (binary[0].is_leaf()) {  // a tree of one leaf: the root node has one child
        WideNode<T, W> root;
        root.clear();
        root.set_box(0, binary[0].bounds);
        root.index[0] = leaf_index(std::uint32_t(0));
        root.meta[0] = binary[0].count << 24;
        set_octant_orders(root);
        out.nodes.push_back(root);
        out.shapes.push_back(0);  // the root itself is the only child
        return;
    }
    const SahGrouping<T, W> grouping(binary, node_cost, leaf_cost, leaf_block, executor, min_parallel);
    // Built in a growing vector, then copied to an exact allocation: one copy of ~4 bytes per
    // triangle costs less than working out the count first (a second pass over the treelets).
    std::vector<WideNode<T, W>> nodes;
    nodes.reserve(binary.size() / std::size_t(W > 2 ? 2 * W - 4 : 1) + 1);
    struct Pending {
        std::uint32_t wide, binary;
    };
    std::vector<Pending> stack{{0, 0}};
    nodes.emplace_back();
    out.shapes.emplace_back();
    while (!stack.empty()) {
        const Pending p = stack.back();
        stack.pop_back();
        const Treelet<W> t = grouping.treelet(p.binary);
        WideNode<T, W> node;
        node.clear();
        std::array<Pending, std::size_t(W)> inner;
        std::size_t inner_count = 0;
        for (std::size_t lane = 0; lane < t.size; ++lane) {
            const BvhNode<T>& child = binary[t.child[lane]];
            node.set_box(int(lane), child.bounds);
            if (child.is_leaf()) {
                node.index[lane] = leaf_index(t.child[lane]);
                node.meta[lane] = child.count << 24;
            } else {
                node.index[lane] = std::uint32_t(nodes.size());
                inner[inner_count++] = {std::uint32_t(nodes.size()), t.child[lane]};
                nodes.emplace_back();
                out.shapes.emplace_back();
            }
        }
        nodes[p.wide] = node;
        out.shapes[p.wide] = t.shape;
        for (std::size_t i = inner_count; i-- > 0;) stack.push_back(inner[i]);
    }
    reserve_huge(out.nodes, nodes.size(), true);
    out.nodes.assign(nodes.begin(), nodes.end());
    // Each node's orders depend on its own boxes only: a pass of its own, in parallel.
    for_each_chunk(executor, out.nodes.size(), std::max<std::size_t>(min_parallel / (2 * W), 1), [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) set_octant_orders(out.nodes[i]);
    });
}

/// The binary tree that `tree` was collapsed from, node for node in the builder's order (root
/// first; a node's two children appended together, then the left subtree, then the right).
/// Leaf boxes are the wide nodes' lanes (out of `frame`), inner boxes the unions of their
/// children's, as the builder's are; leaves index the primitives in leaf order.
template <class T, int W>
std::vector<BvhNode<T>> materialize_binary(const WideTree<T, W>& tree, const Frame<T>& frame = {}) {
    std::vector<BvhNode<T>> out;
    if (tree.nodes.empty()) return out;
    out.reserve(2 * tree.nodes.size() * std::size_t(W));
    std::uint32_t next_leaf_first = 0;
    struct Cursor {
        std::uint32_t wide;
        int bit, lane;
    };
    // Emits the binary node at the cursor (preorder bit `bit` of wide node `wide`, whose next
    // child is `lane`) into out[slot]; returns its box. Recursion as deep as the binary tree.
    const auto emit = [&](auto& self, Cursor& c, std::size_t slot) -> Aabb<T> {
        const WideNode<T, W>& node = tree.nodes[c.wide];
        const bool inner = (unsigned(tree.shapes[c.wide]) >> c.bit++ & 1u) != 0;
        if (inner) {
            const std::uint32_t first = std::uint32_t(out.size());
            out.emplace_back();
            out.emplace_back();
            const Aabb<T> left = self(self, c, first);  // in this order: the cursor moves
            const Aabb<T> box = merge(left, self(self, c, first + 1));
            out[slot] = {box, first, 0};
            return box;
        }
        const int lane = c.lane++;
        if (node.is_leaf(lane)) {
            const std::uint32_t count = node.count(lane);
            const Aabb<T> box = frame.from(node.box(lane));
            out[slot] = {box, next_leaf_first, count};
            next_leaf_first += count;
            return box;
        }
        Cursor child{node.index[lane], 0, 0};  // its treelet's root is this binary node
        return self(self, child, slot);
    };
    out.emplace_back();
    Cursor root{0, 0, 0};
    emit(emit, root, 0);
    return out;
}

}  // namespace bvh::detail
