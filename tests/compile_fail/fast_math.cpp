// Built with -ffast-math (tests/CMakeLists.txt): without BVH_ALLOW_FAST_MATH the library must
// stop the build with its own message, and with it the file must compile.

#include <vector>

#include <bvh/bvh.hpp>

int main() {
    const std::vector<bvh::Triangle<float>> triangles{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}};
    const bvh::Bvh<bvh::Triangle<float>> tree(triangles);
    const bvh::Ray<float> ray{{0.25f, 0.25f, -1}, {0, 0, 1}};
    return tree.closest_hit(ray).has_value() ? 0 : 1;
}
