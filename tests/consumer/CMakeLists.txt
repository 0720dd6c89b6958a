# A tiny user project: links bvh::bvh either from an installed package (find_package) or
# from a source tree (add_subdirectory), as chosen by BVH_CONSUME.
cmake_minimum_required(VERSION 3.16)
project(bvh_consumer LANGUAGES CXX)
if(BVH_CONSUME STREQUAL "subdirectory")
    add_subdirectory(${BVH_SOURCE_DIR} bvh)
else()
    find_package(bvh CONFIG REQUIRED)
endif()
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE bvh::bvh)
