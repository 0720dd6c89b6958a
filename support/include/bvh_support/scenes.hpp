#pragma once
/// \file bvh_support/scenes.hpp
/// Deterministic test scenes and query sets shared by the tests, the benchmark and the
/// examples: random triangle soup, a closed icosphere and a flat grid (both with shared
/// vertices), and random rays and boxes around a scene.
///
/// Everything is a pure function of its arguments: the generator is std::mt19937 (whose
/// output the standard fixes) with our own mapping to [0, 1), and no std::*_distribution
/// or trigonometry, so the same seed gives bit-identical scenes with any standard library.
/// Coordinates are computed in double and rounded to T once per vertex.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include <bvh/aabb.hpp>
#include <bvh/ray.hpp>
#include <bvh/triangle.hpp>

namespace bvh_support {

/// A random source with a portable mapping to doubles: same seed, same numbers everywhere.
class Random {
public:
    explicit Random(std::uint32_t seed) : engine_(seed) {}

    /// Uniform in [0, 1) with 53 random bits.
    double uniform() {
        const std::uint64_t high = engine_() >> 5;  // 27 bits
        const std::uint64_t low = engine_() >> 6;   // 26 bits
        return double((high << 26) | low) * 0x1p-53;
    }
    /// Uniform in [lo, hi).
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    /// Uniform integer in [0, n), n >= 1 (the tiny modulo bias does not matter here).
    std::uint32_t below(std::uint32_t n) { return std::uint32_t(engine_() % n); }
    /// Uniform point in the box [lo, hi].
    std::array<double, 3> point(const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
        std::array<double, 3> p{};
        for (int axis = 0; axis < 3; ++axis) p[axis] = uniform(lo[axis], hi[axis]);
        return p;
    }
    /// Uniform unit vector (rejection sampling in the cube: no trigonometry, hence portable).
    std::array<double, 3> direction() {
        for (;;) {
            const double x = uniform(-1, 1), y = uniform(-1, 1), z = uniform(-1, 1);
            const double length2 = x * x + y * y + z * z;
            if (length2 > 1e-6 && length2 <= 1) {
                const double length = std::sqrt(length2);
                return {x / length, y / length, z / length};
            }
        }
    }

private:
    std::mt19937 engine_;
};

/// A triangle mesh as shared vertices and index triples: adjacent triangles use the very
/// same vertex values, so the mesh is closed bit for bit where the index mesh is.
template <class T>
struct IndexedMesh {
    std::vector<bvh::Vec3<T>> vertices;
    std::vector<std::array<std::uint32_t, 3>> faces;

    /// The triangles, in face order.
    std::vector<bvh::Triangle<T>> triangles() const {
        std::vector<bvh::Triangle<T>> result;
        result.reserve(faces.size());
        for (const auto& f : faces) result.push_back({vertices[f[0]], vertices[f[1]], vertices[f[2]]});
        return result;
    }
};

/// `n` independent random triangles: centres uniform in the cube [-1, 1]^3 scaled by
/// `scene_size`, each vertex within `triangle_size` of its centre per axis.
template <class T>
std::vector<bvh::Triangle<T>> random_soup(std::size_t n, std::uint32_t seed, double scene_size = 1,
                                          double triangle_size = 0.1) {
    Random random(seed);
    std::vector<bvh::Triangle<T>> triangles;
    triangles.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double cx = random.uniform(-1, 1) * scene_size, cy = random.uniform(-1, 1) * scene_size,
                     cz = random.uniform(-1, 1) * scene_size;
        std::array<bvh::Vec3<T>, 3> p;
        for (auto& vertex : p)
            vertex = bvh::Vec3<T>(T(cx + random.uniform(-1, 1) * triangle_size),
                                  T(cy + random.uniform(-1, 1) * triangle_size),
                                  T(cz + random.uniform(-1, 1) * triangle_size));
        triangles.push_back({p[0], p[1], p[2]});
    }
    return triangles;
}

/// A closed sphere: the icosahedron with each face split into four `subdivisions` times
/// (20 * 4^subdivisions triangles), vertices on the sphere, faces counter-clockwise seen
/// from outside. Edge midpoints are shared between the two faces of the edge.
template <class T>
IndexedMesh<T> icosphere_mesh(unsigned subdivisions, double radius = 1, const std::array<double, 3>& center = {}) {
    const double g = (1 + std::sqrt(5.0)) / 2;
    std::vector<std::array<double, 3>> unit = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                                               {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                                               {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    std::vector<std::array<std::uint32_t, 3>> faces = {
        {0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
        {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    const auto normalise = [](std::array<double, 3> p) {
        const double length = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        return std::array<double, 3>{p[0] / length, p[1] / length, p[2] / length};
    };
    for (auto& p : unit) p = normalise(p);
    for (unsigned level = 0; level < subdivisions; ++level) {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoints;
        const auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
            const auto key = std::minmax(a, b);
            const auto found = midpoints.find(key);
            if (found != midpoints.end()) return found->second;
            const auto index = std::uint32_t(unit.size());
            unit.push_back(normalise({unit[a][0] + unit[b][0], unit[a][1] + unit[b][1], unit[a][2] + unit[b][2]}));
            midpoints.emplace(key, index);
            return index;
        };
        std::vector<std::array<std::uint32_t, 3>> finer;
        finer.reserve(faces.size() * 4);
        for (const auto& f : faces) {
            const std::uint32_t ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
            finer.push_back({f[0], ab, ca});
            finer.push_back({f[1], bc, ab});
            finer.push_back({f[2], ca, bc});
            finer.push_back({ab, bc, ca});
        }
        faces = std::move(finer);
    }
    IndexedMesh<T> mesh;
    mesh.vertices.reserve(unit.size());
    for (const auto& p : unit)
        mesh.vertices.emplace_back(T(center[0] + radius * p[0]), T(center[1] + radius * p[1]),
                                   T(center[2] + radius * p[2]));
    // Orient every face outwards (normal along the direction from the centre).
    for (auto& f : faces) {
        const auto& a = unit[f[0]];
        const auto& b = unit[f[1]];
        const auto& c = unit[f[2]];
        const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                             e1[0] * e2[1] - e1[1] * e2[0]};
        if (n[0] * a[0] + n[1] * a[1] + n[2] * a[2] < 0) std::swap(f[1], f[2]);
    }
    mesh.faces = std::move(faces);
    return mesh;
}

/// The triangles of icosphere_mesh.
template <class T>
std::vector<bvh::Triangle<T>> icosphere(unsigned subdivisions, double radius = 1,
                                        const std::array<double, 3>& center = {}) {
    return icosphere_mesh<T>(subdivisions, radius, center).triangles();
}

/// A flat grid in the plane z = 0: nx * ny square cells of side `spacing` starting at the
/// origin, each split into two triangles along its diagonal (2 * nx * ny triangles), vertices
/// shared between neighbouring cells; normals point to +z.
template <class T>
IndexedMesh<T> grid_mesh(std::size_t nx, std::size_t ny, double spacing = 1) {
    IndexedMesh<T> mesh;
    mesh.vertices.reserve((nx + 1) * (ny + 1));
    for (std::size_t j = 0; j <= ny; ++j)
        for (std::size_t i = 0; i <= nx; ++i)
            mesh.vertices.emplace_back(T(double(i) * spacing), T(double(j) * spacing), T(0));
    const auto vertex = [nx](std::size_t i, std::size_t j) { return std::uint32_t(j * (nx + 1) + i); };
    mesh.faces.reserve(2 * nx * ny);
    for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t i = 0; i < nx; ++i) {
            mesh.faces.push_back({vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1)});
            mesh.faces.push_back({vertex(i, j), vertex(i + 1, j + 1), vertex(i, j + 1)});
        }
    return mesh;
}

/// The triangles of grid_mesh.
template <class T>
std::vector<bvh::Triangle<T>> grid(std::size_t nx, std::size_t ny, double spacing = 1) {
    return grid_mesh<T>(nx, ny, spacing).triangles();
}

/// Box of all vertices of `triangles` (empty box for no triangles).
template <class T>
bvh::Aabb<T> bounds_of(const std::vector<bvh::Triangle<T>>& triangles) {
    bvh::Aabb<T> box;
    for (const auto& t : triangles) box.extend(t.bounds());
    return box;
}

namespace detail {

/// The scene box in double, grown by `margin` times its largest extent on every side (a
/// flat scene thus gets some thickness); a unit box when the scene box is empty.
template <class T>
std::pair<std::array<double, 3>, std::array<double, 3>> grown_box(const bvh::Aabb<T>& scene, double margin) {
    if (scene.empty()) return {{-1, -1, -1}, {1, 1, 1}};
    std::array<double, 3> lo{}, hi{};
    double size = 0;
    for (int axis = 0; axis < 3; ++axis) size = std::max(size, double(scene.max[axis]) - double(scene.min[axis]));
    if (!(size > 0)) size = 1;
    for (int axis = 0; axis < 3; ++axis) {
        lo[axis] = double(scene.min[axis]) - margin * size;
        hi[axis] = double(scene.max[axis]) + margin * size;
    }
    return {lo, hi};
}

template <class T>
bvh::Vec3<T> to_vec(const std::array<double, 3>& p) {
    return bvh::Vec3<T>(T(p[0]), T(p[1]), T(p[2]));
}

}  // namespace detail

/// Rays from the surface of the scene box grown by a quarter of its size, each aimed at a
/// random point of the scene box (grown by 2 %): "camera-like" rays that mostly hit.
/// Directions are not normalised (their length is the distance to the aim point).
template <class T>
std::vector<bvh::Ray<T>> rays_from_shell(const bvh::Aabb<T>& scene, std::size_t count, std::uint32_t seed) {
    Random random(seed);
    const auto [outer_lo, outer_hi] = detail::grown_box(scene, 0.25);
    const auto [inner_lo, inner_hi] = detail::grown_box(scene, 0.02);
    std::vector<bvh::Ray<T>> rays;
    rays.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
        std::array<double, 3> origin = random.point(outer_lo, outer_hi);
        const std::uint32_t face = random.below(6);  // put the origin on one of the six faces
        origin[face / 2] = face % 2 ? outer_hi[face / 2] : outer_lo[face / 2];
        const std::array<double, 3> target = random.point(inner_lo, inner_hi);
        bvh::Ray<T> ray;
        ray.origin = detail::to_vec<T>(origin);
        ray.direction = detail::to_vec<T>({target[0] - origin[0], target[1] - origin[1], target[2] - origin[2]});
        rays.push_back(ray);
    }
    return rays;
}

namespace detail {
/// Rays with origins uniform in the scene box grown by `grow` of its size and uniformly
/// random unit directions.
template <class T>
std::vector<bvh::Ray<T>> rays_in_grown_box(const bvh::Aabb<T>& scene, std::size_t count, std::uint32_t seed,
                                           double grow) {
    Random random(seed);
    const auto [lo, hi] = grown_box(scene, grow);
    std::vector<bvh::Ray<T>> rays;
    rays.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
        bvh::Ray<T> ray;
        ray.origin = to_vec<T>(random.point(lo, hi));
        ray.direction = to_vec<T>(random.direction());
        rays.push_back(ray);
    }
    return rays;
}
}  // namespace detail

/// Rays with origins uniform in the scene box grown by a quarter of its size and uniformly
/// random unit directions: many miss, many graze.
template <class T>
std::vector<bvh::Ray<T>> random_rays(const bvh::Aabb<T>& scene, std::size_t count, std::uint32_t seed) {
    return detail::rays_in_grown_box(scene, count, seed, 0.25);
}

/// Rays starting inside the scene box (grown by 2 %, so flat scenes get some thickness)
/// with uniformly random unit directions: incoherent secondary rays.
template <class T>
std::vector<bvh::Ray<T>> rays_from_inside(const bvh::Aabb<T>& scene, std::size_t count, std::uint32_t seed) {
    return detail::rays_in_grown_box(scene, count, seed, 0.02);
}

/// Query boxes: centres uniform in the scene box grown by 10 %, half sizes per axis from
/// 0 to 30 % of the scene size (skewed to small boxes); every 8th box is a single point.
template <class T>
std::vector<bvh::Aabb<T>> random_boxes(const bvh::Aabb<T>& scene, std::size_t count, std::uint32_t seed) {
    Random random(seed);
    const auto [lo, hi] = detail::grown_box(scene, 0.1);
    double size = 0;
    for (int axis = 0; axis < 3; ++axis) size = std::max(size, hi[axis] - lo[axis]);
    std::vector<bvh::Aabb<T>> boxes;
    boxes.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
        const std::array<double, 3> c = random.point(lo, hi);
        std::array<double, 3> half{};
        if (i % 8 != 7)
            for (double& h : half) {
                const double u = random.uniform();
                h = 0.3 * size * u * u;
            }
        bvh::Aabb<T> box;
        box.min = detail::to_vec<T>({c[0] - half[0], c[1] - half[1], c[2] - half[2]});
        box.max = detail::to_vec<T>({c[0] + half[0], c[1] + half[1], c[2] + half[2]});
        boxes.push_back(box);
    }
    return boxes;
}

}  // namespace bvh_support
