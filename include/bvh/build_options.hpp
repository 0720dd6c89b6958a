#pragma once
/// \file build_options.hpp
/// What a user can tune about building a tree.

#include <cstddef>

#include "bvh/platform.hpp"

namespace bvh {
class Executor;
}

namespace bvh {

/// Options of Bvh construction. The defaults suit triangle meshes.
struct BuildOptions {
    /// Worker threads; 0 = all hardware threads. The tree is the same for every value. A build
    /// starts them once (a ThreadPool) for all its phases, unless `executor` is given.
    std::size_t threads = 0;
    /// Runs the build's parallel phases instead of a pool of `threads` (executor.hpp): a
    /// renderer's own pool, or a ThreadPool kept across builds. Not owned; used by one build at
    /// a time. The tree is the same for every executor.
    Executor* executor = nullptr;
    /// SAH cost of visiting an inner node (testing its two child boxes), relative to
    /// intersection_cost. Measured on the bunny and armadillo (1 thread): trace speed is flat
    /// for 1.5..3 (within 3 %), and 2 gives 35 % fewer nodes and faster builds than 1.
    double traversal_cost = 2.0;
    /// SAH cost of testing one primitive.
    double intersection_cost = 1.0;
    /// Subtrees smaller than this are built on the thread that reached them (and trees of
    /// fewer binary nodes are collapsed into the traversal layout on one thread).
    std::size_t parallel_threshold = 4096;
    /// Depth no leaf exceeds. Near it the builder switches to median splits, which
    /// halve the count, so pathological inputs (e.g. exponentially spaced triangles under
    /// the midpoint split) cannot deepen the tree past the traversal stack. 1..64.
    std::size_t max_depth = 64;
    /// The kernel set queries run (platform.hpp): automatic picks the best this CPU runs;
    /// a set that is not available makes the constructor throw std::invalid_argument. Tests
    /// force each set in turn to compare them.
    Isa isa = Isa::automatic;
};

}  // namespace bvh
