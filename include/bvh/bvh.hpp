#pragma once
/// \file bvh.hpp
/// The core of the library: geometry, the tree, the split policies and statistics.
/// I/O (bvh/io/off.hpp) and meshes (bvh/mesh.hpp) are separate and not included here.

#include "bvh/aabb.hpp"
#include "bvh/build_options.hpp"
#include "bvh/hit.hpp"
#include "bvh/instance.hpp"
#include "bvh/node.hpp"
#include "bvh/platform.hpp"
#include "bvh/primitive.hpp"
#include "bvh/ray.hpp"
#include "bvh/ray_box.hpp"
#include "bvh/split/binned_sah.hpp"
#include "bvh/split/median.hpp"
#include "bvh/split/midpoint.hpp"
#include "bvh/split/split.hpp"
#include "bvh/split/sweep_sah.hpp"
#include "bvh/stats.hpp"
#include "bvh/tree.hpp"
#include "bvh/triangle.hpp"
#include "bvh/vec3.hpp"
#include "bvh/watertight.hpp"
#include "bvh/wide_node.hpp"
