# Install rules, included by CMakeLists.txt when BVH_INSTALL is ON. Everything installed is
# architecture-independent (headers, CMake package, pkg-config file, LICENSE), so nothing goes
# to lib/: the CMake package lives in share/cmake/bvh, which find_package searches as well.
include(CMakePackageConfigHelpers)

set(BVH_INSTALL_CMAKEDIR ${CMAKE_INSTALL_DATADIR}/cmake/bvh CACHE STRING
    "Where the CMake package (bvhConfig.cmake) is installed, relative to the prefix")
set(BVH_INSTALL_PKGCONFIGDIR ${CMAKE_INSTALL_DATADIR}/pkgconfig CACHE STRING
    "Where bvh.pc is installed, relative to the prefix")

install(TARGETS bvh EXPORT bvhTargets)
install(DIRECTORY include/bvh DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT bvhTargets NAMESPACE bvh:: DESTINATION ${BVH_INSTALL_CMAKEDIR})
# Not CMAKE_INSTALL_DOCDIR: that cache entry is named after whichever project first included
# GNUInstallDirs, the parent's when bvh is a subproject installed with it.
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/bvh)

configure_package_config_file(cmake/bvhConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/bvhConfig.cmake
    INSTALL_DESTINATION ${BVH_INSTALL_CMAKEDIR})
# Before 1.0 a minor bump may break the API (semantic versioning's 0.x rule), so
# find_package(bvh 0.2) must accept 0.2.x and nothing else: SameMinorVersion. From 1.0 on,
# minor bumps only add, and SameMajorVersion lets find_package(bvh 1.2) take 1.5.
if(PROJECT_VERSION_MAJOR EQUAL 0)
    set(bvh_compatibility SameMinorVersion)
else()
    set(bvh_compatibility SameMajorVersion)
endif()
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/bvhConfigVersion.cmake
    COMPATIBILITY ${bvh_compatibility} ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/bvhConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/bvhConfigVersion.cmake
    DESTINATION ${BVH_INSTALL_CMAKEDIR})

# pkg-config: prefix found from the .pc file's own place (${pcfiledir}), so the installed tree
# can be moved. GLM is required by name only where the build machine has a glm.pc (Debian's
# package has one, not every GLM install does): a Requires on a missing module would make
# `pkg-config --cflags bvh` fail. BVH_PKGCONFIG_REQUIRES overrides the guess (packagers).
if(IS_ABSOLUTE "${BVH_INSTALL_PKGCONFIGDIR}")
    set(BVH_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
else()
    file(RELATIVE_PATH bvh_pc_to_prefix /prefix/${BVH_INSTALL_PKGCONFIGDIR} /prefix)
    string(REGEX REPLACE "/$" "" bvh_pc_to_prefix "${bvh_pc_to_prefix}")
    set(BVH_PC_PREFIX "\${pcfiledir}/${bvh_pc_to_prefix}")
endif()
if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
    set(BVH_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
else()
    set(BVH_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
if(NOT DEFINED BVH_PKGCONFIG_REQUIRES)
    set(bvh_pc_requires "")
    find_package(PkgConfig QUIET)
    if(PKG_CONFIG_FOUND)
        pkg_check_modules(BVH_PC_GLM QUIET glm)
        if(BVH_PC_GLM_FOUND)
            set(bvh_pc_requires glm)
        endif()
    endif()
    set(BVH_PKGCONFIG_REQUIRES "${bvh_pc_requires}" CACHE STRING
        "Requires: line of bvh.pc (default: glm where the build machine has a glm.pc)")
endif()
set(BVH_PC_REQUIRES "${BVH_PKGCONFIG_REQUIRES}")
configure_file(cmake/bvh.pc.in ${CMAKE_CURRENT_BINARY_DIR}/bvh.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/bvh.pc DESTINATION ${BVH_INSTALL_PKGCONFIGDIR})
