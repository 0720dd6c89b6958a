// OFF I/O: what real files contain is accepted, every malformed file is refused with its
// line, save -> load is bit-exact, and no input (truncated or mutated anywhere) crashes.
#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "catch.hpp"

namespace {

using bvh::io::OffError;

template <class T>
bool same_bits(T a, T b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

/// Vertices equal bit for bit (so -0 != +0) and faces equal; reports the first difference.
template <class T>
void require_same_mesh(const bvh::Mesh<T>& actual, const bvh::Mesh<T>& expected) {
    REQUIRE(actual.vertices.size() == expected.vertices.size());
    REQUIRE(actual.faces.size() == expected.faces.size());
    for (std::size_t i = 0; i < expected.vertices.size(); ++i) {
        for (int axis = 0; axis < 3; ++axis) {
            if (!same_bits(actual.vertices[i][axis], expected.vertices[i][axis])) {
                INFO("vertex " << i << " axis " << axis);
                REQUIRE(actual.vertices[i][axis] == expected.vertices[i][axis]);
                REQUIRE(std::signbit(actual.vertices[i][axis]) == std::signbit(expected.vertices[i][axis]));
            }
        }
    }
    for (std::size_t f = 0; f < expected.faces.size(); ++f) {
        if (actual.faces[f] != expected.faces[f]) {
            INFO("face " << f);
            REQUIRE(actual.faces[f][0] == expected.faces[f][0]);
            REQUIRE(actual.faces[f][1] == expected.faces[f][1]);
            REQUIRE(actual.faces[f][2] == expected.faces[f][2]);
        }
    }
}

/// The error that parsing `text` raises; fails the test if it raises none or another kind.
template <class T = float>
OffError parse_error(const std::string& text, const std::string& name = "bad.off") {
    try {
        const auto mesh = bvh::io::parse_off<T>(text, name);
        FAIL("parsed without error: " << mesh.vertices.size() << " vertices, " << mesh.faces.size() << " faces");
    } catch (const OffError& error) {
        return error;
    }
    throw std::logic_error("unreachable");
}

// --- An independent model of what a file says, and a writer of many OFF dialects ---------

/// A polygon mesh as a file describes it, before triangulation.
struct PolygonMesh {
    std::vector<std::array<float, 3>> vertices;
    std::vector<std::vector<std::uint32_t>> polygons;
};

/// Fan triangulation (v0, vi, vi+1), written here independently of the reader.
template <class T>
bvh::Mesh<T> fan_triangulated(const PolygonMesh& source) {
    bvh::Mesh<T> mesh;
    for (const auto& v : source.vertices) mesh.vertices.push_back({T(v[0]), T(v[1]), T(v[2])});
    for (const auto& polygon : source.polygons) {
        for (std::size_t i = 1; i + 1 < polygon.size(); ++i) mesh.faces.push_back({polygon[0], polygon[i], polygon[i + 1]});
    }
    return mesh;
}

PolygonMesh random_polygon_mesh(std::mt19937& random, int vertex_count, int polygon_count) {
    PolygonMesh mesh;
    std::uniform_real_distribution<float> coordinate(-1e3f, 1e3f);
    for (int i = 0; i < vertex_count; ++i) mesh.vertices.push_back({coordinate(random), coordinate(random), coordinate(random)});
    mesh.vertices.push_back({0.0f, -0.0f, std::numeric_limits<float>::denorm_min()});
    mesh.vertices.push_back({std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest(), 1e-30f});
    const auto n = static_cast<std::uint32_t>(mesh.vertices.size());
    for (int f = 0; f < polygon_count; ++f) {
        std::vector<std::uint32_t> polygon(3 + random() % 5);
        for (auto& index : polygon) index = random() % n;
        mesh.polygons.push_back(polygon);
    }
    mesh.polygons.push_back({0, 0, 0});  // a degenerate polygon is kept as it is
    return mesh;
}

/// A float as the test writes it: 9 significant digits, which read back as the same float.
std::string decimal(float value, bool scientific) {
    char number[64];
    std::snprintf(number, sizeof number, scientific ? "%.8e" : "%.9g", double(value));
    return number;
}

/// What a double reader must make of the decimals that `decimal` wrote (strtod is the
/// reference; the reader uses from_chars).
bvh::Mesh<double> read_back_as_double(const bvh::Mesh<float>& mesh, bool scientific) {
    bvh::Mesh<double> result;
    result.faces = mesh.faces;
    for (const auto& v : mesh.vertices) {
        bvh::Vec3<double> p;
        for (int axis = 0; axis < 3; ++axis) p[axis] = std::strtod(decimal(v[axis], scientific).c_str(), nullptr);
        result.vertices.push_back(p);
    }
    return result;
}

/// The ways real OFF files differ from the plain form, each switchable on its own.
struct Dialect {
    int keyword = 0;                 // 0 OFF, 1 COFF, 2 NOFF, 3 CNOFF, 4 no keyword, 5 glued "OFF4 2 0"
    bool counts_on_keyword_line = false;
    bool comments = false;           // whole-line and trailing
    bool blank_lines = false;        // empty and whitespace-only
    int line_end = 0;                // 0 LF, 1 CRLF, 2 CR
    bool tabs = false;
    bool scientific = false;
    int face_colours = 0;            // 0 none, 1 integer RGB, 2 float RGBA
    bool edge_count = true;          // false: the counts line holds only V F
    bool final_line_end = true;
};

std::string render(const PolygonMesh& mesh, const Dialect& dialect) {
    const char* end_of_line = dialect.line_end == 0 ? "\n" : dialect.line_end == 1 ? "\r\n" : "\r";
    const char* gap = dialect.tabs ? "\t " : " ";
    std::string text;
    auto line = [&](const std::string& content) {
        text += content;
        if (dialect.comments) text += std::string(gap) + "# trailing remark";
        text += end_of_line;
        if (dialect.blank_lines) text += std::string(end_of_line) + gap + end_of_line;
    };
    auto real = [&](float value) { return decimal(value, dialect.scientific); };
    if (dialect.comments) text += std::string("# written by test_off.cpp") + end_of_line;
    if (dialect.blank_lines) text += end_of_line;
    static const char* const keywords[] = {"OFF", "COFF", "NOFF", "CNOFF", "", "OFF"};
    std::string counts = std::to_string(mesh.vertices.size()) + gap + std::to_string(mesh.polygons.size());
    if (dialect.edge_count) counts += std::string(gap) + "17";  // a non-zero edge count, ignored
    if (dialect.keyword == 5) {
        line(std::string("OFF") + counts);
    } else if (dialect.keyword == 4) {
        line(counts);
    } else if (dialect.counts_on_keyword_line) {
        line(std::string(keywords[dialect.keyword]) + gap + counts);
    } else {
        line(keywords[dialect.keyword]);
        line(counts);
    }
    const bool colours = dialect.keyword == 1 || dialect.keyword == 3;
    const bool normals = dialect.keyword == 2 || dialect.keyword == 3;
    for (const auto& v : mesh.vertices) {
        std::string content = real(v[0]) + gap + real(v[1]) + gap + real(v[2]);
        if (normals) content += std::string(gap) + "0.0 0.6 -0.8";
        if (colours) content += std::string(gap) + "0.25 0.5 1 1";
        line(content);
    }
    for (const auto& polygon : mesh.polygons) {
        std::string content = std::to_string(polygon.size());
        for (const auto index : polygon) content += gap + std::to_string(index);
        if (dialect.face_colours == 1) content += std::string(gap) + "255 128 0";
        if (dialect.face_colours == 2) content += std::string(gap) + "1.0 0.5 0.0 0.75";
        line(content);
    }
    if (!dialect.final_line_end) {
        while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == '\t' || text.back() == ' ')) {
            text.pop_back();
        }
    }
    return text;
}

std::string with_line_ends(const std::string& text, const char* line_end) {
    std::string result;
    for (const char c : text) {
        if (c == '\n') {
            result += line_end;
        } else {
            result += c;
        }
    }
    return result;
}

const char* const tetrahedron_off =
    "OFF\n"
    "4 4 0\n"
    "0 0 0\n"
    "1 0 0\n"
    "0 1 0\n"
    "0 0 1\n"
    "3 0 2 1\n"
    "3 0 1 3\n"
    "3 1 2 3\n"
    "3 0 3 2\n";

}  // namespace

// --- Accepting what real files contain ---------------------------------------------------

TEST_CASE("OFF: every combination of real-file features reads as the plain mesh", "[off]") {
    std::mt19937 random(20261212);
    const PolygonMesh source = random_polygon_mesh(random, 30, 20);
    const auto expected_float = fan_triangulated<float>(source);
    const bvh::Mesh<double> expected_double[2] = {read_back_as_double(expected_float, false),
                                                  read_back_as_double(expected_float, true)};
    int combinations = 0;
    for (int keyword = 0; keyword < 6; ++keyword) {
        for (int line_end = 0; line_end < 3; ++line_end) {
            for (int face_colours = 0; face_colours < 3; ++face_colours) {
                // All 128 flag sets over the 54 (keyword, line end, colours) triples would be
                // slow; each triple takes a different eighth, so every flag set still occurs.
                const int eighth = (keyword + 6 * line_end + 18 * face_colours) % 8;
                for (int flags = eighth; flags < 128; flags += 8) {
                    Dialect dialect;
                    dialect.keyword = keyword;
                    dialect.line_end = line_end;
                    dialect.face_colours = face_colours;
                    dialect.counts_on_keyword_line = flags & 1;
                    dialect.comments = flags & 2;
                    dialect.blank_lines = flags & 4;
                    dialect.tabs = flags & 8;
                    dialect.scientific = flags & 16;
                    dialect.edge_count = flags & 32;
                    dialect.final_line_end = flags & 64;
                    const std::string text = render(source, dialect);
                    INFO("keyword " << keyword << ", line end " << line_end << ", face colours " << face_colours
                                    << ", flags " << flags << "\n"
                                    << text.substr(0, 300));
                    require_same_mesh(bvh::io::parse_off<float>(text), expected_float);
                    if (flags % 3 == 0) {
                        require_same_mesh(bvh::io::parse_off<double>(text), expected_double[dialect.scientific]);
                    }
                    ++combinations;
                }
            }
        }
    }
    CHECK(combinations == 6 * 3 * 3 * 16);
}

TEST_CASE("OFF: polygons are fan-triangulated in order", "[off]") {
    const auto mesh = bvh::io::parse_off<float>(
        "OFF\n6 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 2 0\n1 2 0\n"
        "4 0 1 2 3\n"
        "5 3 2 5 4 3\n"        // a repeated index makes a degenerate triangle, kept as given
        "3 5 4 3\n");
    const std::vector<std::array<std::uint32_t, 3>> expected = {{0, 1, 2}, {0, 2, 3}, {3, 2, 5}, {3, 5, 4},
                                                                 {3, 4, 3}, {5, 4, 3}};
    CHECK(mesh.faces == expected);
}

TEST_CASE("OFF: header forms, comments, signs and byte order marks", "[off]") {
    const auto plain = bvh::io::parse_off<float>(tetrahedron_off);
    REQUIRE(plain.vertices.size() == 4);
    REQUIRE(plain.faces.size() == 4);
    const char* const variants[] = {
        "OFF 4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n",
        "OFF4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n",
        "4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n",
        "\xEF\xBB\xBFOFF\n4 4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2",
        "# before the header\nOFF# glued comment\n#\n4 4 6#edges\n0 0 0#a\n+1 0 0\n0 +1. -0e0\n0 0 .1e1\n"
        "3 0 2 1 #\n3 +0 1 3\n\t3 1 2 3\t\n   3 0 3 2 0.1 0.2 0.3\n# the end\n\n",
        "COFF\n4 4 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n0 0 1 1 1 1 1\n"
        "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n",
        "NOFF\n4 4 0\n0 0 0 0 0 -1\n1 0 0 1 0 0\n0 1 0 0 1 0\n0 0 1 0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n",
        "CNOFF\n4 4 0\n0 0 0 0 0 -1 1 0 0 1\n1 0 0 1 0 0 1 0 0 1\n0 1 0 0 1 0 1 0 0 1\n0 0 1 0 0 1 1 0 0 1\n"
        "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n",
        "OFF\r\n4 4 0\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n0 0 1\r\n3 0 2 1\r\n3 0 1 3\r\n3 1 2 3\r\n3 0 3 2\r\n",
        "OFF\r4 4 0\r0 0 0\r1 0 0\r0 1 0\r0 0 1\r3 0 2 1\r3 0 1 3\r3 1 2 3\r3 0 3 2\r",
    };
    for (const char* text : variants) {
        INFO(text);
        const auto mesh = bvh::io::parse_off<float>(text);
        CHECK(mesh.vertices == plain.vertices);  // value equality: "-0e0" is allowed to differ in sign
        CHECK(mesh.faces == plain.faces);
    }
}

TEST_CASE("OFF: zero faces, zero vertices, and decimal underflow", "[off]") {
    const auto points = bvh::io::parse_off<float>("OFF\n2 0 0\n1 2 3\n4 5 6");
    CHECK(points.vertices.size() == 2);
    CHECK(points.faces.empty());
    CHECK(bvh::triangles(points).empty());
    const auto nothing = bvh::io::parse_off<double>("OFF\n0 0 0\n");
    CHECK(nothing.vertices.empty());
    CHECK(nothing.faces.empty());

    // Values below the smallest subnormal round to a signed zero, as decimal conversion does;
    // subnormals are kept. Overflow, by contrast, is an error (see the malformed cases).
    const auto tiny = bvh::io::parse_off<float>("OFF\n2 0 0\n1e-50 -1e-50 1e-45\n1e-38 0 0\n");
    CHECK(same_bits(tiny.vertices[0].x, 0.0f));
    CHECK(same_bits(tiny.vertices[0].y, -0.0f));
    CHECK(same_bits(tiny.vertices[0].z, std::numeric_limits<float>::denorm_min()));
    CHECK(tiny.vertices[1].x == 1e-38f);
    const auto tiny_double = bvh::io::parse_off<double>("OFF\n1 0 0\n1e-400 -1e-400 4.9e-324\n");
    CHECK(same_bits(tiny_double.vertices[0].x, 0.0));
    CHECK(same_bits(tiny_double.vertices[0].y, -0.0));
    CHECK(same_bits(tiny_double.vertices[0].z, std::numeric_limits<double>::denorm_min()));
    CHECK(bvh::io::parse_off<double>("OFF\n1 0 0\n1e39 0 0\n").vertices[0].x == 1e39);
}

TEST_CASE("OFF: streams and files give the same mesh as memory", "[off]") {
    const auto from_memory = bvh::io::parse_off<float>(tetrahedron_off);
    std::istringstream stream(tetrahedron_off);
    require_same_mesh(bvh::io::read_off<float>(stream), from_memory);

    const auto path = (std::filesystem::temp_directory_path() /
                       ("bvh_test_off_" + std::to_string(std::random_device{}()) + ".off"))
                          .string();
    bvh::io::save_off(path, from_memory);
    require_same_mesh(bvh::io::load_off(path), from_memory);
    require_same_mesh(bvh::io::load_off<double>(path), fan_triangulated<double>({
        {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}}}));
    std::filesystem::remove(path);

    const OffError missing = [&] {
        try {
            bvh::io::load_off(path);
        } catch (const OffError& error) {
            return error;
        }
        throw std::logic_error("a missing file loaded");
    }();
    CHECK(missing.line() == 0);
    CHECK(missing.file() == path);
    CHECK(std::string(missing.what()).find(path + ": cannot open file") == 0);
}

// --- Rejecting malformed files -----------------------------------------------------------

TEST_CASE("OFF: malformed files are refused with file, line and reason", "[off]") {
    using namespace std::string_literals;
    struct Case {
        std::string text;
        std::size_t line;
        const char* reason;  // a fragment of the message
    };
    // Three vertices and one face; the faults below are made on top of it.
    const Case cases[] = {
        {"", 1, "empty file"},
        {"# nothing but a comment\n\n", 2, "empty file"},
        {"hello world\n", 1, "expected the 'OFF' header keyword, found 'hello'"},
        {"OFFICE 3 1 0\n", 1, "expected the 'OFF' header keyword"},
        {"COFFEE\n3 1 0\n", 1, "expected the 'OFF' header keyword"},
        {"OFF BINARY\n3 1 0\n", 1, "binary OFF is not supported"},
        {"STOFF\n3 1 0\n", 1, "'STOFF' files are not supported"},
        {"4OFF\n3 1 0\n", 1, "'4OFF' files are not supported"},
        {"nOFF\n3\n3 1 0\n", 1, "'nOFF' files are not supported"},
        {"OFF\n", 1, "expected the vertex, face and edge counts"},
        {"OFF\n# counts missing\n", 2, "expected the vertex, face and edge counts"},
        {"OFF\n3\n", 2, "expected the face count"},
        {"OFF\n-3 1 0\n", 2, "negative vertex count '-3'"},
        {"OFF\n3 -1 0\n", 2, "negative face count"},
        {"OFF\n3.0 1 0\n", 2, "expected a non-negative integer (vertex count), found '3.0'"},
        {"OFF\n3 1 zero\n", 2, "(edge count), found 'zero'"},
        {"OFF\n99999999999999999999 1 0\n", 2, "vertex count '99999999999999999999' is too large"},
        {"OFF\n3 18446744073709551616 0\n", 2, "is too large"},
        {"OFF\n4294967296 1 0\n", 2, "exceeds 2^32 - 1"},
        {"OFF\n3 1 0 5\n", 2, "unexpected '5' after the vertex, face and edge counts"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n", 4, "declares 3 vertices, found 2"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1", 5, "vertex 2: expected 3 coordinates, found 2"},
        {"OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", 4, "vertex 1: expected 3 coordinates, found 2"},
        {"OFF\n3 1 0\n0 0 0\n1 abc 0\n0 1 0\n3 0 1 2\n", 4, "vertex 1: expected a number (coordinate), found 'abc'"},
        {"OFF\n3 1 0\n0 0 0\n1.0x 0 0\n0 1 0\n3 0 1 2\n", 4, "found '1.0x'"},
        {"OFF\n3 1 0\n0 0 0\n1,5 0 0\n0 1 0\n3 0 1 2\n", 4, "found '1,5'"},
        {"OFF\n3 1 0\n0 0 0\n1e 0 0\n0 1 0\n3 0 1 2\n", 4, "found '1e'"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0x10\n3 0 1 2\n", 5, "found '0x10'"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 - 0\n3 0 1 2\n", 5, "found '-'"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0 red\n3 0 1 2\n", 5, "(vertex colour or normal component), found 'red'"},
        {"OFF\n3 1 0\nnan 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 3, "vertex 0: non-finite coordinate 'nan'"},
        {"OFF\n3 1 0\n0 inf 0\n1 0 0\n0 1 0\n3 0 1 2\n", 3, "non-finite coordinate 'inf'"},
        {"OFF\n3 1 0\n0 0 -infinity\n1 0 0\n0 1 0\n3 0 1 2\n", 3, "non-finite coordinate '-infinity'"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0 nan\n0 1 0\n3 0 1 2\n", 4, "non-finite vertex colour"},
        {"OFF\n3 1 0\n0 0 0\n1e39 0 0\n0 1 0\n3 0 1 2\n", 4, "coordinate '1e39' is out of range for float"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n", 5, "declares 1 faces, found 0"},
        {"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 6, "declares 2 faces, found 1"},
        {"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# more to come\n\n", 8, "declares 2 faces, found 1"},
        {"OFF\n3 4000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 6, "declares 4000000000 faces, found 1"},
        {"OFF\n4294967295 1 0\n0 0 0\n1 0 0\n0 1 0\n", 5, "declares 4294967295 vertices, found 3"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", 6, "face 0: vertex index '3' is out of range: the file has 3"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 99999999999999999999 1\n", 6, "vertex index '99999999999999999999' is too large"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", 6, "negative vertex index '-1'"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n", 6, "(vertex index), found '1.5'"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", 6, "a face needs at least 3 vertices, this one declares 2"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n1 0\n", 6, "declares 1"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n0\n", 6, "declares 0"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n", 6, "negative number of face vertices"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", 6, "the face declares 4 vertices but lists 3"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n", 6, "declares 4000000000 vertices but lists 3"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n99999999999999999999 0 1 2\n", 6, "number of face vertices '99999999999999999999' is too large"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 red\n", 6, "(face colour component), found 'red'"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", 7, "the header declares 1 faces and all have been read"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n\n# trailer\ngarbage", 9, "unexpected 'garbage'"},
        {"OFF\n3 1 0\n0 0 0\n1 \0 0\n"s, 4, "found '\\x00'"},
    };
    for (const Case& c : cases) {
        for (const char* line_end : {"\n", "\r\n", "\r"}) {
            const std::string text = with_line_ends(c.text, line_end);
            INFO("input:\n" << c.text << "\nline ends: " << (line_end[0] == '\r' ? (line_end[1] ? "CRLF" : "CR") : "LF"));
            const OffError error = parse_error(text);
            CHECK(error.file() == "bad.off");
            CHECK(error.line() == c.line);
            CHECK(std::string(error.what()).rfind("bad.off:" + std::to_string(c.line) + ": ", 0) == 0);
            CHECK_THAT(error.reason(), Catch::Contains(c.reason));
            CHECK_THAT(error.what(), Catch::EndsWith(error.reason()));
        }
    }
}

TEST_CASE("OFF: double files are refused only where double overflows", "[off]") {
    const OffError error = parse_error<double>("OFF\n1 0 0\n\n1e400 0 0\n", "big.off");
    CHECK(error.line() == 4);
    CHECK_THAT(error.reason(), Catch::Contains("vertex 0: coordinate '1e400' is out of range for double"));
}

TEST_CASE("OFF: a failed parse leaves the caller's mesh untouched", "[off]") {
    auto mesh = bvh::io::parse_off<float>(tetrahedron_off);
    const auto before = mesh;
    CHECK_THROWS_AS(mesh = bvh::io::parse_off<float>("OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 4\n"),
                    OffError);
    require_same_mesh(mesh, before);
}

// --- Writing -----------------------------------------------------------------------------

template <class T, class Bits>
bvh::Mesh<T> random_bit_pattern_mesh(std::uint32_t seed, std::size_t vertex_count) {
    std::mt19937_64 random(seed);
    bvh::Mesh<T> mesh;
    const T specials[] = {T(0), -T(0), std::numeric_limits<T>::denorm_min(), -std::numeric_limits<T>::denorm_min(),
                          std::numeric_limits<T>::min() - std::numeric_limits<T>::denorm_min(),  // largest subnormal
                          std::numeric_limits<T>::min(), std::numeric_limits<T>::max(), std::numeric_limits<T>::lowest(),
                          std::numeric_limits<T>::epsilon(), T(1) / T(3), T(0.1), T(1e7), T(123456789)};
    for (std::size_t i = 0; i + 2 < std::size(specials); i += 3) mesh.vertices.push_back({specials[i], specials[i + 1], specials[i + 2]});
    mesh.vertices.push_back({-T(0), -T(0), -T(0)});  // a lost sign on any axis shows
    mesh.vertices.push_back({-std::numeric_limits<T>::denorm_min(), T(0), std::numeric_limits<T>::denorm_min()});
    // Every finite bit pattern equally likely: all exponents, subnormals and signs.
    auto random_finite = [&random] {
        for (;;) {
            const auto bits = static_cast<Bits>(random());
            T value;
            std::memcpy(&value, &bits, sizeof value);
            if (std::isfinite(value)) return value;
        }
    };
    while (mesh.vertices.size() < vertex_count) mesh.vertices.push_back({random_finite(), random_finite(), random_finite()});
    for (std::size_t f = 0; f < vertex_count; ++f) {
        const auto n = static_cast<std::uint64_t>(mesh.vertices.size());
        mesh.faces.push_back({std::uint32_t(random() % n), std::uint32_t(random() % n), std::uint32_t(random() % n)});
    }
    return mesh;
}

TEMPLATE_TEST_CASE("OFF: save -> load is bit-exact for every finite value", "[off]", float, double) {
    using Bits = std::conditional_t<std::is_same_v<TestType, float>, std::uint32_t, std::uint64_t>;
    const auto mesh = random_bit_pattern_mesh<TestType, Bits>(7, 5000);
    std::ostringstream first;
    bvh::io::write_off(first, mesh);
    const auto loaded = bvh::io::parse_off<TestType>(first.str());
    require_same_mesh(loaded, mesh);
    std::ostringstream second;
    bvh::io::write_off(second, loaded);
    CHECK(second.str() == first.str());  // the writer is a fixed point: nothing drifts
    CHECK(first.str().rfind("OFF\n" + std::to_string(mesh.vertices.size()) + " " +
                                std::to_string(mesh.faces.size()) + " 0\n",
                            0) == 0);
}

TEST_CASE("OFF: the writer refuses meshes it could not read back", "[off]") {
    bvh::Mesh<float> mesh = bvh::io::parse_off<float>(tetrahedron_off);
    std::ostringstream out;
    auto bad_index = mesh;
    bad_index.faces[2][1] = 4;
    CHECK_THROWS_AS(bvh::io::write_off(out, bad_index), std::invalid_argument);
    CHECK_THROWS_AS(bvh::triangles(bad_index), std::out_of_range);
    for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
        auto non_finite = mesh;
        non_finite.vertices[3].y = bad;
        CHECK_THROWS_AS(bvh::io::write_off(out, non_finite), std::invalid_argument);
        const auto path = (std::filesystem::temp_directory_path() / "bvh_test_off_never_written.off").string();
        std::filesystem::remove(path);
        CHECK_THROWS_AS(bvh::io::save_off(path, non_finite), std::invalid_argument);
        CHECK_FALSE(std::filesystem::exists(path));
    }
    CHECK(out.str().empty());
    CHECK_THROWS_AS(bvh::io::save_off("/nonexistent-directory/x.off", mesh), OffError);
}

TEST_CASE("OFF: triangles(mesh) follows the face order", "[off]") {
    const auto mesh = bvh::io::parse_off<double>(tetrahedron_off);
    const auto triangles = bvh::triangles(mesh);
    REQUIRE(triangles.size() == mesh.faces.size());
    for (std::size_t f = 0; f < triangles.size(); ++f) {
        CHECK(triangles[f].p0 == mesh.vertices[mesh.faces[f][0]]);
        CHECK(triangles[f].p1 == mesh.vertices[mesh.faces[f][1]]);
        CHECK(triangles[f].p2 == mesh.vertices[mesh.faces[f][2]]);
    }
}

// --- Robustness --------------------------------------------------------------------------

namespace {

/// Parses a copy held in a heap block of exactly its size, so that ASan catches any read
/// past the end; a success must be a consistent mesh, a failure must be an OffError.
void parse_exact_copy(const std::string& text) {
    const std::unique_ptr<char[]> block(new char[text.size() + 1]);  // +1: new char[0] is not a readable byte either
    std::memcpy(block.get(), text.data(), text.size());
    try {
        const auto mesh = bvh::io::parse_off<float>(std::string_view(block.get(), text.size()), "fuzz.off");
        for (const auto& face : mesh.faces) {
            for (const auto index : face) REQUIRE(index < mesh.vertices.size());
        }
        for (const auto& v : mesh.vertices) REQUIRE((std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)));
    } catch (const OffError& error) {
        REQUIRE(error.line() >= 1);
        REQUIRE(error.line() <= static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n') +
                                                          std::count(text.begin(), text.end(), '\r') + 1));
    }
}

}  // namespace

TEST_CASE("OFF: truncating or mutating a file anywhere never crashes", "[off]") {
    const std::string seed_text =
        "\xEF\xBB\xBF# fuzz seed\r\nCOFF 5 3 9\r\n0 0 0 1 1 1 1\n+1.5e0 0 0 0 0 0 0 # c\n\t1 1 -0 .5 .5 .5 1\n"
        "0 1 1e-3 0 0 0 0\n1e-50 2 3E+2 0 0 0 0\n\n5 0 1 2 3 4 255 0 0\n3 4 3 2\n4 0 1 3 2 1.0 0.5 0.0 1.0";
    REQUIRE(bvh::io::parse_off<float>(seed_text).faces.size() == 3 + 1 + 2);
    const char replacements[] = {' ', '\n', '\r', '#', '-', '+', '.', 'e', '9', '0', 'x', '\0', '\t', '\xff'};
    for (std::size_t length = 0; length <= seed_text.size(); ++length) parse_exact_copy(seed_text.substr(0, length));
    for (std::size_t at = 0; at < seed_text.size(); ++at) {
        for (const char replacement : replacements) {
            std::string mutated = seed_text;
            mutated[at] = replacement;
            parse_exact_copy(mutated);
            mutated.erase(at, 1);
            parse_exact_copy(mutated);
        }
    }
    std::mt19937 random(99);
    for (int round = 0; round < 2000; ++round) {
        std::string mutated = seed_text;
        for (int edits = 1 + random() % 4; edits > 0; --edits) {
            mutated[random() % mutated.size()] = static_cast<char>(random() % 256);
        }
        parse_exact_copy(mutated.substr(0, random() % (mutated.size() + 1)));
    }
}

// --- Real meshes -------------------------------------------------------------------------

namespace {

std::string scenes_directory() {
    if (const char* from_environment = std::getenv("BVH_SCENES_DIR")) return from_environment;
#ifdef BVH_SCENES_DIR
    return BVH_SCENES_DIR;
#else
    return {};
#endif
}

/// The text of `"key": value` inside the manifest's object for `file` (flat objects only).
std::string manifest_value(const std::string& manifest, const std::string& file, const std::string& key) {
    const auto object = manifest.find("\"" + file + "\"");
    if (object == std::string::npos) return {};
    const auto object_end = manifest.find('}', object);
    const auto at = manifest.find("\"" + key + "\"", object);
    if (at == std::string::npos || at > object_end) return {};
    auto value = manifest.find(':', at) + 1;
    while (value < manifest.size() && (manifest[value] == ' ' || manifest[value] == '\n')) ++value;
    const auto value_end = manifest.find_first_of(",}\n", value);
    return manifest.substr(value, value_end - value);
}

/// The i-th string of a JSON array of strings like ["-1.5", "2", "3"].
std::string array_item(const std::string& manifest, const std::string& file, const std::string& key, int i) {
    const auto object = manifest.find("\"" + file + "\"");
    auto at = manifest.find('[', manifest.find("\"" + key + "\"", object));
    for (int k = 0;; ++k) {
        const auto open = manifest.find('"', at + 1);
        const auto close = manifest.find('"', open + 1);
        if (k == i) return manifest.substr(open + 1, close - open - 1);
        at = close;
    }
}

}  // namespace

TEST_CASE("OFF: the shared scenes load with their manifest's counts and bounds", "[off][scenes]") {
    const std::filesystem::path directory = scenes_directory();
    std::error_code error;
    if (directory.empty() || !std::filesystem::exists(directory / "manifest.json", error)) {
        WARN("no scenes at '" << directory.string() << "' (set BVH_SCENES_DIR): skipped");
        return;
    }
    std::ifstream manifest_file(directory / "manifest.json");
    const std::string manifest((std::istreambuf_iterator<char>(manifest_file)), std::istreambuf_iterator<char>());
    int scenes = 0;
    for (const auto& entry : std::filesystem::directory_iterator(directory)) {
        if (entry.path().extension() != ".off") continue;
        const std::string name = entry.path().filename().string();
        INFO(name);
        const std::string vertices = manifest_value(manifest, name, "vertices");
        const std::string triangles = manifest_value(manifest, name, "triangles");
        REQUIRE_FALSE(vertices.empty());
        REQUIRE_FALSE(triangles.empty());
        const auto mesh = bvh::io::load_off<float>(entry.path().string());
        CHECK(mesh.vertices.size() == std::stoull(vertices));
        CHECK(mesh.faces.size() == std::stoull(triangles));
        // The manifest's bounds are the file's own digits: rounding them with strtof must
        // give exactly the extremes of the loaded float vertices (rounding is monotonic).
        bvh::Aabb<float> box;
        for (const auto& v : mesh.vertices) box.extend(v);
        for (int axis = 0; axis < 3; ++axis) {
            CHECK(box.min[axis] == std::strtof(array_item(manifest, name, "bbox_min", axis).c_str(), nullptr));
            CHECK(box.max[axis] == std::strtof(array_item(manifest, name, "bbox_max", axis).c_str(), nullptr));
        }
        const auto triangles_of_mesh = bvh::triangles(mesh);
        CHECK(triangles_of_mesh.size() == mesh.faces.size());
        // Real data through the writer and back: bit-exact.
        std::ostringstream saved;
        bvh::io::write_off(saved, mesh);
        require_same_mesh(bvh::io::parse_off<float>(saved.str()), mesh);
        ++scenes;
    }
    CHECK(scenes >= 1);
}

// Not part of the suite (hidden tag): load speed of a multi-million-triangle file.
//   BVH_OFF_SPEED_TRIANGLES=4000000 ./build/tests/bvh_tests "[off-speed]"
TEST_CASE("OFF: load speed of a generated multi-million-triangle file", "[.][off-speed]") {
    const char* requested = std::getenv("BVH_OFF_SPEED_TRIANGLES");
    const std::size_t side = static_cast<std::size_t>(std::sqrt((requested ? std::stod(requested) : 4e6) / 2)) + 1;
    bvh::Mesh<float> grid;  // a height field: side^2 vertices, 2 (side-1)^2 triangles
    std::mt19937 random(1);
    std::uniform_real_distribution<float> height(-1, 1);
    for (std::size_t y = 0; y < side; ++y) {
        for (std::size_t x = 0; x < side; ++x) grid.vertices.push_back({float(x) * 0.37f, float(y) * 0.37f, height(random)});
    }
    for (std::uint32_t y = 0; y + 1 < side; ++y) {
        for (std::uint32_t x = 0; x + 1 < side; ++x) {
            const auto i = static_cast<std::uint32_t>(y * side + x), s = static_cast<std::uint32_t>(side);
            grid.faces.push_back({i, i + 1, i + s + 1});
            grid.faces.push_back({i, i + s + 1, i + s});
        }
    }
    const auto path = (std::filesystem::temp_directory_path() / "bvh_off_speed.off").string();
    using Clock = std::chrono::steady_clock;
    auto seconds = [](Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); };
    const auto save_start = Clock::now();
    bvh::io::save_off(path, grid);
    const double save_seconds = seconds(save_start);
    const double megabytes = double(std::filesystem::file_size(path)) / 1e6;
    // Wall time, and process CPU time too: on a shared machine the latter is the fairer figure.
    double best = 1e30, best_cpu = 1e30;
    for (int run = 0; run < 3; ++run) {
        const auto load_start = Clock::now();
        const std::clock_t cpu_start = std::clock();
        const auto loaded = bvh::io::load_off<float>(path);
        best_cpu = std::min(best_cpu, double(std::clock() - cpu_start) / CLOCKS_PER_SEC);
        best = std::min(best, seconds(load_start));
        if (run == 0) require_same_mesh(loaded, grid);
    }
    const double millions = double(grid.faces.size()) / 1e6;
    WARN(grid.faces.size() << " triangles, " << grid.vertices.size() << " vertices, " << megabytes << " MB: save "
                           << save_seconds << " s, load (best of 3) " << best << " s wall, " << best_cpu << " s CPU = "
                           << best / millions << " s (wall) per million triangles, " << megabytes / best << " MB/s");
    std::filesystem::remove(path);
}

TEST_CASE("OFF: the portable from_chars reads what std::from_chars reads", "[off][from_chars]") {
    // The fallback for standard libraries without floating-point from_chars (libc++ 14) must
    // accept the same text and give the same bits. Where std::from_chars exists it is the
    // reference; everywhere, shortest to_chars output must read back exactly.
    std::vector<std::string> texts = {"1", "1.5", "-2e-3", ".5", "5.", ".", "-", "", "e5", "1e", "1e+", "1e-",
                                      "1e+5x", "+1", " 1", "0x10", "inf", "-inf", "INF", "Infinity", "infinit",
                                      "nan", "nan(12_a)", "nan(", "1e39", "1e-39", "1e-46", "1e309", "1e-310",
                                      "1e-330", "1e5000", "1e-5000", "3.4028235e38", "3.4028236e38", "1.4e-45",
                                      "7e-46", "123456789012345678901234567890", "1..2", "-.e1", "00012", "1,5",
                                      "4.9406564584124654e-324", "2.4703282292062327e-324", "1#c", "2\r\n"};
    std::mt19937_64 engine(5);
    for (int i = 0; i < 20000; ++i) {
        const std::uint64_t bits = engine();
        double d;
        std::memcpy(&d, &bits, sizeof d);
        char text[64];
        std::snprintf(text, sizeof text, i % 3 == 0 ? "%.17g" : i % 3 == 1 ? "%.9g" : "%.3e", d);
        texts.push_back(text);
    }
    std::size_t differ = 0, round_trip = 0;
    const auto compare = [&](auto zero, const std::string& text) {
        using F = decltype(zero);
        F ours = F(7);
        const char* first = text.data();
        const auto mine = bvh::io::detail::from_chars_portable(first, first + text.size(), ours);
#if BVH_HAVE_FLOAT_FROM_CHARS
        F reference = F(7);
        const auto theirs = std::from_chars(first, first + text.size(), reference);
        const bool same_value = std::isnan(ours) ? std::isnan(reference) : same_bits(ours, reference);
        if (mine.ptr != theirs.ptr || mine.ec != theirs.ec || !same_value) {
            if (differ++ < 5) UNSCOPED_INFO("'" << text << "' differs for " << sizeof(F) << "-byte floats");
        }
#endif
        if (mine.ec == std::errc() && std::isfinite(ours)) {
            char shortest[64];
            const auto written = std::to_chars(shortest, shortest + sizeof shortest, ours);
            F back = F(7);
            const auto read = bvh::io::detail::from_chars_portable(shortest, written.ptr, back);
            round_trip += read.ec != std::errc() || read.ptr != written.ptr || !same_bits(back, ours);
        }
    };
    for (const auto& text : texts) {
        compare(0.0f, text);
        compare(0.0, text);
    }
    CHECK(differ == 0);
    CHECK(round_trip == 0);
}
