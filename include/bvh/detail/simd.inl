// The vector layer of one kernel set: included by kernels.hpp once per set, inside namespace
// bvh::detail::BVH_KERNEL_NS, with BVH_KERNEL_LEVEL saying which instructions it may use.
// Types: vec<T, N> (N lanes of T) with the operations the kernels need; comparisons give a
// mask whose bits() are one bit per lane. Every set computes exactly the same values: the
// same operations in the same order, no fused multiply-add.
// No include guard: this file is meant to be included once per kernel set.

template <class T, int N>
struct vec;

#if BVH_KERNEL_LEVEL == BVH_LEVEL_SCALAR

template <class T, int N>
struct vec {
    T v[std::size_t(N)];
};
template <int N>
struct mask {
    unsigned bits_;
};

template <class T, int N>
BVH_ALWAYS_INLINE vec<T, N> load(const T* p, vec<T, N>*) {
    vec<T, N> r;
    for (int i = 0; i < N; ++i) r.v[i] = p[i];
    return r;
}
template <class T, int N>
BVH_ALWAYS_INLINE vec<T, N> splat(T x, vec<T, N>*) {
    vec<T, N> r;
    for (int i = 0; i < N; ++i) r.v[i] = x;
    return r;
}
template <class T, int N>
BVH_ALWAYS_INLINE void store(T* p, const vec<T, N>& a) {
    for (int i = 0; i < N; ++i) p[i] = a.v[i];
}
#define BVH_LANEWISE(name, expr)                                                       \
    template <class T, int N>                                                          \
    BVH_ALWAYS_INLINE vec<T, N> name(const vec<T, N>& a, const vec<T, N>& b) {         \
        vec<T, N> r;                                                                   \
        for (int i = 0; i < N; ++i) r.v[i] = (expr);                                   \
        return r;                                                                      \
    }
BVH_LANEWISE(operator-, a.v[i] - b.v[i])
BVH_LANEWISE(operator+, a.v[i] + b.v[i])
BVH_LANEWISE(operator*, opaque(a.v[i] * b.v[i]))
BVH_LANEWISE(operator/, a.v[i] / b.v[i])
// b when a is NaN, as robust_min / robust_max and the SSE instructions.
BVH_LANEWISE(vmin, a.v[i] < b.v[i] ? a.v[i] : b.v[i])
BVH_LANEWISE(vmax, a.v[i] > b.v[i] ? a.v[i] : b.v[i])
#undef BVH_LANEWISE
#define BVH_COMPARE(name, op)                                                          \
    template <class T, int N>                                                          \
    BVH_ALWAYS_INLINE mask<N> name(const vec<T, N>& a, const vec<T, N>& b) {           \
        unsigned bits = 0;                                                             \
        for (int i = 0; i < N; ++i) bits |= unsigned(a.v[i] op b.v[i]) << i;           \
        return {bits};                                                                 \
    }
BVH_COMPARE(cmp_le, <=)
BVH_COMPARE(cmp_lt, <)
BVH_COMPARE(cmp_gt, >)
#undef BVH_COMPARE
template <class T, int N>
BVH_ALWAYS_INLINE mask<N> cmp_nonzero(const vec<T, N>& a) {  // false for NaN too
    unsigned bits = 0;
    for (int i = 0; i < N; ++i) bits |= unsigned(a.v[i] < 0 || a.v[i] > 0) << i;
    return {bits};
}
template <int N>
BVH_ALWAYS_INLINE mask<N> operator|(mask<N> a, mask<N> b) { return {a.bits_ | b.bits_}; }
template <int N>
BVH_ALWAYS_INLINE mask<N> operator&(mask<N> a, mask<N> b) { return {a.bits_ & b.bits_}; }
template <int N>
BVH_ALWAYS_INLINE mask<N> and_not(mask<N> a, mask<N> b) { return {a.bits_ & ~b.bits_}; }  // a & !b
template <int N>
BVH_ALWAYS_INLINE unsigned bits(mask<N> m) { return m.bits_; }
BVH_ALWAYS_INLINE vec<double, 4> to_double(const vec<float, 4>& a) {
    return {{double(a.v[0]), double(a.v[1]), double(a.v[2]), double(a.v[3])}};
}
BVH_ALWAYS_INLINE vec<double, 4> to_double(const vec<double, 4>& a) { return a; }

#else  // SSE2 and AVX2

// --- 4 floats
template <>
struct vec<float, 4> {
    __m128 v;
};
struct mask_f4 {
    __m128 v;
};
BVH_ALWAYS_INLINE vec<float, 4> load(const float* p, vec<float, 4>*) { return {_mm_load_ps(p)}; }
BVH_ALWAYS_INLINE vec<float, 4> splat(float x, vec<float, 4>*) { return {_mm_set1_ps(x)}; }
BVH_ALWAYS_INLINE void store(float* p, vec<float, 4> a) { _mm_storeu_ps(p, a.v); }
BVH_ALWAYS_INLINE vec<float, 4> operator-(vec<float, 4> a, vec<float, 4> b) { return {_mm_sub_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 4> operator+(vec<float, 4> a, vec<float, 4> b) { return {_mm_add_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 4> operator*(vec<float, 4> a, vec<float, 4> b) { return {opaque_vector(_mm_mul_ps(a.v, b.v))}; }
BVH_ALWAYS_INLINE vec<float, 4> operator/(vec<float, 4> a, vec<float, 4> b) { return {_mm_div_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 4> vmin(vec<float, 4> a, vec<float, 4> b) { return {_mm_min_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 4> vmax(vec<float, 4> a, vec<float, 4> b) { return {_mm_max_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f4 cmp_le(vec<float, 4> a, vec<float, 4> b) { return {_mm_cmple_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f4 cmp_lt(vec<float, 4> a, vec<float, 4> b) { return {_mm_cmplt_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f4 cmp_gt(vec<float, 4> a, vec<float, 4> b) { return {_mm_cmpgt_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f4 operator|(mask_f4 a, mask_f4 b) { return {_mm_or_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f4 operator&(mask_f4 a, mask_f4 b) { return {_mm_and_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f4 and_not(mask_f4 a, mask_f4 b) { return {_mm_andnot_ps(b.v, a.v)}; }
BVH_ALWAYS_INLINE unsigned bits(mask_f4 m) { return unsigned(_mm_movemask_ps(m.v)); }

// --- 2 floats, in the low half of an SSE register (the binary layout)
template <>
struct vec<float, 2> {
    __m128 v;
};
struct mask_f2 {
    __m128 v;
};
BVH_ALWAYS_INLINE vec<float, 2> load(const float* p, vec<float, 2>*) {
    // movq through __m128i, which may alias floats: a double load of float storage broke
    // strict aliasing (g++ 12 -O3 then saw the node's planes as uninitialized).
    return {_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)))};
}
BVH_ALWAYS_INLINE vec<float, 2> splat(float x, vec<float, 2>*) { return {_mm_set1_ps(x)}; }
BVH_ALWAYS_INLINE void store(float* p, vec<float, 2> a) { _mm_storel_pi(reinterpret_cast<__m64*>(p), a.v); }
BVH_ALWAYS_INLINE vec<float, 2> operator-(vec<float, 2> a, vec<float, 2> b) { return {_mm_sub_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 2> operator+(vec<float, 2> a, vec<float, 2> b) { return {_mm_add_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 2> operator*(vec<float, 2> a, vec<float, 2> b) { return {opaque_vector(_mm_mul_ps(a.v, b.v))}; }
BVH_ALWAYS_INLINE vec<float, 2> vmin(vec<float, 2> a, vec<float, 2> b) { return {_mm_min_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 2> vmax(vec<float, 2> a, vec<float, 2> b) { return {_mm_max_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f2 cmp_le(vec<float, 2> a, vec<float, 2> b) { return {_mm_cmple_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f2 operator&(mask_f2 a, mask_f2 b) { return {_mm_and_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE unsigned bits(mask_f2 m) { return unsigned(_mm_movemask_ps(m.v)) & 3u; }

// --- 2 doubles
template <>
struct vec<double, 2> {
    __m128d v;
};
struct mask_d2 {
    __m128d v;
};
BVH_ALWAYS_INLINE vec<double, 2> load(const double* p, vec<double, 2>*) { return {_mm_load_pd(p)}; }
BVH_ALWAYS_INLINE vec<double, 2> splat(double x, vec<double, 2>*) { return {_mm_set1_pd(x)}; }
BVH_ALWAYS_INLINE void store(double* p, vec<double, 2> a) { _mm_storeu_pd(p, a.v); }
BVH_ALWAYS_INLINE vec<double, 2> operator-(vec<double, 2> a, vec<double, 2> b) { return {_mm_sub_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<double, 2> operator+(vec<double, 2> a, vec<double, 2> b) { return {_mm_add_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<double, 2> operator*(vec<double, 2> a, vec<double, 2> b) { return {opaque_vector(_mm_mul_pd(a.v, b.v))}; }
BVH_ALWAYS_INLINE vec<double, 2> operator/(vec<double, 2> a, vec<double, 2> b) { return {_mm_div_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<double, 2> vmin(vec<double, 2> a, vec<double, 2> b) { return {_mm_min_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<double, 2> vmax(vec<double, 2> a, vec<double, 2> b) { return {_mm_max_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_d2 cmp_le(vec<double, 2> a, vec<double, 2> b) { return {_mm_cmple_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_d2 cmp_lt(vec<double, 2> a, vec<double, 2> b) { return {_mm_cmplt_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_d2 cmp_gt(vec<double, 2> a, vec<double, 2> b) { return {_mm_cmpgt_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_d2 operator|(mask_d2 a, mask_d2 b) { return {_mm_or_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_d2 operator&(mask_d2 a, mask_d2 b) { return {_mm_and_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_d2 and_not(mask_d2 a, mask_d2 b) { return {_mm_andnot_pd(b.v, a.v)}; }
BVH_ALWAYS_INLINE unsigned bits(mask_d2 m) { return unsigned(_mm_movemask_pd(m.v)); }

// --- Two halves: 8 floats and 4 doubles on SSE2, 8 doubles on AVX2.
template <class M>
struct mask_pair {
    M lo, hi;
};
#define BVH_PAIR_VEC(T, N, H)                                                                                         \
    template <>                                                                                                       \
    struct vec<T, N> {                                                                                                \
        vec<T, H> lo, hi;                                                                                             \
    };                                                                                                                \
    BVH_ALWAYS_INLINE vec<T, N> load(const T* p, vec<T, N>*) {                                                        \
        return {load(p, (vec<T, H>*)nullptr), load(p + H, (vec<T, H>*)nullptr)};                                      \
    }                                                                                                                 \
    BVH_ALWAYS_INLINE vec<T, N> splat(T x, vec<T, N>*) { return {splat(x, (vec<T, H>*)nullptr), splat(x, (vec<T, H>*)nullptr)}; } \
    BVH_ALWAYS_INLINE void store(T* p, const vec<T, N>& a) {                                                          \
        store(p, a.lo);                                                                                               \
        store(p + H, a.hi);                                                                                           \
    }                                                                                                                 \
    BVH_ALWAYS_INLINE vec<T, N> operator-(const vec<T, N>& a, const vec<T, N>& b) { return {a.lo - b.lo, a.hi - b.hi}; } \
    BVH_ALWAYS_INLINE vec<T, N> operator+(const vec<T, N>& a, const vec<T, N>& b) { return {a.lo + b.lo, a.hi + b.hi}; } \
    BVH_ALWAYS_INLINE vec<T, N> operator*(const vec<T, N>& a, const vec<T, N>& b) { return {a.lo * b.lo, a.hi * b.hi}; } \
    BVH_ALWAYS_INLINE vec<T, N> operator/(const vec<T, N>& a, const vec<T, N>& b) { return {a.lo / b.lo, a.hi / b.hi}; } \
    BVH_ALWAYS_INLINE vec<T, N> vmin(const vec<T, N>& a, const vec<T, N>& b) { return {vmin(a.lo, b.lo), vmin(a.hi, b.hi)}; } \
    BVH_ALWAYS_INLINE vec<T, N> vmax(const vec<T, N>& a, const vec<T, N>& b) { return {vmax(a.lo, b.lo), vmax(a.hi, b.hi)}; } \
    BVH_ALWAYS_INLINE auto cmp_le(const vec<T, N>& a, const vec<T, N>& b) {                                            \
        return mask_pair<decltype(cmp_le(a.lo, b.lo))>{cmp_le(a.lo, b.lo), cmp_le(a.hi, b.hi)};                       \
    }                                                                                                                 \
    BVH_ALWAYS_INLINE auto cmp_lt(const vec<T, N>& a, const vec<T, N>& b) {                                            \
        return mask_pair<decltype(cmp_lt(a.lo, b.lo))>{cmp_lt(a.lo, b.lo), cmp_lt(a.hi, b.hi)};                       \
    }                                                                                                                 \
    BVH_ALWAYS_INLINE auto cmp_gt(const vec<T, N>& a, const vec<T, N>& b) {                                            \
        return mask_pair<decltype(cmp_gt(a.lo, b.lo))>{cmp_gt(a.lo, b.lo), cmp_gt(a.hi, b.hi)};                       \
    }
template <class M>
BVH_ALWAYS_INLINE mask_pair<M> operator|(mask_pair<M> a, mask_pair<M> b) { return {a.lo | b.lo, a.hi | b.hi}; }
template <class M>
BVH_ALWAYS_INLINE mask_pair<M> operator&(mask_pair<M> a, mask_pair<M> b) { return {a.lo & b.lo, a.hi & b.hi}; }
template <class M>
BVH_ALWAYS_INLINE mask_pair<M> and_not(mask_pair<M> a, mask_pair<M> b) { return {and_not(a.lo, b.lo), and_not(a.hi, b.hi)}; }
template <class M>
BVH_ALWAYS_INLINE unsigned bits(mask_pair<M> m) {
    constexpr int half = std::is_same_v<M, mask_d2> ? 2 : 4;
    return bits(m.lo) | bits(m.hi) << half;
}

#if BVH_KERNEL_LEVEL == BVH_LEVEL_SSE2
BVH_PAIR_VEC(float, 8, 4)
BVH_PAIR_VEC(double, 4, 2)
BVH_PAIR_VEC(double, 8, 4)
BVH_ALWAYS_INLINE vec<double, 4> to_double(vec<float, 4> a) {
    return {{_mm_cvtps_pd(a.v)}, {_mm_cvtps_pd(_mm_movehl_ps(a.v, a.v))}};
}
#else  // AVX2
// alignas spelled out: g++ gives __m256 an alignment of 16 where AVX is not enabled, so these
// types (and every struct holding one) would otherwise have one layout in the baseline code
// that instantiates them and another in the AVX2 functions that use them.
template <>
struct alignas(32) vec<float, 8> {
    __m256 v;
};
struct alignas(32) mask_f8 {
    __m256 v;
};
BVH_ALWAYS_INLINE vec<float, 8> load(const float* p, vec<float, 8>*) { return {_mm256_load_ps(p)}; }
BVH_ALWAYS_INLINE vec<float, 8> splat(float x, vec<float, 8>*) { return {_mm256_set1_ps(x)}; }
BVH_ALWAYS_INLINE void store(float* p, vec<float, 8> a) { _mm256_storeu_ps(p, a.v); }
BVH_ALWAYS_INLINE vec<float, 8> operator-(vec<float, 8> a, vec<float, 8> b) { return {_mm256_sub_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 8> operator+(vec<float, 8> a, vec<float, 8> b) { return {_mm256_add_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 8> operator*(vec<float, 8> a, vec<float, 8> b) { return {opaque_vector(_mm256_mul_ps(a.v, b.v))}; }
BVH_ALWAYS_INLINE vec<float, 8> operator/(vec<float, 8> a, vec<float, 8> b) { return {_mm256_div_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 8> vmin(vec<float, 8> a, vec<float, 8> b) { return {_mm256_min_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<float, 8> vmax(vec<float, 8> a, vec<float, 8> b) { return {_mm256_max_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f8 cmp_le(vec<float, 8> a, vec<float, 8> b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ)}; }
BVH_ALWAYS_INLINE mask_f8 cmp_lt(vec<float, 8> a, vec<float, 8> b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ)}; }
BVH_ALWAYS_INLINE mask_f8 cmp_gt(vec<float, 8> a, vec<float, 8> b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)}; }
BVH_ALWAYS_INLINE mask_f8 operator|(mask_f8 a, mask_f8 b) { return {_mm256_or_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f8 operator&(mask_f8 a, mask_f8 b) { return {_mm256_and_ps(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_f8 and_not(mask_f8 a, mask_f8 b) { return {_mm256_andnot_ps(b.v, a.v)}; }
BVH_ALWAYS_INLINE unsigned bits(mask_f8 m) { return unsigned(_mm256_movemask_ps(m.v)); }

template <>
struct alignas(32) vec<double, 4> {
    __m256d v;
};
struct alignas(32) mask_d4 {
    __m256d v;
};
BVH_ALWAYS_INLINE vec<double, 4> load(const double* p, vec<double, 4>*) { return {_mm256_load_pd(p)}; }
BVH_ALWAYS_INLINE vec<double, 4> splat(double x, vec<double, 4>*) { return {_mm256_set1_pd(x)}; }
BVH_ALWAYS_INLINE void store(double* p, vec<double, 4> a) { _mm256_storeu_pd(p, a.v); }
BVH_ALWAYS_INLINE vec<double, 4> operator-(vec<double, 4> a, vec<double, 4> b) { return {_mm256_sub_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<double, 4> operator+(vec<double, 4> a, vec<double, 4> b) { return {_mm256_add_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<double, 4> operator*(vec<double, 4> a, vec<double, 4> b) { return {opaque_vector(_mm256_mul_pd(a.v, b.v))}; }
BVH_ALWAYS_INLINE vec<double, 4> operator/(vec<double, 4> a, vec<double, 4> b) { return {_mm256_div_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<double, 4> vmin(vec<double, 4> a, vec<double, 4> b) { return {_mm256_min_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE vec<double, 4> vmax(vec<double, 4> a, vec<double, 4> b) { return {_mm256_max_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_d4 cmp_le(vec<double, 4> a, vec<double, 4> b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LE_OQ)}; }
BVH_ALWAYS_INLINE mask_d4 cmp_lt(vec<double, 4> a, vec<double, 4> b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LT_OQ)}; }
BVH_ALWAYS_INLINE mask_d4 cmp_gt(vec<double, 4> a, vec<double, 4> b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_GT_OQ)}; }
BVH_ALWAYS_INLINE mask_d4 operator|(mask_d4 a, mask_d4 b) { return {_mm256_or_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_d4 operator&(mask_d4 a, mask_d4 b) { return {_mm256_and_pd(a.v, b.v)}; }
BVH_ALWAYS_INLINE mask_d4 and_not(mask_d4 a, mask_d4 b) { return {_mm256_andnot_pd(b.v, a.v)}; }
BVH_ALWAYS_INLINE unsigned bits(mask_d4 m) { return unsigned(_mm256_movemask_pd(m.v)); }
/// Non-zero and not NaN in one compare ("ordered"; SSE2's cmpneq is unordered, true for NaN).
BVH_ALWAYS_INLINE mask_d4 cmp_nonzero(vec<double, 4> a) { return {_mm256_cmp_pd(a.v, _mm256_setzero_pd(), _CMP_NEQ_OQ)}; }
BVH_PAIR_VEC(double, 8, 4)
BVH_ALWAYS_INLINE vec<double, 4> to_double(vec<float, 4> a) { return {_mm256_cvtps_pd(a.v)}; }
#endif
BVH_ALWAYS_INLINE vec<double, 4> to_double(const vec<double, 4>& a) { return a; }
#undef BVH_PAIR_VEC

/// Non-zero (and not NaN) lanes: x < 0 or x > 0.
template <class T, int N>
BVH_ALWAYS_INLINE auto cmp_nonzero(const vec<T, N>& a) {
    const vec<T, N> zero = splat(T(0), (vec<T, N>*)nullptr);
    return cmp_lt(a, zero) | cmp_gt(a, zero);
}

#endif  // BVH_KERNEL_LEVEL

template <class T, int N>
BVH_ALWAYS_INLINE vec<T, N> splat_as(T x) {
    return splat(x, (vec<T, N>*)nullptr);
}
template <class T, int N>
BVH_ALWAYS_INLINE vec<T, N> load_as(const T* p) {
    return load(p, (vec<T, N>*)nullptr);
}
/// N lanes from `offset` bytes into `base`.
template <class T, int N>
BVH_ALWAYS_INLINE vec<T, N> load_at(const char* base, std::size_t offset) {
    return load(reinterpret_cast<const T*>(base + offset), (vec<T, N>*)nullptr);
}
