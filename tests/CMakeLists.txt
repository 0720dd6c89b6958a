# Catch2 was found by the top-level CMakeLists.txt (v3, else v2): BVH_CATCH_VERSION.
include(Catch)

# Every tests/test_*.cpp joins one executable; catch_discover_tests registers each case.
# BVH_TEST_SOURCES picks a subset (the thread-sanitizer run builds only the threaded tests).
if(BVH_TEST_SOURCES)
    list(TRANSFORM BVH_TEST_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ OUTPUT_VARIABLE BVH_TEST_FILES)
else()
    file(GLOB BVH_TEST_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
endif()
add_executable(bvh_tests ${BVH_TEST_FILES} catch_main.cpp)
target_link_libraries(bvh_tests PRIVATE bvh::bvh bvh_support)
if(BVH_CATCH_VERSION EQUAL 3)
    target_link_libraries(bvh_tests PRIVATE Catch2::Catch2WithMain)
else()
    target_link_libraries(bvh_tests PRIVATE Catch2::Catch2)
endif()
target_compile_definitions(bvh_tests PRIVATE BVH_CATCH_VERSION=${BVH_CATCH_VERSION})
if(BVH_TEST_MATRIX STREQUAL "few")
    target_compile_definitions(bvh_tests PRIVATE BVH_TEST_FEW_CONFIGS)
elseif(NOT BVH_TEST_MATRIX STREQUAL "full")
    message(FATAL_ERROR "BVH_TEST_MATRIX is '${BVH_TEST_MATRIX}': use full or few")
endif()
# The few matrix is the local loop (`make test`): in optimised builds its test programs are
# compiled at -O1, half the compile time of -O3, which is nearly all a fresh `make test` costs.
# The full matrix (.ci/run) keeps the build type's -O3, the code users and the bench run.
set(BVH_TEST_OPTIMISATION "")
if(BVH_TEST_MATRIX STREQUAL "few" AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo|MinSizeRel)$")
    set(BVH_TEST_OPTIMISATION -O1)
endif()
target_compile_options(bvh_tests PRIVATE ${BVH_TEST_OPTIMISATION})
target_include_directories(bvh_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Unity groups: the files of a group compile as one translation unit, so the tree types they
# share are instantiated and optimised once instead of once per file (the four files of
# 'robust': 26 s of CPU at -O1 apart, 10 s together). Names at namespace scope must therefore
# differ within a group; a file in no group (a new one, catch_main.cpp) compiles alone.
# Groups need CMake 3.18 (older versions build file by file); BVH_TEST_UNITY=OFF does too.
option(BVH_TEST_UNITY "Compile the test files in unity groups (faster; OFF: each file alone)" ON)
if(BVH_TEST_UNITY AND NOT CMAKE_VERSION VERSION_LESS 3.18)
    set_target_properties(bvh_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
    foreach(entry
            "robust|robust_far robust_box robust_watertight robust_scale"
            "edges|robust_degenerate robust_wide smoke split_policies reference_judge examples"
            "configs|invariants queries refit small_inputs"
            "primitives|genericity ids mesh off instances"
            "policies|hostile_policies executor concurrency robust_bad_rays")
        string(REPLACE "|" ";" parts "${entry}")
        list(GET parts 0 group)
        list(GET parts 1 names)
        string(REPLACE " " ";" names "${names}")
        foreach(name ${names})
            set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.cpp PROPERTIES UNITY_GROUP ${group})
        endforeach()
    endforeach()
endif()
# Catch2 v2's main pulls in <regex>, where g++ 12 at -O1 warns maybe-uninitialized inside
# libstdc++ (not our code); keep -Werror for everything else. (clang has no such warning.)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    set_source_files_properties(catch_main.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
# A broken builder can loop instead of crashing: fail such a case after 5 minutes.
catch_discover_tests(bvh_tests DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 300)

# The randomised soak (soak/soak.cpp): four fixed rounds in the suite, so that it keeps
# building and agreeing; `make soak` runs it for minutes on a new seed.
add_executable(bvh_soak soak/soak.cpp)
target_link_libraries(bvh_soak PRIVATE bvh::bvh bvh_support)
target_compile_options(bvh_soak PRIVATE ${BVH_TEST_OPTIMISATION})
add_test(NAME soak_four_rounds COMMAND bvh_soak --rounds 4 --seed 1)

# Build checks: headers alone, consumer projects, strict and variant builds, compile-fail
# diagnostics. They test how the code compiles, not how it runs, so a second build of the
# suite (the sanitizer stage of .ci/run) may leave them out with BVH_TEST_BUILD_CHECKS=OFF.
option(BVH_TEST_BUILD_CHECKS "Build and run the build checks (headers alone, consumers, strict builds, diagnostics)" ON)
if(BVH_TEST_BUILD_CHECKS)
# Each public header compiles on its own: one translation unit per header.
file(GLOB_RECURSE BVH_HEADERS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/include
    ${PROJECT_SOURCE_DIR}/include/bvh/*.hpp)
set(BVH_HEADER_SOURCES)
foreach(header ${BVH_HEADERS})
    string(MAKE_C_IDENTIFIER ${header} name)
    set(source ${CMAKE_CURRENT_BINARY_DIR}/standalone/${name}.cpp)
    file(WRITE ${source}.in "#include <${header}>\n#include <${header}>\n")
    configure_file(${source}.in ${source} COPYONLY)
    list(APPEND BVH_HEADER_SOURCES ${source})
endforeach()
add_library(bvh_header_check OBJECT ${BVH_HEADER_SOURCES})
target_link_libraries(bvh_header_check PRIVATE bvh::bvh)
add_test(NAME headers_compile_alone
    COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target bvh_header_check)

# A user project consumes the library the ways the README shows (install + find_package,
# pkg-config, add_subdirectory, FetchContent); the top-level configure without Catch2 or
# Google Benchmark behaves as documented; the version is the same in every file that names
# it. See consumer/check.sh; each takes seconds, offline.
foreach(mode install pkgconfig subdirectory fetchcontent options versions)
    add_test(NAME consumer_${mode}
        COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check.sh ${mode} ${PROJECT_SOURCE_DIR}
                ${CMAKE_CURRENT_BINARY_DIR}/consumer-${mode} ${CMAKE_CXX_COMPILER})
    set_tests_properties(consumer_${mode} PROPERTIES SKIP_RETURN_CODE 77 LABELS packaging COST 100)
endforeach()

# A user's program over every public header, with strict warnings and -Werror: our headers
# must be clean, so here (unlike for outside users) their directory is not a system one.
# Built again without exceptions, without SIMD and with GLM's aligned vec3, at -O0 in
# optimised builds (half the compile time of -O1): what they check, that the variant compiles
# and answers right, does not need the optimiser; the optimiser's warnings are the first
# build's. Each variant runs its own brute-force checks.
set(BVH_STRICT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Werror)
if(CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo|MinSizeRel)$")
    set(BVH_VARIANT_OPTIMISATION -O0)
else()
    set(BVH_VARIANT_OPTIMISATION "")
endif()
function(bvh_strict_consumer name)
    add_executable(${name} strict/consumer.cpp)
    target_link_libraries(${name} PRIVATE bvh::bvh)
    target_compile_options(${name} PRIVATE ${BVH_STRICT_WARNINGS} ${ARGN})
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES PASS_REGULAR_EXPRESSION " 0 failures")
endfunction()
bvh_strict_consumer(bvh_strict_consumer ${BVH_TEST_OPTIMISATION})
bvh_strict_consumer(bvh_no_exceptions ${BVH_VARIANT_OPTIMISATION} -fno-exceptions)
bvh_strict_consumer(bvh_no_simd ${BVH_VARIANT_OPTIMISATION} -DBVH_NO_SIMD)
bvh_strict_consumer(bvh_glm_aligned ${BVH_VARIANT_OPTIMISATION} -DGLM_FORCE_DEFAULT_ALIGNED_GENTYPES -DGLM_FORCE_INTRINSICS)
# Rejected input: an exception, or without exceptions the message and an abort.
set(BVH_REJECT_MESSAGE "bvh::Bvh: primitive 3 has a non-finite bound")
add_test(NAME bvh_strict_consumer_reject COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:bvh_strict_consumer>
    "-DMESSAGE=${BVH_REJECT_MESSAGE}" -DABORT=OFF -P ${CMAKE_CURRENT_SOURCE_DIR}/strict/expect_reject.cmake)
add_test(NAME bvh_no_exceptions_reject COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:bvh_no_exceptions>
    "-DMESSAGE=${BVH_REJECT_MESSAGE}" -DABORT=ON -P ${CMAKE_CURRENT_SOURCE_DIR}/strict/expect_reject.cmake)

# Misuse must fail to compile with a static_assert that says what is missing, and nothing
# from deep inside the walk: each case of compile_fail/diagnostics.cpp is built on its own.
set(BVH_DIAGNOSTICS
    "1|closest_hit and any_hit need 'std::optional<Hit<Scalar>> intersect"
    "2|closest_hit and any_hit need 'std::optional<Hit<Scalar>> intersect"
    "3|Bvh::traverse: the visitor must be callable as visitor\\(const Primitive&, std::uint32_t id, Ray<Scalar>& ray\\)"
    "4|Bvh::query: the callback must be callable as f\\(const Primitive&, std::uint32_t id\\)"
    "5|Bvh::query: the callback must be callable as f\\(const Primitive&, std::uint32_t id\\) and return void or bool"
    "6|Bvh::traverse_nodes: the visitor needs 'Scalar cutoff\\(\\) const'")
set(BVH_BUILD_DIR_TESTS headers_compile_alone)
foreach(entry ${BVH_DIAGNOSTICS})
    string(REPLACE "|" ";" parts "${entry}")
    list(GET parts 0 case)
    list(GET parts 1 expected)
    add_library(bvh_diagnostic_${case} OBJECT EXCLUDE_FROM_ALL compile_fail/diagnostics.cpp)
    target_link_libraries(bvh_diagnostic_${case} PRIVATE bvh::bvh)
    target_compile_definitions(bvh_diagnostic_${case} PRIVATE BVH_DIAGNOSTIC=${case})
    add_test(NAME diagnostic_${case}
        COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target bvh_diagnostic_${case})
    set_tests_properties(diagnostic_${case} PROPERTIES PASS_REGULAR_EXPRESSION "${expected}"
        FAIL_REGULAR_EXPRESSION "no member named|no match for call|no matching function|no type named")
    list(APPEND BVH_BUILD_DIR_TESTS diagnostic_${case})
endforeach()
# The case that must compile: the same file with every call well-formed.
add_library(bvh_diagnostic_0 OBJECT compile_fail/diagnostics.cpp)
target_link_libraries(bvh_diagnostic_0 PRIVATE bvh::bvh)
target_compile_definitions(bvh_diagnostic_0 PRIVATE BVH_DIAGNOSTIC=0)
# Fast-math flags break the precision contract: the library refuses them with its own message,
# unless BVH_ALLOW_FAST_MATH says the program accepts that (then it compiles, warnings or not).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    add_library(bvh_fast_math_refused OBJECT EXCLUDE_FROM_ALL compile_fail/fast_math.cpp)
    target_link_libraries(bvh_fast_math_refused PRIVATE bvh::bvh)
    target_compile_options(bvh_fast_math_refused PRIVATE -ffast-math)
    add_test(NAME diagnostic_fast_math
        COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target bvh_fast_math_refused)
    set_tests_properties(diagnostic_fast_math PROPERTIES PASS_REGULAR_EXPRESSION "bvh: fast-math flags")
    list(APPEND BVH_BUILD_DIR_TESTS diagnostic_fast_math)
    add_library(bvh_fast_math_allowed OBJECT compile_fail/fast_math.cpp)
    target_link_libraries(bvh_fast_math_allowed PRIVATE bvh::bvh)
    target_compile_options(bvh_fast_math_allowed PRIVATE -ffast-math -Wno-error)
    target_compile_definitions(bvh_fast_math_allowed PRIVATE BVH_ALLOW_FAST_MATH)
endif()
# Tests that run the build tool in this build tree must not run at the same time; a high cost
# makes ctest start this chain (and the slower consumer checks) first rather than last, when
# the other job slot would idle.
set_tests_properties(${BVH_BUILD_DIR_TESTS} PROPERTIES RESOURCE_LOCK bvh_build_tree COST 1000)
endif()
