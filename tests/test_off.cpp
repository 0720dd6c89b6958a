#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>

#include <sstream>

#include "catch.hpp"

TEST_CASE("a plain OFF tetrahedron loads", "[off]") {
    const auto mesh = bvh::io::parse_off<float>("OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n");
    CHECK(mesh.vertices.size() == 4);
    CHECK(mesh.faces.size() == 4);
    CHECK(bvh::triangles(mesh).size() == 4);
}
