#pragma once
/// \file config.hpp
/// Compiler hints used in the hot paths.

#if defined(__GNUC__) || defined(__clang__)
/// Per-node and per-primitive tests must be inlined into the traversal loop: g++ 12 kept the
/// box test out of line, a call per box that was 26 % of the bunny's trace profile (perf).
#define BVH_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define BVH_ALWAYS_INLINE inline
#endif
