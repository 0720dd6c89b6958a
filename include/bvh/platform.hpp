#pragma once
/// \file platform.hpp
/// Compiler hints, and the one place that decides which SIMD instruction sets the traversal
/// kernels are compiled for and which one a tree runs.
///
/// Every tree runs one kernel set, chosen when it is built (BuildOptions::isa):
///   - `scalar`: portable C++, no intrinsics (also what -DBVH_NO_SIMD gives everywhere);
///   - `sse2`: x86-64's baseline (MSVC: _M_X64), compiled on x86-64 only;
///   - `avx2`: AVX2 (the traversal uses no fused multiply-add: see opaque()).
/// The kernels the compiler's flags allow are compiled as usual. On x86-64 with GCC or Clang,
/// the AVX2 kernels are compiled as well when the flags do not include AVX2 (per-function
/// targets, see kernels.hpp), and a CPU check picks them at build time: a program compiled
/// for baseline x86-64 still traces with AVX2 on a CPU that has it. -DBVH_NO_DISPATCH turns
/// that off. The memory layout is the same for every kernel set.

#include <cstdint>

// The precision contract (watertight triangles, conservative boxes, NaN input rejected) needs
// IEEE arithmetic. Fast-math flags let the compiler assume there is no NaN or infinity, so
// the validity checks fold away, and let it regroup sums: tests/test_robust_*.cpp then fail
// (bad rays, degenerate triangles, boxes). Every header with geometry includes this one (vec3.hpp
// does), so the build stops here instead; BVH_ALLOW_FAST_MATH builds anyway, without the contract.
#if !defined(BVH_ALLOW_FAST_MATH) && \
    (defined(__FAST_MATH__) || (defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__) || defined(_M_FP_FAST))
#error "bvh: fast-math flags (-ffast-math, -Ofast, -ffinite-math-only, /fp:fast) break its precision contract; build this file without them, or define BVH_ALLOW_FAST_MATH to accept wrong answers on NaN input and edge cases"
#endif

#if defined(__GNUC__) || defined(__clang__)
/// Per-node and per-primitive tests must be inlined into the traversal loop: g++ 12 kept the
/// box test out of line, a call per box that was 26 % of the bunny's trace profile (perf).
/// So must the ray's set-up that the walk keeps in registers: in a translation unit holding
/// many tree types (the benchmark's), g++ 12 called RayTest's and PackRay's constructors and
/// RayTest::set_limit, and that walk traced the bunny's rays 15 % slower.
#define BVH_ALWAYS_INLINE inline __attribute__((always_inline))
#define BVH_LIKELY(x) __builtin_expect(!!(x), 1)
#define BVH_UNLIKELY(x) __builtin_expect(!!(x), 0)
#elif defined(_MSC_VER)
#define BVH_ALWAYS_INLINE __forceinline
#define BVH_LIKELY(x) (x)
#define BVH_UNLIKELY(x) (x)
#else
#define BVH_ALWAYS_INLINE inline
#define BVH_LIKELY(x) (x)
#define BVH_UNLIKELY(x) (x)
#endif

#if defined(__x86_64__) || defined(_M_X64) || defined(_M_AMD64)
#define BVH_X86_64 1
#endif
// SSE2 in the compiler's flags: GCC and Clang say __SSE2__; MSVC says nothing on x64 (where
// SSE2 is the baseline) and _M_IX86_FP >= 2 with /arch:SSE2 on 32-bit x86. MSVC defines
// __AVX2__ with /arch:AVX2 (and has no __FMA__: it never contracts without /fp:contract).
#if defined(__SSE2__) || defined(BVH_X86_64) || (defined(_M_IX86_FP) && _M_IX86_FP >= 2)
#define BVH_FLAGS_SSE2 1
#else
#define BVH_FLAGS_SSE2 0
#endif

// Kernel levels, lowest first. BVH_BASELINE_LEVEL: the best one the compiler's flags allow.
#define BVH_LEVEL_SCALAR 0
#define BVH_LEVEL_SSE2 1
#define BVH_LEVEL_AVX2 2
#if defined(BVH_NO_SIMD)
#define BVH_BASELINE_LEVEL BVH_LEVEL_SCALAR
#elif defined(__AVX2__) && (defined(__FMA__) || defined(_MSC_VER))
#define BVH_BASELINE_LEVEL BVH_LEVEL_AVX2
#elif BVH_FLAGS_SSE2
#define BVH_BASELINE_LEVEL BVH_LEVEL_SSE2
#else
#define BVH_BASELINE_LEVEL BVH_LEVEL_SCALAR
#endif

// Run-time dispatch to AVX2 kernels: x86-64, GCC or Clang (target pragmas and
// __builtin_cpu_supports), flags below AVX2.
#if !defined(BVH_NO_SIMD) && !defined(BVH_NO_DISPATCH) && defined(BVH_X86_64) && \
    (defined(__GNUC__) || defined(__clang__)) && BVH_BASELINE_LEVEL < BVH_LEVEL_AVX2
#define BVH_DISPATCH_AVX2 1
#else
#define BVH_DISPATCH_AVX2 0
#endif

// Code between BVH_BEGIN_AVX2_TARGET and BVH_END_AVX2_TARGET (the AVX2 kernel sets) is
// compiled for AVX2 when dispatching, whatever the flags. No "fma": the kernels never fuse,
// and user code inlined into them (a primitive's intersect, a visitor) must round as it does
// in the rest of the program, which has no FMA either; every kernel set rounds alike.
#if BVH_DISPATCH_AVX2 && defined(__clang__)
#define BVH_BEGIN_AVX2_TARGET \
    _Pragma("clang attribute push(__attribute__((target(\"avx2,bmi,bmi2,lzcnt,popcnt\"))), apply_to = function)")
#define BVH_END_AVX2_TARGET _Pragma("clang attribute pop")
#elif BVH_DISPATCH_AVX2
#define BVH_BEGIN_AVX2_TARGET _Pragma("GCC push_options") _Pragma("GCC target(\"avx2,bmi,bmi2,lzcnt,popcnt\")")
#define BVH_END_AVX2_TARGET _Pragma("GCC pop_options")
#else
#define BVH_BEGIN_AVX2_TARGET
#define BVH_END_AVX2_TARGET
#endif

// SSE2 kernels are compiled on every x86-64 build (also with AVX2 flags, where they are VEX
// encoded), so that tests can compare each kernel set with the others on one machine.
#if !defined(BVH_NO_SIMD) && defined(BVH_X86_64)
#define BVH_HAVE_SSE2_KERNELS 1
#else
#define BVH_HAVE_SSE2_KERNELS 0
#endif
#define BVH_HAVE_AVX2_KERNELS (BVH_BASELINE_LEVEL == BVH_LEVEL_AVX2 || BVH_DISPATCH_AVX2)

namespace bvh {

/// A kernel set of the traversal (see the file comment). `automatic` picks the best one this
/// CPU runs among those compiled.
enum class Isa : std::uint8_t { automatic, scalar, sse2, avx2 };

inline const char* to_string(Isa isa) {
    switch (isa) {
        case Isa::automatic: return "automatic";
        case Isa::scalar: return "scalar";
        case Isa::sse2: return "sse2";
        case Isa::avx2: return "avx2";
    }
    return "?";
}

/// True when kernels for `isa` are compiled into this program and this CPU can run them.
inline bool isa_available(Isa isa) {
    switch (isa) {
        case Isa::automatic:
        case Isa::scalar: return true;
        case Isa::sse2: return BVH_HAVE_SSE2_KERNELS != 0;
        case Isa::avx2:
#if BVH_BASELINE_LEVEL == BVH_LEVEL_AVX2
            return true;
#elif BVH_DISPATCH_AVX2
        {
            // Once per process: the answer cannot change.
            static const bool cpu_has_avx2 = [] {
                __builtin_cpu_init();
                return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("bmi2");
            }();
            return cpu_has_avx2;
        }
#else
            return false;
#endif
    }
    return false;
}

/// `requested`, or for Isa::automatic the best available kernel set.
inline Isa resolve_isa(Isa requested) {
    if (requested != Isa::automatic) return requested;
    if (isa_available(Isa::avx2)) return Isa::avx2;
    // Not the baseline level: on 32-bit x86 with SSE2 flags the SSE2 kernels are not compiled.
    if (isa_available(Isa::sse2)) return Isa::sse2;
    return Isa::scalar;
}

namespace detail {

/// Index of the lowest set bit of `x` (x != 0).
BVH_ALWAYS_INLINE int countr_zero(unsigned x) {
#if defined(__GNUC__) || defined(__clang__)
    return __builtin_ctz(x);
#else
    int n = 0;
    while (!(x & 1u)) x >>= 1, ++n;
    return n;
#endif
}

BVH_ALWAYS_INLINE int popcount(unsigned x) {
#if defined(__GNUC__) || defined(__clang__)
    return __builtin_popcount(x);
#else
    int n = 0;
    for (; x != 0; x &= x - 1) ++n;
    return n;
#endif
}

/// A hint to start loading the cache line of `p`.
BVH_ALWAYS_INLINE void prefetch(const void* p) {
#if defined(__GNUC__) || defined(__clang__)
    __builtin_prefetch(p);
#else
    (void)p;
#endif
}

}  // namespace detail

/// Returns `x` unchanged, but the compiler cannot see that it came from a product: a
/// multiplication followed by an addition is then never fused into one multiply-add. The
/// watertight test needs each product rounded on its own, the same way in every kernel set,
/// whatever -ffp-contract says (g++ fuses across statements by default where FMA exists).
/// No instruction is emitted. MSVC does not contract without /fp:contract or /fp:fast.
template <class V>
BVH_ALWAYS_INLINE V opaque(V x) {
#if (defined(__GNUC__) || defined(__clang__)) && defined(BVH_X86_64)
    __asm__("" : "+x"(x));
#elif (defined(__GNUC__) || defined(__clang__)) && defined(__aarch64__)
    __asm__("" : "+w"(x));
#elif defined(__GNUC__) || defined(__clang__)
    __asm__("" : "+m"(x));  // through memory: slower, but holds on any target
#endif
    return x;
}

}  // namespace bvh
