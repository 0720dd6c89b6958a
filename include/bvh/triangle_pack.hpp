#pragma once
/// \file triangle_pack.hpp
/// Four triangles of one leaf, vertex coordinates lane by lane ("structure of arrays"), so
/// that the watertight test runs on all four at once. The packs are the tree's only copy of
/// its triangles: the leaf-order view is served from them.

#include <cstddef>
#include <cstdint>

#include "bvh/triangle.hpp"

namespace bvh {

/// Triangles of a leaf in lanes 0..3. A leaf of n triangles takes ceil(n / 4) consecutive
/// packs; the unused lanes of its last pack repeat lane 0 (same vertices, so the SIMD test
/// needs no mask and never prefers them: ties go to the lower lane) with id `padding`.
template <class T>
struct alignas(32) TrianglePack {
    static constexpr int lanes = 4;
    static constexpr std::uint32_t padding = ~std::uint32_t(0);

    T v[3][3][lanes];  ///< v[vertex][axis][lane]
    std::uint32_t id[lanes];  ///< input index of the lane's triangle, or `padding`

    Triangle<T> triangle(int lane) const {
        return {{v[0][0][lane], v[0][1][lane], v[0][2][lane]},
                {v[1][0][lane], v[1][1][lane], v[1][2][lane]},
                {v[2][0][lane], v[2][1][lane], v[2][2][lane]}};
    }
    void set(int lane, const Triangle<T>& t, std::uint32_t input_index) {
        v[0][0][lane] = t.p0.x, v[0][1][lane] = t.p0.y, v[0][2][lane] = t.p0.z;
        v[1][0][lane] = t.p1.x, v[1][1][lane] = t.p1.y, v[1][2][lane] = t.p1.z;
        v[2][0][lane] = t.p2.x, v[2][1][lane] = t.p2.y, v[2][2][lane] = t.p2.z;
        id[lane] = input_index;
    }
    /// Byte offset of the lanes of `axis` of `vertex`.
    static constexpr std::size_t offset(int vertex, int axis) {
        return (3 * std::size_t(vertex) + std::size_t(axis)) * lanes * sizeof(T);
    }
};

static_assert(sizeof(TrianglePack<float>) == 160, "a float pack is 144 bytes of vertices and 16 of ids");

/// Packs needed for a leaf of `count` triangles.
constexpr std::uint32_t packs_for(std::uint32_t count) {
    return (count + TrianglePack<float>::lanes - 1) / TrianglePack<float>::lanes;
}

}  // namespace bvh
