#pragma once
/// \file tree.hpp
/// The bounding volume hierarchy: construction, front-to-back traversal with visitors, and
/// the ray and region queries built on it.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "bvh/aabb.hpp"
#include "bvh/build_options.hpp"
#include "bvh/builder.hpp"
#include "bvh/hit.hpp"
#include "bvh/huge_pages.hpp"
#include "bvh/node.hpp"
#include "bvh/node_pair.hpp"
#include "bvh/pair_ray.hpp"
#include "bvh/parallel.hpp"
#include "bvh/primitive.hpp"
#include "bvh/ray.hpp"
#include "bvh/ray_box.hpp"
#include "bvh/split/binned_sah.hpp"
#include "bvh/stats.hpp"
#include "bvh/watertight.hpp"

namespace bvh {

/// A binary BVH over `Primitive` (see primitive.hpp), split by `SplitPolicy` (see
/// split/split.hpp), with at most `MaxLeafTriangles` primitives per leaf. Only the
/// constructor and rebuild() change it; const member functions may be called from many
/// threads at once.
template <class Primitive, class SplitPolicy = BinnedSahSplit<>, std::size_t MaxLeafTriangles = 4>
class Bvh {
    static_assert(check_primitive<Primitive>());
    static_assert(MaxLeafTriangles >= 1, "MaxLeafTriangles must be at least 1");
    static_assert(MaxLeafTriangles <= (std::size_t(1) << 24), "MaxLeafTriangles is unreasonably large");

public:
    using Scalar = typename Primitive::Scalar;
    using Node = BvhNode<Scalar>;
    static constexpr std::size_t max_leaf_triangles = MaxLeafTriangles;  ///< MAX_LEAF_TRIANGLES
    /// Entries of the traversal stack: one per level, and no leaf is deeper than 64.
    static constexpr std::size_t stack_size = 64;
    /// Inputs up to this size are put into leaf order in place (to_leaf_order).
    static constexpr std::size_t in_place_bytes = std::size_t(8) << 20;
    /// Loops over fewer items than this (validation, leaf-order gather) stay on one thread.
    static constexpr std::size_t parallel_items = 1 << 16;

    /// The empty tree: every query answers "nothing".
    Bvh() = default;

    /// Builds the tree over `primitives`. Throws std::invalid_argument naming the first
    /// primitive whose bounds or centroid are not finite (or whose box is empty), and when
    /// there are more than 2^32 - 1 primitives.
    explicit Bvh(std::vector<Primitive> primitives, const BuildOptions& options = {}, SplitPolicy policy = {})
        : options_(options) {
        build(std::move(primitives), policy);
    }

    /// Builds the tree anew over `primitives`, with the same options: the same tree as a new
    /// Bvh, with its nodes, node pairs and index map in the storage this tree already has, so
    /// a program that rebuilds every frame does not fault fresh memory in for them. Those keep
    /// the largest capacity they have had; the primitives are stored in `primitives` itself
    /// (or gathered into this tree's primitive storage when large). Throws as the
    /// constructor: a rejected primitive or size leaves the tree unchanged, a failure during
    /// the build (bad_alloc, an exception from the policy or a primitive's move) leaves it
    /// empty. Not while another thread queries the tree.
    void rebuild(std::vector<Primitive> primitives, SplitPolicy policy = {}) { build(std::move(primitives), policy); }

    std::size_t size() const { return primitives_.size(); }
    bool empty() const { return primitives_.empty(); }
    /// Box of all primitives; empty for the empty tree.
    Aabb<Scalar> bounds() const { return nodes_.empty() ? Aabb<Scalar>{} : nodes_[0].bounds; }
    /// All nodes; nodes()[0] is the root, children of an inner node are adjacent.
    const std::vector<Node>& nodes() const { return nodes_; }
    /// The primitives in leaf order: leaf `n` holds primitives()[n.index, n.index + n.count).
    const std::vector<Primitive>& primitives() const { return primitives_; }
    /// Input index of primitives()[leaf_order_index].
    std::uint32_t original_index(std::size_t leaf_order_index) const { return original_index_[leaf_order_index]; }
    const BuildOptions& options() const { return options_; }

    /// The generic front-to-back walk all queries share. `visitor` provides
    ///   bool enter(const Aabb<Scalar>& box, Scalar& key)  // visit box? key orders siblings (smaller first)
    ///   Scalar cutoff() const                             // skip a pushed node whose key is larger
    ///   bool leaf(const Primitive&, std::uint32_t id)     // id = input index; true stops the walk
    /// and may add, to test both children of an inner node at once,
    ///   unsigned enter_pair(const NodePair<Scalar>&, Scalar keys[2]) const  // bit c: enter child c
    /// Uses a fixed stack of stack_size entries and no recursion or allocation. The walk reads
    /// the NodePair layout (node_pair.hpp), built from nodes() once per tree.
    template <class NodeVisitor>
    void traverse_nodes(NodeVisitor& visitor) const {
        if (nodes_.empty()) return;
        if constexpr (has_enter_pair<NodeVisitor>::value) {
            Scalar keys[2];  // the root is lane 0 of its own pair: no second box test to prepare
            if (!(visitor.enter_pair(root_pair_, keys) & 1u)) return;
        } else {
            Scalar key{};
            if (!visitor.enter(nodes_[0].bounds, key)) return;
        }
        struct Pending {
            ChildRef child;
            Scalar key;
        };
        Pending stack[stack_size];
        std::size_t top = 0;
        ChildRef current = root_pair_.child[0];
        for (;;) {
            if (current.is_leaf()) {
                for (std::uint32_t i = current.index, last = current.index + current.count; i < last; ++i)
                    if (visitor.leaf(primitives_[i], original_index_[i])) return;
            } else {
                const NodePair<Scalar>& pair = pairs_[current.index];
                Scalar keys[2];
                const unsigned hits = enter_pair(visitor, pair, keys);
                if (hits != 0) {
                    // Deliberate branches, ties going left: where they predict well (coherent
                    // rays) the CPU fetches the next pair before the box test is done. A
                    // branch-free select of the child traced primary rays a quarter slower.
                    if (hits == 3u) {
                        if (keys[1] < keys[0]) {
                            stack[top++] = {pair.child[0], keys[0]};
                            current = pair.child[1];
                        } else {
                            stack[top++] = {pair.child[1], keys[1]};
                            current = pair.child[0];
                        }
                    } else if (hits == 1u) {
                        current = pair.child[0];
                    } else {
                        current = pair.child[1];
                    }
                    continue;
                }
            }
            do {
                if (top == 0) return;
                --top;
            } while (stack[top].key > visitor.cutoff());
            current = stack[top].child;
        }
    }

    /// Walks the primitives whose boxes `ray` reaches, nearest box first, calling
    /// visitor(const Primitive&, std::uint32_t id, Ray<Scalar>& ray) -> bool for each. The
    /// visitor may shorten ray.tmax (later boxes beyond it are skipped) and returns true to
    /// stop. An invalid ray (see is_valid) visits nothing.
    template <class Visitor>
    void traverse(const Ray<Scalar>& ray, Visitor&& visitor) const {
        if (is_valid(ray)) traverse_valid(ray, visitor);
    }

    /// The nearest hit with t in [ray.tmin, ray.tmax], or nothing. Hit::primitive is the input index.
    std::optional<Hit<Scalar>> closest_hit(const Ray<Scalar>& ray) const {
        std::optional<Hit<Scalar>> best;
        with_prepared_ray(ray, [&](const auto& prepared, const Primitive& primitive, std::uint32_t id, Ray<Scalar>& r) {
            auto hit = primitive.intersect(prepared);
            if (hit && (!best || hit->t < best->t)) {
                hit->primitive = id;
                best = hit;
                r.tmax = hit->t;
            }
            return false;
        });
        return best;
    }

    /// True when anything is hit with t in [ray.tmin, ray.tmax]; stops at the first hit found.
    bool any_hit(const Ray<Scalar>& ray) const {
        bool found = false;
        with_prepared_ray(ray, [&](const auto& prepared, const Primitive& primitive, std::uint32_t, Ray<Scalar>&) {
            found = primitive.intersect(prepared).has_value();
            return found;
        });
        return found;
    }

    /// Calls f(const Primitive&, std::uint32_t id) for every primitive whose bounds overlap the
    /// closed box `region`; f returns void, or bool where true stops the query.
    template <class F>
    void query(const Aabb<Scalar>& region, F&& f) const {
        struct RegionWalk {
            const Aabb<Scalar>& region;
            F& f;
            bool enter(const Aabb<Scalar>& box, Scalar& key) const {
                key = 0;
                return box.overlaps(region);
            }
            Scalar cutoff() const { return std::numeric_limits<Scalar>::infinity(); }
            bool leaf(const Primitive& primitive, std::uint32_t id) {
                if (!primitive.bounds().overlaps(region)) return false;
                if constexpr (std::is_void_v<std::invoke_result_t<F&, const Primitive&, std::uint32_t>>) {
                    f(primitive, id);
                    return false;
                } else {
                    return bool(f(primitive, id));
                }
            }
        } walk{region, f};
        traverse_nodes(walk);
    }

    /// Counts, depth, leaf sizes, SAH cost (with the build's cost constants) and memory.
    Stats stats() const {
        Stats s = compute_stats(nodes_, options_);
        s.memory_bytes = nodes_.capacity() * sizeof(Node) +
                         detail::HugePageAllocator<NodePair<Scalar>>::allocated_bytes(pairs_.capacity()) +
                         primitives_.capacity() * sizeof(Primitive) + original_index_.capacity() * sizeof(std::uint32_t);
        return s;
    }

private:
    /// Visitors may test both children of a pair at once (RayWalk does, in SIMD lanes).
    template <class V, class = void>
    struct has_enter_pair : std::false_type {};
    template <class V>
    struct has_enter_pair<V, std::void_t<decltype(std::declval<const V&>().enter_pair(
                                 std::declval<const NodePair<Scalar>&>(), std::declval<Scalar*>()))>>
        : std::true_type {};

    /// Bit c set when `visitor` enters child c of `pair`; its key in keys[c].
    template <class NodeVisitor>
    static BVH_ALWAYS_INLINE unsigned enter_pair(NodeVisitor& visitor, const NodePair<Scalar>& pair, Scalar keys[2]) {
        if constexpr (has_enter_pair<NodeVisitor>::value) {
            return visitor.enter_pair(pair, keys);
        } else {
            const bool left = visitor.enter(pair.box(0), keys[0]);
            const bool right = visitor.enter(pair.box(1), keys[1]);
            return unsigned(left) | unsigned(right) << 1;
        }
    }

    /// Validates `primitives` (members untouched so far), then builds into the members,
    /// reusing their storage; a failure after validation leaves the tree empty.
    void build(std::vector<Primitive> primitives, const SplitPolicy& policy) {
        if (primitives.size() > std::numeric_limits<std::uint32_t>::max())
            throw std::invalid_argument("bvh::Bvh: more than 2^32 - 1 primitives (" +
                                        std::to_string(primitives.size()) + ")");
        const std::size_t threads = detail::resolve_threads(options_.threads);
        detail::HugePageVector<PrimitiveRef<Scalar>> refs(primitives.size());
        // Chunks run in index order and each stops at its first bad primitive, so the error
        // (the first one rethrown) names the lowest bad index, as a serial loop would.
        detail::for_each_chunk(primitives.size(), threads, parallel_items, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) {
                const Aabb<Scalar> box = primitives[i].bounds();
                const Vec3<Scalar> centroid = primitives[i].centroid();
                if (!is_finite(box.min) || !is_finite(box.max) || !is_finite(centroid))
                    throw std::invalid_argument("bvh::Bvh: primitive " + std::to_string(i) + " has a non-finite bound");
                if (box.empty())
                    throw std::invalid_argument("bvh::Bvh: primitive " + std::to_string(i) + " has an empty bound");
                refs[i] = {box, centroid, std::uint32_t(i)};
            }
        });
        try {
            build_valid(primitives, refs, threads, policy);
        } catch (...) {
            nodes_.clear();
            pairs_.clear();
            primitives_.clear();
            original_index_.clear();
            throw;
        }
    }

    /// build() after validation: refs hold every primitive's bounds, in input order.
    void build_valid(std::vector<Primitive>& primitives, detail::HugePageVector<PrimitiveRef<Scalar>>& refs,
                     std::size_t threads, const SplitPolicy& policy) {
        nodes_ = detail::Builder<Scalar, SplitPolicy, MaxLeafTriangles>::build(refs, options_, policy, std::move(nodes_));
        make_pairs(threads);
        detail::reserve_huge(original_index_, refs.size(), true);
        original_index_.resize(refs.size());
        detail::for_each_chunk(refs.size(), threads, parallel_items, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) original_index_[i] = refs[i].index;
        });
        // In place while the input fits a cache (see to_leaf_order); beyond that a cycle is a
        // chain of dependent cache misses (1M triangles: 385 -> 512 ms), and a gather into
        // new storage, whose reads are independent and split across threads, is faster.
        if constexpr (std::is_move_assignable_v<Primitive>) {
            if (refs.size() * sizeof(Primitive) <= in_place_bytes) {
                to_leaf_order(primitives, refs);
                primitives_ = std::move(primitives);
                return;
            }
        }
        primitives_.clear();
        detail::reserve_huge(primitives_, refs.size(), true);
        if constexpr (std::is_default_constructible_v<Primitive>) {
            primitives_.resize(refs.size());
            detail::for_each_chunk(refs.size(), threads, parallel_items, [&](std::size_t begin, std::size_t end) {
                for (std::size_t i = begin; i < end; ++i) primitives_[i] = std::move(primitives[refs[i].index]);
            });
        } else {
            for (const auto& ref : refs) primitives_.push_back(std::move(primitives[ref.index]));
        }
    }

    /// Moves primitives[original_index_[i]] to slot i for every i, in place: the input vector
    /// becomes the leaf-order storage, and a build touches no fresh memory for it (a cold
    /// bunny build faulted 610 times for a second copy). Each cycle of the permutation is
    /// followed once, through the compact original_index_ (the next slot is a load that hits
    /// the cache); refs[i].index = i marks slot i as placed.
    template <class Refs>
    void to_leaf_order(std::vector<Primitive>& primitives, Refs& refs) const {
        for (std::uint32_t start = 0; start < refs.size(); ++start) {
            if (refs[start].index == start) continue;
            Primitive carried = std::move(primitives[start]);
            std::uint32_t slot = start;
            for (;;) {
                refs[slot].index = slot;
                const std::uint32_t from = original_index_[slot];
                if (from == start) break;
                primitives[slot] = std::move(primitives[from]);
                slot = from;
            }
            primitives[slot] = std::move(carried);
        }
    }

    /// The traversal layout (node_pair.hpp) from nodes_: the children of nodes_ pair k are
    /// nodes_[2k + 1] and nodes_[2k + 2], so the pairs keep the nodes' depth-first order.
    void make_pairs(std::size_t threads) {
        pairs_.clear();
        if (nodes_.empty()) return;
        const auto ref = [](const Node& n) {
            return n.is_leaf() ? ChildRef{n.index, n.count} : ChildRef{(n.index - 1) / 2, 0};
        };
        root_pair_.set(0, nodes_[0].bounds, ref(nodes_[0]));
        root_pair_.set(1, nodes_[0].bounds, ref(nodes_[0]));
        pairs_.resize((nodes_.size() - 1) / 2);
        detail::for_each_chunk(pairs_.size(), threads, parallel_items, [&](std::size_t begin, std::size_t end) {
            for (std::size_t k = begin; k < end; ++k)
                for (int c = 0; c < 2; ++c) pairs_[k].set(c, nodes_[2 * k + 1 + c].bounds, ref(nodes_[2 * k + 1 + c]));
        });
    }

    /// traverse() for a ray known to be valid.
    template <class Visitor>
    void traverse_valid(const Ray<Scalar>& ray, Visitor&& visitor) const {
        struct RayWalk {
            Ray<Scalar> ray;
            PairRay<Scalar> pair_ray;
            Visitor& user;
            unsigned enter_pair(const NodePair<Scalar>& pair, Scalar entry[2]) const {
                return pair_ray.intersect(pair, entry);
            }
            // Pending nodes beyond this are skipped. Padded like the box test: a node whose
            // rounded entry exceeds tmax by less than the pad may still hold a primitive at
            // exactly t = tmax. Updated in leaf(), the only place tmax changes.
            Scalar cut;
            Scalar cutoff() const { return cut; }
            bool leaf(const Primitive& primitive, std::uint32_t id) {
                const Scalar before = ray.tmax;
                const bool stop = user(primitive, id, ray);
                if (ray.tmax != before) {  // most tests miss: skip re-preparing the box tests
                    pair_ray.set_tmax(ray.tmax);
                    cut = BoxRay<Scalar>::padded_far(ray.tmax);
                }
                return stop;
            }
        } walk{ray, PairRay<Scalar>(ray), visitor, BoxRay<Scalar>::padded_far(ray.tmax)};
        traverse_nodes(walk);
    }

    /// Runs `test(prepared, primitive, id, ray)` over the traversal, with the ray set up once
    /// (WatertightRay) when the primitive accepts it, else the plain ray.
    template <class Test>
    void with_prepared_ray(const Ray<Scalar>& ray, Test&& test) const {
        static_assert(is_ray_intersectable_v<Primitive>,
                      "ray queries need 'std::optional<Hit<Scalar>> intersect(const Ray<Scalar>&) const' on the "
                      "primitive");
        if (!is_valid(ray)) return;
        if constexpr (has_prepared_intersect_v<Primitive>) {
            WatertightRay<Scalar> prepared(ray);
            traverse_valid(ray, [&](const Primitive& primitive, std::uint32_t id, Ray<Scalar>& r) {
                prepared.tmax = r.tmax;
                return test(prepared, primitive, id, r);
            });
        } else {
            traverse_valid(ray, [&](const Primitive& primitive, std::uint32_t id, Ray<Scalar>& r) {
                return test(r, primitive, id, r);
            });
        }
    }

    std::vector<Node> nodes_;
    detail::HugePageVector<NodePair<Scalar>> pairs_;  ///< what traversal reads; nodes_ is the public view
    NodePair<Scalar> root_pair_{};  ///< the root's box and reference in both lanes: the walk starts here
    std::vector<Primitive> primitives_;
    std::vector<std::uint32_t> original_index_;
    BuildOptions options_;
};

}  // namespace bvh
