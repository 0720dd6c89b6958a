#pragma once
/// \file version.hpp
/// The library's version. CMakeLists.txt refuses to configure when these disagree with its
/// project(VERSION), so an installed header, CMake package and pkg-config file name one version.
/// Before 1.0 a minor bump may break the API; find_package(bvh 0.2) accepts 0.2.x only.

/// Major, minor and patch number of this release.
#define BVH_VERSION_MAJOR 0
#define BVH_VERSION_MINOR 2
#define BVH_VERSION_PATCH 0

/// One number for preprocessor comparisons: 0.2.0 is 200, 1.4.12 is 10412.
#define BVH_VERSION (BVH_VERSION_MAJOR * 10000 + BVH_VERSION_MINOR * 100 + BVH_VERSION_PATCH)

/// "major.minor.patch".
#define BVH_VERSION_STRING "0.2.0"
