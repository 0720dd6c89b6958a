#pragma once
/// \file bench/scenes.hpp
/// The bench's own scenes, built with fixed seeds from the shared generators
/// (bvh_support/scenes.hpp) and the real meshes: 16 overlapping instances of a mesh, a
/// small dense object in a large ground grid ("teapot in a stadium"), long thin
/// overlapping slivers, and a soup whose triangle size follows its count.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <bvh/triangle.hpp>
#include <bvh_support/scenes.hpp>

namespace bench {

using Triangles = std::vector<bvh::Triangle<float>>;

/// Copy k (0..15) of bench::instanced16: a linear map about the mesh's box centre, then an
/// offset. 16 copies on a 4 x 4 grid in the xz plane, spaced at 70 % of the mesh's width so
/// that neighbours overlap, each turned about y by its own rotation and scaled by 1 + k/32.
/// The rotations use Pythagorean cosines/sines (exact rationals, no trigonometry) so that the
/// scene is the same on every platform.
struct Instanced16Placement {
    double cos, sin, scale;  ///< the turn about y and the scale
    bvh::Vec3<double> offset;
};
inline Instanced16Placement instanced16_placement(int k, const bvh::Aabb<float>& box) {
    const bvh::Vec3<double> extent(box.extent());
    const double spacing = 0.7 * std::max(extent.x, extent.z);
    constexpr double turns[8][2] = {{1, 0},      {0.6, 0.8},   {0.8, -0.6},           {5.0 / 13, 12.0 / 13},
                                    {-12.0 / 13, 5.0 / 13}, {-0.6, -0.8}, {8.0 / 17, -15.0 / 17}, {-1, 0}};
    return {turns[k % 8][0], (k < 8 ? 1 : -1) * turns[k % 8][1], 1 + k / 32.0,
            {spacing * (k % 4), 0, spacing * (k / 4)}};
}

/// The 16 copies of `mesh` of instanced16_placement, as one triangle soup.
inline Triangles instanced16(const Triangles& mesh) {
    const bvh::Aabb<float> box = bvh_support::bounds_of(mesh);
    const bvh::Vec3<double> center(box.center());
    Triangles result;
    result.reserve(mesh.size() * 16);
    for (int k = 0; k < 16; ++k) {
        const Instanced16Placement at = instanced16_placement(k, box);
        const double c = at.cos, s = at.sin;
        const auto place = [&](const bvh::Vec3<float>& p) {
            const bvh::Vec3<double> q = (bvh::Vec3<double>(p) - center) * at.scale;
            return bvh::Vec3<float>(bvh::Vec3<double>(c * q.x + s * q.z, q.y, -s * q.x + c * q.z) + at.offset);
        };
        for (const auto& t : mesh) result.push_back({place(t.p0), place(t.p1), place(t.p2)});
    }
    return result;
}

/// Seed of the soup scene and of the scaling runs (the same triangles at the same n).
constexpr std::uint32_t soup_seed = 1;

/// `n` random triangles in [-1, 1]^3 whose size (2 / cbrt(n) per axis) keeps the overlap
/// per triangle the same at every n, so build-time scaling compares like with like.
inline Triangles soup(std::size_t n, std::uint32_t seed) {
    return bvh_support::random_soup<float>(n, seed, 1.0, 2.0 / std::cbrt(double(n)));
}

/// A `cells` x `cells` ground grid of unit squares (2 cells^2 triangles) with `object`
/// scaled to 1.5 cells high standing at its centre: the classic case where the object's
/// triangles are tiny next to the scene and midpoint splits waste many levels.
inline Triangles teapot_in_stadium(std::size_t cells, const Triangles& object) {
    Triangles result = bvh_support::grid<float>(cells, cells, 1.0);
    const bvh::Aabb<float> box = bvh_support::bounds_of(object);
    const bvh::Vec3<double> extent(box.extent());
    const double scale = 1.5 / std::max({extent.x, extent.y, extent.z});
    const double middle = double(cells) / 2;
    const bvh::Vec3<double> base(double(box.center().x), double(box.min.y), double(box.center().z));
    // The object's y goes up the grid's z so that it stands on the ground.
    const auto place = [&](const bvh::Vec3<float>& p) {
        const bvh::Vec3<double> q = (bvh::Vec3<double>(p) - base) * scale;
        return bvh::Vec3<float>(float(middle + q.x), float(middle + q.z), float(q.y));
    };
    for (const auto& t : object) result.push_back({place(t.p0), place(t.p1), place(t.p2)});
    return result;
}

/// `n` long thin triangles in [-1, 1]^3: each about 0.5 long and 1e-3 wide in a random
/// direction, so their boxes are huge for their area and overlap heavily (bad for every
/// split policy; object splits cannot separate them).
inline Triangles slivers(std::size_t n, std::uint32_t seed) {
    bvh_support::Random random(seed);
    Triangles result;
    result.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        const std::array<double, 3> c = random.point({-1, -1, -1}, {1, 1, 1});
        const std::array<double, 3> d = random.direction();
        const std::array<double, 3> w = random.direction();
        const auto at = [&](double along, double across) {
            return bvh::Vec3<float>(float(c[0] + along * d[0] + across * w[0]), float(c[1] + along * d[1] + across * w[1]),
                                    float(c[2] + along * d[2] + across * w[2]));
        };
        result.push_back({at(-0.25, 0), at(0.25, 0), at(0.25, 1e-3)});
    }
    return result;
}

}  // namespace bench
