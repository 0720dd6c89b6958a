#pragma once
/// \file tree.hpp
/// The bounding volume hierarchy, a thin façade over the three rooms of a query: the build
/// (builder.hpp: the binary tree and the leaf order), the traversal layout (collapse.hpp:
/// wide nodes; leaf_storage.hpp: triangle packs or primitives in leaf order) and the walk
/// (kernels.hpp), plus input validation and the binary view.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "bvh/aabb.hpp"
#include "bvh/build_options.hpp"
#include "bvh/builder.hpp"
#include "bvh/callbacks.hpp"
#include "bvh/collapse.hpp"
#include "bvh/error.hpp"
#include "bvh/executor.hpp"
#include "bvh/frame.hpp"
#include "bvh/hit.hpp"
#include "bvh/huge_pages.hpp"
#include "bvh/kernels.hpp"
#include "bvh/lazy_vector.hpp"
#include "bvh/leaf_storage.hpp"
#include "bvh/mesh.hpp"
#include "bvh/node.hpp"
#include "bvh/parallel.hpp"
#include "bvh/primitive.hpp"
#include "bvh/ray.hpp"
#include "bvh/split/binned_sah.hpp"
#include "bvh/stats.hpp"
#include "bvh/triangle.hpp"
#include "bvh/watertight.hpp"
#include "bvh/wide_node.hpp"

namespace bvh {

/// Children per node of the traversal layout, by scalar type: 8 for both. Against 4-wide on
/// the bunny (alternating processes, docs/performance.md) primary rays are a wash and
/// incoherent and shadow rays trace 20-52 % faster in float, 3-13 % in double.
template <class T>
inline constexpr int default_width = 8;

/// A BVH over `Primitive` (see primitive.hpp), split by `SplitPolicy` (see split/split.hpp),
/// with at most `MaxLeafTriangles` primitives per leaf (4, or 1 for instances: see
/// default_max_leaf_size), traversed through nodes of `Width`
/// (2, 4 or 8) children. Only the constructor and rebuild() change it; const member functions
/// may be called from many threads at once.
template <class Primitive, class SplitPolicy = BinnedSahSplit<>,
          std::size_t MaxLeafTriangles = default_max_leaf_size<Primitive>,
          int Width = default_width<typename Primitive::Scalar>>
class Bvh {
    static_assert(check_primitive<Primitive>());
    static_assert(MaxLeafTriangles >= 1, "MaxLeafTriangles must be at least 1");
    static_assert(MaxLeafTriangles <= WideNode<float, 8>::max_leaf_count,
                  "MaxLeafTriangles is at most 255 (a leaf's count is one byte of its node)");
    static_assert(Width == 2 || Width == 4 || Width == 8, "the traversal layout has 2, 4 or 8 children per node");

public:
    using Scalar = typename Primitive::Scalar;
    using Node = BvhNode<Scalar>;
    using TraversalNode = WideNode<Scalar, Width>;
    /// What closest_hit returns in its optional: Hit<Scalar>, or the primitive's own
    /// hit_type (InstanceHit for a tree of instances, instance.hpp).
    using HitType = hit_type_t<Primitive>;
    static constexpr std::size_t max_leaf_triangles = MaxLeafTriangles;  ///< MAX_LEAF_TRIANGLES
    static constexpr int width = Width;
    /// Triangles are stored in packs and tested four at a time.
    static constexpr bool packed = is_packed_triangle_v<Primitive>;
    /// No leaf is deeper than this (BuildOptions::max_depth is clamped to it).
    static constexpr std::size_t stack_size = 64;

    /// The empty tree: every query answers "nothing".
    Bvh() = default;

    /// Builds the tree over `primitives`. Throws std::invalid_argument naming the first
    /// primitive whose bounds or centroid are not finite (or whose box is empty), when there
    /// are more than 2^32 - 1 primitives, and when options.isa names a kernel set this
    /// program or CPU cannot run.
    explicit Bvh(std::vector<Primitive> primitives, const BuildOptions& options = {}, SplitPolicy policy = {})
        : options_(options) {
        build(std::move(primitives), policy);
    }

    /// Builds the tree anew over `primitives`, with the same options: the same tree as a new
    /// Bvh. Throws as the constructor, and any failure (a rejected primitive, bad_alloc, an
    /// exception from the policy or a primitive's move) leaves the tree as it was: the new tree
    /// is built in new storage beside the old one, which it then replaces. Not while another
    /// thread queries the tree.
    void rebuild(std::vector<Primitive> primitives, SplitPolicy policy = {}) { build(std::move(primitives), policy); }

    /// A tree over the faces of an indexed mesh, face f being primitive f, built straight from
    /// the vertex and index buffers: no vector of triangles is made, and the tree keeps no
    /// pointer into the mesh (its packs are its own copy). Throws std::out_of_range for a face
    /// that names a vertex the mesh lacks, else as the constructor from triangles.
    template <class P = Primitive, std::enable_if_t<is_packed_triangle_v<P>, int> = 0>
    explicit Bvh(const Mesh<Scalar>& mesh, const BuildOptions& options = {}, SplitPolicy policy = {})
        : options_(options) {
        MeshTriangles<Scalar> faces(mesh, "bvh::Bvh");
        build_from(faces, policy);
    }
    /// rebuild() from an indexed mesh (see the constructor from a mesh).
    template <class P = Primitive, std::enable_if_t<is_packed_triangle_v<P>, int> = 0>
    void rebuild(const Mesh<Scalar>& mesh, SplitPolicy policy = {}) {
        MeshTriangles<Scalar> faces(mesh, "bvh::Bvh::rebuild");
        build_from(faces, policy);
    }

    /// Updates the tree after its primitives moved: `moved` holds as many primitives as the
    /// tree, in input order. Every box is recomputed bottom-up from the moved primitives; the
    /// topology and the leaf order are kept, so ids stay valid and queries agree with the moved
    /// primitives exactly as after a build. The tree's quality (stats().sah_cost) degrades as
    /// the primitives move away from where the tree was built; rebuild() restores it
    /// (docs/design.md, "Refit"). Throws std::invalid_argument as the constructor does, and for
    /// a wrong count, leaving the tree as it was. Runs on BuildOptions' threads; allocates
    /// nothing in proportion to the tree. Not while another thread queries the tree.
    void refit(const std::vector<Primitive>& moved) { refit_from(moved); }
    /// refit() to the moved vertices of the mesh the tree was built from (the same faces).
    template <class P = Primitive, std::enable_if_t<is_packed_triangle_v<P>, int> = 0>
    void refit(const Mesh<Scalar>& moved) {
        refit_from(MeshTriangles<Scalar>(moved, "bvh::Bvh::refit"));
    }

    std::size_t size() const { return storage_.size(); }
    bool empty() const { return storage_.size() == 0; }
    /// Box of all primitives; empty for the empty tree.
    Aabb<Scalar> bounds() const { return bounds_; }

    /// The binary tree the traversal layout was made from: nodes()[0] is the root, the
    /// children of an inner node are adjacent. Made from the layout on the first call (the
    /// layout keeps each wide node's shape), then kept: counted in stats().memory_bytes.
    const std::vector<Node>& nodes() const {
        return binary_.get([&] { return detail::materialize_binary(wide_, frame_); });
    }
    /// The primitive of input index `id`: the one Hit::primitive and the visitors' ids name.
    /// For triangles a Triangle by value (read from its pack), else a reference into the
    /// tree's storage. O(1) through a map from ids to storage, made on the first call rather
    /// than at build, so that trees whose users keep their own per-id data pay nothing for it
    /// (4 bytes per primitive, counted in stats().memory_bytes; thread-safe like nodes()).
    /// Throws std::out_of_range when id >= size().
    decltype(auto) primitive(std::uint32_t id) const {
        if (id >= size())
            detail::throw_error(std::out_of_range("bvh::Bvh::primitive: id " + std::to_string(id) + " of a tree of " +
                                                  std::to_string(size()) + " primitives"));
        const std::vector<std::uint32_t>& locations = locations_.get([&] { return storage_.locations(); });
        return storage_.at_location(locations[id], id);
    }
    /// The primitives in leaf order, not input order: leaf `n` of nodes() holds
    /// leaf_primitives()[n.index, n.index + n.count), and leaf_primitives()[i] is the primitive
    /// of input index original_index(i). To look up a hit, use primitive(hit->primitive).
    /// For triangles a read-only view of the packs (elements by value), else the stored
    /// std::vector.
    decltype(auto) leaf_primitives() const { return storage_.view(); }
    /// The same leaf-order view as leaf_primitives() (indexing it with an input id such as
    /// Hit::primitive gives the wrong primitive: use primitive(id)).
    decltype(auto) primitives() const { return storage_.view(); }
    /// Input index of leaf_primitives()[leaf_order_index].
    std::uint32_t original_index(std::size_t leaf_order_index) const { return storage_.original_index(leaf_order_index); }
    const BuildOptions& options() const { return options_; }
    /// The kernel set the queries run (resolved from BuildOptions::isa).
    Isa isa() const { return isa_; }
    /// The traversal layout's nodes, root first (wide_node.hpp), in its frame.
    const detail::HugePageVector<TraversalNode>& traversal_nodes() const { return wide_.nodes; }
    /// The layout's frame: its boxes (and triangle packs) are the scene's times 2^frame_exponent().
    /// 0 unless every coordinate lies below 2^-32 or above 2^32 in magnitude; then the scene is
    /// stored at unit size, where the tests round as they do at any other scale (frame.hpp).
    int frame_exponent() const { return frame_.exponent(); }

    /// The generic front-to-back walk all queries share. `visitor` provides
    ///   bool enter(const Aabb<Scalar>& box, Scalar& key)  // visit box? key orders siblings (smaller first)
    ///   Scalar cutoff() const                             // skip a pending node whose key is larger
    ///   bool leaf(const Primitive&, std::uint32_t id)     // id = input index; true stops the walk
    /// and may add, to test all children of a traversal node at once,
    ///   unsigned enter_wide(const TraversalNode&, Scalar keys[Width]) const  // bit i: enter lane i
    /// which sees the node as stored: for a scene whose coordinates all lie below 2^-32 or above
    /// 2^32, scaled by 2^frame_exponent() (frame.hpp).
    /// Uses a fixed stack and no recursion or allocation. The root's own box is not tested:
    /// the walk starts with its children.
    /// The visitor may be a temporary.
    template <class NodeVisitor>
    void traverse_nodes(NodeVisitor&& visitor) const {
        using V = std::remove_reference_t<NodeVisitor>;
        constexpr bool wide = detail::has_enter_wide<V, TraversalNode, Scalar>::value;
        constexpr bool enter = wide || detail::has_node_enter<V, Scalar>::value;
        constexpr bool cutoff = detail::has_node_cutoff<V, Scalar>::value;
        constexpr bool leaf_call = detail::has_node_leaf<V, Primitive>::value;
        static_assert(enter, "Bvh::traverse_nodes: the visitor needs 'bool enter(const Aabb<Scalar>& box, Scalar& key)' "
                             "(or 'unsigned enter_wide(const TraversalNode&, Scalar* keys)')");
        static_assert(cutoff, "Bvh::traverse_nodes: the visitor needs 'Scalar cutoff() const'");
        static_assert(leaf_call, "Bvh::traverse_nodes: the visitor needs 'bool leaf(const Primitive&, std::uint32_t id)'");
        if constexpr (enter && cutoff && leaf_call) walk_nodes(visitor);
    }

    /// Walks the primitives whose boxes `ray` reaches, the children of each traversal node in
    /// the order the ray enters their boxes (nearest first), calling
    /// visitor(const Primitive&, std::uint32_t id, Ray<Scalar>& ray) -> bool for each. The
    /// visitor may shorten ray.tmax (later boxes beyond it are skipped) and returns true to
    /// stop. An invalid ray (see is_valid) visits nothing.
    template <class Visitor>
    void traverse(const Ray<Scalar>& ray, Visitor&& visitor) const {
        constexpr bool callable = detail::is_ray_visitor_v<std::remove_reference_t<Visitor>, Primitive>;
        static_assert(callable, "Bvh::traverse: the visitor must be callable as visitor(const Primitive&, std::uint32_t id, "
                                "Ray<Scalar>& ray) and return bool (true stops the walk)");
        if constexpr (callable) walk_ray(ray, visitor);
    }

    /// The nearest hit with t in [ray.tmin, ray.tmax], or nothing. Hit::primitive is the input
    /// index (InstanceHit::instance for a tree of instances).
    std::optional<HitType> closest_hit(const Ray<Scalar>& ray) const {
        detail::NoCounters counters;
        return closest_hit(ray, counters);
    }

    /// True when anything is hit with t in [ray.tmin, ray.tmax]; stops at the first hit found.
    bool any_hit(const Ray<Scalar>& ray) const {
        detail::NoCounters counters;
        return any_hit(ray, counters);
    }

    /// closest_hit() with the walk's work counted into `counters` (debug/traversal_cost.hpp).
    template <class Counters>
    std::optional<HitType> closest_hit(const Ray<Scalar>& ray, Counters& counters) const {
        static_assert(is_ray_intersectable_v<Primitive>,
                      "Bvh::closest_hit and any_hit need 'std::optional<Hit<Scalar>> intersect(const Ray<Scalar>&) const' "
                      "on the primitive (primitive.hpp)");
        if constexpr (is_ray_intersectable_v<Primitive>) return closest_hit_checked(ray, counters);
        else return std::nullopt;
    }

    /// any_hit() with the walk's work counted into `counters`.
    template <class Counters>
    bool any_hit(const Ray<Scalar>& ray, Counters& counters) const {
        static_assert(is_ray_intersectable_v<Primitive>,
                      "Bvh::closest_hit and any_hit need 'std::optional<Hit<Scalar>> intersect(const Ray<Scalar>&) const' "
                      "on the primitive (primitive.hpp)");
        if constexpr (is_ray_intersectable_v<Primitive>) return any_hit_checked(ray, counters);
        else return false;
    }

    /// Calls f(const Primitive&, std::uint32_t id) for every primitive whose bounds overlap the
    /// closed box `region`; f returns void, or bool where true stops the query.
    template <class F>
    void query(const Aabb<Scalar>& region, F&& f) const {
        constexpr bool callable = detail::is_region_callback<std::remove_reference_t<F>, Primitive>();
        static_assert(callable, "Bvh::query: the callback must be callable as f(const Primitive&, std::uint32_t id) and "
                                "return void or bool (true stops the query)");
        if constexpr (callable) walk_region(region, f);
    }

    /// Counts, depth, leaf sizes, SAH cost (with the build's cost constants) of the binary tree,
    /// and the memory the tree holds.
    Stats stats() const {
        const std::vector<Node>* binary = binary_.made();
        const std::vector<Node> made = binary ? std::vector<Node>{} : detail::materialize_binary(wide_, frame_);
        Stats s = compute_stats(binary ? *binary : made, options_);
        s.traversal_node_count = wide_.nodes.size();
        s.traversal_width = std::size_t(Width);
        s.memory_bytes = wide_.memory_bytes() + storage_.memory_bytes() + binary_.memory_bytes() + locations_.memory_bytes();
        return s;
    }

private:
    using Storage = std::conditional_t<packed, PackedTriangles<Scalar>, LeafPrimitives<Primitive>>;

    // The bodies of the public queries, instantiated only once their static_asserts hold, so a
    // misuse reports the assertion and not an error from inside the walk.
    template <class NodeVisitor>
    void walk_nodes(NodeVisitor& visitor) const {
        if (wide_.nodes.empty()) return;
        struct Leaf {
            const Storage& storage;
            NodeVisitor& visitor;
            const void* address(std::uint32_t first) const { return storage.address(first); }
            bool operator()(std::uint32_t first, std::uint32_t count, Scalar&) {
                return storage.for_each_in_leaf(first, count, [&](const auto& p, std::uint32_t id) { return visitor.leaf(p, id); });
            }
        } leaf{storage_, visitor};
        if constexpr (detail::has_enter_wide<NodeVisitor, TraversalNode, Scalar>::value) {
            detail::with_kernels(isa_, [&](auto kernels) {
                decltype(kernels)::walk_visitor(wide_.nodes.data(), visitor, leaf);
            });
        } else {
            // enter() is offered the boxes as the scene has them, out of the layout's frame.
            struct Unframed {
                NodeVisitor& visitor;
                const detail::Frame<Scalar>& frame;
                bool enter(const Aabb<Scalar>& box, Scalar& key) { return visitor.enter(frame.from(box), key); }
                Scalar cutoff() const { return visitor.cutoff(); }
            } unframed{visitor, frame_};
            detail::with_kernels(isa_, [&](auto kernels) {
                decltype(kernels)::walk_visitor(wide_.nodes.data(), unframed, leaf);
            });
        }
    }

    template <class Visitor>
    void walk_ray(const Ray<Scalar>& ray, Visitor& visitor) const {
        if (!is_valid(ray) || wide_.nodes.empty()) return;
        struct Leaf {
            const Storage& storage;
            Visitor& visitor;
            Ray<Scalar> ray;
            const typename detail::Frame<Scalar>::FramedRay& framed;
            const void* address(std::uint32_t first) const { return storage.address(first); }
            bool operator()(std::uint32_t first, std::uint32_t count, Scalar& tmax) {
                const bool stop = storage.for_each_in_leaf(first, count, [&](const auto& p, std::uint32_t id) {
                    return bool(visitor(p, id, ray));
                });
                tmax = framed.to_frame(ray.tmax);
                return stop;
            }
        };
        detail::NoCounters counters;
        const auto framed = in_frame(ray);
        if (!frame_.identity() && !is_valid(framed.ray)) return;  // the identity's is `ray`, checked
        Leaf leaf{storage_, visitor, ray, framed};
        detail::with_kernels(isa_, [&](auto kernels) {
            decltype(kernels)::template walk_ray<detail::Order::keys>(wide_.nodes.data(), framed.ray, leaf, counters);
        });
    }

    template <class Counters>
    std::optional<HitType> closest_hit_checked(const Ray<Scalar>& ray, Counters& counters) const {
        if (wide_.nodes.empty()) return std::nullopt;
        if constexpr (packed) {
            // The kernels check the ray they are given (valid_ray): the caller's, or the framed one.
            const auto trace = [&](const Ray<Scalar>& r) {
                return detail::with_kernels(isa_, [&](auto kernels) {
                    return decltype(kernels)::closest_hit(wide_.nodes.data(), storage_.packs(), r, counters);
                });
            };
            // Scenes of ordinary size (nearly all) trace the caller's ray as it is: no copy into
            // a framed ray (its long double offset costs a root-missing ray a sixth of its
            // instructions).
            if (BVH_LIKELY(frame_.identity())) return trace(ray);
            if (!is_valid(ray)) return std::nullopt;  // before frame_.to, which needs finite values
            const auto framed = frame_.to(ray, bounds_);
            auto hit = trace(framed.ray);
            if (hit) hit->t = framed.to_caller(hit->t);
            return hit;
        } else {
            return intersect_primitives<false>(ray, counters);
        }
    }

    template <class Counters>
    bool any_hit_checked(const Ray<Scalar>& ray, Counters& counters) const {
        if (wide_.nodes.empty()) return false;
        if constexpr (packed) {
            const auto trace = [&](const Ray<Scalar>& r) {
                return detail::with_kernels(isa_, [&](auto kernels) {
                    return decltype(kernels)::any_hit(wide_.nodes.data(), storage_.packs(), r, counters);
                });
            };
            if (BVH_LIKELY(frame_.identity())) return trace(ray);  // as closest_hit_checked
            return is_valid(ray) && trace(frame_.to(ray, bounds_).ray);
        } else {
            return intersect_primitives<true>(ray, counters).has_value();
        }
    }

    template <class F>
    void walk_region(const Aabb<Scalar>& region, F& f) const {
        if (wide_.nodes.empty()) return;
        struct Leaf {
            const Storage& storage;
            const Aabb<Scalar>& region;
            F& f;
            const void* address(std::uint32_t first) const { return storage.address(first); }
            bool operator()(std::uint32_t first, std::uint32_t count, Scalar&) {
                return storage.for_each_in_leaf(first, count, [&](const auto& p, std::uint32_t id) {
                    if (!p.bounds().overlaps(region)) return false;
                    if constexpr (std::is_void_v<std::invoke_result_t<F&, const Primitive&, std::uint32_t>>) {
                        f(p, id);
                        return false;
                    } else {
                        return bool(f(p, id));
                    }
                });
            }
        } leaf{storage_, region, f};
        const Aabb<Scalar> framed = frame_.identity() ? region : frame_.to_outward(region);
        detail::with_kernels(isa_, [&](auto kernels) { decltype(kernels)::walk_region(wide_.nodes.data(), framed, leaf); });
    }

    /// `ray` in the layout's frame (the same ray for scenes of ordinary size).
    typename detail::Frame<Scalar>::FramedRay in_frame(const Ray<Scalar>& ray) const {
        return frame_.identity() ? typename detail::Frame<Scalar>::FramedRay{ray} : frame_.to(ray, bounds_);
    }

    /// closest_hit / any_hit for primitives other than packed triangles: their own intersect,
    /// with the ray prepared once (WatertightRay) when the primitive accepts it; any_hit uses
    /// the primitive's own any_hit when it has one (an instance asks its tree for any hit).
    template <bool Any, class Counters>
    std::optional<HitType> intersect_primitives(const Ray<Scalar>& ray, Counters& counters) const {
        using Prepared = std::conditional_t<has_prepared_intersect_v<Primitive>, WatertightRay<Scalar>, Ray<Scalar>>;
        struct Leaf {
            const Storage& storage;
            Prepared prepared;
            const typename detail::Frame<Scalar>::FramedRay& framed;
            std::optional<HitType> best;
            const void* address(std::uint32_t first) const { return storage.address(first); }
            bool operator()(std::uint32_t first, std::uint32_t count, Scalar& tmax) {
                const bool stop = storage.for_each_in_leaf(first, count, [&](const Primitive& p, std::uint32_t id) {
                    if constexpr (Any && has_any_hit_v<Primitive> && std::is_same_v<Prepared, Ray<Scalar>>) {
                        if (!p.any_hit(prepared)) return false;
                        best = HitType{};
                        return true;
                    }
                    std::optional<HitType> hit = p.intersect(prepared);
                    if (!hit || (best && !(hit->t < best->t))) return false;
                    set_input_index(*hit, id);
                    best = hit;
                    prepared.tmax = hit->t;
                    return Any;
                });
                if (best) tmax = framed.to_frame(best->t);
                return stop;
            }
        };
        if (!is_valid(ray)) return std::nullopt;  // before in_frame, which needs finite values
        const auto framed = in_frame(ray);
        if (!frame_.identity() && !is_valid(framed.ray)) return std::nullopt;  // the identity's is `ray`
        Leaf leaf{storage_, Prepared(ray), framed, std::nullopt};
        detail::with_kernels(isa_, [&](auto kernels) {
            decltype(kernels)::template walk_ray<Any ? detail::Order::lanes : detail::Order::octant>(
                wide_.nodes.data(), framed.ray, leaf, counters);
        });
        return leaf.best;
    }

    /// Builds the new tree beside the old one and swaps them at the end (nothing that can throw
    /// comes after the first member changes), so that any failure leaves the tree as it was.
    void build(std::vector<Primitive> primitives, const SplitPolicy& policy) { build_from(primitives, policy); }

    /// build() from any source of primitives in input order: size() and operator[] (a vector,
    /// or MeshTriangles, which makes each triangle when asked).
    template <class Source>
    void build_from(Source& primitives, const SplitPolicy& policy) {
        if (primitives.size() > std::numeric_limits<std::uint32_t>::max())
            detail::throw_error(std::invalid_argument("bvh::Bvh: more than 2^32 - 1 primitives (" +
                                                      std::to_string(primitives.size()) + ")"));
        const Isa isa = resolve_isa(options_.isa);
        if (!isa_available(isa))
            detail::throw_error(std::invalid_argument(std::string("bvh::Bvh: BuildOptions::isa = ") + to_string(isa) +
                                                      ", but those kernels are not compiled in or this CPU cannot run them"));
        on_executor(primitives.size(), [&](Executor& executor) { build_on(primitives, policy, isa, executor); });
    }

    /// Runs f(executor) on BuildOptions' executor, or on a pool of BuildOptions::threads for
    /// `items` primitives (fewer than a parallel build needs start no thread).
    template <class F>
    void on_executor(std::size_t items, F&& f) const {
        if (options_.executor) return f(*options_.executor);
        const std::size_t threads = detail::resolve_threads(options_.threads);
        const std::size_t parallel_build = 2 * std::max<std::size_t>(options_.parallel_threshold, 1);
        if (threads > 1 && items >= std::min(parallel_build, parallel_items)) {
            ThreadPool pool(threads);
            return f(pool);
        }
        SequentialExecutor sequential;
        f(sequential);
    }

    /// Checks every primitive's bounds and centroid (throws std::invalid_argument naming the
    /// lowest bad index) and returns the box of all. each(i, box, centroid) sees every
    /// primitive; those of a chunk with a bad one may be seen before the throw.
    template <class Source, class Each>
    static Aabb<Scalar> checked_bounds(const Source& primitives, Executor& executor, Each&& each) {
        Aabb<Scalar> scene;
        std::mutex scene_merge;
        // Chunks run in index order and each stops at its first bad primitive, so the error
        // (the first one rethrown) names the lowest bad index, as a serial loop would.
        detail::for_each_chunk(executor, primitives.size(), parallel_items, [&](std::size_t begin, std::size_t end) {
            Aabb<Scalar> chunk;
            if (!bounds_if_valid(primitives, begin, end, each, chunk))
                chunk = bounds_one_by_one(primitives, begin, end, each);
            const std::lock_guard<std::mutex> lock(scene_merge);
            scene.extend(chunk);
        });
        return scene;
    }

    /// `box` with -0 made +0 (x + 0 rounds it so). A union keeps the first of two equal bounds:
    /// the scene box, merged from the workers' pieces as they finish, and the bins of a node
    /// binned in pieces (build_parallel), would otherwise depend on the workers in the sign of
    /// a zero where the input has both.
    static Aabb<Scalar> without_negative_zeros(const Aabb<Scalar>& box) {
        return {box.min + Scalar(0), box.max + Scalar(0)};
    }

    /// checked_bounds() of primitives [begin, end) into `box`, without a branch per primitive:
    /// the checks are summed over the range. False when one failed or a primitive threw, for
    /// bounds_one_by_one to find it (`box` is then unspecified).
    template <class Source, class Each>
    static bool bounds_if_valid(const Source& primitives, std::size_t begin, std::size_t end, Each& each,
                                Aabb<Scalar>& box) {
        // x - x is 0 for a finite x, NaN for an infinite or NaN one, and a NaN stays NaN in a
        // sum. A sum of a primitive's values is not finite when one of them is not (nor when it
        // overflows, for coordinates near the largest finite: the careful loop then accepts).
        Scalar not_finite = 0;
        unsigned ordered = 1;
        Aabb<Scalar> chunk;
#if BVH_EXCEPTIONS
        try {
#endif
            for (std::size_t i = begin; i < end; ++i) {
                const Aabb<Scalar> bounds = without_negative_zeros(primitives[i].bounds());
                const Vec3<Scalar> centroid = primitives[i].centroid();
                const Vec3<Scalar> sum = (bounds.min + bounds.max) + centroid;
                const Vec3<Scalar> zero_if_finite = sum - sum;
                not_finite += zero_if_finite.x + zero_if_finite.y + zero_if_finite.z;
                ordered &= unsigned(bounds.min.x <= bounds.max.x) & unsigned(bounds.min.y <= bounds.max.y) &
                           unsigned(bounds.min.z <= bounds.max.z);
                each(i, bounds, centroid);
                chunk.extend(bounds);
            }
#if BVH_EXCEPTIONS
        } catch (...) {
            return false;  // the careful loop rethrows it, or what an earlier primitive is found to be
        }
#endif
        box = chunk;
        return ordered != 0 && not_finite == 0;
    }

    /// checked_bounds() of primitives [begin, end), stopping at the first bad one.
    template <class Source, class Each>
    static Aabb<Scalar> bounds_one_by_one(const Source& primitives, std::size_t begin, std::size_t end, Each& each) {
        Aabb<Scalar> chunk;
        for (std::size_t i = begin; i < end; ++i) {
            Aabb<Scalar> box;
            Vec3<Scalar> centroid;
            // A primitive may reject itself (an instance with a singular transform); the
            // message gets the index, which only the tree knows. (Without exceptions the
            // primitive's own message is printed before the abort.)
#if BVH_EXCEPTIONS
            try {
                box = primitives[i].bounds();
                centroid = primitives[i].centroid();
            } catch (const std::invalid_argument& e) {
                throw std::invalid_argument("bvh::Bvh: primitive " + std::to_string(i) + ": " + e.what());
            }
#else
            box = primitives[i].bounds();
            centroid = primitives[i].centroid();
#endif
            if (!is_finite(box.min) || !is_finite(box.max) || !is_finite(centroid))
                detail::throw_error(
                    std::invalid_argument("bvh::Bvh: primitive " + std::to_string(i) + " has a non-finite bound"));
            if (box.empty())
                detail::throw_error(
                    std::invalid_argument("bvh::Bvh: primitive " + std::to_string(i) + " has an empty bound"));
            box = without_negative_zeros(box);
            each(i, box, centroid);
            chunk.extend(box);
        }
        return chunk;
    }

    template <class Source>
    void build_on(Source& primitives, const SplitPolicy& policy, Isa isa, Executor& executor) {
        detail::HugePageVector<PrimitiveRef<Scalar>> refs;
        // Faulted in with one call: with threads, glibc often hands the last build's buffers
        // back to the kernel, and this one would then fault page by page.
        detail::reserve_huge(refs, primitives.size(), true);
        refs.resize(primitives.size());
        const Aabb<Scalar> scene = checked_bounds(primitives, executor, [&](std::size_t i, const Aabb<Scalar>& box, const Vec3<Scalar>& centroid) {
            refs[i] = {box, centroid, std::uint32_t(i)};
        });
        // A scene of tiny or huge coordinates is built and stored in its frame (frame.hpp).
        const detail::Frame<Scalar> frame(scene);
        if (!frame.identity())
            detail::for_each_chunk(executor, refs.size(), parallel_items, [&](std::size_t begin, std::size_t end) {
                for (std::size_t i = begin; i < end; ++i) {
                    // A tiny negative bound can round to -0 in the frame.
                    refs[i].bounds = without_negative_zeros(frame.to_outward(refs[i].bounds));
                    // A triangle's centroid is taken in the frame: p / 3 rounds differently for
                    // subnormal coordinates, and the tree would not be the unit-scale one.
                    if constexpr (packed) {
                        const Primitive& t = primitives[i];
                        refs[i].centroid = Primitive{frame.to(t.p0), frame.to(t.p1), frame.to(t.p2)}.centroid();
                    } else {
                        refs[i].centroid = frame.to(refs[i].centroid);
                    }
                }
            });
        detail::WideTree<Scalar, Width> wide;
        Storage storage;
        build_valid(primitives, refs, executor, policy, frame, wide, storage);
        // Commit: moves of vectors and copies of plain values.
        wide_ = std::move(wide);
        storage_ = std::move(storage);
        frame_ = frame;
        bounds_ = scene;
        isa_ = isa;
        binary_.reset();
        locations_.reset();
    }

    /// refit() from any source of primitives in input order (a vector, a mesh's faces).
    template <class Source>
    void refit_from(const Source& moved) {
        if (moved.size() != size())
            detail::throw_error(std::invalid_argument("bvh::Bvh::refit: " + std::to_string(moved.size()) +
                                                      " primitives, but the tree holds " + std::to_string(size())));
        if (empty()) return;
        on_executor(moved.size(), [&](Executor& executor) {
            const Aabb<Scalar> scene = checked_bounds(moved, executor, [](std::size_t, const Aabb<Scalar>&, const Vec3<Scalar>&) {});
            // Nothing below throws (but a throwing copy of a primitive, before any change).
            const detail::Frame<Scalar> frame(scene);
            if constexpr (packed) {
                storage_.refit(moved, executor, frame);
            } else {
                storage_.refit(moved, executor);
                if constexpr (has_prepare_v<Primitive>) storage_.prepare(executor);
            }
            refit_boxes(frame, executor);
            frame_ = frame;
            bounds_ = scene;
        });
        binary_.reset();
    }

    /// refit()'s box pass: each leaf lane's box from its primitives, each inner lane's from
    /// the lanes of its node, children before parents (a wide node's children come after it).
    /// With more than one thread, the subtrees two levels below the root are refitted in
    /// parallel, then the nodes above them.
    void refit_boxes(const detail::Frame<Scalar>& frame, Executor& executor) {
        // From the storage, just written in leaf order: no second pass over the input's order.
        const auto leaf_box = [&](std::uint32_t first, std::uint32_t count) {
            if constexpr (packed)
                return storage_.leaf_box(first, count);
            else
                return storage_.leaf_box(first, count, frame);
        };
        const auto node_box = [&](std::uint32_t n) {
            Aabb<Scalar> box;
            for (int lane = 0; lane < Width; ++lane)
                if (wide_.nodes[n].used(lane)) box.extend(wide_.nodes[n].box(lane));
            return box;
        };
        // Refits node n and its subtree down to (not into) wide depth `stop` (n at `depth`);
        // nodes at `stop` are taken as refitted. Recursion as deep as the tree (<= 64 levels).
        const auto refit_node = [&](auto& self, std::uint32_t n, int depth, int stop) -> Aabb<Scalar> {
            TraversalNode& node = wide_.nodes[n];
            Aabb<Scalar> total;
            for (int lane = 0; lane < Width; ++lane) {
                if (!node.used(lane)) continue;
                const std::uint32_t child = node.index[lane];
                const Aabb<Scalar> box = node.is_leaf(lane) ? leaf_box(child, node.count(lane))
                                         : depth + 1 == stop ? node_box(child)
                                                             : self(self, child, depth + 1, stop);
                node.set_box(lane, box);
                total.extend(box);
            }
            detail::set_octant_orders(node);
            return total;
        };
        constexpr int never = -1;
        if (executor.size() <= 1) {
            refit_node(refit_node, 0, 0, never);
            return;
        }
        // The inner nodes two levels down: at most Width^2, independent of each other.
        std::uint32_t frontier[std::size_t(Width) * std::size_t(Width)];
        std::size_t frontier_size = 0;
        const TraversalNode& root = wide_.nodes[0];
        for (int lane = 0; lane < Width; ++lane) {
            if (!root.used(lane) || root.is_leaf(lane)) continue;
            const TraversalNode& child = wide_.nodes[root.index[lane]];
            for (int grand = 0; grand < Width; ++grand)
                if (child.used(grand) && !child.is_leaf(grand)) frontier[frontier_size++] = child.index[grand];
        }
        detail::for_each_chunk(executor, frontier_size, 2, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) refit_node(refit_node, frontier[i], 2, never);
        });
        refit_node(refit_node, 0, 0, 2);
    }

    /// Loops over fewer items than this (validation) stay on one thread.
    static constexpr std::size_t parallel_items = 1 << 16;
    /// The collapse's SAH weighs a traversal node's test against a leaf block's as equal: both are
    /// one SIMD pass over one to four cache lines (the grouping barely depends on the ratio:
    /// the same node count on the bunny for ratios 0.5 to 2).
    static constexpr double node_test_cost = 1.0, leaf_test_cost = 1.0;
    /// Primitives a leaf tests at once, for the SAH: a triangle pack holds 4.
    static constexpr std::size_t leaf_block = packed ? std::size_t(TrianglePack<Scalar>::lanes) : 1;

    /// build() after validation (refs hold every primitive's bounds in `frame`, in input
    /// order), into `wide` and `storage`.
    template <class Source>
    void build_valid(Source& primitives, detail::HugePageVector<PrimitiveRef<Scalar>>& refs,
                     Executor& executor, const SplitPolicy& policy, const detail::Frame<Scalar>& frame,
                     detail::WideTree<Scalar, Width>& wide, Storage& storage) const {
        std::vector<Node> binary =
            detail::Builder<Scalar, SplitPolicy, MaxLeafTriangles>::build(refs, options_, policy, executor, leaf_block);
        if constexpr (!is_trusted_policy_v<SplitPolicy>) check_policy_output(primitives, refs, frame, binary);
        if constexpr (packed) {
            std::vector<std::uint32_t> first_pack;
            storage.build(primitives, refs, binary, executor, frame, first_pack);
            if constexpr (std::is_same_v<Source, std::vector<Primitive>>)
                std::vector<Primitive>().swap(primitives);  // the packs are the only copy
            detail::collapse(binary, wide, node_test_cost, leaf_test_cost, leaf_block, executor,
                             options_.parallel_threshold, [&](std::uint32_t n) { return first_pack[n]; });
        } else {
            detail::collapse(binary, wide, node_test_cost, leaf_test_cost, leaf_block, executor,
                             options_.parallel_threshold, [&](std::uint32_t n) { return binary[n].index; });
            storage.build(primitives, refs, executor);
            if constexpr (has_prepare_v<Primitive>) storage.prepare(executor);
        }
    }

    /// After a policy that is not the library's own: the references must still name every input
    /// primitive once, and every box is recomputed from the primitives' own bounds (leaves) and
    /// the children's boxes (inner nodes), whatever the policy did to the references' boxes or
    /// handed back as the children's.
    template <class Source>
    static void check_policy_output(const Source& primitives,
                                    const detail::HugePageVector<PrimitiveRef<Scalar>>& refs,
                                    const detail::Frame<Scalar>& frame, std::vector<Node>& binary) {
        std::vector<bool> seen(primitives.size(), false);
        for (const auto& ref : refs) {
            if (ref.index >= primitives.size() || seen[ref.index])
                detail::throw_error(std::invalid_argument(
                    "bvh::Bvh: the split policy changed the primitive references (input index " + std::to_string(ref.index) +
                    (ref.index >= primitives.size() ? " is out of range)" : " appears twice)")));
            seen[ref.index] = true;
        }
        for (std::size_t n = binary.size(); n-- > 0;) {  // children come after their parent
            Node& node = binary[n];
            Aabb<Scalar> box;
            if (node.is_leaf()) {
                for (std::uint32_t i = node.index; i < node.index + node.count; ++i)
                    box.extend(frame.to_outward(primitives[refs[i].index].bounds()));
            } else {
                box = merge(binary[node.index].bounds, binary[node.index + 1].bounds);
            }
            node.bounds = box;
        }
    }

    detail::WideTree<Scalar, Width> wide_;
    Storage storage_;
    Aabb<Scalar> bounds_{};
    detail::LazyVector<Node> binary_;
    detail::LazyVector<std::uint32_t> locations_;  ///< input id -> place in storage_ (see primitive())
    detail::Frame<Scalar> frame_;
    BuildOptions options_;
    Isa isa_ = resolve_isa(Isa::automatic);
};

}  // namespace bvh
