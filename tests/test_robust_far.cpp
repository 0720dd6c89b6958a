// Numerical contract, clause "far from the origin": a scene translated by 1e5..1e6 answers
// like a brute force in long double within a tolerance derived in docs/precision.md:
//   same float vertices:        tau_a = 32 u (|o - c|_inf + extent)   (errors relative to the
//                                 distance from the ray origin, not to |coordinates|)
//   exact (unrounded) scene:    tau_b = tau_a + 2 u (|o|_inf + |p|_inf) (the rounding of the
//                                 vertices and of the ray origin to float)
// with u the unit roundoff of the tree's scalar.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <bvh/bvh.hpp>

#include "bvh_support/reference.hpp"
#include "bvh_support/robust_scenes.hpp"
#include "bvh_support/scenes.hpp"
#include "catch.hpp"

using bvh_support::effort;
using bvh_support::Wide;

namespace {

template <class T>
std::vector<bvh::Triangle<T>> far_scene(const std::array<double, 3>& offset, double size = 1) {
    auto triangles = bvh_support::icosphere<T>(4, size, offset);
    auto soup = bvh_support::random_soup<double>(300, 31, 1.5 * size, 0.1 * size);
    for (const auto& t : soup) {
        const auto shift = [&](const bvh::Vec3<double>& p) {
            return bvh::Vec3<T>(T(p.x + offset[0]), T(p.y + offset[1]), T(p.z + offset[2]));
        };
        triangles.push_back({shift(t.p0), shift(t.p1), shift(t.p2)});
    }
    return triangles;
}

template <class T>
Wide max_abs(const bvh::Vec3<T>& v) {
    return std::max({std::fabs(Wide(v.x)), std::fabs(Wide(v.y)), std::fabs(Wide(v.z))});
}

const std::array<std::array<double, 3>, 4> offsets = {
    {{1e5, 0, 0}, {0, -3.3e5, 1e5}, {1e6, 1e6, 1e6}, {-7.7e5, 2.5e5, -1e6}}};

}  // namespace

TEMPLATE_TEST_CASE("far: a translated scene answers like the reference on the same vertices", "[robust][far]", float,
                   double) {
    using T = TestType;
    const Wide u = Wide(std::numeric_limits<T>::epsilon()) / 2;
    std::size_t total = 0;
    for (const auto& offset : offsets) {
        const auto triangles = far_scene<T>(offset);
        const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
        const bvh::Vec3<T> center = tree.bounds().center();
        const Wide extent = max_abs(tree.bounds().extent());
        const auto tolerance = [&](const bvh::Ray<T>& ray, const bvh_support::ReferenceHit&) {
            return 32 * u * (max_abs(ray.origin - center) + extent);
        };
        const bvh_support::Reference<T> reference(triangles, 4 * 32 * u * 4 * extent);
        auto rays = bvh_support::rays_from_shell<T>(tree.bounds(), effort(1500), 41);
        const auto inside = bvh_support::rays_from_inside<T>(tree.bounds(), effort(1500), 42);
        rays.insert(rays.end(), inside.begin(), inside.end());
        const auto tally = bvh_support::compare_with_reference(tree, reference, rays, tolerance);
        INFO("offset " << offset[0] << ' ' << offset[1] << ' ' << offset[2] << ": " << tally.rays << " rays, "
                       << tally.excused << " excused; " << tally.first_failure);
        CHECK(tally.failures() == 0);
        CHECK(tally.agree > tally.rays * 9 / 10);
        total += tally.rays;
    }
    INFO(total << " rays");
    SUCCEED();
}

TEST_CASE("far: a float scene translated by up to 1e6 answers like the exact double scene within the derived "
          "tolerance",
          "[robust][far]") {
    const Wide u = Wide(std::numeric_limits<float>::epsilon()) / 2;
    std::size_t total = 0;
    for (const auto& offset : offsets) {
        // The "true" scene in double; the tree gets it rounded to float. Size 64: at 1e6 the
        // float grid is 1/16, so the rounded triangles (edges ~5) keep their shape.
        const auto exact = far_scene<double>(offset, 64);
        std::vector<bvh::Triangle<float>> rounded;
        for (const auto& t : exact) rounded.push_back({bvh::Vec3<float>(t.p0), bvh::Vec3<float>(t.p1), bvh::Vec3<float>(t.p2)});
        const bvh::Bvh<bvh::Triangle<float>> tree(rounded);
        const bvh::Aabb<double> box = bvh_support::bounds_of(exact);
        const Wide extent = max_abs(box.extent()), coordinates = bvh_support::coordinate_scale(box);
        const bvh_support::Reference<double> reference(exact, 4 * (32 * u * 4 * extent + 2 * u * 4 * coordinates));
        auto rays = bvh_support::rays_from_shell<double>(box, effort(1500), 51);
        const auto inside = bvh_support::rays_from_inside<double>(box, effort(1500), 52);
        rays.insert(rays.end(), inside.begin(), inside.end());
        std::size_t agree = 0, excused = 0, failures = 0;
        for (const auto& ray : rays) {
            const bvh::Ray<float> ray_float{bvh::Vec3<float>(ray.origin), bvh::Vec3<float>(ray.direction)};
            const auto hit = tree.closest_hit(ray_float);
            std::optional<bvh::Hit<double>> hit_double;
            if (hit) hit_double = bvh::Hit<double>{hit->primitive, double(hit->t), double(hit->u), double(hit->v)};
            const auto expected = reference.closest_hit(ray);
            const Wide tau_a = 32 * u * (max_abs(ray.origin - box.center()) + extent);
            const Wide tau_b = tau_a + 2 * u * (max_abs(ray.origin) + coordinates);
            const auto verdict = reference.judge(ray, expected, hit_double, tau_b);
            agree += verdict == bvh_support::Verdict::agree;
            excused += verdict == bvh_support::Verdict::excused;
            if (verdict != bvh_support::Verdict::agree && verdict != bvh_support::Verdict::excused) {
                if (failures == 0)
                    UNSCOPED_INFO(to_string(verdict) << ": reference " << expected.hit << ' ' << expected.primitive << " t "
                                                    << double(expected.t) << " margin " << double(expected.margin())
                                                    << ", tree " << bool(hit) << ' ' << (hit ? hit->primitive : 0)
                                                    << " t " << (hit ? hit->t : 0) << ", tolerance " << double(tau_b));
                ++failures;
            }
        }
        INFO("offset " << offset[0] << ' ' << offset[1] << ' ' << offset[2] << ": " << rays.size() << " rays, "
                       << excused << " excused");
        CHECK(failures == 0);
        CHECK(agree > rays.size() * 3 / 4);
        total += rays.size();
    }
    INFO(total << " rays");
    SUCCEED();
}

TEMPLATE_TEST_CASE("far: a closed sphere translated by 1e6 stays watertight", "[robust][far]", float, double) {
    using T = TestType;
    for (const auto& offset : offsets) {
        // Radius 64: at 1e6 float vertices are quantised to 1/16, the mesh stays closed.
        const auto triangles = bvh_support::icosphere<T>(3, 64.0, offset);
        const bvh::Bvh<bvh::Triangle<T>> tree(triangles);
        const bvh::Vec3<T> center{T(offset[0]), T(offset[1]), T(offset[2])};
        bvh_support::Random random(61);
        const std::size_t count = effort(20000);
        std::size_t misses = 0;
        for (std::size_t i = 0; i < count; ++i) {
            const auto d = random.direction();
            if (!tree.closest_hit({center, {T(d[0]), T(d[1]), T(d[2])}})) ++misses;
        }
        INFO("offset " << offset[0] << ' ' << offset[1] << ' ' << offset[2] << ", " << count << " rays");
        CHECK(misses == 0);
    }
}

TEST_CASE("far: double triangles far smaller than their distance from the ray are not hit by rays that pass them by",
          "[robust][far][double]") {
    // Triangles of size 2^-k at the origin, rays from up to a unit away that pass them at a
    // tenth of a unit or more. Near k = 53 the sheared vertices lie within a few units in the
    // last place of each other and edge functions round to zero: two false zeros made such a
    // ray hit a vertex (about 3 pairs in 1,000 at 2^-54) until WatertightRay::edge_residual.
    // The control rays, aimed at the triangles' centroids from the same distance, must hit at
    // sizes where the aim's rounding cannot miss.
    using T = double;
    bvh_support::Random random(73);
    std::size_t passing = 0, false_hits = 0, controls = 0, control_misses = 0, sets = 0;
    std::string first;
    for (const bvh::Isa isa : {bvh::Isa::scalar, bvh::Isa::sse2, bvh::Isa::avx2}) {
        if (!bvh::isa_available(isa)) continue;
        ++sets;
        bvh::BuildOptions options;
        options.isa = isa;
        for (const int k : {30, 48, 50, 52, 53, 54, 55, 56, 58}) {
            const double size = std::ldexp(1.0, -k);
            const auto vertex = [&] {
                return bvh::Vec3<T>(random.uniform(-size, size), random.uniform(-size, size), random.uniform(-size, size));
            };
            std::vector<bvh::Triangle<T>> triangles;
            for (int i = 0; i < 16; ++i) triangles.push_back({vertex(), vertex(), vertex()});
            const bvh::Bvh<bvh::Triangle<T>> tree(triangles, options);
            for (std::size_t r = 0; r < effort(1500); ++r) {
                const bvh::Vec3<T> origin(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1));
                const bvh::Vec3<T> aim(random.uniform(-0.5, 0.5), random.uniform(-0.5, 0.5), random.uniform(-0.5, 0.5));
                if (!(std::abs(aim.x) > 0.1 || std::abs(aim.y) > 0.1 || std::abs(aim.z) > 0.1)) continue;
                const bvh::Ray<T> ray{origin, aim - origin, 0, 1e30};
                ++passing;
                std::size_t hits = tree.closest_hit(ray).has_value() + tree.any_hit(ray);
                for (const auto& triangle : triangles) hits += triangle.intersect(ray).has_value();
                if (hits != 0 && false_hits == 0)
                    first = std::string(bvh::to_string(isa)) + " at 2^-" + std::to_string(k);
                false_hits += hits;
                if (k > 40) continue;
                const auto& target = triangles[r % triangles.size()];
                const bvh::Vec3<T> centroid = (target.p0 + target.p1 + target.p2) / T(3);
                ++controls;
                control_misses += !target.intersect({origin, centroid - origin, 0, 1e30});
            }
        }
    }
    INFO(passing << " passing rays over " << sets << " kernel sets; first false hit: " << first);
    CHECK(false_hits == 0);
    CHECK(controls > 0);
    CHECK(control_misses == 0);
}
