# A tiny user project that links bvh::bvh the ways the README shows, as chosen by BVH_CONSUME:
# install (find_package), subdirectory (add_subdirectory) or fetchcontent (FetchContent).
cmake_minimum_required(VERSION 3.16)
project(bvh_consumer LANGUAGES CXX)
set(BVH_VERSION_REQUEST 0.2 CACHE STRING "The version asked of find_package(bvh)")
if(BVH_CONSUME STREQUAL "install")
    find_package(bvh ${BVH_VERSION_REQUEST} REQUIRED)
elseif(BVH_CONSUME STREQUAL "subdirectory")
    add_subdirectory(${BVH_SOURCE_DIR} bvh)
elseif(BVH_CONSUME STREQUAL "fetchcontent")
    # As a user writes it; the test points FETCHCONTENT_SOURCE_DIR_BVH at the source tree,
    # so nothing is downloaded and the repository below is never contacted.
    include(FetchContent)
    FetchContent_Declare(bvh GIT_REPOSITORY ${BVH_GIT_REPOSITORY} GIT_TAG v0.2.0)
    FetchContent_MakeAvailable(bvh)
else()
    message(FATAL_ERROR "BVH_CONSUME is '${BVH_CONSUME}': use install, subdirectory or fetchcontent")
endif()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE bvh::bvh)

if(BVH_CONSUME STREQUAL "install")
    # The installed header names the version the package file was found with.
    target_sources(consumer PRIVATE version_check.cpp)
    target_compile_definitions(consumer PRIVATE EXPECTED_MAJOR=${bvh_VERSION_MAJOR}
        EXPECTED_MINOR=${bvh_VERSION_MINOR} EXPECTED_PATCH=${bvh_VERSION_PATCH})
else()
    # A vendored bvh builds none of its own tests, bench or examples (targets are global).
    foreach(target bvh_tests bvh_header_check bvh_bench bvh_trace_probe raycast bvh_view bvh_support)
        if(TARGET ${target})
            message(FATAL_ERROR "bvh as a subproject defined its target '${target}'")
        endif()
    endforeach()
endif()
