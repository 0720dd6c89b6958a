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
#include "bvh/primitive.hpp"
#include "bvh/ray.hpp"
#include "bvh/vec3.hpp"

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
    // inf * 0 and NaN * 0 are NaN: one test for all 16 entries, no branch per entry.
    T zero = 0;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) zero += m[c][r] * T(0);
    if (zero != 0) return "the transform has a non-finite entry";
    if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1)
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

/// `x` rounded to T towards -inf (down) or +inf (up).
template <class T, class W>
T round_outward(W x, bool up) {
    T r = T(x);
    if (up ? W(r) < x : W(r) > x)
        r = std::nextafter(r, up ? std::numeric_limits<T>::infinity() : -std::numeric_limits<T>::infinity());
    return r;
}

}  // namespace detail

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

    /// The box of the bottom tree's box transformed, as centre M c + b and half extent |M| h
    /// (Arvo 1990: exactly the box of the transformed box), in Wide, each side moved outward
    /// by a bound of that rounding and rounded outward to Scalar, so that it contains the exact
    /// image of every bottom primitive. Throws std::invalid_argument for a null or empty tree
    /// or a bad transform (see above).
    Aabb<Scalar> bounds() const {
        if (const char* problem = detail::transform_problem(transform)) detail::throw_error(std::invalid_argument(problem));
        if (!tree) detail::throw_error(std::invalid_argument("the instance has no tree"));
        const Aabb<Scalar> local = tree->bounds();
        if (local.empty()) detail::throw_error(std::invalid_argument("the instance's tree is empty"));
        // Each side is a sum of 7 terms (and c, h each rounded once), every rounding relative
        // to the sum of their magnitudes: 16 units of Wide cover them with room.
        constexpr Wide pad = 16 * std::numeric_limits<Wide>::epsilon();
        Wide c[3], h[3];
        for (int a = 0; a < 3; ++a) {
            c[a] = (Wide(local.min[a]) + Wide(local.max[a])) / 2;
            h[a] = (Wide(local.max[a]) - Wide(local.min[a])) / 2;
        }
        Aabb<Scalar> box;
        for (int r = 0; r < 3; ++r) {
            Wide centre = Wide(transform[3][r]), radius = 0, magnitude = std::abs(centre);
            for (int a = 0; a < 3; ++a) {
                const Wide m = Wide(transform[a][r]), term = m * c[a];
                centre += term;
                radius += std::abs(m) * h[a];
                magnitude += std::abs(term);
            }
            magnitude += radius;
            box.min[r] = detail::round_outward<Scalar>(centre - radius - pad * magnitude, false);
            box.max[r] = detail::round_outward<Scalar>(centre + radius + pad * magnitude, true);
        }
        return box;
    }
    /// The centre of bounds(), as the image of the bottom box's centre: an affine map takes the
    /// box to a parallelepiped symmetric about that point, so its box is too (equal up to one
    /// rounding, and a quarter of the work of bounds()).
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
    Ray<Scalar> to_object(const Ray<Scalar>& ray) const {
        using M = typename decltype(inverse)::value_type;
        const M o[3] = {M(ray.origin.x) - M(transform[3][0]), M(ray.origin.y) - M(transform[3][1]),
                        M(ray.origin.z) - M(transform[3][2])};
        const M d[3] = {M(ray.direction.x), M(ray.direction.y), M(ray.direction.z)};
        Ray<Scalar> object{{}, {}, ray.tmin, ray.tmax};
        for (int r = 0; r < 3; ++r) {
            object.origin[r] = Scalar(inverse[0][r] * o[0] + inverse[1][r] * o[1] + inverse[2][r] * o[2]);
            object.direction[r] = Scalar(inverse[0][r] * d[0] + inverse[1][r] * d[1] + inverse[2][r] * d[2]);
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
};

/// A top tree tests each instance by its own box: one per leaf (against 4 per leaf, 16 bunnies:
/// primary rays 30 % faster, incoherent 17 %; bench/instances.cpp).
template <class Tree>
inline constexpr std::size_t default_max_leaf_size<Instance<Tree>> = 1;

}  // namespace bvh
