# bvh_bench: Google Benchmark over split policies, leaf sizes, scalars and triangle tests,
# beside Embree 3 when it is installed. `make bench` builds it and runs bench/run.sh.
find_package(benchmark REQUIRED)
find_package(embree 3 QUIET)

option(BVH_BENCH_NATIVE "Compile the benchmark (only) with -march=native" ON)
# CI compiles the tools at -O1 only to check that they build (they are not run there): about a
# quarter of the Release stage's compiling otherwise. Figures from such a build mean nothing.
set(BVH_BENCH_OPTIMISATION "" CACHE STRING "Optimisation flag added to the bench tools' build type's (CI: -O1)")

add_executable(bvh_bench main.cpp harness.cpp configs_float.cpp configs_double.cpp embree.cpp)
target_link_libraries(bvh_bench PRIVATE bvh_support benchmark::benchmark)
set(bvh_bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${CMAKE_BUILD_TYPE}}")
string(TOUPPER "${CMAKE_BUILD_TYPE}" bvh_bench_config)
set(bvh_bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${bvh_bench_config}}")
if(BVH_BENCH_NATIVE)
    target_compile_options(bvh_bench PRIVATE -march=native)
    string(APPEND bvh_bench_flags " -march=native")
endif()
if(BVH_BENCH_OPTIMISATION)
    string(APPEND bvh_bench_flags " ${BVH_BENCH_OPTIMISATION}")
endif()
if(NOT bvh_bench_config STREQUAL "RELEASE")
    message(WARNING "bvh_bench is built as '${CMAKE_BUILD_TYPE}': its figures mean little outside Release")
endif()
string(STRIP "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${bvh_bench_flags}" bvh_bench_flags)
target_compile_definitions(bvh_bench PRIVATE BVH_BENCH_FLAGS="${bvh_bench_flags}")

# The first builds of a fresh process and their page faults (see cold_build.cpp).
add_executable(bvh_cold_build cold_build.cpp)
target_link_libraries(bvh_cold_build PRIVATE bvh_support)
if(BVH_BENCH_NATIVE)
    target_compile_options(bvh_cold_build PRIVATE -march=native)
endif()

# One-thread trace speed beside Embree for any scene, and the cost of a root-box miss.
add_executable(bvh_trace_probe trace_probe.cpp)
target_link_libraries(bvh_trace_probe PRIVATE bvh_support)
if(BVH_BENCH_NATIVE)
    target_compile_options(bvh_trace_probe PRIVATE -march=native)
endif()

# An animated scene: refit + trace against rebuild + trace, beside Embree's refit.
add_executable(bvh_animate animate.cpp)
target_link_libraries(bvh_animate PRIVATE bvh_support)
if(BVH_BENCH_NATIVE)
    target_compile_options(bvh_animate PRIVATE -march=native)
endif()

# Instanced scenes: our top-level tree of instances against Embree's instances.
add_executable(bvh_instances instances.cpp)
target_link_libraries(bvh_instances PRIVATE bvh_support)
if(BVH_BENCH_NATIVE)
    target_compile_options(bvh_instances PRIVATE -march=native)
endif()

# The same probe compiled with the project's flags alone (no -march): what a renderer built
# for baseline x86-64 gets through the run-time ISA dispatch. run.sh runs both.
add_executable(bvh_trace_probe_baseline trace_probe.cpp)
target_link_libraries(bvh_trace_probe_baseline PRIVATE bvh_support)
# Likewise for the build: the builder's kernels are dispatched too (docs/performance.md).
add_executable(bvh_cold_build_baseline cold_build.cpp)
target_link_libraries(bvh_cold_build_baseline PRIVATE bvh_support)

if(embree_FOUND)
    message(STATUS "bvh_bench: Embree ${embree_VERSION} found, measuring it beside our trees")
    target_link_libraries(bvh_trace_probe_baseline PRIVATE embree)
    target_compile_definitions(bvh_trace_probe_baseline PRIVATE BVH_HAVE_EMBREE=1)
    target_link_libraries(bvh_bench PRIVATE embree)
    target_compile_definitions(bvh_bench PRIVATE BVH_HAVE_EMBREE=1)
    target_link_libraries(bvh_trace_probe PRIVATE embree)
    target_compile_definitions(bvh_trace_probe PRIVATE BVH_HAVE_EMBREE=1)
    target_link_libraries(bvh_animate PRIVATE embree)
    target_compile_definitions(bvh_animate PRIVATE BVH_HAVE_EMBREE=1)
    target_link_libraries(bvh_instances PRIVATE embree)
    target_compile_definitions(bvh_instances PRIVATE BVH_HAVE_EMBREE=1)
else()
    message(STATUS "bvh_bench: Embree 3 not found, measuring our trees only")
endif()

foreach(tool bvh_bench bvh_cold_build bvh_trace_probe bvh_animate bvh_instances bvh_trace_probe_baseline bvh_cold_build_baseline)
    target_compile_options(${tool} PRIVATE ${BVH_BENCH_OPTIMISATION})
endforeach()
