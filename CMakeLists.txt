cmake_minimum_required(VERSION 3.16)
project(bvh VERSION 0.1.0 LANGUAGES CXX)

# Header-only library: the INTERFACE target carries the include path, C++17 and GLM.
include(GNUInstallDirs)
find_package(glm REQUIRED)
find_package(Threads REQUIRED)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
    set(BVH_TOP_LEVEL ON)
else()
    set(BVH_TOP_LEVEL OFF)
endif()
# A project that adds this one (add_subdirectory, FetchContent) gets the headers as system
# headers, so its own warning flags do not report our code; an installed package's imported
# target is a system include anyway. This project's tests see them as ordinary headers:
# tests/strict/consumer.cpp keeps them clean under strict warnings.
if(BVH_TOP_LEVEL)
    set(BVH_SYSTEM_INCLUDES_DEFAULT OFF)
else()
    set(BVH_SYSTEM_INCLUDES_DEFAULT ON)
endif()
option(BVH_SYSTEM_INCLUDES "Consumers see bvh's include directory as a system include" ${BVH_SYSTEM_INCLUDES_DEFAULT})
if(BVH_SYSTEM_INCLUDES)
    set(BVH_INCLUDE_KIND SYSTEM)
else()
    set(BVH_INCLUDE_KIND "")
endif()

add_library(bvh INTERFACE)
add_library(bvh::bvh ALIAS bvh)
target_include_directories(bvh ${BVH_INCLUDE_KIND} INTERFACE
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Consumers inherit cxx_std_17 (CXX_STANDARD on an INTERFACE target would not propagate).
target_compile_features(bvh INTERFACE cxx_std_17)
target_link_libraries(bvh INTERFACE glm::glm Threads::Threads)

include(CMakePackageConfigHelpers)
install(TARGETS bvh EXPORT bvhTargets)
install(DIRECTORY include/bvh DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT bvhTargets NAMESPACE bvh:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bvh)
configure_package_config_file(cmake/bvhConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/bvhConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bvh)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/bvhConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/bvhConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/bvhConfigVersion.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bvh)

option(BVH_BUILD_TESTS "Build the unit tests" ${BVH_TOP_LEVEL})
option(BVH_BUILD_EXAMPLES "Build the example programs" ${BVH_TOP_LEVEL})
option(BVH_BUILD_BENCH "Build the benchmarks" ${BVH_TOP_LEVEL})
option(BVH_WERROR "Treat warnings as errors" OFF)
option(BVH_BUILD_FUZZ "Build the libFuzzer target tests/fuzz (clang only)" OFF)
set(BVH_TEST_MATRIX "full" CACHE STRING
    "Template suites over 'full' (every policy x leaf size x scalar, 40 trees) or 'few' (4: a fast local loop)")
set_property(CACHE BVH_TEST_MATRIX PROPERTY STRINGS full few)
set(BVH_TEST_SOURCES "" CACHE STRING "Test files (test_*.cpp names) to build into bvh_tests; empty: all")

if(BVH_TOP_LEVEL)
    add_compile_options(-Wall -Wextra -Wpedantic)
    if(BVH_WERROR)
        add_compile_options(-Werror)
    endif()
endif()

if(BVH_BUILD_TESTS OR BVH_BUILD_BENCH OR BVH_BUILD_EXAMPLES OR BVH_BUILD_FUZZ)
    # Internal helpers shared by tests, bench and examples (scene generators, brute-force
    # reference); not installed. Real meshes live in ../shared/scenes beside the clone.
    add_library(bvh_support INTERFACE)
    target_include_directories(bvh_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support/include)
    target_link_libraries(bvh_support INTERFACE bvh::bvh)
    target_compile_definitions(bvh_support INTERFACE
        BVH_SCENES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared/scenes")
endif()

if(BVH_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
if(BVH_BUILD_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
        message(FATAL_ERROR "BVH_BUILD_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
    endif()
    add_executable(bvh_off_fuzz tests/fuzz/off_fuzz.cpp)
    target_link_libraries(bvh_off_fuzz PRIVATE bvh::bvh bvh_support)
    target_compile_options(bvh_off_fuzz PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
    target_link_options(bvh_off_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
endif()
if(BVH_BUILD_EXAMPLES AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/examples/CMakeLists.txt)
    add_subdirectory(examples)
endif()
if(BVH_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
    add_subdirectory(bench)
endif()
