#pragma once
/// \file scenes.hpp
/// The two renderer scenes of raycast: copies of one mesh placed as instances on a ground
/// plane (--instances), and the mesh swaying in a wave, frame by frame (--animate). Pure
/// functions of their arguments, so a test can rebuild exactly what the program rendered.

#include <algorithm>
#include <bvh/aabb.hpp>
#include <bvh/mesh.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <glm/mat4x4.hpp>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

namespace examples {

/// The box of a mesh's vertices (those its faces use or not).
inline bvh::Aabb<float> mesh_bounds(const bvh::Mesh<float>& mesh) {
    bvh::Aabb<float> box;
    for (const auto& v : mesh.vertices) box.extend(v);
    return box;
}

/// splitmix64: a fixed stream for a fixed seed on every platform (std distributions are not).
class SplitMix {
public:
    explicit SplitMix(std::uint64_t seed) : state_(seed) {}
    /// Uniform in [0, 1), 53 bits.
    double uniform() {
        std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return double((z ^ (z >> 31)) >> 11) * 0x1p-53;
    }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

private:
    std::uint64_t state_;
};

inline constexpr double two_pi = 6.283185307179586;

/// Object-to-world transforms of `count` copies of a y-up mesh with bounds `box`: a jittered
/// square grid on the ground plane y = 0 centred on the origin, each copy turned about +y at
/// random, scaled by 0.75..1.25 and standing on the plane (its lowest point at y = 0).
/// Cells are 1.1 footprint diagonals wide, so large neighbours may interpenetrate a little
/// (and their boxes overlap in the top tree).
inline std::vector<glm::mat4> instance_placements(const bvh::Aabb<float>& box, std::size_t count,
                                                  std::uint64_t seed = 17) {
    SplitMix random(seed);
    const double ex = double(box.max.x) - double(box.min.x), ez = double(box.max.z) - double(box.min.z);
    const double spacing = 1.1 * std::max(std::hypot(ex, ez), 1e-30);
    const auto side = std::size_t(std::ceil(std::sqrt(double(count))));
    const double cx = 0.5 * (double(box.min.x) + double(box.max.x)), cz = 0.5 * (double(box.min.z) + double(box.max.z));
    std::vector<glm::mat4> result;
    result.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
        const double scale = random.uniform(0.75, 1.25), angle = random.uniform(0, two_pi);
        const double jitter_x = random.uniform(-0.15, 0.15), jitter_z = random.uniform(-0.15, 0.15);
        const double c = std::cos(angle) * scale, s = std::sin(angle) * scale;
        // x -> M (x - base) + offset, M = scale * (turn about y), base = the footprint's centre at the bottom.
        const double m[3][3] = {{c, 0, s}, {0, scale, 0}, {-s, 0, c}};  // [row][column]
        const double base[3] = {cx, double(box.min.y), cz};
        const double offset[3] = {(double(i % side) - 0.5 * double(side - 1) + jitter_x) * spacing, 0,
                                  (double(i / side) - 0.5 * double(side - 1) + jitter_z) * spacing};
        glm::mat4 t(1.0f);  // glm: t[column][row]
        for (int r = 0; r < 3; ++r) {
            double translation = offset[r];
            for (int col = 0; col < 3; ++col) {
                t[col][r] = float(m[r][col]);
                translation -= m[r][col] * base[col];
            }
            t[3][r] = float(translation);
        }
        result.push_back(t);
    }
    return result;
}

/// The wave of --animate: each vertex at relative height s (0 at the bottom of `rest_box`,
/// 1 at the top) moves horizontally by a * s * (sin, 0, cos / 2) of the phase
/// 2 pi (s - frame / 32), a travelling sway that leaves the base in place. The amplitude a
/// eases in from 0 at frame 0 to 12 % of the box's largest side at frame 16 and stays there.
struct Wave {
    static constexpr double period = 32, ease_frames = 16, sway = 0.12;

    /// a for `frame`; exactly 0 at frame 0, so frame 0 is the rest mesh bit for bit.
    static double amplitude(const bvh::Aabb<float>& rest_box, std::size_t frame) {
        const bvh::Vec3<float> e = rest_box.extent();
        const double size = double(std::max({e.x, e.y, e.z}));
        const double ease =
            double(frame) >= ease_frames ? 1 : 0.5 - 0.5 * std::cos(3.141592653589793 * double(frame) / ease_frames);
        return sway * size * ease;
    }
    /// `rest_box` grown by the farthest any frame moves a vertex, for a camera that sees all frames.
    static bvh::Aabb<float> reach(const bvh::Aabb<float>& rest_box) {
        const float a = float(1.001 * amplitude(rest_box, std::size_t(ease_frames)));  // outward of rounding
        bvh::Aabb<float> box = rest_box;
        box.min.x -= a, box.max.x += a, box.min.z -= a / 2, box.max.z += a / 2;
        return box;
    }
    /// The mesh at `frame`: `rest` with its vertices moved (faces unchanged); rest_box is
    /// the bounds of rest.
    static bvh::Mesh<float> at(const bvh::Mesh<float>& rest, const bvh::Aabb<float>& rest_box, std::size_t frame) {
        const double a = amplitude(rest_box, frame);
        const double bottom = double(rest_box.min.y), height = double(rest_box.max.y) - bottom;
        bvh::Mesh<float> moved = rest;
        for (auto& v : moved.vertices) {
            const double s = height > 0 ? (double(v.y) - bottom) / height : 0;
            const double phase = two_pi * (s - double(frame) / period);
            v.x = float(double(v.x) + a * s * std::sin(phase));
            v.z = float(double(v.z) + 0.5 * a * s * std::cos(phase));
        }
        return moved;
    }
};

/// The file of frame `frame` for --out `out`: "-NNN" (at least three digits) before a final
/// ".pgm", else "-NNN.pgm" appended: frames.pgm -> frames-007.pgm.
inline std::string frame_path(const std::string& out, std::size_t frame) {
    std::ostringstream number;
    number << '-' << std::setw(3) << std::setfill('0') << frame << ".pgm";
    const bool has_extension = out.size() >= 4 && out.compare(out.size() - 4, 4, ".pgm") == 0;
    return (has_extension ? out.substr(0, out.size() - 4) : out) + number.str();
}

}  // namespace examples
