#pragma once
/// \file bench/scene_arg.hpp
/// The scene argument of the small bench tools: "soupN" for N random triangles (as the
/// benchmark's soup scenes), else the path of an OFF mesh.

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>
#include <bvh/triangle.hpp>
#include <bvh_support/scenes.hpp>

namespace bench {

inline std::vector<bvh::Triangle<float>> load_scene_arg(const std::string& name) {
    if (name.rfind("soup", 0) == 0 && name.size() > 4) {
        const std::size_t n = std::stoul(name.substr(4));
        return bvh_support::random_soup<float>(n, 1u, 1.0, 2.0 / std::cbrt(double(n)));
    }
    return bvh::triangles(bvh::io::load_off<float>(name));
}

}  // namespace bench
