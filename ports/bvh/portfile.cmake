# vcpkg overlay port that builds this source tree: vcpkg install bvh --overlay-ports=<repo>/ports
# (docs/packaging.md). A registry port would fetch a tagged commit instead of SOURCE_PATH below:
#   vcpkg_from_git(OUT_SOURCE_PATH SOURCE_PATH URL <repository> REF <commit of v0.2.0>)
# Not run in CI here: vcpkg is not packaged for Debian and cannot be downloaded on our machines.

# Header-only: the release configuration is the whole package, no debug/ tree.
set(VCPKG_BUILD_TYPE release)
get_filename_component(SOURCE_PATH "${CURRENT_PORT_DIR}/../.." ABSOLUTE)

vcpkg_cmake_configure(
    SOURCE_PATH "${SOURCE_PATH}"
    OPTIONS
        -DBVH_INSTALL=ON
        -DBVH_BUILD_TESTS=OFF
        -DBVH_BUILD_BENCH=OFF
        -DBVH_BUILD_EXAMPLES=OFF
        # vcpkg's glm need not ship a glm.pc; GLM's headers are on vcpkg's include path anyway.
        -DBVH_PKGCONFIG_REQUIRES=
)
vcpkg_cmake_install()
# Our package is in share/cmake/bvh; vcpkg wants share/bvh (and drops the empty share/cmake).
vcpkg_cmake_config_fixup(CONFIG_PATH share/cmake/bvh)
vcpkg_fixup_pkgconfig()

# The licence goes to share/bvh/copyright, where vcpkg looks for it, not share/doc/bvh.
file(REMOVE_RECURSE "${CURRENT_PACKAGES_DIR}/share/doc")
vcpkg_install_copyright(FILE_LIST "${SOURCE_PATH}/LICENSE")
