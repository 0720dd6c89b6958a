#pragma once
/// \file off_write.hpp
/// Writing a `bvh::Mesh` as an ASCII OFF file that reads back bit-exactly.
///
/// Coordinates are written with `std::to_chars`' shortest representation, which by
/// definition parses back to the same float or double (-0 and subnormals included), so
/// load -> save -> load is lossless. The output is the plain form every OFF reader knows:
/// "OFF", "V F 0", one "x y z" line per vertex, one "3 i j k" line per face.

#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "bvh/error.hpp"
#include "bvh/io/off_error.hpp"
#include "bvh/mesh.hpp"

namespace bvh::io {

namespace detail {

/// Formats into a fixed block and hands it to the stream in large writes.
class OffWriter {
public:
    explicit OffWriter(std::ostream& out) : out_(out) {}
    ~OffWriter() = default;
    OffWriter(const OffWriter&) = delete;
    OffWriter& operator=(const OffWriter&) = delete;

    template <class V>
    void number(V value) {
        // Room for the longest shortest-form double ("-2.2250738585072014e-308") or uint64.
        if (static_cast<std::size_t>(block_.data() + block_.size() - cursor_) < 32) flush();
        cursor_ = std::to_chars(cursor_, block_.data() + block_.size(), value).ptr;
    }
    void put(char c) {
        if (cursor_ == block_.data() + block_.size()) flush();
        *cursor_++ = c;
    }
    void text(const char* s) {
        while (*s) put(*s++);
    }
    void flush() {
        out_.write(block_.data(), cursor_ - block_.data());
        cursor_ = block_.data();
    }

private:
    std::ostream& out_;
    std::array<char, 1 << 16> block_{};
    char* cursor_ = block_.data();
};

/// Throws std::invalid_argument for a mesh whose OFF file could not be read back.
template <class T>
void check_writable(const Mesh<T>& mesh) {
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
        const Vec3<T>& p = mesh.vertices[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
            bvh::detail::throw_error(std::invalid_argument("write_off: vertex " + std::to_string(i) +
                                                           " has a non-finite coordinate, which OFF cannot hold"));
        }
    }
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
        for (const std::uint32_t index : mesh.faces[f]) {
            if (index >= mesh.vertices.size()) {
                bvh::detail::throw_error(std::invalid_argument("write_off: face " + std::to_string(f) + " refers to vertex " +
                                                               std::to_string(index) + " but the mesh has " +
                                                               std::to_string(mesh.vertices.size()) + " vertices"));
            }
        }
    }
}

}  // namespace detail

/// Writes `mesh` as ASCII OFF. Throws `std::invalid_argument` for a mesh no OFF reader
/// could take back (a non-finite coordinate, a face index past the vertices) before
/// writing anything, and OffError (named `name`) when the stream fails.
template <class T>
void write_off(std::ostream& out, const Mesh<T>& mesh, const std::string& name = "<stream>") {
    detail::check_writable(mesh);
    {
        detail::OffWriter writer(out);
        writer.text("OFF\n");
        writer.number(mesh.vertices.size());
        writer.put(' ');
        writer.number(mesh.faces.size());
        writer.text(" 0\n");
        for (const Vec3<T>& p : mesh.vertices) {
            writer.number(p.x);
            writer.put(' ');
            writer.number(p.y);
            writer.put(' ');
            writer.number(p.z);
            writer.put('\n');
        }
        for (const auto& face : mesh.faces) {
            writer.text("3 ");
            writer.number(face[0]);
            writer.put(' ');
            writer.number(face[1]);
            writer.put(' ');
            writer.number(face[2]);
            writer.put('\n');
        }
        writer.flush();
    }
    out.flush();
    if (!out) bvh::detail::throw_error(OffError(name, 0, "write error"));
}

/// Saves `mesh` as an ASCII OFF file (see write_off). Throws OffError naming `path` when
/// the file cannot be created or written.
template <class T>
void save_off(const std::string& path, const Mesh<T>& mesh) {
    detail::check_writable(mesh);  // before the file is created or truncated
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) bvh::detail::throw_error(OffError(path, 0, "cannot open file for writing"));
    write_off(out, mesh, path);
    out.close();
    if (!out) bvh::detail::throw_error(OffError(path, 0, "write error"));
}

}  // namespace bvh::io
