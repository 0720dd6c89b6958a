// One ray against one triangle through the packaged headers; exit 0 on the expected hit.
#include <bvh/bvh.hpp>
#include <bvh/version.hpp>
#include <iostream>

int main() {
    std::vector<bvh::Triangle<float>> triangles = {{{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}}};
    bvh::Bvh<bvh::Triangle<float>> tree(triangles);
    auto hit = tree.closest_hit(bvh::Ray<float>{{0, 0, -1}, {0, 0, 1}});
    std::cout << "bvh " << BVH_VERSION_STRING << ": " << (hit ? "hit" : "no hit") << "\n";
    return hit && hit->t == 1.0f ? 0 : 1;
}
