#pragma once
/// \file config.hpp
/// Compiler hints used in the hot paths.

#if defined(__GNUC__) || defined(__clang__)
/// Per-node and per-primitive tests must be inlined into the traversal loop; measured: g++ 12
/// otherwise keeps the box test out of line and the bunny traces 1.7x slower.
#define BVH_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define BVH_ALWAYS_INLINE inline
#endif
