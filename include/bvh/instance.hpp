#pragma once
/// \file instance.hpp
/// Instancing: a bottom-level tree placed in the world by an affine transform, as a primitive
/// of a top-level Bvh. Many instances share one bottom tree (held by pointer), so a top tree
/// costs O(instances) whatever the meshes hold. Rays are taken into object space once per
/// instance visit and traced through the bottom tree there.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>

#include "bvh/aabb.hpp"
#include "bvh/error.hpp"
#include "bvh/hit.hpp"
#include "bvh/platform.hpp"
#include "bvh/primitive.hpp"
#include "bvh/ray.hpp"
#include "bvh/vec3.hpp"

#if BVH_HAVE_AVX2_KERNELS
#include <immintrin.h>
#elif BVH_BASELINE_LEVEL == BVH_LEVEL_SSE2
#include <emmintrin.h>
#endif

namespace bvh {

/// A hit through an instance: `instance` is the input index of the instance in the top-level
/// tree, `primitive` the input index within its bottom tree; t is the parameter of the world
/// ray (the same as along the object-space ray), u and v those of the bottom hit.
template <class T>
struct InstanceHit {
    std::uint32_t instance = 0, primitive = 0;
    T t = 0, u = 0, v = 0;
};

/// The top-level tree stamps its input index into `instance`.
template <class T>
void set_input_index(InstanceHit<T>& hit, std::uint32_t index) {
    hit.instance = index;
}

namespace detail {

/// The type instances do their matrix arithmetic in: double for float (the products of two
/// floats are exact there), long double for double.
template <class T>
using InstanceWide = std::conditional_t<std::is_same_v<T, float>, double, long double>;

/// Why `m` cannot be an object-to-world transform, or nullptr if it can: every entry finite,
/// the last row exactly (0 0 0 1), the linear part of non-zero determinant (in W) with a finite
/// inverse.
template <class T>
const char* transform_problem(const glm::mat<4, 4, T>& m) {
    // inf * 0 and NaN * 0 are NaN: one test for all 16 entries, no branch per entry; four
    // partial sums, one per row, so that the sums are one vector (the order does not matter).
    T zero[4] = {};
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) zero[r] += m[c][r] * T(0);
    if ((zero[0] + zero[1]) + (zero[2] + zero[3]) != 0) return "the transform has a non-finite entry";
    if (int(m[0][3] != 0) | int(m[1][3] != 0) | int(m[2][3] != 0) | int(m[3][3] != 1))
        return "the transform is not affine (its last row must be 0 0 0 1)";
    using W = InstanceWide<T>;
    const W a = m[0][0], b = m[1][0], c = m[2][0], d = m[0][1], e = m[1][1], f = m[2][1], g = m[0][2], h = m[1][2],
            i = m[2][2];
    const W det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    if (!(det != 0) || !std::isfinite(W(1) / det)) return "the transform is not invertible";
    return nullptr;
}

/// The inverse of the linear (upper 3x3) part of `m`, computed in W by cofactors. Assumes
/// transform_problem(m) is nullptr.
template <class T>
glm::mat<3, 3, InstanceWide<T>> inverse_linear(const glm::mat<4, 4, T>& m) {
    using W = InstanceWide<T>;
    // Row-major names: row r, column c is m[c][r].
    const W a = m[0][0], b = m[1][0], c = m[2][0], d = m[0][1], e = m[1][1], f = m[2][1], g = m[0][2], h = m[1][2],
            i = m[2][2];
    const W A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
    const W s = W(1) / (a * A + b * B + c * C);
    glm::mat<3, 3, W> inv;  // glm: inv[column][row]
    inv[0][0] = A * s, inv[1][0] = -(b * i - c * h) * s, inv[2][0] = (b * f - c * e) * s;
    inv[0][1] = B * s, inv[1][1] = (a * i - c * g) * s, inv[2][1] = -(a * f - c * d) * s;
    inv[0][2] = C * s, inv[1][2] = -(a * h - b * g) * s, inv[2][2] = (a * e - b * d) * s;
    return inv;
}

/// The bits of x (float or double) as an unsigned integer, and back.
template <class T>
using BitsOf = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
template <class T>
BitsOf<T> bits_of(T x) {
    static_assert(sizeof(T) == sizeof(BitsOf<T>) && std::numeric_limits<T>::is_iec559, "IEEE float or double");
    BitsOf<T> bits;
    std::memcpy(&bits, &x, sizeof bits);
    return bits;
}
template <class T>
T from_bits(BitsOf<T> bits) {
    T x;
    std::memcpy(&x, &bits, sizeof x);
    return x;
}

/// The next T above the finite `x`, without branches (x + 0 turns -0 into +0, whose successor
/// is the smallest subnormal; a negative x's magnitude falls).
template <class T>
T next_up(T x) {
    const BitsOf<T> bits = bits_of(x + T(0));
    return from_bits<T>(bits + 1 - 2 * BitsOf<T>(x < 0));
}

/// `x` rounded to T towards -inf (down) or +inf (up); a NaN or infinite x stays so (a finite x
/// beyond T's range goes to infinity outwards, to T's largest finite value inwards). Without
/// branches on the value: whether the rounding went the wrong way is a coin toss, and its
/// mispredictions cost about 8 % of a top-level build's time (perf, 10,000 instances).
template <class T, class W>
T round_outward(W x, bool up) {
    const T r = T(x);
    if (!(x - x == 0)) return r;
    const bool wrong_way = up ? W(r) < x : W(r) > x;
    const T stepped = up ? next_up(r) : -next_up(-r);
    const BitsOf<T> keep = BitsOf<T>(0) - BitsOf<T>(wrong_way);
    return from_bits<T>((bits_of(stepped) & keep) | (bits_of(r) & ~keep));
}

}  // namespace detail
}  // namespace bvh

#if BVH_HAVE_AVX2_KERNELS
BVH_BEGIN_AVX2_TARGET
namespace bvh::detail::avx2 {

/// x * y rounded on its own (opaque() for a register of this target: see platform.hpp).
BVH_ALWAYS_INLINE __m256d unfused_product(__m256d x, __m256d y) {
    __m256d p = _mm256_mul_pd(x, y);
#if defined(__GNUC__) || defined(__clang__)
    __asm__("" : "+x"(p));
#endif
    return p;
}
BVH_ALWAYS_INLINE __m256d magnitude_of(__m256d x) { return _mm256_andnot_pd(_mm256_set1_pd(-0.0), x); }

/// Instance::transformed<double>() of a float node's eight boxes under `transform`, four per
/// register, with the same operations in the same order; chosen by a CPU check, so that a
/// program built without -march gets it too. g++ does not vectorise the scalar loops (their
/// float compares may trap), which were a tenth of a top-level build's instructions.
/// Products of floats do not overflow double, so the wider fallback is never needed here.
inline Aabb<float> transformed_boxes(const float (&planes)[6][8], const glm::mat<4, 4, float>& transform) {
    constexpr double pad = 16 * std::numeric_limits<double>::epsilon();
    constexpr double tiny = 16 * std::numeric_limits<double>::denorm_min();
    const __m256d half = _mm256_set1_pd(0.5);
    __m256d c[3][2], h[3][2];
    for (int a = 0; a < 3; ++a) {
        const __m256 lo = _mm256_loadu_ps(planes[2 * a]), hi = _mm256_loadu_ps(planes[2 * a + 1]);
        const __m256 used = _mm256_cmp_ps(lo, hi, _CMP_LE_OQ);
        const __m256 low = _mm256_blendv_ps(_mm256_set1_ps(planes[2 * a][0]), lo, used);
        const __m256 high = _mm256_blendv_ps(_mm256_set1_ps(planes[2 * a + 1][0]), hi, used);
        const __m256d lows[2] = {_mm256_cvtps_pd(_mm256_castps256_ps128(low)),
                                 _mm256_cvtps_pd(_mm256_extractf128_ps(low, 1))};
        const __m256d highs[2] = {_mm256_cvtps_pd(_mm256_castps256_ps128(high)),
                                  _mm256_cvtps_pd(_mm256_extractf128_ps(high, 1))};
        for (int j = 0; j < 2; ++j) {  // x / 2 and x * 0.5 round alike
            c[a][j] = _mm256_mul_pd(_mm256_add_pd(lows[j], highs[j]), half);
            h[a][j] = _mm256_mul_pd(_mm256_sub_pd(highs[j], lows[j]), half);
        }
    }
    Aabb<float> box;
    for (int r = 0; r < 3; ++r) {
        const __m256d m0 = _mm256_set1_pd(double(transform[0][r])), m1 = _mm256_set1_pd(double(transform[1][r]));
        const __m256d m2 = _mm256_set1_pd(double(transform[2][r])), b = _mm256_set1_pd(double(transform[3][r]));
        __m256d lower[2], upper[2], not_finite = _mm256_setzero_pd();
        for (int j = 0; j < 2; ++j) {
            const __m256d t0 = unfused_product(m0, c[0][j]), t1 = unfused_product(m1, c[1][j]),
                          t2 = unfused_product(m2, c[2][j]);
            const __m256d centre = _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(b, t0), t1), t2);
            const __m256d radius = _mm256_add_pd(
                _mm256_add_pd(unfused_product(magnitude_of(m0), h[0][j]), unfused_product(magnitude_of(m1), h[1][j])),
                unfused_product(magnitude_of(m2), h[2][j]));
            const __m256d magnitude = _mm256_add_pd(
                _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(magnitude_of(b), magnitude_of(t0)), magnitude_of(t1)),
                              magnitude_of(t2)),
                radius);
            const __m256d slack = _mm256_add_pd(unfused_product(_mm256_set1_pd(pad), magnitude), _mm256_set1_pd(tiny));
            lower[j] = _mm256_sub_pd(_mm256_sub_pd(centre, radius), slack);
            upper[j] = _mm256_add_pd(_mm256_add_pd(centre, radius), slack);
            not_finite = _mm256_add_pd(
                not_finite, _mm256_add_pd(_mm256_sub_pd(lower[j], lower[j]), _mm256_sub_pd(upper[j], upper[j])));
        }
        __m256d lowest = _mm256_min_pd(lower[0], lower[1]), highest = _mm256_max_pd(upper[0], upper[1]);
        lowest = _mm256_min_pd(lowest, _mm256_permute2f128_pd(lowest, lowest, 1));
        highest = _mm256_max_pd(highest, _mm256_permute2f128_pd(highest, highest, 1));
        lowest = _mm256_min_pd(lowest, _mm256_permute_pd(lowest, 5));
        highest = _mm256_max_pd(highest, _mm256_permute_pd(highest, 5));
        const bool numbers = _mm256_movemask_pd(_mm256_cmp_pd(not_finite, _mm256_setzero_pd(), _CMP_NEQ_UQ)) == 0;
        const double nan = std::numeric_limits<double>::quiet_NaN();
        box.min[r] = round_outward<float>(numbers ? _mm256_cvtsd_f64(lowest) : nan, false);
        box.max[r] = round_outward<float>(numbers ? _mm256_cvtsd_f64(highest) : nan, true);
    }
    return box;
}

}  // namespace bvh::detail::avx2
BVH_END_AVX2_TARGET
#endif

namespace bvh {

/// A primitive of a top-level Bvh: the bottom-level tree `tree` (any Bvh whose closest_hit
/// returns Hit<Scalar>; not owned, it must outlive the top tree and not change while the top
/// tree is queried), placed in the world by the affine object-to-world `transform` (glm,
/// column-major: transform[3] holds the translation), and a user `id` the library does not
/// use. Made as {tree, transform, id}; the trailing members are filled by prepare(), which
/// the top-level build and refit call on their own copies, so changing `transform` before a
/// build cannot leave a stale inverse. A top-level build rejects (std::invalid_argument naming
/// the instance's index) a null or empty tree and a transform with a non-finite entry, a last
/// row other than 0 0 0 1, or a singular linear part.
template <class Tree>
struct Instance {
    using Scalar = typename Tree::Scalar;
    using hit_type = InstanceHit<Scalar>;
    using Wide = detail::InstanceWide<Scalar>;
    static_assert(std::is_same_v<typename Tree::HitType, Hit<Scalar>>,
                  "the bottom tree of an Instance must answer closest_hit with Hit<Scalar>");

    const Tree* tree = nullptr;                   ///< shared bottom-level tree
    glm::mat<4, 4, Scalar> transform{Scalar(1)};  ///< object to world, affine
    std::uint32_t id = 0;                         ///< the caller's, not used by the library

    /// World to object, linear part, filled by prepare(); object = inverse * (world - transform[3]).
    /// Kept in double for float (a ray transformed in float would lose the bits that a
    /// translation of 1e6 leaves), and rounded to double for double (long double is slow).
    glm::mat<3, 3, std::conditional_t<std::is_same_v<Scalar, float>, double, Scalar>> inverse{
        std::conditional_t<std::is_same_v<Scalar, float>, double, Scalar>(0)};

    /// The union of the boxes of the bottom tree's root children transformed, each as centre
    /// M c + b and half extent |M| h (Arvo 1990: exactly the box of the transformed box), in
    /// double, each side moved outward by a bound of that rounding and rounded outward to
    /// Scalar, so that it contains the exact image of every bottom primitive. The children's
    /// boxes, not the tree's one box: a rotated box's box is loose, and the union of its parts'
    /// is tighter (16 rotated bunnies: an eighth fewer instance visits per ray). Throws
    /// std::invalid_argument for a null or empty tree or a bad transform (see above).
    Aabb<Scalar> bounds() const { return bounds_using(true); }
    /// bounds() one lane at a time: the reference that the vector version matches bit for bit.
    Aabb<Scalar> bounds_scalar() const { return bounds_using(false); }
    /// The image of the centre of the bottom tree's box: where the instance is, for the builder
    /// to sort and bin instances by (a quarter of the work of one transformed box). Near the
    /// centre of bounds(), though not always inside it: the union of the children's images
    /// need not cover the image of the whole box's centre.
    /// (The tree's validation calls bounds() first, which rejects what this does not check.)
    Vec3<Scalar> centroid() const {
        if (!tree || tree->empty()) return Vec3<Scalar>(0);
        const Aabb<Scalar> local = tree->bounds();
        const Wide p[3] = {(Wide(local.min.x) + Wide(local.max.x)) / 2, (Wide(local.min.y) + Wide(local.max.y)) / 2,
                           (Wide(local.min.z) + Wide(local.max.z)) / 2};
        Vec3<Scalar> c;
        for (int r = 0; r < 3; ++r)
            c[r] = Scalar(Wide(transform[0][r]) * p[0] + Wide(transform[1][r]) * p[1] + Wide(transform[2][r]) * p[2] +
                          Wide(transform[3][r]));
        return c;
    }

    /// Fills `inverse` from `transform` (called by the top-level build and refit after
    /// bounds() accepted the transform). An instance that was not prepared hits nothing.
    void prepare() noexcept {
        if (detail::transform_problem(transform)) return;
        const auto wide = detail::inverse_linear(transform);
        for (int c = 0; c < 3; ++c)
            for (int r = 0; r < 3; ++r) inverse[c][r] = static_cast<typename decltype(inverse)::value_type>(wide[c][r]);
    }

    /// The world ray in object space. Origin as a point, direction as a vector, not
    /// normalised: for an affine map A x + b, A^-1 (o + t d - b) = A^-1 (o - b) + t A^-1 d, so
    /// the point at parameter t is the same point on both rays and t, tmin and tmax carry over
    /// unchanged. o - b is taken first (exact in double for float input), so that a far
    /// instance seen from nearby keeps the precision of the distance, not of the coordinates.
    /// Each product is rounded on its own (opaque) and the sums run left to right, so every
    /// build computes the same object ray, with or without vector instructions.
    Ray<Scalar> to_object(const Ray<Scalar>& ray) const {
#if BVH_BASELINE_LEVEL == BVH_LEVEL_AVX2
        return to_object_avx(ray);
#elif BVH_BASELINE_LEVEL == BVH_LEVEL_SSE2
        return to_object_sse2(ray);
#else
        return to_object_scalar(ray);
#endif
    }
    /// to_object one lane at a time: the reference the vector versions match bit for bit.
    Ray<Scalar> to_object_scalar(const Ray<Scalar>& ray) const {
        using M = typename decltype(inverse)::value_type;
        const M o[3] = {M(ray.origin.x) - M(transform[3][0]), M(ray.origin.y) - M(transform[3][1]),
                        M(ray.origin.z) - M(transform[3][2])};
        const M d[3] = {M(ray.direction.x), M(ray.direction.y), M(ray.direction.z)};
        Ray<Scalar> object{{}, {}, ray.tmin, ray.tmax};
        for (int r = 0; r < 3; ++r) {
            object.origin[r] =
                Scalar(opaque(inverse[0][r] * o[0]) + opaque(inverse[1][r] * o[1]) + opaque(inverse[2][r] * o[2]));
            object.direction[r] =
                Scalar(opaque(inverse[0][r] * d[0]) + opaque(inverse[1][r] * d[1]) + opaque(inverse[2][r] * d[2]));
        }
        return object;
    }

    /// The nearest hit of the bottom tree along the world ray, t in world ray units.
    /// `instance` is left 0 for the top tree to fill in.
    std::optional<InstanceHit<Scalar>> intersect(const Ray<Scalar>& ray) const {
        const auto hit = tree->closest_hit(to_object(ray));
        if (!hit) return std::nullopt;
        return InstanceHit<Scalar>{0, hit->primitive, hit->t, hit->u, hit->v};
    }
    /// Whether the bottom tree is hit along the world ray (its any_hit: stops at the first hit).
    bool any_hit(const Ray<Scalar>& ray) const { return tree->any_hit(to_object(ray)); }

private:
    /// bounds(), with the eight-lane kernel when `vector` and the CPU has AVX2 (whatever the
    /// tree's BuildOptions::isa: both give the same box).
    Aabb<Scalar> bounds_using([[maybe_unused]] bool vector) const {
        if (const char* problem = detail::transform_problem(transform))
            detail::throw_error(std::invalid_argument(problem));
        if (!tree) detail::throw_error(std::invalid_argument("the instance has no tree"));
        const Aabb<Scalar> local = tree->bounds();
        if (local.empty()) detail::throw_error(std::invalid_argument("the instance's tree is empty"));
        const auto& nodes = tree->traversal_nodes();
        // A layout in a scaled frame (scenes of extreme size) has its boxes in that frame: use the
        // tree's box, which is in the scene's.
        const Scalar whole[6][1] = {{local.min.x}, {local.max.x}, {local.min.y},
                                    {local.max.y}, {local.min.z}, {local.max.z}};
        if (tree->frame_exponent() != 0 || nodes.empty() || !nodes[0].used(0)) return transformed<Wide>(whole);
        const auto& root = nodes[0];
        using Node = std::remove_reference_t<decltype(root)>;
        // The node begins with its six planes, lo_x, hi_x, lo_y, hi_y, lo_z, hi_z (wide_node.hpp).
        static_assert(Node::plane_offset(2, true) == 5 * sizeof root.lo_x, "the planes are the node's first bytes");
        Scalar planes[6][Node::lanes];
        std::memcpy(planes, static_cast<const void*>(&root), sizeof planes);
        // The children in double for both scalars (eight boxes in long double cost a double tree
        // 3.6 times the top-level build); the padding covers double's rounding as it covers
        // Wide's. Where double overflows, the one box in long double decides.
#if BVH_HAVE_AVX2_KERNELS
        if constexpr (std::is_same_v<Scalar, float> && Node::lanes == 8)
            if (vector && isa_available(Isa::avx2)) return detail::avx2::transformed_boxes(planes, transform);
#endif
        const Aabb<Scalar> box = transformed<double>(planes);
        if constexpr (!std::is_same_v<Wide, double>)
            if (!is_finite(box.min) || !is_finite(box.max)) return transformed<Wide>(whole);
        return box;
    }

    /// The box of the images of the N boxes whose planes are planes[2 axis][k] (min) and
    /// planes[2 axis + 1][k] (max), as a wide node stores them (see bounds()); an empty box
    /// (min > max: an unused lane) counts as box 0.
    /// Computed in W (double or Wide).
    template <class W, std::size_t N>
    Aabb<Scalar> transformed(const Scalar (&planes)[6][N]) const {
        // Each side is a sum of 7 terms (and c, h each rounded once), every rounding relative
        // to the sum of their magnitudes: 16 units of W cover them with room. Below W's normal
        // range a rounding errs by up to half the smallest subnormal instead: 16 of those too.
        constexpr W pad = 16 * std::numeric_limits<W>::epsilon();
        constexpr W tiny = 16 * std::numeric_limits<W>::denorm_min();
        static_assert((N & (N - 1)) == 0, "the pairwise min and max need a power of two");
        W c[3][N], h[3][N];
        for (int a = 0; a < 3; ++a) {
            const Scalar lo0 = planes[2 * a][0], hi0 = planes[2 * a + 1][0];
            for (std::size_t k = 0; k < N; ++k) {
                const Scalar lo = planes[2 * a][k], hi = planes[2 * a + 1][k];
                const bool used = lo <= hi;
                const W low = W(used ? lo : lo0), high = W(used ? hi : hi0);
                c[a][k] = (low + high) / 2;
                h[a][k] = (high - low) / 2;
            }
        }
        Aabb<Scalar> box;
        for (int r = 0; r < 3; ++r) {
            const W m0 = W(transform[0][r]), m1 = W(transform[1][r]), m2 = W(transform[2][r]);
            const W b = W(transform[3][r]);
            W lower[N], upper[N];
            // A side that overflowed W is infinite or NaN (inf - inf); x - x is NaN then, and
            // the sum of them makes the whole box NaN, for the caller to redo in a wider type
            // (or reject), where std::min would skip a NaN.
            W not_finite = 0;
            // Each product rounded on its own (opaque; x87's long double has no fused form), so
            // that the vector version computes the same box under any -ffp-contract.
            const auto product = [](W x, W y) {
                if constexpr (std::is_same_v<W, long double>)
                    return x * y;
                else
                    return opaque(x * y);
            };
            for (std::size_t k = 0; k < N; ++k) {
                const W t0 = product(m0, c[0][k]), t1 = product(m1, c[1][k]), t2 = product(m2, c[2][k]);
                const W centre = b + t0 + t1 + t2;
                const W radius =
                    product(std::abs(m0), h[0][k]) + product(std::abs(m1), h[1][k]) + product(std::abs(m2), h[2][k]);
                const W magnitude = std::abs(b) + std::abs(t0) + std::abs(t1) + std::abs(t2) + radius;
                const W slack = product(pad, magnitude) + tiny;
                lower[k] = centre - radius - slack;
                upper[k] = centre + radius + slack;
                not_finite += (lower[k] - lower[k]) + (upper[k] - upper[k]);
            }
            // Pairwise, in the order and with the ties (the second of equals, as minpd and
            // maxpd take it: -0 or +0) of avx2::transformed_boxes' reduction.
            for (std::size_t width = N / 2; width > 0; width /= 2)
                for (std::size_t k = 0; k < width; ++k) {
                    lower[k] = lower[k] < lower[k + width] ? lower[k] : lower[k + width];
                    upper[k] = upper[k] > upper[k + width] ? upper[k] : upper[k + width];
                }
            const W lowest = not_finite == 0 ? lower[0] : std::numeric_limits<W>::quiet_NaN();
            const W highest = not_finite == 0 ? upper[0] : std::numeric_limits<W>::quiet_NaN();
            box.min[r] = detail::round_outward<Scalar>(lowest, false);
            box.max[r] = detail::round_outward<Scalar>(highest, true);
        }
        return box;
    }

#if BVH_BASELINE_LEVEL == BVH_LEVEL_AVX2
    /// to_object with the rows of the inverse as the lanes of one register: origin and direction
    /// each take three broadcasts, three products and two sums. Lane 3 carries junk that no store
    /// keeps; the last column is loaded masked, so nothing past `inverse` is read.
    Ray<Scalar> to_object_avx(const Ray<Scalar>& ray) const {
        const __m256d c0 = _mm256_loadu_pd(&inverse[0][0]), c1 = _mm256_loadu_pd(&inverse[1][0]);
        const __m256d c2 = _mm256_maskload_pd(&inverse[2][0], _mm256_set_epi64x(0, -1, -1, -1));
        const auto times = [&](__m256d v) {
            const __m256d p0 = opaque(_mm256_mul_pd(c0, _mm256_permute4x64_pd(v, 0x00)));
            const __m256d p1 = opaque(_mm256_mul_pd(c1, _mm256_permute4x64_pd(v, 0x55)));
            const __m256d p2 = opaque(_mm256_mul_pd(c2, _mm256_permute4x64_pd(v, 0xaa)));
            return _mm256_add_pd(_mm256_add_pd(p0, p1), p2);
        };
        Ray<Scalar> object;
        if constexpr (std::is_same_v<Scalar, float>) {
            static_assert(sizeof(Ray<float>) == 32, "Ray<float> is origin, direction, tmin, tmax");
            __m256 in;  // origin xyz, direction xyz, tmin, tmax
            std::memcpy(&in, &ray, sizeof in);
            __m128 translation, direction;
            std::memcpy(&translation, &transform[3][0], sizeof translation);
            std::memcpy(&direction, reinterpret_cast<const char*>(&ray) + sizeof(Vec3<Scalar>), sizeof direction);
            const __m256d o = _mm256_sub_pd(_mm256_cvtps_pd(_mm256_castps256_ps128(in)), _mm256_cvtps_pd(translation));
            const __m128 object_origin = _mm256_cvtpd_ps(times(o));
            const __m128 object_direction = _mm256_cvtpd_ps(times(_mm256_cvtps_pd(direction)));
            const __m256 both = _mm256_insertf128_ps(_mm256_castps128_ps256(object_origin), object_direction, 1);
            const __m256 packed = _mm256_permutevar8x32_ps(both, _mm256_setr_epi32(0, 1, 2, 4, 5, 6, 6, 7));
            const __m256 out = _mm256_blend_ps(packed, in, 0xc0);  // tmin and tmax as given
            std::memcpy(static_cast<void*>(&object), &out, sizeof out);
        } else {
            static_assert(sizeof(Ray<double>) == 64, "Ray<double> is origin, direction, tmin, tmax");
            __m256d low, high, translation;  // origin xyz + direction x; direction yz, tmin, tmax
            std::memcpy(&low, &ray, sizeof low);
            std::memcpy(&high, reinterpret_cast<const char*>(&ray) + sizeof low, sizeof high);
            std::memcpy(&translation, &transform[3][0], sizeof translation);
            __m256d direction;
            std::memcpy(&direction, reinterpret_cast<const char*>(&ray) + sizeof(Vec3<Scalar>), sizeof direction);
            const __m256d object_origin = times(_mm256_sub_pd(low, translation));
            const __m256d object_direction = times(direction);
            const __m256d out_low = _mm256_blend_pd(object_origin, _mm256_permute4x64_pd(object_direction, 0x00), 0x8);
            const __m256d out_high = _mm256_blend_pd(_mm256_permute4x64_pd(object_direction, 0xf9), high, 0xc);
            std::memcpy(static_cast<void*>(&object), &out_low, sizeof out_low);
            std::memcpy(reinterpret_cast<char*>(static_cast<void*>(&object)) + sizeof out_low, &out_high,
                        sizeof out_high);
        }
        return object;
    }

#elif BVH_BASELINE_LEVEL == BVH_LEVEL_SSE2
    /// to_object with rows x and y as the two lanes of one register and row z in another.
    Ray<Scalar> to_object_sse2(const Ray<Scalar>& ray) const {
        struct Rows {
            __m128d xy, z;
        };
        const auto times = [&](__m128d v_xy, __m128d v_z) {
            const __m128d v0 = _mm_unpacklo_pd(v_xy, v_xy), v1 = _mm_unpackhi_pd(v_xy, v_xy);
            const __m128d v2 = _mm_unpacklo_pd(v_z, v_z);
            const __m128d xy = _mm_add_pd(_mm_add_pd(opaque(_mm_mul_pd(_mm_loadu_pd(&inverse[0][0]), v0)),
                                                     opaque(_mm_mul_pd(_mm_loadu_pd(&inverse[1][0]), v1))),
                                          opaque(_mm_mul_pd(_mm_loadu_pd(&inverse[2][0]), v2)));
            const __m128d z = _mm_add_sd(_mm_add_sd(opaque(_mm_mul_sd(_mm_load_sd(&inverse[0][2]), v0)),
                                                    opaque(_mm_mul_sd(_mm_load_sd(&inverse[1][2]), v1))),
                                         opaque(_mm_mul_sd(_mm_load_sd(&inverse[2][2]), v2)));
            return Rows{xy, z};
        };
        Ray<Scalar> object{{}, {}, ray.tmin, ray.tmax};
        if constexpr (std::is_same_v<Scalar, float>) {
            const auto pair = [](const float* p) {
                double two;  // the bits of two floats, loaded as one (memcpy: no aliasing of float as double)
                std::memcpy(&two, p, sizeof two);
                return _mm_cvtps_pd(_mm_castpd_ps(_mm_set_sd(two)));
            };
            const auto one = [](float x) { return _mm_cvtss_sd(_mm_setzero_pd(), _mm_set_ss(x)); };
            const auto [origin_xy, origin_z] = times(_mm_sub_pd(pair(&ray.origin.x), pair(&transform[3][0])),
                                                     _mm_sub_sd(one(ray.origin.z), one(transform[3][2])));
            const auto [direction_xy, direction_z] = times(pair(&ray.direction.x), one(ray.direction.z));
            const auto store = [](Vec3<float>& out, __m128d xy, __m128d z) {
                float lanes[4];
                _mm_storeu_ps(lanes, _mm_cvtpd_ps(xy));
                out.x = lanes[0], out.y = lanes[1];
                out.z = _mm_cvtss_f32(_mm_cvtsd_ss(_mm_setzero_ps(), z));
            };
            store(object.origin, origin_xy, origin_z);
            store(object.direction, direction_xy, direction_z);
        } else {
            const auto [origin_xy, origin_z] =
                times(_mm_sub_pd(_mm_loadu_pd(&ray.origin.x), _mm_loadu_pd(&transform[3][0])),
                      _mm_sub_sd(_mm_load_sd(&ray.origin.z), _mm_load_sd(&transform[3][2])));
            const auto [direction_xy, direction_z] =
                times(_mm_loadu_pd(&ray.direction.x), _mm_load_sd(&ray.direction.z));
            _mm_storeu_pd(&object.origin.x, origin_xy);
            _mm_store_sd(&object.origin.z, origin_z);
            _mm_storeu_pd(&object.direction.x, direction_xy);
            _mm_store_sd(&object.direction.z, direction_z);
        }
        return object;
    }
#endif
};

/// A top tree tests each instance by its own box: one per leaf (against 4 per leaf, 16 bunnies:
/// primary rays 30 % faster, incoherent 17 %; bench/instances.cpp).
template <class Tree>
inline constexpr std::size_t default_max_leaf_size<Instance<Tree>> = 1;

}  // namespace bvh
