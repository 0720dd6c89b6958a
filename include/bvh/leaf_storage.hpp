#pragma once
/// \file leaf_storage.hpp
/// What the leaves of the traversal layout point into. Triangles are stored as packs
/// (triangle_pack.hpp), the tree's only copy of them; any other primitive is stored in leaf
/// order as given, with the input index of each.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <type_traits>
#include <utility>
#include <vector>

#include "bvh/frame.hpp"
#include "bvh/huge_pages.hpp"
#include "bvh/node.hpp"
#include "bvh/parallel.hpp"
#include "bvh/platform.hpp"
#include "bvh/split/split.hpp"
#include "bvh/triangle_pack.hpp"

namespace bvh {

template <class T>
struct Triangle;

/// True for the triangle types that the tree stores in packs and tests four at a time.
template <class P>
inline constexpr bool is_packed_triangle_v =
    std::is_same_v<P, Triangle<float>> || std::is_same_v<P, Triangle<double>>;

namespace detail {

/// A leaf of the binary tree: its node, first primitive and count.
struct LeafRef {
    std::uint32_t node, first, count;
};

/// The leaves of `binary` in leaf order (depth first, left first).
template <class T>
std::vector<LeafRef> leaves_in_order(const std::vector<BvhNode<T>>& binary) {
    std::vector<LeafRef> leaves;
    leaves.reserve((binary.size() + 1) / 2);
    std::uint32_t stack[64 + 1];  // one pending right child per level
    int top = 0;
    std::uint32_t n = 0;
    for (;;) {
        const BvhNode<T>& node = binary[n];
        if (!node.is_leaf()) {
            stack[top++] = node.index + 1;
            n = node.index;
            continue;
        }
        leaves.push_back({n, node.index, node.count});
        if (top == 0) break;
        n = stack[--top];
    }
    return leaves;
}

}  // namespace detail

/// The triangles of a tree in packs of four, leaf by leaf (a leaf of n triangles takes
/// ceil(n / 4) packs), and a random-access view of them in leaf order.
template <class T>
class PackedTriangles {
public:
    using Pack = TrianglePack<T>;

    /// A read-only range of the triangles in leaf order; elements are returned by value.
    class View {
    public:
        using value_type = Triangle<T>;
        using size_type = std::size_t;
        class iterator {
        public:
            using iterator_category = std::forward_iterator_tag;
            using value_type = Triangle<T>;
            using difference_type = std::ptrdiff_t;
            using pointer = void;
            using reference = Triangle<T>;
            iterator() = default;
            Triangle<T> operator*() const { return storage_->triangle(pack_, lane_); }
            iterator& operator++() {
                if (++lane_ == Pack::lanes || storage_->packs_[pack_].id[lane_] == Pack::padding) ++pack_, lane_ = 0;
                return *this;
            }
            iterator operator++(int) {
                iterator old = *this;
                ++*this;
                return old;
            }
            friend bool operator==(const iterator& a, const iterator& b) { return a.pack_ == b.pack_ && a.lane_ == b.lane_; }
            friend bool operator!=(const iterator& a, const iterator& b) { return !(a == b); }

        private:
            friend class View;
            iterator(const PackedTriangles* s, std::size_t pack, int lane) : storage_(s), pack_(pack), lane_(lane) {}
            const PackedTriangles* storage_ = nullptr;
            std::size_t pack_ = 0;
            int lane_ = 0;
        };

        explicit View(const PackedTriangles& s) : storage_(&s) {}
        std::size_t size() const { return storage_->size_; }
        bool empty() const { return storage_->size_ == 0; }
        /// The triangle at leaf-order position i (a binary search over the packs).
        Triangle<T> operator[](std::size_t i) const {
            const auto [pack, lane] = storage_->locate(i);
            return storage_->triangle(pack, lane);
        }
        iterator begin() const { return iterator(storage_, 0, 0); }
        iterator end() const { return iterator(storage_, storage_->packs_.size(), 0); }

    private:
        const PackedTriangles* storage_;
    };

    /// Packs `triangles` (input order) for the leaves of `binary`, scaled into `frame`;
    /// `leaf_order[i].index` is the input index of leaf-order position i. Returns, for each
    /// binary node that is a leaf, its first pack, in `first_pack` (indexed by binary node).
    template <class Source, class Refs>
    void build(const Source& triangles, const Refs& leaf_order, const std::vector<BvhNode<T>>& binary,
               Executor& executor, const detail::Frame<T>& frame, std::vector<std::uint32_t>& first_pack) {
        size_ = triangles.size();
        frame_ = frame;
        packs_.clear();
        first_.clear();
        first_pack.assign(binary.size(), 0);
        if (binary.empty()) return;
        const auto leaves = detail::leaves_in_order(binary);
        std::vector<std::uint32_t> start(leaves.size() + 1, 0);
        for (std::size_t k = 0; k < leaves.size(); ++k) {
            start[k + 1] = start[k] + packs_for(leaves[k].count);
            first_pack[leaves[k].node] = start[k];
        }
        detail::reserve_huge(packs_, start.back(), true);
        packs_.resize(start.back());
        first_.resize(start.back());
        detail::for_each_chunk(executor, leaves.size(), std::size_t(1) << 14, [&](std::size_t begin, std::size_t end) {
            for (std::size_t k = begin; k < end; ++k) {
                const std::uint32_t first = leaves[k].first, count = leaves[k].count;
                // The reads of `triangles` are in leaf order, scattered over the input, and were
                // four fifths of this pass (perf, bunny): start each 32 leaf-order positions
                // ahead so that their cache misses overlap (leaves are consecutive in leaf order).
                constexpr std::size_t ahead = 32;
                const std::size_t prefetch_end = std::min<std::size_t>(first + count + ahead, leaf_order.size());
                for (std::size_t i = first + ahead; i < prefetch_end; ++i)
                    detail::prefetch(address_of(triangles, leaf_order[i].index));
                for (std::uint32_t p = 0; p < packs_for(count); ++p) {
                    Pack& pack = packs_[start[k] + p];
                    first_[start[k] + p] = first + 4 * p;
                    for (int lane = 0; lane < Pack::lanes; ++lane) {
                        const std::uint32_t offset = 4 * p + std::uint32_t(lane);
                        const bool real = offset < count;
                        const std::uint32_t input = leaf_order[first + (real ? offset : 4 * p)].index;
                        const Triangle<T> t = triangles[input];
                        pack.set(lane, frame.identity() ? t : Triangle<T>{frame.to(t.p0), frame.to(t.p1), frame.to(t.p2)},
                                 real ? input : Pack::padding);
                    }
                }
            }
        });
    }

    /// Writes the moved triangles (input order, as many as built) into their lanes, scaled
    /// into `frame`; the leaf order and the packs stay where they are. Allocates nothing.
    template <class Source>
    void refit(const Source& moved, Executor& executor, const detail::Frame<T>& frame) {
        frame_ = frame;
        detail::for_each_chunk(executor, packs_.size(), std::size_t(1) << 14, [&](std::size_t begin, std::size_t end) {
            for (std::size_t p = begin; p < end; ++p) {
                // The reads of `moved` are in leaf order, scattered over the input: start them
                // a few packs ahead so that their cache misses overlap.
                constexpr std::size_t ahead = 8;
                if (p + ahead < end)
                    for (int lane = 0; lane < Pack::lanes; ++lane) {
                        const std::uint32_t id = packs_[p + ahead].id[lane];
                        if (id != Pack::padding) detail::prefetch(address_of(moved, id));
                    }
                Pack& pack = packs_[p];
                for (int lane = 0; lane < Pack::lanes; ++lane) {
                    const std::uint32_t id = pack.id[lane];
                    const Triangle<T> t = moved[id == Pack::padding ? pack.id[0] : id];
                    pack.set(lane, frame.identity() ? t : Triangle<T>{frame.to(t.p0), frame.to(t.p1), frame.to(t.p2)}, id);
                }
            }
        });
    }

    std::size_t size() const { return size_; }
    View view() const { return View(*this); }
    const Pack* packs() const { return packs_.data(); }
    std::size_t pack_count() const { return packs_.size(); }
    /// For each input id, the pack holding it (its lane is found among the pack's four ids).
    std::vector<std::uint32_t> locations() const {
        std::vector<std::uint32_t> pack_of(size_);
        for (std::size_t p = 0; p < packs_.size(); ++p)
            for (int lane = 0; lane < Pack::lanes; ++lane)
                if (packs_[p].id[lane] != Pack::padding) pack_of[packs_[p].id[lane]] = std::uint32_t(p);
        return pack_of;
    }
    /// The triangle of input id `id`, held by pack `pack` (from locations()).
    Triangle<T> at_location(std::uint32_t pack, std::uint32_t id) const {
        int lane = 0;
        while (lane + 1 < Pack::lanes && packs_[pack].id[lane] != id) ++lane;
        return triangle(pack, lane);
    }
    /// Input index of the triangle at leaf-order position i.
    std::uint32_t original_index(std::size_t i) const {
        const auto [pack, lane] = locate(i);
        return packs_[pack].id[lane];
    }
    /// Calls f(triangle, input index) for the `count` triangles of the leaf at pack `first`;
    /// stops when f returns true, and returns whether it did.
    template <class F>
    bool for_each_in_leaf(std::uint32_t first, std::uint32_t count, F&& f) const {
        for (std::uint32_t i = 0; i < count; ++i)
            if (f(triangle(first + i / 4, int(i % 4)), packs_[first + i / 4].id[i % 4])) return true;
        return false;
    }
    /// Box of the `count` triangles of the leaf at pack `first`, in the frame (the coordinates
    /// the walk tests).
    Aabb<T> leaf_box(std::uint32_t first, std::uint32_t count) const {
        Aabb<T> box;
        for (std::uint32_t i = 0; i < count; ++i) {
            const Pack& pack = packs_[first + i / 4];
            const int lane = int(i % 4);
            for (int vertex = 0; vertex < 3; ++vertex)
                box.extend(Vec3<T>{pack.v[vertex][0][lane], pack.v[vertex][1][lane], pack.v[vertex][2][lane]});
        }
        return box;
    }
    /// The triangle in lane `lane` of pack `pack`, out of the frame.
    Triangle<T> triangle(std::size_t pack, int lane) const {
        const Triangle<T> t = packs_[pack].triangle(lane);
        return frame_.identity() ? t : Triangle<T>{frame_.from(t.p0), frame_.from(t.p1), frame_.from(t.p2)};
    }
    /// Where the leaf at pack `first` starts (for prefetching).
    const void* address(std::uint32_t first) const { return packs_.data() + first; }
    std::size_t memory_bytes() const {
        return detail::HugePageAllocator<Pack>::allocated_bytes(packs_.capacity()) +
               first_.capacity() * sizeof(std::uint32_t);
    }

private:
    static const void* address_of(const std::vector<Triangle<T>>& triangles, std::size_t i) { return &triangles[i]; }
    template <class Source>
    static const void* address_of(const Source& source, std::size_t i) {
        return source.address(i);
    }
    std::pair<std::size_t, int> locate(std::size_t i) const {
        const std::size_t pack = std::size_t(std::upper_bound(first_.begin(), first_.end(), std::uint32_t(i)) - first_.begin()) - 1;
        return {pack, int(i - first_[pack])};
    }

    detail::HugePageVector<Pack> packs_;
    std::vector<std::uint32_t> first_;  ///< leaf-order position of each pack's lane 0
    std::size_t size_ = 0;
    detail::Frame<T> frame_;            ///< the packs' coordinates are the triangles' scaled into it
};

/// Primitives of any other type, in leaf order, with the input index of each.
template <class Primitive>
class LeafPrimitives {
public:
    /// Inputs up to this size are put into leaf order in place (see to_leaf_order).
    static constexpr std::size_t in_place_bytes = std::size_t(8) << 20;

    /// Takes `primitives` (input order) into leaf order: `leaf_order[i].index` is the input
    /// index of leaf-order position i. The input vector becomes the storage when it is small
    /// enough to permute in place.
    template <class Refs>
    void build(std::vector<Primitive>& primitives, Refs& leaf_order, Executor& executor) {
        constexpr std::size_t parallel_items = 1 << 16;
        detail::reserve_huge(ids_, leaf_order.size(), true);
        ids_.resize(leaf_order.size());
        detail::for_each_chunk(executor, leaf_order.size(), parallel_items, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) ids_[i] = leaf_order[i].index;
        });
        // In place while the input fits a cache; beyond that a cycle is a chain of dependent
        // cache misses (1M triangles: 385 -> 512 ms), and a gather into new storage, whose
        // reads are independent and split across threads, is faster.
        if constexpr (std::is_move_assignable_v<Primitive>) {
            if (leaf_order.size() * sizeof(Primitive) <= in_place_bytes) {
                to_leaf_order(primitives, leaf_order);
                primitives_ = std::move(primitives);
                return;
            }
        }
        primitives_.clear();
        detail::reserve_huge(primitives_, leaf_order.size(), true);
        if constexpr (std::is_default_constructible_v<Primitive>) {
            primitives_.resize(leaf_order.size());
            detail::for_each_chunk(executor, leaf_order.size(), parallel_items, [&](std::size_t begin, std::size_t end) {
                for (std::size_t i = begin; i < end; ++i) primitives_[i] = std::move(primitives[leaf_order[i].index]);
            });
        } else {
            for (const auto& ref : leaf_order) primitives_.push_back(std::move(primitives[ref.index]));
        }
    }

    /// Copies the moved primitives (input order, as many as built) into leaf order. Allocates
    /// nothing when Primitive's copy assignment cannot throw; otherwise the copy is made beside
    /// the old storage, so that a throwing copy leaves it as it was.
    void refit(const std::vector<Primitive>& moved, Executor& executor) {
        constexpr std::size_t parallel_items = 1 << 16;
        if constexpr (std::is_nothrow_copy_assignable_v<Primitive>) {
            detail::for_each_chunk(executor, primitives_.size(), parallel_items, [&](std::size_t begin, std::size_t end) {
                for (std::size_t i = begin; i < end; ++i) primitives_[i] = moved[ids_[i]];
            });
        } else {
            std::vector<Primitive> copy;
            copy.reserve(primitives_.size());
            for (const std::uint32_t id : ids_) copy.push_back(moved[id]);
            primitives_.swap(copy);
        }
    }

    /// Calls prepare() on every stored primitive (see primitive.hpp), after build or refit.
    void prepare(Executor& executor) {
        constexpr std::size_t parallel_items = 1 << 16;
        detail::for_each_chunk(executor, primitives_.size(), parallel_items, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) primitives_[i].prepare();
        });
    }

    std::size_t size() const { return primitives_.size(); }
    const std::vector<Primitive>& view() const { return primitives_; }
    std::uint32_t original_index(std::size_t i) const { return ids_[i]; }
    /// For each input id, its leaf-order position.
    std::vector<std::uint32_t> locations() const {
        std::vector<std::uint32_t> position(ids_.size());
        for (std::size_t i = 0; i < ids_.size(); ++i) position[ids_[i]] = std::uint32_t(i);
        return position;
    }
    /// The primitive of input id `id`, at leaf-order position `position` (from locations()).
    const Primitive& at_location(std::uint32_t position, std::uint32_t /*id*/) const { return primitives_[position]; }
    template <class F>
    bool for_each_in_leaf(std::uint32_t first, std::uint32_t count, F&& f) const {
        for (std::uint32_t i = first, last = first + count; i < last; ++i)
            if (f(primitives_[i], ids_[i])) return true;
        return false;
    }
    /// Box of the `count` primitives of the leaf at `first`, scaled outward into `frame`.
    Aabb<typename Primitive::Scalar> leaf_box(std::uint32_t first, std::uint32_t count,
                                              const detail::Frame<typename Primitive::Scalar>& frame) const {
        Aabb<typename Primitive::Scalar> box;
        for (std::uint32_t i = first, last = first + count; i < last; ++i)
            box.extend(frame.identity() ? primitives_[i].bounds() : frame.to_outward(primitives_[i].bounds()));
        return box;
    }
    /// Where the leaf at `first` starts (for prefetching).
    const void* address(std::uint32_t first) const { return primitives_.data() + first; }
    std::size_t memory_bytes() const {
        return primitives_.capacity() * sizeof(Primitive) + ids_.capacity() * sizeof(std::uint32_t);
    }

private:
    /// Moves primitives[ids_[i]] to slot i for every i, in place: the input vector becomes
    /// the leaf-order storage, and a build touches no fresh memory for it (a cold bunny build
    /// faulted 610 times for a second copy). Each cycle of the permutation is followed once,
    /// through the compact ids_ (the next slot is a load that hits the cache);
    /// leaf_order[i].index = i marks slot i as placed.
    template <class Refs>
    void to_leaf_order(std::vector<Primitive>& primitives, Refs& leaf_order) const {
        for (std::uint32_t start = 0; start < leaf_order.size(); ++start) {
            if (leaf_order[start].index == start) continue;
            Primitive carried = std::move(primitives[start]);
            std::uint32_t slot = start;
            for (;;) {
                leaf_order[slot].index = slot;
                const std::uint32_t from = ids_[slot];
                if (from == start) break;
                primitives[slot] = std::move(primitives[from]);
                slot = from;
            }
            primitives[slot] = std::move(carried);
        }
    }

    std::vector<Primitive> primitives_;
    std::vector<std::uint32_t> ids_;
};

}  // namespace bvh
