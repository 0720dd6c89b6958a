// Numerical contract, clause "watertight triangles" (Woop, Benthin & Wald 2013): a ray
// through a shared edge or vertex of a closed mesh hits at least one adjacent triangle.

#include <array>
#include <cmath>
#include <cstdint>
#include <set>
#include <utility>
#include <vector>

#include <bvh/bvh.hpp>

#include "bvh_support/reference.hpp"
#include "bvh_support/robust_scenes.hpp"
#include "bvh_support/scenes.hpp"
#include "catch.hpp"

using bvh_support::effort;

namespace {

/// Unique undirected edges of an indexed mesh.
template <class T>
std::vector<std::pair<std::uint32_t, std::uint32_t>> edges_of(const bvh_support::IndexedMesh<T>& mesh) {
    std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
    for (const auto& f : mesh.faces)
        for (int k = 0; k < 3; ++k) edges.insert(std::minmax(f[k], f[(k + 1) % 3]));
    return {edges.begin(), edges.end()};
}

}  // namespace

TEMPLATE_TEST_CASE("watertight: rays from outside aimed at every vertex and edge midpoint of a closed sphere hit it",
                   "[robust][watertight]", float, double) {
    using T = TestType;
    std::size_t rays = 0, misses = 0;
    // Off-centre, unevenly sized spheres so vertex coordinates use all mantissa bits.
    for (const auto& [radius, center] : {std::pair<double, std::array<double, 3>>{1.0, {0, 0, 0}},
                                         {3.7, {0.3, -1.1, 2.9}}, {1e-3, {1e-3, 2e-3, -5e-4}}}) {
        const auto mesh = bvh_support::icosphere_mesh<T>(3, radius, center);
        const bvh::Bvh<bvh::Triangle<T>> tree(mesh.triangles());
        const bvh::Vec3<T> c{T(center[0]), T(center[1]), T(center[2])};
        std::vector<bvh::Vec3<T>> targets = mesh.vertices;
        for (const auto& [a, b] : edges_of(mesh)) {
            targets.push_back((mesh.vertices[a] + mesh.vertices[b]) * T(0.5));
            targets.push_back(mesh.vertices[a] + (mesh.vertices[b] - mesh.vertices[a]) * T(0.25));
        }
        bvh_support::Random random(5);
        for (const auto& target : targets) {
            // From a random outside point towards the target, and inwards along the radius through
            // it (origin c + k (p - c), direction -(p - c): through p itself up to the rounding of c + k (p - c)).
            // A random outside point in the outer half space of the target's tangent plane
            // (rays nearly tangent to the sphere may rightly miss it).
            const bvh::Vec3<T> outward = target - c;
            auto u = random.direction();
            while (u[0] * outward.x + u[1] * outward.y + u[2] * outward.z < 0.5 * double(glm::length(outward)))
                u = random.direction();
            const bvh::Vec3<T> origin = target + bvh::Vec3<T>(T(u[0]), T(u[1]), T(u[2])) * T(4 * radius);
            for (const bvh::Ray<T>& ray : {bvh::Ray<T>{origin, target - origin},
                                           bvh::Ray<T>{c + outward * T(4), -outward},
                                           bvh::Ray<T>{c + outward * T(2), -outward}}) {
                ++rays;
                if (!tree.closest_hit(ray) || !tree.any_hit(ray)) ++misses;
            }
        }
    }
    INFO(rays << " rays at vertices and edges");
    CHECK(misses == 0);
}

TEMPLATE_TEST_CASE("watertight: rays from inside a closed sphere in many directions all hit", "[robust][watertight]",
                   float, double) {
    using T = TestType;
    const auto triangles = bvh_support::icosphere<T>(4, 2.5, {0.1, 0.2, -0.3});
    const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
    bvh_support::Random random(17);
    const std::size_t count = effort(100000);
    std::size_t misses = 0;
    // The centre, and points near the surface, where rays meet edges at grazing angles.
    const std::array<double, 4> offsets = {0, 1.2, 2.2, 2.45};
    for (std::size_t i = 0; i < count; ++i) {
        const auto d = random.direction();
        const auto e = random.direction();
        const double r = offsets[i % offsets.size()];
        const bvh::Ray<T> ray{{T(0.1 + r * e[0]), T(0.2 + r * e[1]), T(-0.3 + r * e[2])},
                              {T(d[0]), T(d[1]), T(d[2])}};
        if (!tree.closest_hit(ray)) ++misses;
    }
    INFO(count << " rays from inside");
    CHECK(misses == 0);
}

TEMPLATE_TEST_CASE("watertight: a flat grid hit perpendicularly at exact vertices and edges", "[robust][watertight]",
                   float, double) {
    using T = TestType;
    std::size_t rays = 0, misses = 0;
    for (int exponent : {-40, -3, 0, 5, 40}) {
        const double spacing = std::ldexp(1.0, exponent);
        const std::size_t n = 24;
        const auto triangles = bvh_support::grid<T>(n, n, spacing);
        const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
        // Every quarter-cell position: vertices, edge midpoints (incl. the diagonals) and
        // interior points, from above and below, also with -0 in the direction.
        for (std::size_t j = 0; j <= 4 * n; ++j)
            for (std::size_t i = 0; i <= 4 * n; ++i)
                for (T sign : {T(1), T(-1)}) {
                    const T x = T(double(i) * spacing / 4), y = T(double(j) * spacing / 4);
                    const bvh::Ray<T> ray{{x, y, sign * T(spacing)}, {-T(0), T(0), -sign}};
                    ++rays;
                    const auto hit = tree.closest_hit(ray);
                    if (!hit || hit->t != T(spacing)) ++misses;
                }
    }
    INFO(rays << " perpendicular rays");
    CHECK(misses == 0);
}

TEMPLATE_TEST_CASE("watertight: axis-parallel rays through the vertices of closed spheres", "[robust][watertight]",
                   float, double) {
    using T = TestType;
    const auto mesh = bvh_support::icosphere_mesh<T>(3, 1.5, {0.25, 0.5, -0.125});
    const bvh::Vec3<T> center(T(0.25), T(0.5), T(-0.125));
    const bvh::Bvh<bvh::Triangle<T>> tree(mesh.triangles());
    std::size_t rays = 0, misses = 0;
    for (const auto& v : mesh.vertices)
        for (int axis = 0; axis < 3; ++axis)
            for (T sign : {T(1), T(-1)}) {
                // Start outside the sphere on the axis line through the vertex, pointing in.
                bvh::Ray<T> ray{v, bvh::Vec3<T>(T(0))};
                ray.direction[axis] = sign;
                ray.origin[axis] = center[axis] - sign * T(4);
                ++rays;
                if (!tree.closest_hit(ray)) ++misses;
            }
    INFO(rays << " axis-parallel rays");
    CHECK(misses == 0);
}

TEMPLATE_TEST_CASE("watertight: random rays on meshes answer like the long double reference", "[robust][watertight]",
                   float, double) {
    using T = TestType;
    std::size_t total = 0;
    for (std::uint32_t seed : {1u, 2u, 3u, 4u}) {
        auto triangles = bvh_support::icosphere<T>(2, 1.0, {0.1 * seed, 0, 0});
        const auto soup = bvh_support::random_soup<T>(200, seed, 1.0, 0.2);
        triangles.insert(triangles.end(), soup.begin(), soup.end());
        const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
        const bvh_support::Reference<T> reference(triangles, 1e-3);
        auto rays = bvh_support::rays_from_shell<T>(tree.bounds(), effort(1500), seed);
        const auto inside = bvh_support::rays_from_inside<T>(tree.bounds(), effort(1500), seed + 100);
        rays.insert(rays.end(), inside.begin(), inside.end());
        const auto tally = bvh_support::compare_with_reference(
            tree, reference, rays, [](const bvh::Ray<T>&, const bvh_support::ReferenceHit&) {
                return bvh_support::tolerance_for<T>(2);
            });
        total += tally.rays;
        INFO("seed " << seed << ": " << tally.rays << " rays, " << tally.excused << " excused; "
                     << tally.first_failure);
        CHECK(tally.failures() == 0);
    }
    INFO(total << " rays");
    SUCCEED();
}
