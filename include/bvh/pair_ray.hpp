#pragma once
/// \file pair_ray.hpp
/// The conservative slab test of ray_box.hpp applied to both children of a NodePair at once:
/// the same entry distances and the same rounding bound on the padded exit, with float pairs
/// done in SSE lanes [child 0 entry, child 1 entry, child 0 exit, child 1 exit].

#include <cmath>
#include <limits>

#include "bvh/config.hpp"
#include "bvh/node_pair.hpp"
#include "bvh/ray.hpp"
#include "bvh/ray_box.hpp"

// Define BVH_NO_SIMD to use the portable scalar code everywhere.
#if !defined(BVH_NO_SIMD) && (defined(__SSE2__) || defined(_M_X64))
#include <emmintrin.h>
#define BVH_PAIR_SSE 1
#if defined(__AVX__)
#include <immintrin.h>  // _mm_permutevar_ps
#endif
#endif

namespace bvh {

/// A ray prepared for many NodePair tests. Per axis, `near_*` is the lane offset (0: min
/// planes, 2: max planes) of the planes the ray meets first; the far planes are at 2 - near.
template <class T>
struct PairRay {
    Vec3<T> origin, inverse_direction;
    T tmin, tmax;
    int near_x, near_y, near_z;

    explicit PairRay(const Ray<T>& ray)
        : origin(ray.origin), inverse_direction(T(1) / ray.direction), tmin(ray.tmin), tmax(ray.tmax) {
        // signbit, not < 0: a direction of -0 gives -inf and must be treated as negative.
        near_x = std::signbit(inverse_direction.x) ? 2 : 0;
        near_y = std::signbit(inverse_direction.y) ? 2 : 0;
        near_z = std::signbit(inverse_direction.z) ? 2 : 0;
    }

    void set_tmax(T t) { tmax = t; }

    /// Bit c set when the ray meets child c's box within [tmin, tmax] (exit padded as in
    /// BoxRay::intersect); entry[c] is then its entry distance.
    BVH_ALWAYS_INLINE unsigned intersect(const NodePair<T>& pair, T entry[2]) const {
        unsigned hits = 0;
        for (int c = 0; c < 2; ++c) {
            const T enter_x = (pair.x[near_x + c] - origin.x) * inverse_direction.x;
            const T enter_y = (pair.y[near_y + c] - origin.y) * inverse_direction.y;
            const T enter_z = (pair.z[near_z + c] - origin.z) * inverse_direction.z;
            const T exit_x = (pair.x[2 - near_x + c] - origin.x) * inverse_direction.x;
            const T exit_y = (pair.y[2 - near_y + c] - origin.y) * inverse_direction.y;
            const T exit_z = (pair.z[2 - near_z + c] - origin.z) * inverse_direction.z;
            const T t_enter = robust_max(enter_z, robust_max(enter_y, robust_max(enter_x, tmin)));
            const T t_exit = robust_min(exit_z, robust_min(exit_y, robust_min(exit_x, tmax)));
            entry[c] = t_enter;
            hits |= unsigned(t_enter <= BoxRay<T>::padded_far(t_exit)) << c;
        }
        return hits;
    }
};

#ifdef BVH_PAIR_SSE
/// Float pairs in SSE. Exit distances are carried negated, (plane - origin) * -inverse, so
/// that one max per axis updates entries and exits alike; max_ps(t, running) returns
/// `running` when t is NaN, exactly like robust_max.
///
/// For tmin >= 0 the exit pad is folded into the far lanes' reciprocal: (plane - origin) *
/// (inverse * pad) has as many roundings as ((plane - origin) * inverse) * pad, so the same
/// bound holds, and a negative exit, which that would enlarge, cannot matter (every entry is
/// >= tmin >= 0, and the sign of the exit is exact). Rays with tmin < 0 pad each exit as BoxRay
/// does (a branch that is the same for every node of the ray). 5 % faster traversal (bunny).
template <>
struct PairRay<float> {
    static constexpr float pad = 1 + 2 * gamma_bound<float>(3);
    __m128 origin_x, origin_y, origin_z;
    __m128 inverse_x, inverse_y, inverse_z;  ///< [1/d, 1/d, -1/d * pad, -1/d * pad] (pad: tmin >= 0)
    __m128 bounds;                            ///< [tmin, tmin, -padded_far(tmax) x 2] (tmin < 0: -tmax)
#if defined(__AVX__)
    /// Per axis, the lane order that turns the stored [min 0, min 1, max 0, max 1] into
    /// [near 0, near 1, far 0, far 1]: one aligned load and one in-register permutation
    /// instead of two loads at offsets held in registers (5 % less time per shadow ray, bunny
    /// and armadillo).
    __m128i order_x, order_y, order_z;
#endif
    float tmin, tmax;
    int near_x, near_y, near_z;
#if !defined(__AVX__)
    int far_x, far_y, far_z;  ///< 2 - near: the far planes' lane offsets
#endif
    bool signed_exits;  ///< tmin < 0: exits may be negative and are padded one by one

    explicit PairRay(const Ray<float>& ray) : tmin(ray.tmin), tmax(ray.tmax), signed_exits(ray.tmin < 0) {
        const Vec3<float> inverse = 1.0f / ray.direction;
        const Vec3<float> far = signed_exits ? -inverse : -(inverse * pad);
        origin_x = _mm_set1_ps(ray.origin.x), origin_y = _mm_set1_ps(ray.origin.y), origin_z = _mm_set1_ps(ray.origin.z);
        inverse_x = _mm_setr_ps(inverse.x, inverse.x, far.x, far.x);
        inverse_y = _mm_setr_ps(inverse.y, inverse.y, far.y, far.y);
        inverse_z = _mm_setr_ps(inverse.z, inverse.z, far.z, far.z);
        near_x = std::signbit(inverse.x) ? 2 : 0;
        near_y = std::signbit(inverse.y) ? 2 : 0;
        near_z = std::signbit(inverse.z) ? 2 : 0;
#if !defined(__AVX__)
        far_x = 2 - near_x, far_y = 2 - near_y, far_z = 2 - near_z;
#else
        // Lane i reads lane i ^ near: near = 2 swaps the min and max halves.
        const __m128i lanes = _mm_setr_epi32(0, 1, 2, 3);
        order_x = _mm_xor_si128(lanes, _mm_set1_epi32(near_x));
        order_y = _mm_xor_si128(lanes, _mm_set1_epi32(near_y));
        order_z = _mm_xor_si128(lanes, _mm_set1_epi32(near_z));
#endif
        set_tmax(tmax);
    }

    void set_tmax(float t) {
        tmax = t;
        const float far = signed_exits ? t : BoxRay<float>::padded_far(t);
        bounds = _mm_setr_ps(tmin, tmin, -far, -far);
    }

    /// [near planes of both children, far planes of both children] along one axis, from its
    /// 16-byte aligned lanes in the NodePair.
#if defined(__AVX__)
    static BVH_ALWAYS_INLINE __m128 planes(const float* axis, __m128i order) {
        return _mm_permutevar_ps(_mm_load_ps(axis), order);
    }
#else
    static BVH_ALWAYS_INLINE __m128 planes(const float* axis, int near, int far) {
        const __m128 low = _mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(axis + near)));
        return _mm_loadh_pi(low, reinterpret_cast<const __m64*>(axis + far));
    }
#endif

    BVH_ALWAYS_INLINE unsigned intersect(const NodePair<float>& pair, float entry[2]) const {
#if defined(__AVX__)
        const __m128 tx = _mm_mul_ps(_mm_sub_ps(planes(pair.x, order_x), origin_x), inverse_x);
        const __m128 ty = _mm_mul_ps(_mm_sub_ps(planes(pair.y, order_y), origin_y), inverse_y);
        const __m128 tz = _mm_mul_ps(_mm_sub_ps(planes(pair.z, order_z), origin_z), inverse_z);
#else
        const __m128 tx = _mm_mul_ps(_mm_sub_ps(planes(pair.x, near_x, far_x), origin_x), inverse_x);
        const __m128 ty = _mm_mul_ps(_mm_sub_ps(planes(pair.y, near_y, far_y), origin_y), inverse_y);
        const __m128 tz = _mm_mul_ps(_mm_sub_ps(planes(pair.z, near_z, far_z), origin_z), inverse_z);
#endif
        // Lanes: [enter 0, enter 1, -exit 0, -exit 1].
        const __m128 t = _mm_max_ps(tz, _mm_max_ps(ty, _mm_max_ps(tx, bounds)));
        __m128 negated_exits = t;
        // -padded_far(exit) = min(-exit * pad, -exit * (2 - pad)).
        if (signed_exits)
            negated_exits = _mm_min_ps(_mm_mul_ps(t, _mm_set1_ps(pad)), _mm_mul_ps(t, _mm_set1_ps(2 - pad)));
        const __m128 exits = _mm_xor_ps(negated_exits, _mm_set1_ps(-0.0f));
        const __m128 hit = _mm_cmple_ps(t, _mm_movehl_ps(exits, exits));
        // Not stored through a pointer: an __m64 store may alias anything and made g++ reload
        // the ray from memory on every node.
        entry[0] = _mm_cvtss_f32(t);
        entry[1] = _mm_cvtss_f32(_mm_shuffle_ps(t, t, 1));
        return unsigned(_mm_movemask_ps(hit)) & 3u;
    }
};
#endif

}  // namespace bvh
