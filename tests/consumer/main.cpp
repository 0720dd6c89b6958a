// tests/consumer/main.cpp: the tests build it in each way shown in Install.
#include <bvh/bvh.hpp>
#include <iostream>

int main() {
    std::vector<bvh::Triangle<float>> triangles = {{{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}}};
    bvh::Bvh<bvh::Triangle<float>> tree(triangles);
    bvh::Ray<float> ray{{0, 0, -1}, {0, 0, 1}};
    if (auto hit = tree.closest_hit(ray)) std::cout << "hit triangle " << hit->primitive << " at t = " << hit->t << "\n";
    return tree.closest_hit(ray) ? 0 : 1;
}
