#pragma once
/// \file callbacks.hpp
/// The shapes of the callbacks that Bvh's queries take (traverse's visitor, query's callback,
/// traverse_nodes' node visitor), as traits that the queries static_assert on: a callback of
/// the wrong shape fails with a message saying what is expected, not deep inside the walk.

#include <cstdint>
#include <type_traits>
#include <utility>

#include "bvh/aabb.hpp"
#include "bvh/ray.hpp"

namespace bvh::detail {

/// True when F can be called with Args and its result tested as a bool (true stops).
template <class F, class... Args>
constexpr bool returns_stop_flag() {
    if constexpr (std::is_invocable_v<F, Args...>)
        return std::is_constructible_v<bool, std::invoke_result_t<F, Args...>>;
    else
        return false;
}

/// traverse(ray, visitor): bool visitor(const Primitive&, std::uint32_t id, Ray<Scalar>& ray).
template <class Visitor, class Primitive>
inline constexpr bool is_ray_visitor_v =
    returns_stop_flag<Visitor&, const Primitive&, std::uint32_t, Ray<typename Primitive::Scalar>&>();

/// query(region, f): f(const Primitive&, std::uint32_t id), returning void or bool.
template <class F, class Primitive>
constexpr bool is_region_callback() {
    if constexpr (std::is_invocable_v<F&, const Primitive&, std::uint32_t>)
        return std::is_void_v<std::invoke_result_t<F&, const Primitive&, std::uint32_t>> ||
               returns_stop_flag<F&, const Primitive&, std::uint32_t>();
    else
        return false;
}

// traverse_nodes(visitor): enter (or enter_wide), cutoff and leaf.
template <class V, class T, class = void>
struct has_node_enter : std::false_type {};
template <class V, class T>
struct has_node_enter<V, T, std::void_t<decltype(std::declval<V&>().enter(std::declval<const Aabb<T>&>(), std::declval<T&>()))>>
    : std::is_constructible<bool, decltype(std::declval<V&>().enter(std::declval<const Aabb<T>&>(), std::declval<T&>()))> {};

template <class V, class T, class = void>
struct has_node_cutoff : std::false_type {};
template <class V, class T>
struct has_node_cutoff<V, T, std::void_t<decltype(std::declval<V&>().cutoff())>>
    : std::is_convertible<decltype(std::declval<V&>().cutoff()), T> {};

template <class V, class P, class = void>
struct has_node_leaf : std::false_type {};
template <class V, class P>
struct has_node_leaf<V, P, std::void_t<decltype(std::declval<V&>().leaf(std::declval<const P&>(), std::uint32_t{}))>>
    : std::is_constructible<bool, decltype(std::declval<V&>().leaf(std::declval<const P&>(), std::uint32_t{}))> {};

}  // namespace bvh::detail
