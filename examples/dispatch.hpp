#pragma once
/// \file dispatch.hpp
/// Maps the run-time choices --split, --leaf and --scalar onto the compile-time Bvh
/// instances, once per run, so the hot loops see one concrete type and no virtual calls.

#include <cstddef>
#include <initializer_list>
#include <string>
#include <utility>

#include <bvh/bvh.hpp>

#include "cli.hpp"

namespace examples {

enum class SplitChoice { midpoint, median, sah, sweep };
enum class ScalarChoice { single, dual };

inline const char* to_string(SplitChoice split) {
    switch (split) {
        case SplitChoice::midpoint: return "midpoint";
        case SplitChoice::median: return "median";
        case SplitChoice::sah: return "sah";
        case SplitChoice::sweep: return "sweep";
    }
    return "?";
}

// BVH_EXAMPLES_FEW_CONFIGS (CMake option of the same name, for CI's sanitizer build): only the
// trees the end-to-end tests run (median and binned SAH, leaf 1 and 4), a fifth of the
// compiling; other choices are usage errors.

/// Whether the trees of `split` are compiled into this build.
constexpr bool compiled_in([[maybe_unused]] SplitChoice split) {
#ifdef BVH_EXAMPLES_FEW_CONFIGS
    return split == SplitChoice::median || split == SplitChoice::sah;
#else
    return true;
#endif
}

/// "midpoint", "median", "sah" (binned, 16 bins) or "sweep" (exact SAH).
inline SplitChoice parse_split(const std::string& name) {
    for (SplitChoice split : {SplitChoice::midpoint, SplitChoice::median, SplitChoice::sah, SplitChoice::sweep}) {
        if (name != to_string(split)) continue;
        if (!compiled_in(split)) throw UsageError("--split: '" + name + "' is not compiled into this build");
        return split;
    }
    throw UsageError("--split: unknown policy '" + name + "' (midpoint, median, sah, sweep)");
}

/// "float" or "double".
inline ScalarChoice parse_scalar(const std::string& name) {
    if (name == "float") return ScalarChoice::single;
    if (name == "double") return ScalarChoice::dual;
    throw UsageError("--scalar: unknown type '" + name + "' (float, double)");
}

/// The leaf sizes compiled in.
#ifdef BVH_EXAMPLES_FEW_CONFIGS
inline constexpr std::size_t leaf_sizes[] = {1, 4};
#else
inline constexpr std::size_t leaf_sizes[] = {1, 2, 4, 8, 16};
#endif

/// Parses --leaf; only the compiled-in sizes are accepted.
inline std::size_t parse_leaf(const std::string& text) {
    std::string sizes;
    for (std::size_t size : leaf_sizes) {
        if (text == std::to_string(size)) return size;
        sizes += (sizes.empty() ? "" : ", ") + std::to_string(size);
    }
    throw UsageError("--leaf: '" + text + "' is not one of " + sizes);
}

/// Carries a type through a generic lambda: f(Tag<T>{}) and then `typename decltype(tag)::type`.
template <class T>
struct Tag {
    using type = T;
};

/// Calls f(Tag<Policy>{}) for the chosen split policy.
template <class F>
decltype(auto) with_split_policy(SplitChoice split, F&& f) {
    switch (split) {
        case SplitChoice::median: return f(Tag<bvh::MedianSplit>{});
        case SplitChoice::sah: return f(Tag<bvh::BinnedSahSplit<>>{});
#ifndef BVH_EXAMPLES_FEW_CONFIGS
        case SplitChoice::midpoint: return f(Tag<bvh::MidpointSplit>{});
        case SplitChoice::sweep: return f(Tag<bvh::SweepSahSplit>{});
#endif
        default: break;
    }
    throw UsageError(std::string("--split: '") + to_string(split) + "' is not compiled into this build");
}

/// Calls f(std::integral_constant<std::size_t, Leaf>{}) for the chosen leaf size.
template <class F>
decltype(auto) with_leaf_size(std::size_t leaf, F&& f) {
    switch (leaf) {
        case 1: return f(std::integral_constant<std::size_t, 1>{});
        case 4: return f(std::integral_constant<std::size_t, 4>{});
#ifndef BVH_EXAMPLES_FEW_CONFIGS
        case 2: return f(std::integral_constant<std::size_t, 2>{});
        case 8: return f(std::integral_constant<std::size_t, 8>{});
        case 16: return f(std::integral_constant<std::size_t, 16>{});
#endif
    }
    throw UsageError("--leaf " + std::to_string(leaf) + " is not compiled into this build");
}

/// Calls f(Tag<bvh::Bvh<Primitive<T>, Policy, Leaf>>{}) for the chosen scalar, split and leaf
/// size: 2 x 4 x 5 instances, selected with three switches before any work starts.
template <template <class> class Primitive, class F>
decltype(auto) with_tree_type(ScalarChoice scalar, SplitChoice split, std::size_t leaf, F&& f) {
    const auto for_scalar = [&](auto scalar_tag) -> decltype(auto) {
        using T = typename decltype(scalar_tag)::type;
        return with_split_policy(split, [&](auto policy_tag) -> decltype(auto) {
            using Policy = typename decltype(policy_tag)::type;
            return with_leaf_size(leaf, [&](auto leaf_size) -> decltype(auto) {
                return f(Tag<bvh::Bvh<Primitive<T>, Policy, decltype(leaf_size)::value>>{});
            });
        });
    };
    if (scalar == ScalarChoice::dual) return for_scalar(Tag<double>{});
    return for_scalar(Tag<float>{});
}

}  // namespace examples
