#pragma once
/// \file mesh.hpp
/// An indexed triangle mesh and its conversion to triangle primitives. No I/O here:
/// reading and writing OFF files lives in bvh/io/off.hpp.

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "bvh/error.hpp"
#include "bvh/triangle.hpp"
#include "bvh/vec3.hpp"

namespace bvh {

/// An indexed triangle mesh: shared vertex positions and faces of three 0-based indices
/// into `vertices`. Polygons read from files are fan-triangulated before they get here.
template <class T = float>
struct Mesh {
    using Scalar = T;
    /// Index triple (i, j, k) of one triangle, counter-clockwise seen from its front side.
    using Face = std::array<std::uint32_t, 3>;

    std::vector<Vec3<T>> vertices;  ///< vertex positions
    std::vector<Face> faces;        ///< triangles as indices into `vertices`
};

/// One `Triangle<T>` per face, in face order, so that `Hit::primitive` of a tree built from
/// the result is the face index. Throws `std::out_of_range` naming the first face that
/// refers to a vertex the mesh does not have.
template <class T>
std::vector<Triangle<T>> triangles(const Mesh<T>& mesh) {
    std::vector<Triangle<T>> result;
    result.reserve(mesh.faces.size());
    const std::size_t vertex_count = mesh.vertices.size();
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
        const auto& face = mesh.faces[f];
        for (const std::uint32_t index : face) {
            if (index >= vertex_count) {
                detail::throw_error(std::out_of_range("bvh::triangles: face " + std::to_string(f) + " refers to vertex " +
                                                      std::to_string(index) + " but the mesh has " +
                                                      std::to_string(vertex_count) + " vertices"));
            }
        }
        result.push_back({mesh.vertices[face[0]], mesh.vertices[face[1]], mesh.vertices[face[2]]});
    }
    return result;
}

}  // namespace bvh
