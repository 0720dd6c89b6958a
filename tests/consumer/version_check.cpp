// The installed version header agrees with the CMake package that found it.
#include <bvh/version.hpp>

static_assert(BVH_VERSION_MAJOR == EXPECTED_MAJOR && BVH_VERSION_MINOR == EXPECTED_MINOR &&
                  BVH_VERSION_PATCH == EXPECTED_PATCH,
              "bvh/version.hpp disagrees with bvhConfigVersion.cmake");
static_assert(BVH_VERSION == EXPECTED_MAJOR * 10000 + EXPECTED_MINOR * 100 + EXPECTED_PATCH,
              "BVH_VERSION is not major * 10000 + minor * 100 + patch");
