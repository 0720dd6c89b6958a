// The traversal tests all children of a wide node at once, and the triangles of a pack four at
// a time, in each kernel set (scalar, SSE2, AVX2: every set compiled in and runnable here).
// Against the scalar BoxRay that test_robust_box.cpp holds to the numerical contract: entry
// distances are the same bit for bit; the hit decision is the same for rays with tmin < 0
// (same arithmetic) and may differ otherwise only for a ray within rounding of grazing the
// box (the exit pad is folded into the reciprocal). Where the truth is known exactly, every
// kernel set must give it. The pack test must give Triangle::intersect's hit bit for bit, and
// whole trees the same answers in every kernel set.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh/io/off.hpp>
#include <bvh/kernels.hpp>

#include "bvh_support/robust_scenes.hpp"
#include "bvh_support/scenes.hpp"
#include "catch.hpp"
#include "test_support.hpp"

using bvh_support::effort;

namespace {

template <class T>
bool same_bits(T a, T b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

/// Entry and exit of `ray` in `box` in long double (exact for the small-integer cases).
template <class T>
std::array<long double, 2> slab(const bvh::Ray<T>& ray, const bvh::Aabb<T>& box) {
    long double enter = ray.tmin, exit = ray.tmax;
    for (int axis = 0; axis < 3; ++axis) {
        const long double o = ray.origin[axis], d = ray.direction[axis];
        const long double lo = box.min[axis], hi = box.max[axis];
        if (d == 0) {
            if (o < lo || o > hi) return {1, 0};
            continue;
        }
        long double t0 = (lo - o) / d, t1 = (hi - o) / d;
        if (t0 > t1) std::swap(t0, t1);
        enter = std::max(enter, t0);
        exit = std::min(exit, t1);
    }
    return {enter, exit};
}

enum class Truth { unknown, hit, miss };

/// Tallies the wide node test of every kernel set on a node holding `boxes` (one per lane,
/// the rest unused) against BoxRay and, where given, the exact answer.
template <class T, int W>
struct Agreement {
    std::size_t tests = 0, wrong = 0, grazing_differences = 0;
    std::string first;

    void check(const bvh::Ray<T>& ray, T tmax, const std::vector<bvh::Aabb<T>>& boxes,
               const std::vector<Truth>& truth) {
        bvh::WideNode<T, W> node;
        node.clear();
        for (std::size_t lane = 0; lane < boxes.size(); ++lane) node.set_box(int(lane), boxes[lane]);
        bvh::Ray<T> shortened = ray;
        shortened.tmax = tmax;
        const bvh::BoxRay<T> box_ray(shortened);
        bvh::detail::for_each_kernel_set([&](auto set) {
            alignas(64) T entries[W];
            const unsigned hits = decltype(set)::intersect_node(ray, tmax, node, entries);
            for (int lane = 0; lane < W; ++lane) {
                const bool got = (hits >> lane) & 1u;
                ++tests;
                if (std::size_t(lane) >= boxes.size()) {  // unused lanes are never entered
                    if (got) note(set, lane, false, 0, got, entries[lane], ray, bvh::Aabb<T>{});
                    continue;
                }
                const auto& box = boxes[std::size_t(lane)];
                T entry = 0;
                const bool scalar = box_ray.intersect(box, entry);
                bool ok = !(got && scalar) || same_bits(entry, entries[lane]);
                if (truth[std::size_t(lane)] != Truth::unknown) {
                    ok = ok && got == (truth[std::size_t(lane)] == Truth::hit);
                } else if (got != scalar) {
                    const auto s = slab(shortened, box);
                    const bool grazing = std::abs(s[1] - s[0]) <= 1e-5L * std::max(std::abs(s[0]), std::abs(s[1]));
                    ok = ok && ray.tmin >= 0 && grazing;
                    grazing_differences += ok;
                }
                if (!ok) note(set, lane, scalar, entry, got, entries[lane], shortened, box);
            }
        });
    }

    template <class Set>
    void note(Set, int lane, bool scalar, T entry, bool got, T wide_entry, const bvh::Ray<T>& ray,
              const bvh::Aabb<T>& box) {
        if (wrong++ != 0) return;
        std::ostringstream out;
        out.precision(std::numeric_limits<T>::max_digits10);
        out << bvh::to_string(Set::isa) << " " << W << "-wide, lane " << lane << ": BoxRay " << scalar << " entry "
            << entry << ", wide test " << got << " entry " << wide_entry << "; origin " << ray.origin.x << ' '
            << ray.origin.y << ' ' << ray.origin.z << " direction " << ray.direction.x << ' ' << ray.direction.y << ' '
            << ray.direction.z << " t " << ray.tmin << ".." << ray.tmax << " box " << box.min.x << ' ' << box.min.y
            << ' ' << box.min.z << " / " << box.max.x << ' ' << box.max.y << ' ' << box.max.z;
        first = out.str();
    }
};

template <class T, int W>
void report(const Agreement<T, W>& agreement) {
    INFO(W << "-wide: " << agreement.tests << " lane tests, " << agreement.grazing_differences
           << " grazing differences; " << agreement.first);
    CHECK(agreement.wrong == 0);
}

}  // namespace

TEMPLATE_TEST_CASE("wide test: rays that exactly touch a box enter it, with the scalar test's entry",
                   "[robust][box][wide]", float, double) {
    using T = TestType;
    bvh_support::Random random(20261212);
    Agreement<T, 8> eight;
    Agreement<T, 4> four;
    Agreement<T, 2> two;
    const std::size_t cases = effort(20000);
    for (std::size_t i = 0; i < cases; ++i) {
        const auto c = bvh_support::touching_case<T>(random, int(random.below(121)) - 60);
        std::vector<bvh::Aabb<T>> boxes;
        std::vector<Truth> truth;
        const std::size_t lane = random.below(4), used = lane + 1 + random.below(4);
        for (std::size_t k = 0; k < used; ++k) {
            boxes.push_back(k == lane ? c.box : bvh_support::touching_case<T>(random, int(random.below(121)) - 60).box);
            truth.push_back(k == lane ? Truth::hit : Truth::unknown);
        }
        bvh::Ray<T> ending = c.ray, starting = c.ray, from_behind = c.ray, backwards = c.ray;
        ending.tmax = c.touch_t;
        starting.tmin = c.touch_t;
        from_behind.tmin = -c.touch_t;  // the tmin < 0 path
        // Touching at t = -touch_t: a negative exit, which the pad must move towards zero.
        backwards.direction = -c.ray.direction;
        backwards.tmin = -std::numeric_limits<T>::infinity();
        backwards.tmax = 0;
        for (const auto& ray : {c.ray, ending, starting, from_behind, backwards}) {
            eight.check(ray, ray.tmax, boxes, truth);
            four.check(ray, ray.tmax, std::vector<bvh::Aabb<T>>(boxes.begin(), boxes.begin() + std::min<std::size_t>(4, used)),
                       std::vector<Truth>(truth.begin(), truth.begin() + std::min<std::size_t>(4, used)));
            if (lane < 2 && used >= 2)
                two.check(ray, ray.tmax, std::vector<bvh::Aabb<T>>(boxes.begin(), boxes.begin() + 2),
                          std::vector<Truth>(truth.begin(), truth.begin() + 2));
        }
    }
    report(eight);
    report(four);
    report(two);
}

TEMPLATE_TEST_CASE("wide test: exact answers for signed zeros, origins on planes, edges and corners",
                   "[robust][box][wide]", float, double) {
    using T = TestType;
    const T inf = std::numeric_limits<T>::infinity();
    const std::array<T, 5> origins = {-1, 0, T(0.5), 1, 2};
    const std::array<T, 4> components = {-1, -T(0), T(0), 1};
    const std::array<std::array<T, 2>, 4> intervals = {{{0, inf}, {0, 1}, {1, inf}, {-inf, 0}}};
    const std::vector<bvh::Aabb<T>> boxes = {{{0, 0, 0}, {1, 1, 1}},
                                             {{0, 0, T(0.5)}, {1, 1, T(0.5)}},
                                             {{T(0.5), T(0.5), T(0.5)}, {T(0.5), T(0.5), T(0.5)}},
                                             {{1, 0, 0}, {1, 1, 1}},
                                             {{0, 0, 0}, {0, 0, 1}}};
    Agreement<T, 8> eight;
    Agreement<T, 4> four;
    const auto truth = [](const bvh::Ray<T>& ray, const bvh::Aabb<T>& box) {
        const auto s = slab(ray, box);
        return s[0] <= s[1] ? Truth::hit : Truth::miss;
    };
    for (T ox : origins)
        for (T oy : origins)
            for (T oz : origins)
                for (T dx : components)
                    for (T dy : components)
                        for (T dz : components) {
                            if (dx == 0 && dy == 0 && dz == 0) continue;
                            for (const auto& interval : intervals) {
                                const bvh::Ray<T> ray{{ox, oy, oz}, {dx, dy, dz}, interval[0], interval[1]};
                                std::vector<Truth> truths;
                                for (const auto& box : boxes) truths.push_back(truth(ray, box));
                                eight.check(ray, ray.tmax, boxes, truths);
                                four.check(ray, ray.tmax, std::vector<bvh::Aabb<T>>(boxes.begin() + 1, boxes.end()),
                                           std::vector<Truth>(truths.begin() + 1, truths.end()));
                            }
                        }
    report(eight);
    report(four);
}

TEMPLATE_TEST_CASE("wide test: agrees with the scalar box test on random boxes, rays and shortened tmax",
                   "[robust][box][wide]", float, double) {
    using T = TestType;
    bvh_support::Random random(7);
    Agreement<T, 8> eight;
    Agreement<T, 4> four;
    const auto box = [&](double scale) {
        bvh::Vec3<T> p(0), q(0);
        for (int axis = 0; axis < 3; ++axis) {
            p[axis] = T(random.uniform(-scale, scale));
            q[axis] = random.below(8) == 0 ? p[axis] : T(random.uniform(-scale, scale));
        }
        return bvh::Aabb<T>{glm::min(p, q), glm::max(p, q)};
    };
    const std::vector<Truth> unknown(8, Truth::unknown);
    for (std::size_t i = 0; i < effort(40000); ++i) {
        const double scale = std::ldexp(1.0, int(random.below(41)) - 20);
        const auto d = random.direction();
        bvh::Ray<T> ray{{T(random.uniform(-2 * scale, 2 * scale)), T(random.uniform(-2 * scale, 2 * scale)),
                         T(random.uniform(-2 * scale, 2 * scale))},
                        {T(d[0]), T(d[1]), T(d[2])}};
        if (random.below(4) == 0) ray.direction[int(random.below(3))] = random.below(2) ? T(0) : -T(0);
        if (random.below(2) == 0) ray.tmin = T(random.uniform(-scale, scale));
        if (random.below(2) == 0) ray.tmax = T(random.uniform(0, 4 * scale));
        if (!(ray.tmin <= ray.tmax)) std::swap(ray.tmin, ray.tmax);
        std::vector<bvh::Aabb<T>> boxes;
        for (int k = 0; k < 8; ++k) boxes.push_back(box(scale));
        // tmax lowered after the set-up, as closest_hit does after each hit.
        const T tmax = random.below(2) == 0 ? ray.tmax : T(random.uniform(0, 1)) * ray.tmax;
        eight.check(ray, std::max(tmax, ray.tmin), boxes, unknown);
        four.check(ray, std::max(tmax, ray.tmin), std::vector<bvh::Aabb<T>>(boxes.begin(), boxes.begin() + 4), unknown);
    }
    report(eight);
    report(four);
}

TEMPLATE_TEST_CASE("pack test: every lane gives Triangle::intersect's hit bit for bit, in every kernel set",
                   "[robust][watertight][wide]", float, double) {
    using T = TestType;
    bvh_support::Random random(11);
    std::size_t tests = 0, hits = 0, wrong = 0;
    std::string first;
    for (std::size_t i = 0; i < effort(20000); ++i) {
        const double scale = std::ldexp(1.0, int(random.below(81)) - 40);
        const auto point = [&] {
            return bvh::Vec3<T>(T(random.uniform(-scale, scale)), T(random.uniform(-scale, scale)),
                                T(random.uniform(-scale, scale)));
        };
        bvh::TrianglePack<T> pack;
        bvh::Triangle<T> triangles[4];
        for (int lane = 0; lane < 4; ++lane) {
            triangles[lane] = {point(), point(), point()};
            if (lane == 3 && random.below(4) == 0) triangles[lane].p2 = triangles[lane].p1;  // degenerate
            pack.set(lane, triangles[lane], std::uint32_t(lane));
        }
        // Aimed at a triangle's vertex, edge or inside, so that many rays hit.
        const auto& target = triangles[random.below(4)];
        const double a = random.uniform(0, 1), b = random.uniform(0, 1 - a);
        const bvh::Vec3<T> aim = random.below(4) == 0 ? target.p1
                                                      : target.p0 + T(a) * (target.p1 - target.p0) + T(b) * (target.p2 - target.p0);
        const bvh::Vec3<T> origin = point() * T(3);
        bvh::Ray<T> ray{origin, aim - origin};
        if (random.below(3) == 0) ray.tmax = T(random.uniform(0.5, 1.5));
        if (random.below(4) == 0) ray.tmin = T(random.uniform(-1, 0.5));
        if (!bvh::is_valid(ray)) continue;
        bvh::detail::for_each_kernel_set([&](auto set) {
            for (int lane = 0; lane < 4; ++lane) {
                const auto expected = triangles[lane].intersect(ray);
                const auto got = decltype(set)::intersect_pack(ray, pack, lane);
                ++tests;
                hits += expected.has_value();
                const bool same = expected.has_value() == got.has_value() &&
                                  (!expected || (same_bits(expected->t, got->t) && same_bits(expected->u, got->u) &&
                                                 same_bits(expected->v, got->v)));
                if (same || wrong++ != 0) continue;
                std::ostringstream out;
                out.precision(std::numeric_limits<T>::max_digits10);
                out << bvh::to_string(decltype(set)::isa) << " lane " << lane << ": expected "
                    << (expected ? expected->t : T(-1)) << ", got " << (got ? got->t : T(-1));
                first = out.str();
            }
        });
    }
    INFO(tests << " lane tests, " << hits << " hits; " << first);
    CHECK(hits > tests / 20);
    CHECK(wrong == 0);
}

TEMPLATE_TEST_CASE("kernel sets: whole trees give the same answers bit for bit in every set", "[wide][isa]", float,
                   double) {
    using T = TestType;
    const auto triangles = bvh_support::random_soup<T>(4000, 5, 1.0, 0.05);
    const auto rays = bvh_support::rays_from_shell(bvh::Bvh<bvh::Triangle<T>>(triangles).bounds(), effort(4000), 3u);
    const auto answers = [&](bvh::Isa isa, auto width) {
        constexpr int W = decltype(width)::value;
        bvh::BuildOptions options;
        options.isa = isa;
        const bvh::Bvh<bvh::Triangle<T>, bvh::BinnedSahSplit<>, 4, W> tree(triangles, options);
        std::vector<std::array<double, 5>> out;
        for (const auto& r : rays) {
            const bvh::Ray<T> ray{bvh::Vec3<T>(r.origin), bvh::Vec3<T>(r.direction), T(r.tmin), T(r.tmax)};
            const auto hit = tree.closest_hit(ray);
            bvh::Ray<T> shadow = ray;
            shadow.tmax = T(0.5);
            out.push_back({hit ? double(hit->primitive) : -1.0, hit ? double(hit->t) : 0.0, hit ? double(hit->u) : 0.0,
                           hit ? double(hit->v) : 0.0, double(tree.any_hit(shadow))});
        }
        return out;
    };
    for (const int width : {8, 4, 2}) {
        INFO(width << "-wide");
        const auto run = [&](bvh::Isa isa) {
            return width == 8   ? answers(isa, std::integral_constant<int, 8>{})
                   : width == 4 ? answers(isa, std::integral_constant<int, 4>{})
                                : answers(isa, std::integral_constant<int, 2>{});
        };
        const auto reference = run(bvh::Isa::scalar);
        std::size_t hits = 0;
        for (const auto& a : reference) hits += a[0] >= 0;
        CHECK(hits > reference.size() / 4);
        for (const bvh::Isa isa : {bvh::Isa::sse2, bvh::Isa::avx2}) {
            if (!bvh::isa_available(isa)) continue;
            INFO(bvh::to_string(isa));
            CHECK(run(isa) == reference);
        }
    }
}

namespace {

/// Everything a build decides: the wide nodes and the binary view byte for byte, the leaf
/// order, and the triangles as the packs hold them (bit patterns, as doubles hold them all).
template <class Tree>
std::vector<std::uint8_t> tree_bytes(const Tree& tree) {
    std::vector<std::uint8_t> out;
    const auto append = [&](const void* p, std::size_t size) {
        const auto* bytes = static_cast<const std::uint8_t*>(p);
        out.insert(out.end(), bytes, bytes + size);
    };
    for (const auto& node : tree.traversal_nodes()) append(&node, sizeof(node));
    for (const auto& node : tree.nodes()) append(&node, sizeof(node));
    for (std::size_t i = 0; i < tree.size(); ++i) {
        const std::uint32_t id = tree.original_index(i);
        append(&id, sizeof(id));
    }
    for (const auto& t : tree.primitives()) append(&t, sizeof(t));
    return out;
}

/// Offset of the first byte where `a` and `b` differ (the shorter size if one is a prefix of
/// the other); -1 when they are equal. Reported instead of the bytes themselves.
long first_difference(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
    const auto [at_a, at_b] = std::mismatch(a.begin(), a.end(), b.begin(), b.end());
    if (at_a == a.end() && at_b == b.end()) return -1;
    return long(at_a - a.begin());
}

}  // namespace

TEMPLATE_TEST_CASE("kernel sets: every set builds the same tree, bit for bit", "[wide][isa][build]", float, double) {
    using T = TestType;
    struct Scene {
        std::string name;
        std::vector<bvh::Triangle<T>> triangles;
    };
    std::vector<Scene> scenes;
    // Large enough for nodes of every binning path: 32 bins above 128 primitives, 16 bins,
    // and the small nodes' sorts and sweeps (<= 16 and <= 32).
    scenes.push_back({"soup", bvh_support::random_soup<T>(20000, 11, 1.0, 0.02)});
    // A soup flattened onto the plane z = 0.25: every centroid on one z, one flat axis.
    scenes.push_back({"slab", bvh_support::random_soup<T>(6000, 12, 1.0, 0.3)});
    for (auto& t : scenes.back().triangles) t.p0[2] = t.p1[2] = t.p2[2] = T(0.25);
    // Tiny coordinates: built in a scaled frame (frame.hpp).
    scenes.push_back({"tiny soup", bvh_support::random_soup<T>(4000, 13, 1.0, 0.05)});
    for (auto& t : scenes.back().triangles) {
        const T tiny = std::ldexp(T(1), -60);
        t.p0 *= tiny, t.p1 *= tiny, t.p2 *= tiny;
    }
    const auto bunny = test::scenes_dir() / "stanford-bunny.off";
    if (std::filesystem::exists(bunny)) {
        scenes.push_back({"bunny", bvh::triangles(bvh::io::load_off<T>(bunny.string()))});
    } else {
        WARN("skipped the bunny: " << bunny.string() << " not found (set BVH_SCENES_DIR)");
    }
    const auto build = [](const auto& policy, const std::vector<bvh::Triangle<T>>& triangles, bvh::Isa isa,
                          std::size_t threads) {
        bvh::BuildOptions options;
        options.isa = isa;
        options.threads = threads;
        options.parallel_threshold = 512;  // with 2 threads: the parallel build's top nodes too
        const bvh::Bvh<bvh::Triangle<T>, std::decay_t<decltype(policy)>, 4, 8> tree(triangles, options);
        CHECK(tree.isa() == isa);
        return tree_bytes(tree);
    };
    for (const Scene& scene : scenes) {
        for (const std::size_t threads : {std::size_t(1), std::size_t(2)}) {
            INFO(scene.name << ", " << threads << " thread(s)");
            // The binned SAH (the default) and the full sweep (its large nodes' radix path; not
            // on the bunny, where it is slow in the sanitizer builds).
            const bool sweep_too = scene.triangles.size() <= 20000;
            const auto binned = build(bvh::BinnedSahSplit<>{}, scene.triangles, bvh::Isa::scalar, threads);
            const auto sweep = sweep_too ? build(bvh::SweepSahSplit{}, scene.triangles, bvh::Isa::scalar, threads)
                                         : std::vector<std::uint8_t>{};
            CHECK(binned.size() > 100 * sizeof(typename bvh::Bvh<bvh::Triangle<T>>::TraversalNode));
            if (sweep_too) CHECK(first_difference(binned, sweep) >= 0);  // the comparison tells trees apart
            for (const bvh::Isa isa : {bvh::Isa::sse2, bvh::Isa::avx2}) {
                if (!bvh::isa_available(isa)) continue;
                INFO(bvh::to_string(isa));
                CHECK(first_difference(build(bvh::BinnedSahSplit<>{}, scene.triangles, isa, threads), binned) == -1);
                if (sweep_too)
                    CHECK(first_difference(build(bvh::SweepSahSplit{}, scene.triangles, isa, threads), sweep) == -1);
            }
        }
    }
}

TEMPLATE_TEST_CASE("layout: the binary view is the builder's tree, node for node", "[wide][invariants]", float,
                   double) {
    using T = TestType;
    const auto triangles = bvh_support::random_soup<T>(3000, 5, 1.0, 0.05);
    bvh::detail::HugePageVector<bvh::PrimitiveRef<T>> refs(triangles.size());
    for (std::size_t i = 0; i < triangles.size(); ++i)
        refs[i] = {triangles[i].bounds(), triangles[i].centroid(), std::uint32_t(i)};
    const bvh::BuildOptions options;
    bvh::SequentialExecutor executor;
    const auto built = bvh::detail::Builder<T, bvh::BinnedSahSplit<>, 4>::build(refs, options, bvh::BinnedSahSplit<>{}, executor, 4);
    const auto compare = [&](const auto& tree) {
        const auto& nodes = tree.nodes();
        REQUIRE(nodes.size() == built.size());
        std::size_t mismatches = 0;
        for (std::size_t i = 0; i < nodes.size(); ++i)
            mismatches += !(std::memcmp(&nodes[i], &built[i], sizeof(nodes[i])) == 0);
        CHECK(mismatches == 0);
        // And the leaf order: primitives()[i] is input[refs[i].index].
        std::size_t wrong_order = 0;
        for (std::size_t i = 0; i < refs.size(); ++i) wrong_order += tree.original_index(i) != refs[i].index;
        CHECK(wrong_order == 0);
    };
    compare(bvh::Bvh<bvh::Triangle<T>, bvh::BinnedSahSplit<>, 4, 8>(triangles));
    compare(bvh::Bvh<bvh::Triangle<T>, bvh::BinnedSahSplit<>, 4, 4>(triangles));
    compare(bvh::Bvh<bvh::Triangle<T>, bvh::BinnedSahSplit<>, 4, 2>(triangles));
}

namespace {

/// The octant orders of `node` the plain way: per octant, the used lanes (a prefix) stably
/// sorted by their box centre projected on the octant's diagonal, unused lanes in place, and
/// the opposite octant the reverse of the used lanes. Keys as set_octant_orders defines them:
/// in double, ((+-cx) + (+-cy)) + cz with c = lo / 2 + hi / 2, each half rounded on its own.
template <class T, int W>
std::array<std::array<int, W>, 8> octant_orders_by_sorting(const bvh::WideNode<T, W>& node) {
    int used = 0;
    while (used < W && node.used(used)) ++used;
    const auto centre = [](T lo, T hi) { return bvh::opaque(double(lo) / 2) + bvh::opaque(double(hi) / 2); };
    std::array<std::array<int, W>, 8> orders{};
    for (int octant = 0; octant < 4; ++octant) {
        std::array<double, W> key{};
        for (int lane = 0; lane < used; ++lane) {
            const double x = centre(node.lo_x[lane], node.hi_x[lane]);
            const double y = centre(node.lo_y[lane], node.hi_y[lane]);
            const double z = centre(node.lo_z[lane], node.hi_z[lane]);
            key[std::size_t(lane)] = ((octant & 1 ? -x : x) + (octant & 2 ? -y : y)) + z;
        }
        std::array<int, W>& forward = orders[std::size_t(octant)];
        std::array<int, W>& backward = orders[std::size_t(7 - octant)];
        for (int lane = 0; lane < W; ++lane) forward[std::size_t(lane)] = backward[std::size_t(lane)] = lane;
        std::stable_sort(forward.begin(), forward.begin() + used,
                         [&](int a, int b) { return key[std::size_t(a)] < key[std::size_t(b)]; });
        std::reverse_copy(forward.begin(), forward.begin() + used, backward.begin());
    }
    return orders;
}

/// A coordinate drawn to make ties: few distinct values per node, signed zeros, subnormals,
/// and the largest magnitudes (for double boxes, keys that overflow to infinity).
template <class T>
T tied_coordinate(bvh_support::Random& random, int style) {
    switch (style) {
        case 0: return T(int(random.below(5)) - 2);
        case 1: return T(int(random.below(3)) - 1) * T(0.5);
        case 2: return random.below(2) ? T(-0.0) : T(0.0);
        case 3: return T(random.below(3)) * std::numeric_limits<T>::denorm_min();
        case 4: return T(int(random.below(3)) - 1) * std::numeric_limits<T>::max();
        default: return T(random.uniform(-1, 1));
    }
}

template <class T, int W>
void check_octant_orders_on_random_nodes(std::size_t nodes) {
    bvh_support::Random random(20261219u + std::uint32_t(W) * 8u + std::uint32_t(sizeof(T)));
    std::size_t wrong = 0;
    std::string first;
    for (std::size_t n = 0; n < nodes; ++n) {
        bvh::WideNode<T, W> node;
        node.clear();
        const int used = 1 + int(random.below(std::uint32_t(W)));
        const int style = int(random.below(6));
        for (int lane = 0; lane < used; ++lane) {
            bvh::Aabb<T> box;
            for (int axis = 0; axis < 3; ++axis) {
                const T a = tied_coordinate<T>(random, style), b = tied_coordinate<T>(random, style);
                box.min[axis] = std::min(a, b);
                box.max[axis] = random.below(4) == 0 ? box.min[axis] : std::max(a, b);  // points tie more
            }
            node.set_box(lane, box);
            node.meta[lane] = random.below(256) << 24 | random.below(1u << 24);  // stale orders
        }
        for (int lane = used; lane < W; ++lane) node.meta[lane] = random.below(1u << 24);
        std::array<std::uint32_t, W> counts{};
        for (int lane = 0; lane < W; ++lane) counts[std::size_t(lane)] = node.count(lane);
        bvh::detail::set_octant_orders(node);
        const auto expected = octant_orders_by_sorting(node);
        bool same = true;
        for (int lane = 0; lane < W; ++lane) same = same && node.count(lane) == counts[std::size_t(lane)];
        int bad_octant = -1;
        for (int octant = 0; octant < 8; ++octant)
            for (int position = 0; position < W; ++position)
                if (node.ordered_lane(octant, position) != expected[std::size_t(octant)][std::size_t(position)])
                    bad_octant = bad_octant < 0 ? octant : bad_octant;
        same = same && bad_octant < 0;
        if (!same && wrong++ == 0) {
            const int octant = std::max(bad_octant, 0);
            std::ostringstream out;
            out << W << "-wide node " << n << " (" << used << " used, style " << style << "): octant " << octant
                << " order";
            for (int position = 0; position < W; ++position) out << ' ' << node.ordered_lane(octant, position);
            out << ", sorted";
            for (int position = 0; position < W; ++position)
                out << ' ' << expected[std::size_t(octant)][std::size_t(position)];
            out << (bad_octant < 0 ? "; a leaf count changed" : "");
            first = out.str();
        }
    }
    INFO(nodes << " nodes; " << first);
    CHECK(wrong == 0);
}

}  // namespace

TEMPLATE_TEST_CASE("layout: octant orders are stable sorts of the box centres, opposite octants reversed",
                   "[wide][octant]", float, double) {
    check_octant_orders_on_random_nodes<TestType, 2>(effort(20000));
    check_octant_orders_on_random_nodes<TestType, 4>(effort(20000));
    check_octant_orders_on_random_nodes<TestType, 8>(effort(20000));
}
