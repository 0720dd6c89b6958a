#pragma once
/// \file bench/scene_arg.hpp
/// The scene argument of the small bench tools: "soupN" for N random triangles (as the
/// benchmark's soup scenes), "instanced16:mesh.off" for the bench's 16 instances of a mesh
/// (instanced16:stanford-bunny.off is its instanced16), else the path of an OFF mesh.

#include <cstddef>
#include <string>
#include <vector>

#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>
#include <bvh/triangle.hpp>

#include "scenes.hpp"

namespace bench {

inline std::vector<bvh::Triangle<float>> load_scene_arg(const std::string& name) {
    if (name.rfind("soup", 0) == 0 && name.size() > 4) {
        const std::size_t n = std::stoul(name.substr(4));
        return soup(n, soup_seed);
    }
    const std::string instanced = "instanced16:";
    if (name.rfind(instanced, 0) == 0)
        return instanced16(bvh::triangles(bvh::io::load_off<float>(name.substr(instanced.size()))));
    return bvh::triangles(bvh::io::load_off<float>(name));
}

}  // namespace bench
