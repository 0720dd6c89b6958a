#pragma once
/// \file bench/rays.hpp
/// The ray sets every configuration is measured on: primary rays of a pinhole camera that
/// frames the scene, incoherent rays from a shell around the scene into it, and shadow rays
/// from the primary hit points to a point light.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include <glm/geometric.hpp>

#include <bvh/aabb.hpp>
#include <bvh/ray.hpp>
#include <bvh_support/scenes.hpp>

namespace bench {

/// A pinhole camera looking at the centre of `box` from a fixed oblique direction, far
/// enough that the bounding sphere fills a 40 degree field of view; `width` x `height` rays
/// through the pixel centres, row by row (coherent neighbours).
inline std::vector<bvh::Ray<float>> camera_rays(const bvh::Aabb<float>& box, std::size_t width, std::size_t height) {
    using V = bvh::Vec3<double>;
    const V center(box.center());
    const double radius = std::max(0.5 * glm::length(V(box.extent())), 1e-30);
    const V view = glm::normalize(V(-0.55, -0.35, -0.76));  // from front-right-above
    const double half_fov = 20.0 * 3.14159265358979323846 / 180.0;
    const V eye = center - view * (radius / std::sin(half_fov));
    // Up follows the scene's z when the view is not along it (OFF meshes use y or z up).
    const V right = glm::normalize(glm::cross(view, V(0, 1, 0)));
    const V up = glm::cross(right, view);
    const double half = std::tan(half_fov);
    std::vector<bvh::Ray<float>> rays;
    rays.reserve(width * height);
    for (std::size_t y = 0; y < height; ++y)
        for (std::size_t x = 0; x < width; ++x) {
            const double sx = (2 * (double(x) + 0.5) / double(width) - 1) * half;
            const double sy = (1 - 2 * (double(y) + 0.5) / double(height)) * half;
            bvh::Ray<float> ray;
            ray.origin = bvh::Vec3<float>(eye);
            ray.direction = bvh::Vec3<float>(glm::normalize(view + sx * right + sy * up));
            rays.push_back(ray);
        }
    return rays;
}

/// The light of the shadow rays: above and to the left of the scene, outside its box.
inline bvh::Vec3<float> light_position(const bvh::Aabb<float>& box) {
    const bvh::Vec3<double> center(box.center());
    const double radius = 0.5 * glm::length(bvh::Vec3<double>(box.extent()));
    return bvh::Vec3<float>(center + radius * bvh::Vec3<double>(0.8, 2.0, 1.2));
}

/// One shadow ray per hit: from the hit point towards `light`, over t in [1e-4, 1 - 1e-4]
/// of the segment, so that neither the surface it starts on (float rounding of the hit
/// point is ~1e-7 of the coordinates) nor the light counts as an occluder.
inline std::vector<bvh::Ray<float>> shadow_rays(const std::vector<bvh::Vec3<float>>& hit_points,
                                                const bvh::Vec3<float>& light) {
    std::vector<bvh::Ray<float>> rays;
    rays.reserve(hit_points.size());
    for (const auto& p : hit_points) {
        bvh::Ray<float> ray;
        ray.origin = p;
        ray.direction = light - p;
        ray.tmin = 1e-4f;
        ray.tmax = 1 - 1e-4f;
        rays.push_back(ray);
    }
    return rays;
}

/// `rays` in double precision (exactly the same values).
inline std::vector<bvh::Ray<double>> widen(const std::vector<bvh::Ray<float>>& rays) {
    std::vector<bvh::Ray<double>> result;
    result.reserve(rays.size());
    for (const auto& r : rays)
        result.push_back({bvh::Vec3<double>(r.origin), bvh::Vec3<double>(r.direction), double(r.tmin), double(r.tmax)});
    return result;
}

/// The three sets for the scene of `tree` (a float tree): side x side primary rays, as many
/// incoherent ones, and one shadow ray per primary hit, the hits found with `tree`; in the
/// order primary, incoherent, shadow.
template <class Tree>
std::array<std::vector<bvh::Ray<float>>, 3> ray_sets(const Tree& tree, std::size_t side) {
    const bvh::Aabb<float> box = tree.bounds();
    std::array<std::vector<bvh::Ray<float>>, 3> sets;
    sets[0] = camera_rays(box, side, side);
    sets[1] = bvh_support::rays_from_shell(box, side * side, 20261212u);
    std::vector<bvh::Vec3<float>> hit_points;
    for (const auto& ray : sets[0])
        if (const auto hit = tree.closest_hit(ray)) hit_points.push_back(ray.origin + hit->t * ray.direction);
    sets[2] = shadow_rays(hit_points, light_position(box));
    return sets;
}

}  // namespace bench
