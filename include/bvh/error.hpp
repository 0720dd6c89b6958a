#pragma once
/// \file error.hpp
/// How the library rejects input. With exceptions it throws (the exception each function
/// documents). Built without them (-fno-exceptions, or MSVC without /EHsc) it writes the same
/// message to stderr and calls std::abort(): rejected input never becomes a tree, and there
/// is no half-built state to return. BVH_EXCEPTIONS (0 or 1) may be defined to override the
/// detection.

#include <cstdio>
#include <cstdlib>
#include <utility>

#ifndef BVH_EXCEPTIONS
#if defined(__cpp_exceptions) || defined(__EXCEPTIONS) || defined(_CPPUNWIND)
#define BVH_EXCEPTIONS 1
#else
#define BVH_EXCEPTIONS 0
#endif
#endif

namespace bvh::detail {

/// Throws `error`; without exceptions prints error.what() and aborts.
template <class Exception>
[[noreturn]] void throw_error(Exception&& error) {
#if BVH_EXCEPTIONS
    throw std::forward<Exception>(error);
#else
    std::fprintf(stderr, "%s\n", error.what());
    std::fflush(stderr);
    std::abort();
#endif
}

}  // namespace bvh::detail
