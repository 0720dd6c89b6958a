cmake_minimum_required(VERSION 3.16)
# The version is also in include/bvh/version.hpp (checked below) and CHANGELOG.md.
project(bvh VERSION 0.2.0 LANGUAGES CXX)

# project() sets PROJECT_IS_TOP_LEVEL from CMake 3.21 on; the same test for 3.16 to 3.20.
if(CMAKE_VERSION VERSION_LESS 3.21)
    string(COMPARE EQUAL "${CMAKE_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}" PROJECT_IS_TOP_LEVEL)
endif()
set(BVH_IS_TOP_LEVEL ${PROJECT_IS_TOP_LEVEL})

# A header that disagrees with project(VERSION) would make installed packages lie about
# themselves: fail at configure time, where the one who bumped the version sees it.
file(STRINGS ${PROJECT_SOURCE_DIR}/include/bvh/version.hpp bvh_version_lines
     REGEX "^#define BVH_VERSION_(MAJOR|MINOR|PATCH) ")
string(REGEX REPLACE "[^;]*MAJOR ([0-9]+);[^;]*MINOR ([0-9]+);[^;]*PATCH ([0-9]+)" "\\1.\\2.\\3"
       bvh_header_version "${bvh_version_lines}")
if(NOT bvh_header_version STREQUAL PROJECT_VERSION)
    message(FATAL_ERROR "include/bvh/version.hpp says ${bvh_header_version}, project(VERSION) says ${PROJECT_VERSION}")
endif()

# Header-only library: the INTERFACE target carries the include path, C++17 and GLM.
include(GNUInstallDirs)
find_package(glm REQUIRED)
find_package(Threads REQUIRED)

# A project that adds this one (add_subdirectory, FetchContent) gets the headers as system
# headers, so its own warning flags do not report our code; an installed package's imported
# target is a system include anyway. This project's tests see them as ordinary headers:
# tests/strict/consumer.cpp keeps them clean under strict warnings.
if(BVH_IS_TOP_LEVEL)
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

# A project that vendors bvh (add_subdirectory, FetchContent) installs its own things, not ours,
# unless it asks; tests, bench and examples are ours to build, not a subproject's.
option(BVH_INSTALL "Generate the install rules (headers, CMake package, pkg-config file, LICENSE)"
       ${BVH_IS_TOP_LEVEL})
if(BVH_INSTALL)
    include(${PROJECT_SOURCE_DIR}/cmake/install.cmake)
endif()

# Tests and bench need Catch2 and Google Benchmark. AUTO, the default at top level, builds
# them where the package is found and says so where it is not, so that a plain
# `cmake -S . -B build` needs GLM only; ON makes a missing package an error, so `make test`
# and CI never pass by skipping. A parent's normal variable wins (hence the DEFINED guard).
if(BVH_IS_TOP_LEVEL)
    set(bvh_optional_default AUTO)
else()
    set(bvh_optional_default OFF)
endif()
if(NOT DEFINED BVH_BUILD_TESTS)
    set(BVH_BUILD_TESTS ${bvh_optional_default} CACHE STRING "Build the unit tests: AUTO (if Catch2 is found), ON or OFF")
    set_property(CACHE BVH_BUILD_TESTS PROPERTY STRINGS AUTO ON OFF)
endif()
if(NOT DEFINED BVH_BUILD_BENCH)
    set(BVH_BUILD_BENCH ${bvh_optional_default} CACHE STRING "Build the benchmarks: AUTO (if Google Benchmark is found), ON or OFF")
    set_property(CACHE BVH_BUILD_BENCH PROPERTY STRINGS AUTO ON OFF)
endif()
option(BVH_BUILD_EXAMPLES "Build the example programs" ${BVH_IS_TOP_LEVEL})
option(BVH_WERROR "Treat warnings as errors" OFF)
option(BVH_BUILD_FUZZ "Build the libFuzzer target tests/fuzz (clang only)" OFF)
set(BVH_TEST_MATRIX "full" CACHE STRING
    "Template suites over 'full' (every policy x leaf size x scalar, 40 trees) or 'few' (4: a fast local loop)")
set_property(CACHE BVH_TEST_MATRIX PROPERTY STRINGS full few)
set(BVH_TEST_SOURCES "" CACHE STRING "Test files (test_*.cpp names) to build into bvh_tests; empty: all")

# BVH_WITH_TESTS / BVH_WITH_BENCH: what this configuration really builds.
set(BVH_WITH_TESTS OFF)
if(BVH_BUILD_TESTS)
    # Catch2 v3 where found, else Debian's v2.13 (single header with its own main).
    find_package(Catch2 3 QUIET)
    if(Catch2_FOUND)
        set(BVH_CATCH_VERSION 3)
    else()
        find_package(Catch2 2 QUIET)
        set(BVH_CATCH_VERSION 2)
    endif()
    string(TOUPPER "${BVH_BUILD_TESTS}" bvh_mode)
    if(Catch2_FOUND)
        set(BVH_WITH_TESTS ON)
    elseif(bvh_mode STREQUAL "AUTO")
        message(STATUS "bvh: Catch2 not found, the tests are not built "
                       "(install catch2, or -DBVH_BUILD_TESTS=OFF to say so)")
    else()
        message(FATAL_ERROR "bvh: BVH_BUILD_TESTS is ${BVH_BUILD_TESTS} but Catch2 (v2 or v3) was not found. "
                            "Install it (Debian: apt-get install catch2, or `make deps`), or configure with -DBVH_BUILD_TESTS=OFF.")
    endif()
endif()
set(BVH_WITH_BENCH OFF)
if(BVH_BUILD_BENCH)
    find_package(benchmark QUIET)
    string(TOUPPER "${BVH_BUILD_BENCH}" bvh_mode)
    if(benchmark_FOUND)
        set(BVH_WITH_BENCH ON)
    elseif(bvh_mode STREQUAL "AUTO")
        message(STATUS "bvh: Google Benchmark not found, the bench is not built "
                       "(install libbenchmark-dev, or -DBVH_BUILD_BENCH=OFF to say so)")
    else()
        message(FATAL_ERROR "bvh: BVH_BUILD_BENCH is ${BVH_BUILD_BENCH} but Google Benchmark was not found. "
                            "Install it (Debian: apt-get install libbenchmark-dev, or `make bench-deps`), or configure with -DBVH_BUILD_BENCH=OFF.")
    endif()
endif()

if(BVH_IS_TOP_LEVEL)
    add_compile_options(-Wall -Wextra -Wpedantic)
    if(BVH_WERROR)
        add_compile_options(-Werror)
    endif()
endif()

if(BVH_WITH_TESTS OR BVH_WITH_BENCH OR BVH_BUILD_EXAMPLES OR BVH_BUILD_FUZZ)
    # Internal helpers shared by tests, bench and examples (scene generators, brute-force
    # reference); not installed. Real meshes live in ../shared/scenes beside the clone.
    add_library(bvh_support INTERFACE)
    target_include_directories(bvh_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support/include)
    target_link_libraries(bvh_support INTERFACE bvh::bvh)
    target_compile_definitions(bvh_support INTERFACE
        BVH_SCENES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared/scenes")
endif()

if(BVH_WITH_TESTS)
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
if(BVH_WITH_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
    add_subdirectory(bench)
endif()
