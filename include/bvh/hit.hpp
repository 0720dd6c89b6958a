#pragma once
/// \file hit.hpp
/// The answer of a ray query.

#include <cstdint>

namespace bvh {

/// A ray hit: `primitive` is the index of the primitive in the input given to the tree (not its
/// position in leaf order), `t` the ray parameter, `u` and `v` the barycentric weights of the
/// second and third vertex (for triangles; other primitives may use them freely).
template <class T>
struct Hit {
    std::uint32_t primitive = 0;
    T t = 0, u = 0, v = 0;
};

/// Stamps a primitive's hit with the primitive's input index (the tree does it; a primitive
/// with its own hit_type provides the overload for it, see primitive.hpp).
template <class T>
void set_input_index(Hit<T>& hit, std::uint32_t index) {
    hit.primitive = index;
}

}  // namespace bvh
