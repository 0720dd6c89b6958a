#pragma once
/// \file tree_levels.hpp
/// The boxes of chosen levels of a tree, for drawing (the task sheet's addAABBsToMesh).
/// Debug output only: bvh.hpp does not include it.

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "bvh/aabb.hpp"
#include "bvh/debug/sketch.hpp"
#include "bvh/mesh.hpp"

namespace bvh::debug {

/// Calls f(node, depth) for every node of `tree` with first_depth <= depth <= last_depth,
/// root depth 0, parents before children. Uses an explicit stack: no recursion.
template <class Tree, class F>
void for_each_node_at_depths(const Tree& tree, std::size_t first_depth, std::size_t last_depth, F&& f) {
    const auto& nodes = tree.nodes();
    if (nodes.empty()) return;
    std::vector<std::pair<std::uint32_t, std::size_t>> stack{{0u, std::size_t(0)}};
    while (!stack.empty()) {
        const auto [index, depth] = stack.back();
        stack.pop_back();
        const auto& node = nodes[index];
        if (depth >= first_depth) f(node, depth);
        if (!node.is_leaf() && depth < last_depth) {
            stack.push_back({node.index + 1, depth + 1});
            stack.push_back({node.index, depth + 1});
        }
    }
}

/// A colour per depth, cycling through six well-separated hues.
inline Colour depth_colour(std::size_t depth) {
    static constexpr Colour palette[] = {{230, 60, 50}, {240, 160, 30}, {80, 180, 60},
                                         {40, 160, 220}, {120, 80, 210}, {220, 70, 170}};
    return palette[depth % (sizeof(palette) / sizeof(palette[0]))];
}

/// Adds the box of every node with depth in [first_depth, last_depth] as quads coloured by depth.
template <class Tree>
void add_tree_levels(Sketch<typename Tree::Scalar>& sketch, const Tree& tree, std::size_t first_depth,
                     std::size_t last_depth) {
    for_each_node_at_depths(tree, first_depth, last_depth,
                            [&](const auto& node, std::size_t depth) { sketch.add_box(node.bounds, depth_colour(depth)); });
}

/// Appends the boxes of the nodes with depth in [first_depth, last_depth] to `mesh`, each as
/// 8 vertices and 12 outward-facing triangles (a Mesh holds triangles only; Sketch keeps quads).
template <class Tree>
void add_aabbs_to_mesh(Mesh<typename Tree::Scalar>& mesh, const Tree& tree, std::size_t first_depth,
                       std::size_t last_depth) {
    Sketch<typename Tree::Scalar> boxes;
    add_tree_levels(boxes, tree, first_depth, last_depth);
    const std::uint32_t offset = std::uint32_t(mesh.vertices.size());
    mesh.vertices.insert(mesh.vertices.end(), boxes.vertices.begin(), boxes.vertices.end());
    for (const auto& quad : boxes.faces) {
        mesh.faces.push_back({offset + quad[0], offset + quad[1], offset + quad[2]});
        mesh.faces.push_back({offset + quad[0], offset + quad[2], offset + quad[3]});
    }
}

}  // namespace bvh::debug
