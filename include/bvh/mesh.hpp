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

namespace detail {

/// Throws std::out_of_range naming the first face of `mesh` that refers to a vertex the mesh
/// does not have; `who` names the caller in the message.
template <class T>
void check_face_indices(const Mesh<T>& mesh, const char* who) {
    const std::size_t vertex_count = mesh.vertices.size();
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
        for (const std::uint32_t index : mesh.faces[f])
            if (index >= vertex_count)
                throw_error(std::out_of_range(std::string(who) + ": face " + std::to_string(f) + " refers to vertex " +
                                              std::to_string(index) + " but the mesh has " +
                                              std::to_string(vertex_count) + " vertices"));
}

}  // namespace detail

/// One `Triangle<T>` per face, in face order, so that `Hit::primitive` of a tree built from
/// the result is the face index. Throws `std::out_of_range` naming the first face that
/// refers to a vertex the mesh does not have.
template <class T>
std::vector<Triangle<T>> triangles(const Mesh<T>& mesh) {
    detail::check_face_indices(mesh, "bvh::triangles");
    std::vector<Triangle<T>> result;
    result.reserve(mesh.faces.size());
    for (const auto& face : mesh.faces)
        result.push_back({mesh.vertices[face[0]], mesh.vertices[face[1]], mesh.vertices[face[2]]});
    return result;
}

/// The faces of a mesh read as triangles where they lie, face f being triangle f: what a tree
/// built from a Mesh reads instead of a vector of triangles. Checks the indices once, when
/// made (std::out_of_range as triangles()); refers to the mesh, so lives no longer than it.
template <class T>
class MeshTriangles {
public:
    explicit MeshTriangles(const Mesh<T>& mesh, const char* who = "bvh::MeshTriangles") : mesh_(&mesh) {
        detail::check_face_indices(mesh, who);
    }
    std::size_t size() const { return mesh_->faces.size(); }
    Triangle<T> operator[](std::size_t f) const {
        const auto& face = mesh_->faces[f];
        return {mesh_->vertices[face[0]], mesh_->vertices[face[1]], mesh_->vertices[face[2]]};
    }
    /// Where face f's indices lie (for prefetching).
    const void* address(std::size_t f) const { return &mesh_->faces[f]; }

private:
    const Mesh<T>* mesh_;
};

}  // namespace bvh
