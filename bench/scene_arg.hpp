#pragma once
/// \file bench/scene_arg.hpp
/// The scene argument of the small bench tools: "soupN" for N random triangles as the bench's
/// soups (soup2k = 2048, soup1M = 2^20), "instanced16:mesh.off" for the bench's 16 instances
/// of a mesh (instanced16:stanford-bunny.off is its instanced16), else the path of an OFF mesh.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>
#include <bvh/triangle.hpp>

#include "scenes.hpp"

namespace bench {

inline std::vector<bvh::Triangle<float>> load_scene_arg(const std::string& name) {
    if (name.rfind("soup", 0) == 0 && name.size() > 4) {
        // soupN, or soupNk / soupNM (x 1024, x 2^20: soup1M is the bench's soup1M)
        std::size_t digits = 0;
        const std::size_t count = std::stoul(name.substr(4), &digits);
        const std::string suffix = name.substr(4 + digits);
        if (suffix.size() > 1 || (suffix.size() == 1 && suffix != "k" && suffix != "M"))
            throw std::invalid_argument("scene '" + name + "': expected soupN, soupNk or soupNM");
        return soup(count << (suffix == "k" ? 10 : suffix == "M" ? 20 : 0), soup_seed);
    }
    const std::string instanced = "instanced16:";
    if (name.rfind(instanced, 0) == 0)
        return instanced16(bvh::triangles(bvh::io::load_off<float>(name.substr(instanced.size()))));
    return bvh::triangles(bvh::io::load_off<float>(name));
}

}  // namespace bench
