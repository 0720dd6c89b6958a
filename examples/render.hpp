#pragma once
/// \file render.hpp
/// The raycaster's two passes over all cores: a shaded image from Bvh::closest_hit (of a tree
/// of triangles or of their instances), and the traversal cost (box tests) per pixel with the
/// same rays.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

#include <glm/geometric.hpp>

#include <bvh/debug/traversal_cost.hpp>
#include <bvh/hit.hpp>
#include <bvh/instance.hpp>
#include <bvh/triangle.hpp>

#include "camera.hpp"
#include "pgm.hpp"

namespace examples {

/// Runs body(x0, y0, x1, y1) over square tiles of a width x height image on `threads`
/// threads (0 = all cores). Tiles are handed out through an atomic counter, so a thread
/// that drew cheap tiles (background) takes more.
template <class Body>
void for_each_tile(std::size_t width, std::size_t height, std::size_t threads, Body&& body) {
    constexpr std::size_t tile = 16;
    const std::size_t tiles_x = (width + tile - 1) / tile, tiles_y = (height + tile - 1) / tile;
    const std::size_t tile_count = tiles_x * tiles_y;
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    threads = std::max<std::size_t>(1, std::min(threads, tile_count));
    std::atomic<std::size_t> next{0};
    const auto work = [&] {
        for (std::size_t t; (t = next.fetch_add(1, std::memory_order_relaxed)) < tile_count;) {
            const std::size_t x0 = (t % tiles_x) * tile, y0 = (t / tiles_x) * tile;
            body(x0, y0, std::min(x0 + tile, width), std::min(y0 + tile, height));
        }
    };
    std::vector<std::thread> pool;
    for (std::size_t i = 1; i < threads; ++i) pool.emplace_back(work);
    work();
    for (auto& thread : pool) thread.join();
}

/// Grey level of a surface seen at cosine |N.V| = `facing`. Squaring the cosine darkens
/// oblique faces and brings out the mesh's relief (plain |N.V| looks flat and washed out);
/// the background stays darker than any surface so silhouettes remain visible.
inline std::uint8_t shade(double facing) {
    const double f = std::clamp(facing, 0.0, 1.0);
    return std::uint8_t(std::lround(30 + 225 * f * f));
}
inline constexpr std::uint8_t background_grey = 20;

/// |cos| of the angle between a surface normal and a ray direction (neither need be unit
/// length), in double: the same number for the same vectors through a plain tree or an instance.
inline double facing(const bvh::Vec3<double>& normal, const bvh::Vec3<double>& direction) {
    const double lengths = glm::dot(normal, normal) * glm::dot(direction, direction);
    return lengths > 0 ? std::abs(glm::dot(normal, direction)) / std::sqrt(lengths) : 0;
}

/// The hit triangle's geometric normal (tree.primitive(id): Hit::primitive is an input index,
/// not a position in the leaf-order primitives()).
template <class Tree, class T>
bvh::Vec3<double> hit_normal(const Tree& tree, const bvh::Hit<T>& hit) {
    return bvh::Vec3<double>(tree.primitive(hit.primitive).normal());
}

/// Through an instance: the bottom triangle's normal taken to world space by the inverse
/// transpose of the instance's linear part (normals stay perpendicular to the surface under
/// any affine map); the top tree's copy of the instance holds that inverse.
template <class Top, class T>
bvh::Vec3<double> hit_normal(const Top& top, const bvh::InstanceHit<T>& hit) {
    const auto& instance = top.primitive(hit.instance);
    const bvh::Vec3<double> n(instance.tree->primitive(hit.primitive).normal());
    bvh::Vec3<double> world;
    for (int r = 0; r < 3; ++r)  // (A^-T n)_r = sum over c of (A^-1)_cr n_c; glm indexes [column][row]
        world[r] = double(instance.inverse[r][0]) * n.x + double(instance.inverse[r][1]) * n.y +
                   double(instance.inverse[r][2]) * n.z;
    return world;
}

/// Result of the shaded pass.
struct ShadedRender {
    GrayImage image;
    std::size_t hits = 0;   ///< pixels whose ray hit a triangle
    double seconds = 0;     ///< wall time of the pass
};

/// Shades |N.V| with the hit triangle's geometric normal (hit_normal): any tree of triangles,
/// or a top-level tree of their instances.
template <class Tree>
ShadedRender render_shaded(const Tree& tree, const Camera& camera, std::size_t width, std::size_t height,
                           std::size_t threads) {
    using T = typename Tree::Scalar;
    ShadedRender result;
    result.image = GrayImage(width, height, background_grey);
    std::atomic<std::size_t> hits{0};
    const auto start = std::chrono::steady_clock::now();
    for_each_tile(width, height, threads, [&](std::size_t x0, std::size_t y0, std::size_t x1, std::size_t y1) {
        std::size_t tile_hits = 0;
        for (std::size_t y = y0; y < y1; ++y)
            for (std::size_t x = x0; x < x1; ++x) {
                const bvh::Ray<T> ray = camera.ray<T>(x, y, width, height);
                if (const auto hit = tree.closest_hit(ray)) {
                    ++tile_hits;
                    result.image.at(x, y) = shade(facing(hit_normal(tree, *hit), bvh::Vec3<double>(ray.direction)));
                }
            }
        hits.fetch_add(tile_hits, std::memory_order_relaxed);
    });
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.hits = hits.load();
    return result;
}

/// Result of the cost pass.
struct CostRender {
    std::size_t width = 0, height = 0;
    std::vector<std::uint32_t> nodes_visited;  ///< box tests per pixel, row-major
    double seconds = 0;
};

/// Counts the box tests closest_hit spends on each pixel's ray (bvh::debug::closest_hit_counted).
template <class Tree>
CostRender render_cost(const Tree& tree, const Camera& camera, std::size_t width, std::size_t height,
                       std::size_t threads) {
    using T = typename Tree::Scalar;
    CostRender result{width, height, std::vector<std::uint32_t>(width * height, 0), 0};
    const auto start = std::chrono::steady_clock::now();
    for_each_tile(width, height, threads, [&](std::size_t x0, std::size_t y0, std::size_t x1, std::size_t y1) {
        for (std::size_t y = y0; y < y1; ++y)
            for (std::size_t x = x0; x < x1; ++x) {
                const auto counted = bvh::debug::closest_hit_counted(tree, camera.ray<T>(x, y, width, height));
                result.nodes_visited[y * width + x] = std::uint32_t(counted.nodes_visited);
            }
    });
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

/// The value below which `percent` % of `values` lie (nearest rank); 0 for no values.
inline std::uint32_t percentile(std::vector<std::uint32_t> values, double percent) {
    if (values.empty()) return 0;
    const double rank = std::ceil(percent / 100 * double(values.size()));
    const std::size_t k = std::min(values.size() - 1, std::size_t(std::max(1.0, rank)) - 1);
    std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(k), values.end());
    return values[k];
}

/// Maps costs to grey linearly, 0 -> black and `scale` (and anything above) -> white.
/// A scale at the 99th percentile keeps a few extreme pixels from darkening the rest.
inline GrayImage heatmap(const CostRender& cost, std::uint32_t scale) {
    GrayImage image(cost.width, cost.height);
    const double top = std::max<std::uint32_t>(scale, 1);
    for (std::size_t i = 0; i < cost.nodes_visited.size(); ++i)
        image.pixels[i] = std::uint8_t(std::lround(255 * std::min(1.0, cost.nodes_visited[i] / top)));
    return image;
}

}  // namespace examples
