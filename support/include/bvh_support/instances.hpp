#pragma once
/// \file instances.hpp
/// Instanced scenes for tests and the soak: placements (rotation, scale, mirror,
/// translation), a world of bottom trees and their instances, and the judge of a top tree's
/// answers against the long double brute force over every instance's triangles in world space.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include <bvh/bvh.hpp>

#include "bvh_support/reference.hpp"
#include "bvh_support/scenes.hpp"

namespace bvh_support {

/// An affine transform as the library gets it (rounded to T), and a bound on its condition
/// number (the ratio of the largest to the smallest scale), by which object-space rounding
/// is magnified in world space.
template <class T>
struct Placement {
    glm::mat<4, 4, T> transform;
    double condition = 1;
};

/// Rotation by the unit quaternion q (w, x, y, z; normalised here), then per-axis scale s
/// (negative entries mirror), then translation t: transform = [R diag(s) | t], rounded to T.
template <class T>
Placement<T> place(std::array<double, 4> q, const std::array<double, 3>& s, const std::array<double, 3>& t) {
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double& x : q) x /= n;
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                            {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                            {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    Placement<T> p{glm::mat<4, 4, T>(T(1))};
    for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) p.transform[col][row] = T(r[row][col] * s[col]);
        p.transform[3][row] = T(t[row]);
    }
    const double a0 = std::abs(s[0]), a1 = std::abs(s[1]), a2 = std::abs(s[2]);
    p.condition = std::max({a0, a1, a2}) / std::min({a0, a1, a2});
    return p;
}

/// Random rotation (or none: `axis_aligned`, where the bottom box's faces map onto the world
/// box's and the mesh touches them, so an inward rounding of the box shows), scale (a fifth
/// of the axes mirrored) and translation.
template <class T>
Placement<T> random_placement(bvh_support::Random& random, double spread, double min_scale, double max_scale,
                              bool axis_aligned = false) {
    std::array<double, 3> s{}, t{};
    for (double& x : s) x = random.uniform(min_scale, max_scale) * (random.uniform() < 0.2 ? -1 : 1);
    for (double& x : t) x = random.uniform(-spread, spread);
    if (axis_aligned) return place<T>({1, 0, 0, 0}, s, t);
    return place<T>({random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1)}, s, t);
}

/// `p` mapped by `m` in long double (m's entries exactly as the library has them), minus
/// `shift`: the brute force works relative to a point of the scene, where long double keeps
/// the bits that a translation of 1e6 would take (exact: m's translation and shift are T values).
template <class T>
bvh::Vec3<Wide> to_world(const glm::mat<4, 4, T>& m, const bvh::Vec3<Wide>& p, const bvh::Vec3<Wide>& shift = {}) {
    bvh::Vec3<Wide> out;
    for (int r = 0; r < 3; ++r)
        out[r] = Wide(m[0][r]) * p.x + Wide(m[1][r]) * p.y + Wide(m[2][r]) * p.z + (Wide(m[3][r]) - shift[r]);
    return out;
}

template <class T>
bvh::Vec3<Wide> widen(const bvh::Vec3<T>& p) {
    return {Wide(p.x), Wide(p.y), Wide(p.z)};
}

template <class T>
using BottomTree = bvh::Bvh<bvh::Triangle<T>>;
template <class T>
using TopTree = bvh::Bvh<bvh::Instance<BottomTree<T>>>;

/// Bottom trees over `meshes`, instances of them, the top tree, and the brute force over the
/// world-space triangles (global index = first[instance] + primitive).
template <class T>
struct World {
    std::vector<std::vector<bvh::Triangle<T>>> meshes;
    std::deque<BottomTree<T>> trees;  // stable addresses for the instances
    std::vector<bvh::Instance<BottomTree<T>>> instances;
    std::vector<std::uint32_t> mesh_of, first;
    double condition = 1;

    World(std::vector<std::vector<bvh::Triangle<T>>> m) : meshes(std::move(m)) {
        for (const auto& mesh : meshes) trees.emplace_back(mesh);
    }
    void add(std::uint32_t mesh, const Placement<T>& p) {
        // ids differ from indices: hits must report the index.
        instances.push_back({&trees[mesh], p.transform, std::uint32_t(1000 + instances.size())});
        mesh_of.push_back(mesh);
        condition = std::max(condition, p.condition);
    }
    /// The brute force's origin: the first instance's translation.
    bvh::Vec3<Wide> shift() const {
        return {Wide(instances[0].transform[3][0]), Wide(instances[0].transform[3][1]),
                Wide(instances[0].transform[3][2])};
    }
    /// Every instance's triangles in world space minus shift().
    std::vector<bvh::Triangle<Wide>> world_triangles() {
        std::vector<bvh::Triangle<Wide>> out;
        first.clear();
        const auto s = shift();
        for (std::size_t i = 0; i < instances.size(); ++i) {
            first.push_back(std::uint32_t(out.size()));
            const auto& m = instances[i].transform;
            for (const auto& t : meshes[mesh_of[i]])
                out.push_back({to_world(m, widen(t.p0), s), to_world(m, widen(t.p1), s), to_world(m, widen(t.p2), s)});
        }
        return out;
    }
};

template <class T>
bvh::Ray<Wide> widen(const bvh::Ray<T>& ray, const bvh::Vec3<Wide>& shift) {
    return {widen(ray.origin) - shift, widen(ray.direction), Wide(ray.tmin), Wide(ray.tmax)};
}

struct Agreement {
    std::size_t rays = 0, hits = 0, wrong_closest = 0, wrong_any = 0, wrong_index = 0;
    Wide max_t_error = 0;  ///< |t - t_ref| |d| / scale of the agreeing hits, in units of T's roundoff
};

/// Every ray's closest and any hit through `top` judged against the brute force. The
/// tolerance is `ulps` roundoffs of T times the transforms' condition times the ray's
/// distance scale |o - c|inf + extent (c the scene centre): object-space rounding is relative
/// to the distance from the ray origin (docs/precision.md, "Far from the origin").
template <class T>
Agreement judge_rays(World<T>& world, const TopTree<T>& top, const std::vector<bvh::Ray<T>>& rays, double ulps = 64) {
    const auto triangles = world.world_triangles();
    const bvh::Aabb<T> box = top.bounds();
    const Wide u = std::numeric_limits<T>::epsilon() / 2;
    Wide extent = 0, far = 0;
    for (int a = 0; a < 3; ++a) extent = std::max(extent, Wide(box.max[a]) - Wide(box.min[a]));
    for (const auto& r : rays)
        for (int a = 0; a < 3; ++a) far = std::max(far, std::abs(Wide(r.origin[a]) - Wide(box.center()[a])));
    const Wide largest_tolerance = Wide(ulps) * u * Wide(world.condition) * (far + extent);
    const bvh_support::Reference<Wide> reference(triangles, 8 * largest_tolerance);
    Agreement a;
    for (const auto& ray : rays) {
        ++a.rays;
        Wide distance = 0;
        for (int axis = 0; axis < 3; ++axis)
            distance = std::max(distance, std::abs(Wide(ray.origin[axis]) - Wide(box.center()[axis])));
        const Wide scale = distance + extent;
        const Wide tolerance = Wide(ulps) * u * Wide(world.condition) * scale;
        const auto wide_ray = widen(ray, world.shift());
        const auto ref = reference.closest_hit(wide_ray);
        const auto hit = top.closest_hit(ray);
        a.hits += ref.hit;
        std::optional<bvh::Hit<Wide>> as_wide;
        if (hit) {
            if (hit->instance >= world.instances.size() ||
                hit->primitive >= world.meshes[world.mesh_of[hit->instance]].size()) {
                ++a.wrong_index;
                continue;
            }
            as_wide =
                bvh::Hit<Wide>{world.first[hit->instance] + hit->primitive, Wide(hit->t), Wide(hit->u), Wide(hit->v)};
        }
        const auto verdict = reference.judge(wide_ray, ref, as_wide, tolerance);
        if (verdict != bvh_support::Verdict::agree && verdict != bvh_support::Verdict::excused) ++a.wrong_closest;
        if (verdict == bvh_support::Verdict::agree && hit) {
            const Wide length =
                std::sqrt(wide_ray.direction.x * wide_ray.direction.x + wide_ray.direction.y * wide_ray.direction.y +
                          wide_ray.direction.z * wide_ray.direction.z);
            // Times |cos|: a grazing ray meets the plane at an ill-conditioned t (the judge allows 1 / cos).
            const Wide e = std::abs(Wide(hit->t) - ref.t) * length * std::max(ref.cosine, Wide(1e-4)) / scale / u;
            a.max_t_error = std::max(a.max_t_error, e);
        }
        const auto any = bvh_support::Reference<Wide>::judge(reference.any_hit(wide_ray), top.any_hit(ray), tolerance);
        if (any != bvh_support::Verdict::agree && any != bvh_support::Verdict::excused) ++a.wrong_any;
    }
    return a;
}

}  // namespace bvh_support
