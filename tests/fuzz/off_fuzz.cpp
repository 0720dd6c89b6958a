// libFuzzer target for the OFF reader and what a program does next with its mesh: parse the
// input; if it parses, write it, read it back (the same mesh bit for bit), build a tree over its
// triangles unless the reader let through a value the tree rejects, and compare closest and any
// hit with the long-double brute force on a few rays. Any difference, crash or sanitizer report
// is a finding. `make fuzz` runs it; .ci/run runs it for a bounded time.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include <bvh/bvh.hpp>
#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>
#include <bvh_support/reference.hpp>
#include <bvh_support/scenes.hpp>

namespace {

[[noreturn]] void finding(const char* what) {
    std::fprintf(stderr, "off_fuzz: %s\n", what);
    std::abort();
}

template <class T>
bool same_bits(const bvh::Mesh<T>& a, const bvh::Mesh<T>& b) {
    return a.vertices.size() == b.vertices.size() && a.faces == b.faces &&
           (a.vertices.empty() ||
            std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(a.vertices[0])) == 0);
}

/// The largest longest-edge^2 / (2 area) of the triangles that have an area (at least 1).
template <class T>
long double largest_aspect_ratio(const std::vector<bvh::Triangle<T>>& triangles) {
    long double largest = 1;
    for (const auto& t : triangles) {
        const auto edge = [](const bvh::Vec3<T>& a, const bvh::Vec3<T>& b) {
            return std::array<long double, 3>{(long double)b.x - a.x, (long double)b.y - a.y, (long double)b.z - a.z};
        };
        const auto e1 = edge(t.p0, t.p1), e2 = edge(t.p0, t.p2), e3 = edge(t.p1, t.p2);
        const long double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
                          cz = e1[0] * e2[1] - e1[1] * e2[0];
        const long double twice_area = std::sqrt(cx * cx + cy * cy + cz * cz);
        long double longest = 0;
        for (const auto& e : {e1, e2, e3}) longest = std::max(longest, e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        if (twice_area > 0 && std::isfinite(longest / twice_area)) largest = std::max(largest, longest / twice_area);
    }
    return largest;
}

template <class T>
void check(std::string_view text) {
    bvh::Mesh<T> mesh;
    try {
        mesh = bvh::io::parse_off<T>(text, "fuzz");
    } catch (const bvh::io::OffError&) {
        return;  // a malformed file, rejected with a message: what the reader promises
    }
    std::ostringstream out;
    bvh::io::write_off(out, mesh, "fuzz");
    if (!same_bits(bvh::io::parse_off<T>(out.str(), "fuzz (written back)"), mesh)) finding("write + read is not the identity");

    const auto triangles = bvh::triangles(mesh);
    if (triangles.size() > 20000) return;  // keep each input fast
    std::optional<bvh::Bvh<bvh::Triangle<T>>> tree;
    try {
        tree.emplace(triangles);
    } catch (const std::invalid_argument&) {
        return;  // e.g. infinite coordinates: the tree refuses them with the primitive's index
    }
    if (tree->size() != triangles.size()) finding("the tree lost primitives");
    if (triangles.empty()) return;
    const bvh::Aabb<T> box = tree->bounds();
    const auto scale = bvh_support::coordinate_scale(box);
    // In double the edge functions round, so t errs by up to the aspect ratio times more
    // (docs/precision.md, "slivers"; a fuzzed 90 x 1 sliver erred 7x the plain tolerance).
    const auto tolerance = bvh_support::tolerance_for<T>(scale) * (sizeof(T) == 8 ? largest_aspect_ratio(triangles) : 1);
    const bvh_support::Reference<T> reference(triangles, 4 * tolerance);
    for (const auto& ray : bvh_support::rays_from_shell(box, 16, 1u)) {
        const auto verdict = reference.judge(ray, reference.closest_hit(ray), tree->closest_hit(ray), tolerance);
        if (verdict != bvh_support::Verdict::agree && verdict != bvh_support::Verdict::excused)
            finding(bvh_support::to_string(verdict));
        const auto any = bvh_support::Reference<T>::judge(reference.any_hit(ray), tree->any_hit(ray), tolerance);
        if (any != bvh_support::Verdict::agree && any != bvh_support::Verdict::excused) finding("any hit disagrees");
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    check<float>(text);
    check<double>(text);
    return 0;
}
