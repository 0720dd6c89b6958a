#pragma once
/// \file primitive.hpp
/// The Primitive concept, checked with static_asserts that name what is missing.
///
/// A Primitive is any type with
///   using Scalar = float or double;
///   Aabb<Scalar> bounds() const;      // encloses the primitive
///   Vec3<Scalar> centroid() const;    // a representative point (near bounds()), used to sort and bin
/// and, for the built-in ray queries only,
///   std::optional<Hit<Scalar>> intersect(const Ray<Scalar>&) const;
/// A primitive may also offer intersect(const WatertightRay<Scalar>&) (as Triangle does) to
/// reuse the ray set-up across a traversal, and (as Instance does, instance.hpp):
///   using hit_type = ...;                    // what intersect returns in its optional, and
///                                            // closest_hit too (default Hit<Scalar>); the tree
///                                            // stamps the input index with set_input_index(hit, id)
///   bool any_hit(const Ray<Scalar>&) const;  // used by any_hit instead of intersect (unless
///                                            // the primitive takes a WatertightRay)
///   void prepare() noexcept;                 // called by build and refit on the tree's own copy
///                                            // of each primitive once it passed validation

#include <cstddef>
#include <optional>
#include <type_traits>
#include <utility>

#include "bvh/aabb.hpp"
#include "bvh/hit.hpp"
#include "bvh/ray.hpp"
#include "bvh/watertight.hpp"

namespace bvh {

/// What a ray query on primitives of type P returns (in a std::optional): P::hit_type when P
/// declares it, else Hit<P::Scalar>.
template <class P, class = void>
struct hit_type {
    using type = Hit<typename P::Scalar>;
};
template <class P>
struct hit_type<P, std::void_t<typename P::hit_type>> {
    using type = typename P::hit_type;
};
template <class P>
using hit_type_t = typename hit_type<P>::type;

namespace detail {

template <class, class = void>
struct has_scalar : std::false_type {};
template <class P>
struct has_scalar<P, std::void_t<typename P::Scalar>> : std::true_type {};

template <class, class = void>
struct has_bounds : std::false_type {};
template <class P>
struct has_bounds<P, std::void_t<decltype(std::declval<const P&>().bounds())>>
    : std::is_convertible<decltype(std::declval<const P&>().bounds()), Aabb<typename P::Scalar>> {};

template <class, class = void>
struct has_centroid : std::false_type {};
template <class P>
struct has_centroid<P, std::void_t<decltype(std::declval<const P&>().centroid())>>
    : std::is_convertible<decltype(std::declval<const P&>().centroid()), Vec3<typename P::Scalar>> {};

template <class P, class R, class = void>
struct has_intersect_with : std::false_type {};
template <class P, class R>
struct has_intersect_with<P, R, std::void_t<decltype(std::declval<const P&>().intersect(std::declval<const R&>()))>>
    : std::is_convertible<decltype(std::declval<const P&>().intersect(std::declval<const R&>())),
                          std::optional<hit_type_t<P>>> {};

template <class, class = void>
struct has_any_hit : std::false_type {};
template <class P>
struct has_any_hit<P, std::void_t<decltype(std::declval<const P&>().any_hit(std::declval<const Ray<typename P::Scalar>&>()))>>
    : std::is_convertible<decltype(std::declval<const P&>().any_hit(std::declval<const Ray<typename P::Scalar>&>())), bool> {};

template <class, class = void>
struct has_prepare : std::false_type {};
template <class P>
struct has_prepare<P, std::void_t<decltype(std::declval<P&>().prepare())>> : std::true_type {};

}  // namespace detail

/// The default leaf cap of a Bvh over P: 4 (a triangle pack), 1 for instances (instance.hpp),
/// whose test is a whole bottom-level query that the top level's box test should cull one by one.
template <class P>
inline constexpr std::size_t default_max_leaf_size = 4;

/// Checks that `P` can be stored in a Bvh; fails to compile with a message naming what is missing.
template <class P>
constexpr bool check_primitive() {
    static_assert(detail::has_scalar<P>::value, "Primitive needs a member type 'Scalar' (float or double)");
    if constexpr (detail::has_scalar<P>::value) {
        static_assert(std::is_floating_point_v<typename P::Scalar>, "Primitive::Scalar must be float or double");
        static_assert(detail::has_bounds<P>::value, "Primitive needs 'Aabb<Scalar> bounds() const'");
        static_assert(detail::has_centroid<P>::value, "Primitive needs 'Vec3<Scalar> centroid() const'");
    }
    return true;
}

/// True when `P` answers ray queries: intersect(const Ray<Scalar>&) -> std::optional<hit_type_t<P>>.
template <class P>
constexpr bool is_ray_intersectable_v = detail::has_intersect_with<P, Ray<typename P::Scalar>>::value;

/// True when `P` accepts a ray prepared once per traversal (WatertightRay).
template <class P>
constexpr bool has_prepared_intersect_v = detail::has_intersect_with<P, WatertightRay<typename P::Scalar>>::value;

/// True when `P` has its own occlusion test, any_hit(const Ray<Scalar>&) -> bool.
template <class P>
constexpr bool has_any_hit_v = detail::has_any_hit<P>::value;

/// True when `P` has prepare(), which the tree calls on its copies after validation.
template <class P>
constexpr bool has_prepare_v = detail::has_prepare<P>::value;

}  // namespace bvh
