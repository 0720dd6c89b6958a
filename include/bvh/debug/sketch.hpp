#pragma once
/// \file sketch.hpp
/// A coloured polygon soup for looking at boxes, rays and triangles in a mesh viewer such as
/// MeshLab, written as OFF with one RGB colour per face. Debug output only: bvh.hpp does not
/// include it.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "bvh/aabb.hpp"
#include "bvh/error.hpp"
#include "bvh/triangle.hpp"
#include "bvh/vec3.hpp"

namespace bvh::debug {

/// 8-bit RGB, the face colour of OFF files.
struct Colour {
    std::uint8_t r = 200, g = 200, b = 200;
};

/// Polygons over shared vertices, each face with its own colour.
template <class T>
struct Sketch {
    std::vector<Vec3<T>> vertices;
    std::vector<std::vector<std::uint32_t>> faces;  ///< indices into vertices, counter-clockwise
    std::vector<Colour> colours;                    ///< one per face

    /// Adds `box` as 8 vertices and 6 outward-facing quads; as quads (not triangles), a
    /// viewer's wireframe mode shows just the box's 12 edges. An empty box adds nothing.
    void add_box(const Aabb<T>& box, Colour colour) {
        if (box.empty()) return;
        const std::uint32_t first = std::uint32_t(vertices.size());
        for (int corner = 0; corner < 8; ++corner)
            vertices.push_back({corner & 1 ? box.max.x : box.min.x, corner & 2 ? box.max.y : box.min.y,
                                corner & 4 ? box.max.z : box.min.z});
        // Corner bits: 1 = +x, 2 = +y, 4 = +z; each quad is counter-clockwise seen from outside.
        static constexpr std::uint32_t quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                                      {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
        for (const auto& quad : quads) add_face({first + quad[0], first + quad[1], first + quad[2], first + quad[3]}, colour);
    }

    /// Adds the segment from `from` to `to` as two crossed quads of the given width, so it
    /// stays visible from every side. A zero-length segment adds nothing.
    void add_segment(const Vec3<T>& from, const Vec3<T>& to, T width, Colour colour) {
        const Vec3<T> along = to - from;
        if (!(glm::length(along) > 0)) return;
        const Vec3<T> axis = glm::normalize(along);
        // Any vector not parallel to the segment gives the two perpendicular directions.
        const Vec3<T> helper = std::abs(axis.x) < T(0.9) ? Vec3<T>(1, 0, 0) : Vec3<T>(0, 1, 0);
        const Vec3<T> side = glm::normalize(glm::cross(axis, helper)) * (width / 2);
        const Vec3<T> other = glm::normalize(glm::cross(axis, side)) * (width / 2);
        for (const Vec3<T>& offset : {side, other}) {
            const std::uint32_t first = std::uint32_t(vertices.size());
            vertices.insert(vertices.end(), {from - offset, from + offset, to + offset, to - offset});
            add_face({first, first + 1, first + 2, first + 3}, colour);
        }
    }

    /// Adds triangles as they are.
    void add_triangles(const std::vector<Triangle<T>>& triangles, Colour colour) {
        for (const auto& triangle : triangles) {
            const std::uint32_t first = std::uint32_t(vertices.size());
            vertices.insert(vertices.end(), {triangle.p0, triangle.p1, triangle.p2});
            add_face({first, first + 1, first + 2}, colour);
        }
    }

    void add_face(std::vector<std::uint32_t> face, Colour colour) {
        faces.push_back(std::move(face));
        colours.push_back(colour);
    }
};

/// Writes `sketch` as OFF: "OFF", "V F 0", the vertices, then "n i0 .. in-1 r g b" per face
/// (the colour form of the OFF specification, read by MeshLab). Coordinates are written with
/// max_digits10 digits, so they read back exactly.
template <class T>
void write_off(std::ostream& out, const Sketch<T>& sketch) {
    out.precision(std::numeric_limits<T>::max_digits10);
    out << "OFF\n" << sketch.vertices.size() << ' ' << sketch.faces.size() << " 0\n";
    for (const auto& v : sketch.vertices) out << v.x << ' ' << v.y << ' ' << v.z << '\n';
    for (std::size_t f = 0; f < sketch.faces.size(); ++f) {
        out << sketch.faces[f].size();
        for (const std::uint32_t index : sketch.faces[f]) out << ' ' << index;
        const Colour c = f < sketch.colours.size() ? sketch.colours[f] : Colour{};
        out << ' ' << int(c.r) << ' ' << int(c.g) << ' ' << int(c.b) << '\n';
    }
}

/// write_off into the file at `path`; throws std::runtime_error naming the path on failure.
template <class T>
void save_off(const std::string& path, const Sketch<T>& sketch) {
    std::ofstream out(path);
    if (!out) bvh::detail::throw_error(std::runtime_error(path + ": cannot open for writing"));
    write_off(out, sketch);
    out.flush();
    if (!out) bvh::detail::throw_error(std::runtime_error(path + ": write failed"));
}

}  // namespace bvh::debug
