// A user's program over every public header, compiled with strict warnings and -Werror
// (tests/CMakeLists.txt): -Wshadow -Wconversion -Wsign-conversion must find nothing in our
// headers. The same source is built again with -fno-exceptions, with -DBVH_NO_SIMD and with
// GLM's aligned vec3, so each variant also checks its answers: every query is compared with a
// brute force over the input. Exits non-zero on any mismatch. With "--reject" it builds a
// tree over a NaN triangle, which must throw (or, without exceptions, abort with the message).

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh/config.hpp>
#include <bvh/debug/sketch.hpp>
#include <bvh/debug/traversal_cost.hpp>
#include <bvh/debug/tree_levels.hpp>
#include <bvh/executor.hpp>
#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>

#if defined(BVH_NO_SIMD) && (BVH_HAVE_SSE2_KERNELS || BVH_HAVE_AVX2_KERNELS || BVH_BASELINE_LEVEL != BVH_LEVEL_SCALAR)
#error "-DBVH_NO_SIMD must leave only the scalar kernels"
#endif
// Nor may any header include intrinsics then (the standard library may, for SSE3 and up).
#if defined(BVH_NO_SIMD) && !defined(__SSE3__) &&                                          \
    (defined(_EMMINTRIN_H_INCLUDED) || defined(_IMMINTRIN_H_INCLUDED) || defined(__EMMINTRIN_H) || \
     defined(__IMMINTRIN_H))
#error "-DBVH_NO_SIMD: a bvh header included SIMD intrinsics"
#endif

// The tree's layouts need packed vectors, whatever GLM's default is.
static_assert(sizeof(bvh::Vec3<float>) == 12 && sizeof(bvh::BvhNode<float>) == 32, "packed layouts");
#if defined(GLM_FORCE_DEFAULT_ALIGNED_GENTYPES)
static_assert(sizeof(glm::vec3) == 16, "this variant is meant to run with GLM's aligned vec3");
#endif

namespace {

int failures = 0;

void check(bool ok, const char* what, std::size_t index = 0) {
    if (ok) return;
    if (failures++ < 20) std::fprintf(stderr, "FAILED: %s (case %zu)\n", what, index);
}

/// A triangle that refers into a user's vertex and index buffers, as renderers hold them.
struct IndexedTriangle {
    using Scalar = float;
    const bvh::Mesh<float>* mesh;
    std::uint32_t face;
    bvh::Triangle<float> triangle() const {
        const auto& f = mesh->faces[face];
        return {mesh->vertices[f[0]], mesh->vertices[f[1]], mesh->vertices[f[2]]};
    }
    bvh::Aabb<float> bounds() const { return triangle().bounds(); }
    bvh::Vec3<float> centroid() const { return triangle().centroid(); }
    std::optional<bvh::Hit<float>> intersect(const bvh::Ray<float>& ray) const { return triangle().intersect(ray); }
};

/// A sphere in double precision.
struct Sphere {
    using Scalar = double;
    bvh::Vec3<double> center;
    double radius;
    bvh::Aabb<double> bounds() const { return {center - radius, center + radius}; }
    bvh::Vec3<double> centroid() const { return center; }
    // Products through bvh::opaque: never fused into multiply-adds, so the tree's walk and the
    // brute force below (inlined elsewhere) get the same t for a grazing ray.
    static double dot(const bvh::Vec3<double>& u, const bvh::Vec3<double>& w) {
        return (bvh::opaque(u.x * w.x) + bvh::opaque(u.y * w.y)) + bvh::opaque(u.z * w.z);
    }
    std::optional<bvh::Hit<double>> intersect(const bvh::Ray<double>& ray) const {
        const bvh::Vec3<double> oc = ray.origin - center;
        const double a = dot(ray.direction, ray.direction), b = dot(oc, ray.direction);
        const double discriminant = bvh::opaque(b * b) - bvh::opaque(a * (dot(oc, oc) - bvh::opaque(radius * radius)));
        if (discriminant < 0) return std::nullopt;
        const double root = std::sqrt(discriminant);
        for (const double t : {(-b - root) / a, (-b + root) / a})
            if (t >= ray.tmin && t <= ray.tmax) return bvh::Hit<double>{0, t, 0, 0};
        return std::nullopt;
    }
};

template <class T>
bool same(const bvh::Vec3<T>& a, const bvh::Vec3<T>& b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}
template <class T>
bool same(const bvh::Triangle<T>& a, const bvh::Triangle<T>& b) {
    return same(a.p0, b.p0) && same(a.p1, b.p1) && same(a.p2, b.p2);
}
bool same(const IndexedTriangle& a, const IndexedTriangle& b) { return a.mesh == b.mesh && a.face == b.face; }
bool same(const Sphere& a, const Sphere& b) { return same(a.center, b.center) && a.radius == b.radius; }

template <class T>
bvh::Vec3<T> random_point(std::mt19937& engine, T low, T high) {
    std::uniform_real_distribution<T> uniform(low, high);
    const T x = uniform(engine), y = uniform(engine), z = uniform(engine);
    return {x, y, z};
}

template <class T>
std::vector<bvh::Triangle<T>> random_triangles(std::size_t n, std::uint32_t seed) {
    std::mt19937 engine(seed);
    std::vector<bvh::Triangle<T>> triangles;
    for (std::size_t i = 0; i < n; ++i) {
        const bvh::Vec3<T> c = random_point<T>(engine, -1, 1);
        triangles.push_back({c + random_point<T>(engine, T(-0.1), T(0.1)), c + random_point<T>(engine, T(-0.1), T(0.1)),
                             c + random_point<T>(engine, T(-0.1), T(0.1))});
    }
    return triangles;
}

template <class T>
std::vector<bvh::Ray<T>> random_rays(std::size_t n, std::uint32_t seed) {
    std::mt19937 engine(seed);
    std::vector<bvh::Ray<T>> rays;
    for (std::size_t i = 0; i < n; ++i) {
        bvh::Ray<T> ray;
        ray.origin = random_point<T>(engine, -2, 2);
        ray.direction = random_point<T>(engine, T(-0.5), T(0.5)) - ray.origin;
        if (i % 2 == 1) ray.tmax = T(0.5);  // segments, for any_hit
        rays.push_back(ray);
    }
    return rays;
}

/// Counts every primitive of every leaf: a node visitor that enters everything.
template <class Tree>
struct CountAll {
    std::size_t* count;
    bool enter(const bvh::Aabb<typename Tree::Scalar>&, typename Tree::Scalar& key) {
        key = 0;
        return true;
    }
    typename Tree::Scalar cutoff() const { return std::numeric_limits<typename Tree::Scalar>::infinity(); }
    template <class P>
    bool leaf(const P&, std::uint32_t) {
        ++*count;
        return false;
    }
};

/// Every query of `tree` against brute force over `input` (the primitives' own intersect).
template <class Tree, class P>
void check_tree(const Tree& tree, const std::vector<P>& input, const char* name) {
    using T = typename Tree::Scalar;
    std::size_t hits = 0;
    const auto rays = random_rays<T>(600, 7);
    for (std::size_t r = 0; r < rays.size(); ++r) {
        const bvh::Ray<T>& ray = rays[r];
        std::optional<bvh::Hit<T>> best;
        std::vector<std::uint32_t> all;
        for (std::uint32_t i = 0; i < input.size(); ++i)
            if (const auto h = input[i].intersect(ray)) {
                all.push_back(i);
                if (!best || h->t < best->t) best = bvh::Hit<T>{i, h->t, h->u, h->v};
            }
        const auto hit = tree.closest_hit(ray);
        check(hit.has_value() == best.has_value(), name, r);
        check(tree.any_hit(ray) == best.has_value(), name, r);
        if (hit && best) {
            ++hits;
            // Equal t: the same primitive, or a tie whose primitive hits at the same t.
            check(hit->t == best->t, name, r);
            const auto own = input[hit->primitive].intersect(ray);
            check(own.has_value() && own->t == hit->t, name, r);
            check(same(tree.primitive(hit->primitive), input[hit->primitive]), name, r);
        }
        std::vector<std::uint32_t> visited;
        tree.traverse(ray, [&](const P& p, std::uint32_t id, bvh::Ray<T>& walked) {
            if (p.intersect(walked)) visited.push_back(id);
            return false;
        });
        std::sort(visited.begin(), visited.end());
        check(visited == all, name, r);
        const auto counted = bvh::debug::closest_hit_counted(tree, ray);
        check(counted.hit.has_value() == hit.has_value() && (!hit || counted.hit->t == hit->t), name, r);
    }
    check(hits > 20, name);
    std::mt19937 engine(3);
    for (std::size_t q = 0; q < 50; ++q) {
        bvh::Aabb<T> region = bvh::Aabb<T>::of_point(random_point<T>(engine, -1, 1));
        region.extend(random_point<T>(engine, -1, 1));
        std::vector<std::uint32_t> found, expected;
        tree.query(region, [&](const P&, std::uint32_t id) { found.push_back(id); });
        for (std::uint32_t i = 0; i < input.size(); ++i)
            if (input[i].bounds().overlaps(region)) expected.push_back(i);
        std::sort(found.begin(), found.end());
        check(found == expected, name, q);
    }
    std::size_t count = 0;
    tree.traverse_nodes(CountAll<Tree>{&count});  // a temporary visitor
    check(count == input.size(), name);
    std::size_t leaf_total = 0;
    for (const auto& node : tree.nodes()) leaf_total += node.is_leaf() ? node.count : 0;
    check(leaf_total == input.size() && tree.leaf_primitives().size() == input.size(), name);
    std::ostringstream stats;
    stats << tree.stats();
    check(!stats.str().empty(), name);
}

/// OFF text written and read back is the same mesh, bit for bit.
template <class T>
void check_off(const std::vector<bvh::Triangle<T>>& triangles) {
    bvh::Mesh<T> mesh;
    for (const auto& t : triangles) {
        const auto first = static_cast<std::uint32_t>(mesh.vertices.size());
        mesh.vertices.insert(mesh.vertices.end(), {t.p0, t.p1, t.p2});
        mesh.faces.push_back({first, first + 1, first + 2});
    }
    std::ostringstream out;
    bvh::io::write_off(out, mesh);
    std::istringstream in(out.str());
    const bvh::Mesh<T> back = bvh::io::read_off<T>(in);
    bool equal = back.faces == mesh.faces && back.vertices.size() == mesh.vertices.size();
    for (std::size_t i = 0; equal && i < mesh.vertices.size(); ++i) equal = same(back.vertices[i], mesh.vertices[i]);
    check(equal, "OFF round trip");
    const auto parsed = bvh::io::parse_off<T>("COFF\n# comment\n4 1 0\n0 0 0 1 1 1\n1.5 0 0\n0 -2e-3 0\n+.5 0 1\n4 0 1 2 3\n");
    check(parsed.faces.size() == 2 && parsed.vertices[1].x == T(1.5) && parsed.vertices[2].y == T(-2e-3) &&
              parsed.vertices[3].x == T(0.5),
          "OFF parse");
    check(same(bvh::triangles(parsed)[1].p2, parsed.vertices[3]), "Mesh triangles");
#if BVH_EXCEPTIONS
    bool rejected = false;
    try {
        bvh::io::parse_off<T>("OFF\n1 0 0\n1 2 x\n");
    } catch (const bvh::io::OffError& e) {
        rejected = e.line() == 3 && std::string(e.what()).find("expected a number (coordinate), found 'x'") != std::string::npos;
    }
    check(rejected, "OFF error");
#endif
}

template <class T>
void check_triangles() {
    const auto triangles = random_triangles<T>(700, 11);
    bvh::BuildOptions options;
    options.threads = 2;
    options.parallel_threshold = 64;
    check_tree(bvh::Bvh<bvh::Triangle<T>>(triangles, options), triangles, "triangles");
    check_tree(bvh::Bvh<bvh::Triangle<T>, bvh::SweepSahSplit, 2, 4>(triangles), triangles, "sweep, width 4");
    check_tree(bvh::Bvh<bvh::Triangle<T>, bvh::MedianSplit, 8, 2>(triangles), triangles, "median, width 2");
    check_tree(bvh::Bvh<bvh::Triangle<T>, bvh::MidpointSplit, 1>(triangles), triangles, "midpoint, leaf 1");
    bvh::Bvh<bvh::Triangle<T>> scalar;
    bvh::BuildOptions scalar_options;
    scalar_options.isa = bvh::Isa::scalar;
    scalar = bvh::Bvh<bvh::Triangle<T>>(triangles, scalar_options);
    check(scalar.isa() == bvh::Isa::scalar, "Isa::scalar");
    check_tree(scalar, triangles, "scalar kernels");
    check_off(triangles);
    // Built from an indexed mesh, and refitted to moved triangles (then checked on them).
    bvh::Mesh<T> mesh;
    for (const auto& t : triangles) {
        const auto first = static_cast<std::uint32_t>(mesh.vertices.size());
        mesh.vertices.insert(mesh.vertices.end(), {t.p0, t.p1, t.p2});
        mesh.faces.push_back({first, first + 1, first + 2});
    }
    bvh::Bvh<bvh::Triangle<T>> refitted(mesh, options);
    check_tree(refitted, triangles, "from a mesh");
    std::vector<bvh::Triangle<T>> moved = triangles;
    for (auto& t : moved) t = {t.p0 * T(2), t.p1 * T(2), t.p2 + bvh::Vec3<T>(T(0.5))};
    refitted.refit(moved);
    check_tree(refitted, moved, "refitted");
    // Instances: the tree under the identity and again translated by (4, 0, 0). A world ray
    // hits what the bottom tree hits along it, or along it moved back by 4 (in double, as
    // the transform does), whichever is nearer.
    using Bottom = bvh::Bvh<bvh::Triangle<T>>;
    const Bottom bottom(triangles);
    glm::mat<4, 4, T> shift(T(1));
    shift[3] = glm::vec<4, T>(T(4), T(0), T(0), T(1));
    const bvh::Bvh<bvh::Instance<Bottom>> top(
        std::vector<bvh::Instance<Bottom>>{{&bottom, glm::mat<4, 4, T>(T(1)), 0}, {&bottom, shift, 1}});
    const auto instance_rays = random_rays<T>(400, 8);
    for (std::size_t r = 0; r < instance_rays.size(); ++r) {
        bvh::Ray<T> ray = instance_rays[r];
        ray.origin.x += T(2) * T(r % 3);  // some rays start between or beyond the copies
        bvh::Ray<T> back = ray;
        back.origin.x = T(double(ray.origin.x) - 4.0);
        const auto near = bottom.closest_hit(ray), far = bottom.closest_hit(back);
        const auto hit = top.closest_hit(ray);
        bool agree = hit.has_value() == (near || far);
        if (hit && agree) {
            const bool first = near && (!far || near->t <= far->t), tie = near && far && near->t == far->t;
            const auto& expected = first ? *near : *far;
            agree = hit->t == expected.t &&
                    (tie || (hit->instance == (first ? 0u : 1u) && hit->primitive == expected.primitive));
        }
        check(agree, "instances", r);
        check(top.any_hit(ray) == (near || far), "instances, any hit", r);
    }
    // glm's own vectors (aligned in one variant) convert to the library's.
    const glm::vec<3, T> a(0, 0, 0), b(1, 0, 0), c(0, 1, 0), origin(T(0.25), T(0.25), -1), up(0, 0, 1);
    const bvh::Bvh<bvh::Triangle<T>> single(std::vector<bvh::Triangle<T>>{{a, b, c}});
    const auto single_hit = single.closest_hit(bvh::Ray<T>{origin, up});
    check(single_hit && single_hit->t == T(1), "glm vectors");
    bvh::debug::Sketch<T> sketch;
    bvh::debug::add_tree_levels(sketch, scalar, 0, 2);
    sketch.add_segment(bvh::Vec3<T>(0), bvh::Vec3<T>(1), T(0.01), bvh::debug::depth_colour(1));
    std::ostringstream sketch_off;
    bvh::debug::write_off(sketch_off, sketch);
    check(!sketch.faces.empty() && !sketch_off.str().empty(), "sketch");
    bvh::Mesh<T> boxes;
    bvh::debug::add_aabbs_to_mesh(boxes, scalar, 1, 1);
    check(!boxes.faces.empty(), "add_aabbs_to_mesh");
}

void check_indexed_and_spheres() {
    bvh::Mesh<float> mesh;
    for (const auto& t : random_triangles<float>(400, 12)) {
        const auto first = static_cast<std::uint32_t>(mesh.vertices.size());
        mesh.vertices.insert(mesh.vertices.end(), {t.p0, t.p1, t.p2});
        mesh.faces.push_back({first, first + 1, first + 2});
    }
    std::vector<IndexedTriangle> indexed;
    for (std::uint32_t f = 0; f < mesh.faces.size(); ++f) indexed.push_back({&mesh, f});
    bvh::ThreadPool pool(2);
    bvh::BuildOptions options;
    options.executor = &pool;
    check_tree(bvh::Bvh<IndexedTriangle>(indexed, options), indexed, "indexed triangles");

    std::mt19937 engine(5);
    std::uniform_real_distribution<double> radius(0.01, 0.1);
    std::vector<Sphere> spheres;
    for (int i = 0; i < 500; ++i) spheres.push_back({random_point<double>(engine, -1, 1), radius(engine)});
    check_tree(bvh::Bvh<Sphere, bvh::BinnedSahSplit<8>, 2>(spheres), spheres, "spheres");
}

/// A NaN vertex: the constructor rejects it by index.
int reject() {
    std::vector<bvh::Triangle<float>> triangles = random_triangles<float>(10, 1);
    triangles[3].p1.y = std::numeric_limits<float>::quiet_NaN();
#if BVH_EXCEPTIONS
    try {
        const bvh::Bvh<bvh::Triangle<float>> tree(triangles);
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 0;
    }
    return 1;
#else
    const bvh::Bvh<bvh::Triangle<float>> tree(triangles);  // aborts with the message
    return 1;
#endif
}

}  // namespace

int main(int argc, char** argv) {
    if (argc > 1 && std::string(argv[1]) == "--reject") return reject();
    check_triangles<float>();
    check_triangles<double>();
    check_indexed_and_spheres();
    std::printf("%s: %d failures (isa %s)\n", argv[0], failures, bvh::to_string(bvh::resolve_isa(bvh::Isa::automatic)));
    return failures == 0 ? 0 : 1;
}
