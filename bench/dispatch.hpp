#pragma once
/// \file bench/dispatch.hpp
/// From run-time names (policy, leaf size, triangle test) to the template configuration.
/// Included by one source file per scalar so that the two halves compile in parallel.

#include <cstddef>
#include <stdexcept>
#include <string>

#include <bvh/bvh.hpp>

#include "configs.hpp"
#include "moller.hpp"

namespace bench {

template <class Primitive, class Policy>
void register_with_leaf(const std::string& scene, const std::string& impl, std::size_t leaf, const Plan& plan) {
    switch (leaf) {
        case 1: return register_config<Primitive, Policy, 1>(scene, impl, plan);
        case 2: return register_config<Primitive, Policy, 2>(scene, impl, plan);
        case 4: return register_config<Primitive, Policy, 4>(scene, impl, plan);
        case 8: return register_config<Primitive, Policy, 8>(scene, impl, plan);
        case 16: return register_config<Primitive, Policy, 16>(scene, impl, plan);
        default: throw std::invalid_argument("bvh_bench: leaf size " + std::to_string(leaf) + " is not compiled in");
    }
}

/// The traversal layouts beside the default one, compiled for the default policy and leaf only.
template <class T>
void register_width(const std::string& scene, const std::string& impl, int width, const Plan& plan) {
    using P = bvh::Triangle<T>;
    using Policy = bvh::BinnedSahSplit<16>;
    switch (width) {
        case 2: return register_config<P, Policy, 4, 2>(scene, impl, plan);
        case 4: return register_config<P, Policy, 4, 4>(scene, impl, plan);
        case 8: return register_config<P, Policy, 4, 8>(scene, impl, plan);
        default: throw std::invalid_argument("bvh_bench: width " + std::to_string(width) + " is not compiled in");
    }
}

template <class Policy, class T>
void register_with_test(const std::string& scene, const std::string& impl, std::size_t leaf, bool moller,
                        const Plan& plan) {
    if (!moller) return register_with_leaf<bvh::Triangle<T>, Policy>(scene, impl, leaf, plan);
    // Möller–Trumbore is compared at the default leaf size only (it doubles compile time otherwise).
    if (leaf != 4) throw std::invalid_argument("bvh_bench: the Möller–Trumbore test is compiled for leaf 4 only");
    register_config<MollerTriangle<T>, Policy, 4>(scene, impl, plan);
}

template <class T>
void register_scalar(const std::string& scene, const std::string& policy, std::size_t leaf, bool moller,
                     const Plan& plan, int width = 0) {
    std::string impl = policy + "-L" + std::to_string(leaf) + (std::is_same_v<T, float> ? "-float" : "-double") +
                       (moller ? "-mt" : "-wt");
    if (width != 0 && width != bvh::default_width<T>) {
        if (policy != "binned16" || leaf != 4 || moller)
            throw std::invalid_argument("bvh_bench: other widths are compiled for binned16, leaf 4, watertight only");
        return register_width<T>(scene, impl + "-W" + std::to_string(width), width, plan);
    }
    if (policy == "midpoint") return register_with_test<bvh::MidpointSplit, T>(scene, impl, leaf, moller, plan);
    if (policy == "median") return register_with_test<bvh::MedianSplit, T>(scene, impl, leaf, moller, plan);
    if (policy == "binned8") return register_with_test<bvh::BinnedSahSplit<8>, T>(scene, impl, leaf, moller, plan);
    if (policy == "binned16") return register_with_test<bvh::BinnedSahSplit<16>, T>(scene, impl, leaf, moller, plan);
    if (policy == "binned32") return register_with_test<bvh::BinnedSahSplit<32>, T>(scene, impl, leaf, moller, plan);
    if (policy == "sweep") return register_with_test<bvh::SweepSahSplit, T>(scene, impl, leaf, moller, plan);
    throw std::invalid_argument("bvh_bench: unknown split policy '" + policy + "'");
}

}  // namespace bench
