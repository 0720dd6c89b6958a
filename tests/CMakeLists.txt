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
target_include_directories(bvh_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Catch2 v2's main pulls in <regex>, where g++ 12 at -O1 warns maybe-uninitialized inside
# libstdc++ (not our code); keep -Werror for everything else.
set_source_files_properties(catch_main.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
# A broken builder can loop instead of crashing: fail such a case after 5 minutes.
catch_discover_tests(bvh_tests DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 300)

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
    set_tests_properties(consumer_${mode} PROPERTIES SKIP_RETURN_CODE 77 LABELS packaging)
endforeach()
