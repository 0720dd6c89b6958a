#pragma once
/// \file off_read.hpp
/// Reading OFF meshes (Geomview's Object File Format) into a `bvh::Mesh`.
///
/// Accepted: the header keywords OFF, COFF, NOFF and CNOFF (the counts may follow on the
/// same line, even glued to the keyword as in "OFF490 518 0"), or no keyword at all;
/// `#` comments on their own lines or after data; blank lines; LF, CRLF or CR line ends;
/// tabs; a UTF-8 byte order mark; numbers in any notation `std::from_chars` reads (1, 1.5, -2e-3, .5); extra numbers
/// after a vertex's x y z (colours, normals) and after a face's indices (colours); polygons
/// of any size, fan-triangulated as (v0, vi, vi+1); a non-zero edge count (ignored).
/// Rejected with `OffError` naming file, line and reason: everything else, including the
/// ST/4/n variants and binary OFF, which this reader does not implement.
///
/// The whole file is read into memory and parsed with `std::from_chars` over the bounded
/// buffer: no per-number iostream, no strtod on unterminated text (where the standard library
/// lacks from_chars for floating point, io/from_chars.hpp reads the same numbers). Nothing is
/// reserved from a count beyond what the remaining bytes could hold, so a lying header
/// cannot exhaust memory; a mesh is returned only when the whole file parsed.

#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <istream>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>

#include "bvh/error.hpp"
#include "bvh/io/from_chars.hpp"
#include "bvh/io/off_error.hpp"
#include "bvh/mesh.hpp"

namespace bvh::io {

namespace detail {

/// A single-pass OFF parser over an in-memory buffer. It tracks the 1-based line and what
/// it is reading (header, vertex i, face i) so that every error says where it happened.
template <class T>
class OffParser {
    static_assert(std::is_floating_point_v<T>, "OFF meshes hold float or double coordinates");

public:
    OffParser(std::string_view text, std::string name)
        : begin_(text.empty() ? "" : text.data()),  // never a null cursor, even for an empty view
          pos_(begin_),
          end_(begin_ + text.size()),
          name_(std::move(name)) {}

    Mesh<T> parse() {
        Mesh<T> mesh;
        // A UTF-8 byte order mark, as some Windows tools write, is not content.
        if (std::string_view(pos_, static_cast<std::size_t>(end_ - pos_)).substr(0, 3) == "\xEF\xBB\xBF") pos_ += 3;
        const Counts counts = parse_header();
        parse_vertices(mesh, counts.vertices);
        parse_faces(mesh, counts.faces);
        section_ = "after the faces";
        if (next_content_line()) {
            fail("unexpected " + quote_token() + ": the header declares " + std::to_string(counts.faces) +
                 " faces and all have been read");
        }
        return mesh;
    }

private:
    struct Counts {
        std::uint64_t vertices = 0, faces = 0;
    };

    // The shortest possible lines ("0 0 0" and "3 0 0 0" plus a line break) bound how many
    // items the remaining bytes can hold; reserving more would trust the header too much.
    static constexpr std::size_t min_vertex_line_bytes = 6;
    static constexpr std::size_t min_face_line_bytes = 8;
    static constexpr std::uint64_t max_index_count = std::numeric_limits<std::uint32_t>::max();

    Counts parse_header() {
        section_ = "header";
        if (!next_content_line()) fail_at_end("empty file: expected the 'OFF' header");
        // Without a keyword the first line holds the counts (Geomview makes the keyword optional).
        const std::string_view first = scan_token_at(pos_);
        if (first.find_first_not_of("0123456789") != std::string_view::npos) parse_keyword();
        if (!has_token()) {
            next_line();
            if (!next_content_line()) fail_at_end("unexpected end of file: expected the vertex, face and edge counts");
        }
        Counts counts;
        counts.vertices = read_count("vertex count");
        if (!has_token()) fail("expected the face count after the vertex count");
        counts.faces = read_count("face count");
        if (has_token()) read_count("edge count");  // optional in practice, and unused
        if (has_token()) fail("unexpected " + quote_token() + " after the vertex, face and edge counts");
        if (counts.vertices > max_index_count) {
            fail("vertex count " + std::to_string(counts.vertices) + " exceeds 2^32 - 1 (indices are 32-bit)");
        }
        if (counts.faces > max_index_count) {
            fail("face count " + std::to_string(counts.faces) + " exceeds 2^32 - 1 (triangle ids are 32-bit)");
        }
        next_line();
        return counts;
    }

    // [C][N]OFF, optionally followed by the counts; ST, 4, n and BINARY are recognised only
    // to be refused by name.
    void parse_keyword() {
        const char* const start = pos_;
        const std::string_view word = scan_token();
        std::string_view rest = word;
        const bool texture = consume_prefix(rest, "ST");
        consume_prefix(rest, "C");
        consume_prefix(rest, "N");
        const bool homogeneous = consume_prefix(rest, "4");
        const bool dimension = consume_prefix(rest, "n");
        if (!consume_prefix(rest, "OFF") || (!rest.empty() && !is_digit(rest.front()))) {
            pos_ = start;
            fail("expected the 'OFF' header keyword, found " + quote_token());
        }
        const std::string keyword(word.substr(0, word.size() - rest.size()));
        if (texture || homogeneous || dimension) {
            fail("'" + keyword + "' files are not supported (only OFF, COFF, NOFF and CNOFF)");
        }
        // "OFF490 518 0" (seen in ModelNet): the counts start right after the keyword.
        pos_ -= rest.size();
        if (has_token() && scan_token_at(pos_) == "BINARY") fail("binary OFF is not supported, only ASCII OFF");
    }

    void parse_vertices(Mesh<T>& mesh, std::uint64_t count) {
        section_ = "vertex";
        mesh.vertices.reserve(affordable(count, min_vertex_line_bytes));
        for (item_ = 0; item_ < count; ++item_) {
            if (!next_content_line()) {
                fail_at_end("unexpected end of file: the header declares " + std::to_string(count) +
                            " vertices, found " + std::to_string(item_));
            }
            Vec3<T> p;
            for (int axis = 0; axis < 3; ++axis) {
                if (!has_token()) {
                    fail("expected 3 coordinates, found " + std::to_string(axis) + " (vertex lines must hold x y z)");
                }
                p[axis] = read_real<T>("coordinate");
            }
            // COFF colours, NOFF normals: checked to be numbers, then dropped.
            while (has_token()) read_real<double>("vertex colour or normal component");
            mesh.vertices.push_back(p);
            next_line();
        }
    }

    void parse_faces(Mesh<T>& mesh, std::uint64_t count) {
        section_ = "face";
        mesh.faces.reserve(affordable(count, min_face_line_bytes));
        const std::uint64_t vertex_count = mesh.vertices.size();
        for (item_ = 0; item_ < count; ++item_) {
            if (!next_content_line()) {
                fail_at_end("unexpected end of file: the header declares " + std::to_string(count) +
                            " faces, found " + std::to_string(item_));
            }
            const std::uint64_t corners = read_count("number of face vertices");
            if (corners < 3) fail("a face needs at least 3 vertices, this one declares " + std::to_string(corners));
            // Fan triangulation streams the polygon: no per-face storage, so a huge declared
            // corner count costs nothing before the line runs out.
            std::uint32_t first = 0, previous = 0;
            for (std::uint64_t corner = 0; corner < corners; ++corner) {
                if (!has_token()) {
                    fail("the face declares " + std::to_string(corners) + " vertices but lists " +
                         std::to_string(corner));
                }
                const std::uint32_t index = read_index(vertex_count);
                if (corner == 0) {
                    first = index;
                } else if (corner >= 2) {
                    mesh.faces.push_back({first, previous, index});
                }
                previous = index;
            }
            while (has_token()) read_real<double>("face colour component");
            next_line();
        }
    }

    // --- lexical layer --------------------------------------------------------------------

    static bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f'; }
    static bool is_line_break(char c) { return c == '\n' || c == '\r'; }
    static bool is_digit(char c) { return c >= '0' && c <= '9'; }
    bool is_delimiter(const char* p) const { return p == end_ || is_blank(*p) || is_line_break(*p) || *p == '#'; }

    static bool consume_prefix(std::string_view& text, std::string_view prefix) {
        if (text.substr(0, prefix.size()) != prefix) return false;
        text.remove_prefix(prefix.size());
        return true;
    }

    /// Skips blanks; true when a token follows on the current line (a comment ends the line).
    bool has_token() {
        while (pos_ != end_ && is_blank(*pos_)) ++pos_;
        return !is_delimiter(pos_);
    }

    /// Moves past the rest of the current line (comment included) and its line break.
    void next_line() {
        while (pos_ != end_ && !is_line_break(*pos_)) ++pos_;
        if (pos_ == end_) return;
        if (*pos_ == '\r' && pos_ + 1 != end_ && pos_[1] == '\n') ++pos_;
        ++pos_;
        ++line_;
    }

    /// Skips blank and comment-only lines; false at the end of the file.
    bool next_content_line() {
        while (!has_token()) {
            if (pos_ == end_) return false;
            next_line();
        }
        return true;
    }

    std::string_view scan_token_at(const char* p) const {
        const char* q = p;
        while (!is_delimiter(q)) ++q;
        return {p, static_cast<std::size_t>(q - p)};
    }
    std::string_view scan_token() {
        const std::string_view token = scan_token_at(pos_);
        pos_ += token.size();
        return token;
    }

    /// Capacity to reserve for `count` items of at least `min_bytes` each in what is left.
    std::size_t affordable(std::uint64_t count, std::size_t min_bytes) const {
        const std::uint64_t room = static_cast<std::uint64_t>(end_ - pos_) / min_bytes + 1;
        return static_cast<std::size_t>(count < room ? count : room);
    }

    /// A finite number of type F. Underflow rounds to zero or a subnormal (as decimal
    /// conversion should); overflow and inf/nan are errors.
    template <class F>
    F read_real(const char* what) {
        const char* first = skip_plus(pos_);
        F value{};
        auto [last, error] = from_chars_real(first, end_, value);
        if (error == std::errc::result_out_of_range && is_delimiter(last)) {
            value = narrow_out_of_range<F>(first, last, what);
        } else if (error != std::errc() || !is_delimiter(last)) {
            fail(std::string("expected a number (") + what + "), found " + quote_token());
        }
        if (!std::isfinite(value)) fail(std::string("non-finite ") + what + " " + quote_token());
        pos_ = last;
        return value;
    }

    // from_chars reports both overflow and underflow as out of range. Reading the digits
    // again in the widest type tells them apart; this path is cold (never taken by files
    // that save_off wrote).
    template <class F>
    F narrow_out_of_range(const char* first, const char* last, const char* what) {
        long double wide = 0;
        const auto [wide_last, wide_error] = from_chars_real(first, last, wide);
        if (wide_error == std::errc() && wide_last == last &&
            std::fabs(wide) <= static_cast<long double>(std::numeric_limits<F>::max())) {
            return static_cast<F>(wide);
        }
        fail(std::string(what) + " " + quote_token() + " is out of range for " +
             (std::is_same_v<F, float> ? "float" : "double"));
    }

    /// A non-negative integer; '-' and overflow get their own messages.
    std::uint64_t read_count(const char* what) {
        const char* first = skip_plus(pos_);
        if (*first == '-') fail(std::string("negative ") + what + " " + quote_token());
        std::uint64_t value = 0;
        const auto [last, error] = std::from_chars(first, end_, value);
        if (error == std::errc::result_out_of_range && is_delimiter(last)) {
            fail(std::string(what) + " " + quote_token() + " is too large");
        }
        if (error != std::errc() || !is_delimiter(last)) {
            fail(std::string("expected a non-negative integer (") + what + "), found " + quote_token());
        }
        pos_ = last;
        return value;
    }

    std::uint32_t read_index(std::uint64_t vertex_count) {
        const char* const start = pos_;
        const std::uint64_t index = read_count("vertex index");
        if (index >= vertex_count) {
            pos_ = start;
            fail("vertex index " + quote_token() + " is out of range: the file has " + std::to_string(vertex_count) +
                 " vertices (indices are 0-based)");
        }
        return static_cast<std::uint32_t>(index);
    }

    /// from_chars refuses a leading '+', which some writers emit before a digit.
    const char* skip_plus(const char* p) const {
        if (p != end_ && *p == '+' && p + 1 != end_ && (is_digit(p[1]) || p[1] == '.')) return p + 1;
        return p;
    }

    // --- errors ---------------------------------------------------------------------------

    /// The token at the cursor, quoted, shortened and with unprintable bytes escaped.
    std::string quote_token() const {
        constexpr std::size_t max_shown = 40;
        const std::string_view token = scan_token_at(pos_);
        std::string shown = "'";
        for (std::size_t i = 0; i < token.size() && i < max_shown; ++i) {
            const auto byte = static_cast<unsigned char>(token[i]);
            if (byte >= 0x20 && byte < 0x7f) {
                shown += static_cast<char>(byte);
            } else {
                static constexpr char hex[] = "0123456789abcdef";
                shown += "\\x";
                shown += hex[byte >> 4];
                shown += hex[byte & 15];
            }
        }
        if (token.size() > max_shown) shown += "...";
        return shown + "'";
    }

    [[noreturn]] void fail(const std::string& reason) const { bvh::detail::throw_error(OffError(name_, line_, where() + reason)); }

    /// At the end of the file the cursor sits after the last line break; the error belongs
    /// to the last line that exists.
    [[noreturn]] void fail_at_end(const std::string& reason) const {
        const bool ends_with_break = end_ != begin_ && is_line_break(end_[-1]);
        bvh::detail::throw_error(OffError(name_, ends_with_break && line_ > 1 ? line_ - 1 : line_, reason));
    }

    std::string where() const {
        const std::string section = section_;
        if (section == "vertex" || section == "face") return section + " " + std::to_string(item_) + ": ";
        return section + ": ";
    }

    const char* begin_;
    const char* pos_;
    const char* end_;
    std::string name_;
    std::size_t line_ = 1;
    const char* section_ = "header";
    std::uint64_t item_ = 0;
};

/// The whole content of a stream; OffError when reading fails.
inline std::string read_all(std::istream& in, const std::string& name) {
    std::string data;
    char chunk[1 << 16];
    while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
        data.append(chunk, static_cast<std::size_t>(in.gcount()));
    }
    if (in.bad()) bvh::detail::throw_error(OffError(name, 0, "read error"));
    return data;
}

/// The whole content of a file, sized once up front; OffError when it cannot be read.
inline std::string read_all(const std::string& path) {
    struct Closer {
        void operator()(std::FILE* file) const { std::fclose(file); }
    };
    errno = 0;
    const std::unique_ptr<std::FILE, Closer> file(std::fopen(path.c_str(), "rb"));
    if (!file) bvh::detail::throw_error(OffError(path, 0, "cannot open file: " + std::generic_category().message(errno)));
    std::string data;
    std::error_code size_error;
    const std::uintmax_t size = std::filesystem::file_size(path, size_error);  // fails for non-regular files
    if (!size_error && size <= data.max_size()) data.resize(static_cast<std::size_t>(size));
    std::size_t used = std::fread(data.data(), 1, data.size(), file.get());
    // Whatever the size hint said (pipes, files that grow), read on to the real end.
    char chunk[1 << 16];
    for (std::size_t got; (got = std::fread(chunk, 1, sizeof chunk, file.get())) > 0;) {
        data.resize(used);
        data.append(chunk, got);
        used += got;
    }
    if (std::ferror(file.get())) bvh::detail::throw_error(OffError(path, 0, "read error: " + std::generic_category().message(errno)));
    data.resize(used);
    return data;
}

}  // namespace detail

/// Parses OFF text held in memory; `name` is used in error messages.
template <class T = float>
Mesh<T> parse_off(std::string_view text, const std::string& name = "<memory>") {
    return detail::OffParser<T>(text, name).parse();
}

/// Reads an OFF mesh from a stream (to its end); `name` is used in error messages.
template <class T = float>
Mesh<T> read_off(std::istream& in, const std::string& name = "<stream>") {
    const std::string text = detail::read_all(in, name);
    return parse_off<T>(text, name);
}

/// Loads an OFF file. Throws OffError ("path:line: reason") if it cannot be read or parsed.
template <class T = float>
Mesh<T> load_off(const std::string& path) {
    const std::string text = detail::read_all(path);
    return parse_off<T>(text, path);
}

}  // namespace bvh::io
