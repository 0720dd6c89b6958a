#!/usr/bin/env bash
# The library as a user project gets it, each check a few seconds and offline:
#   install       cmake --install, the prefix moved elsewhere, find_package(bvh 0.2 REQUIRED);
#                 find_package(bvh 0.1 / 0.3 / 1.0) must fail
#   pkgconfig     the same moved install through pkg-config --cflags/--libs bvh, no CMake
#   subdirectory  add_subdirectory: no tests/bench/examples targets, nothing installed
#   fetchcontent  FetchContent_Declare + MakeAvailable on this source tree, the same checks
#   options       the top-level configure without Catch2 / Google Benchmark: AUTO skips
#                 with a message, ON is an error that names the package
#   versions      version.hpp, project(VERSION), the vcpkg port and CHANGELOG.md agree
# Usage: check.sh MODE SOURCE_DIR WORK_DIR [CXX]. Exit 77: skipped (no pkg-config).
set -euo pipefail
mode=$1 source=$2 work=$3 cxx=${4:-c++}
rm -rf "$work" && mkdir -p "$work"
quiet() { "$@" >"$work/last.log" 2>&1 || { cat "$work/last.log"; return 1; }; }
fail() { echo "FAIL: $*" >&2; exit 1; }
header_version=$(sed -n 's/^#define BVH_VERSION_STRING "\(.*\)"$/\1/p' "$source/include/bvh/version.hpp")

# Installs to a staging prefix, checks what is there, then moves it: whatever still works
# after the move is relocatable.
install_moved() {
    quiet cmake -S "$source" -B "$work/lib" -DCMAKE_CXX_COMPILER="$cxx" \
        -DBVH_BUILD_TESTS=OFF -DBVH_BUILD_EXAMPLES=OFF -DBVH_BUILD_BENCH=OFF
    quiet cmake --install "$work/lib" --prefix "$work/staging"
    for file in include/bvh/bvh.hpp include/bvh/version.hpp share/cmake/bvh/bvhConfig.cmake \
                share/cmake/bvh/bvhConfigVersion.cmake share/cmake/bvh/bvhTargets.cmake \
                share/pkgconfig/bvh.pc share/doc/bvh/LICENSE; do
        [ -f "$work/staging/$file" ] || fail "install lacks $file"
    done
    [ ! -e "$work/staging/lib" ] || fail "a header-only install put something in lib/"
    [ ! -e "$work/staging/include/bvh_support" ] && ! grep -rq "support/include" "$work/staging" \
        || fail "the internal support headers leaked into the install"
    mv "$work/staging" "$work/prefix"
}

run_consumer() {
    "$work/app/consumer" | tee "$work/consumer.out"
    grep -q "hit triangle 0 at t = 1" "$work/consumer.out" || fail "consumer printed no hit"
}

case $mode in
install)
    install_moved
    quiet cmake -S "$source/tests/consumer" -B "$work/app" -DCMAKE_CXX_COMPILER="$cxx" \
        -DBVH_CONSUME=install -DCMAKE_PREFIX_PATH="$work/prefix"
    grep -q "bvh_DIR:PATH=$work/prefix/share/cmake/bvh" "$work/app/CMakeCache.txt" \
        || fail "find_package took a bvh other than the moved install"
    quiet cmake --build "$work/app"
    run_consumer
    # 0.x: a minor bump may break, so only 0.2.x satisfies a request for 0.2 (or 0.2.0).
    for request in 0.2.0 0.1 0.3 1.0; do
        if cmake -S "$source/tests/consumer" -B "$work/version" -DCMAKE_CXX_COMPILER="$cxx" \
               -DBVH_CONSUME=install -DCMAKE_PREFIX_PATH="$work/prefix" \
               -DBVH_VERSION_REQUEST=$request >"$work/version.log" 2>&1; then
            [ $request = 0.2.0 ] || fail "find_package(bvh $request) accepted $header_version"
        else
            [ $request != 0.2.0 ] || { cat "$work/version.log"; fail "find_package(bvh 0.2.0) failed"; }
            tr -s ' \n' ' ' <"$work/version.log" | grep -q "compatible with requested version \"$request\"" \
                || { cat "$work/version.log"; fail "find_package(bvh $request) failed for another reason"; }
        fi
        echo "find_package(bvh $request): $([ $request = 0.2.0 ] && echo accepted || echo refused), as it should"
    done
    ;;
pkgconfig)
    command -v pkg-config >/dev/null || { echo "pkg-config not installed: skipped"; exit 77; }
    install_moved
    export PKG_CONFIG_PATH="$work/prefix/share/pkgconfig"
    [ "$(pkg-config --modversion bvh)" = "$header_version" ] || fail "bvh.pc version is not $header_version"
    pkg-config --atleast-version=0.2 bvh || fail "pkg-config: bvh < 0.2"
    cflags=$(pkg-config --cflags bvh) libs=$(pkg-config --libs bvh)
    echo "pkg-config --cflags bvh: $cflags"
    # One of the -I (GLM may add its own) is the moved prefix's include/, however spelled.
    found=no
    for flag in $cflags; do
        [[ $flag == -I* ]] && [ -d "${flag#-I}" ] \
            && [ "$(cd "${flag#-I}" && pwd -P)" = "$(cd "$work/prefix/include" && pwd -P)" ] && found=yes
    done
    [ $found = yes ] || fail "no -I of '$cflags' is the moved prefix's include/"
    mkdir -p "$work/app"
    # shellcheck disable=SC2086 # the flags are words
    quiet "$cxx" -std=c++17 $cflags "$source/tests/consumer/main.cpp" -o "$work/app/consumer" $libs
    run_consumer
    ;;
subdirectory | fetchcontent)
    quiet cmake -S "$source/tests/consumer" -B "$work/app" -DCMAKE_CXX_COMPILER="$cxx" -DBVH_CONSUME="$mode" \
        -DBVH_SOURCE_DIR="$source" -DFETCHCONTENT_SOURCE_DIR_BVH="$source" \
        -DBVH_GIT_REPOSITORY="file://$source" -DFETCHCONTENT_FULLY_DISCONNECTED=ON
    ! grep -q "^BVH_INSTALL:BOOL=ON" "$work/app/CMakeCache.txt" || fail "BVH_INSTALL is ON in a subproject"
    quiet cmake --build "$work/app"
    run_consumer
    quiet cmake --install "$work/app" --prefix "$work/installed"
    [ -z "$(find "$work/installed" -type f 2>/dev/null)" ] || fail "a subproject installed files: $(find "$work/installed" -type f)"
    echo "$mode: no bvh tests, bench or examples targets, nothing installed"
    ;;
options)
    # One build tree, reconfigured: compiler detection runs once.
    no_packages=(-DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_DISABLE_FIND_PACKAGE_Catch2=ON
                 -DCMAKE_DISABLE_FIND_PACKAGE_benchmark=ON -DBVH_BUILD_EXAMPLES=OFF)
    quiet cmake -S "$source" -B "$work/top" "${no_packages[@]}"
    grep -q "Catch2 not found, the tests are not built" "$work/last.log" || fail "no message for the skipped tests"
    grep -q "Google Benchmark not found, the bench is not built" "$work/last.log" || fail "no message for the skipped bench"
    echo "default configure without Catch2 and Google Benchmark: tests and bench skipped with a message"
    for part in "TESTS Catch2" "BENCH Google Benchmark"; do
        option=BVH_BUILD_${part%% *} package=${part#* }
        if cmake -S "$source" -B "$work/top" "${no_packages[@]}" -DBVH_BUILD_TESTS=OFF -DBVH_BUILD_BENCH=OFF \
               -D"$option"=ON >"$work/last.log" 2>&1; then
            fail "$option=ON configured without $package"
        fi
        grep -q "$option is ON but $package" "$work/last.log" || { cat "$work/last.log"; fail "$option=ON failed for another reason"; }
        echo "$option=ON without $package: a configure error that names it"
    done
    ;;
versions)
    # conanfile.py reads version.hpp itself; CMake refuses a version.hpp unlike project().
    project_version=$(sed -n 's/^project(bvh VERSION \([0-9.]*\).*/\1/p' "$source/CMakeLists.txt")
    port_version=$(sed -n 's/^  "version": "\(.*\)",$/\1/p' "$source/ports/bvh/vcpkg.json")
    [ -n "$header_version" ] && [ "$project_version" = "$header_version" ] \
        || fail "project(VERSION) is '$project_version', version.hpp '$header_version'"
    [ "$port_version" = "$header_version" ] || fail "ports/bvh/vcpkg.json has '$port_version', version.hpp '$header_version'"
    grep -q "^## \[$header_version\] - " "$source/CHANGELOG.md" || fail "CHANGELOG.md has no '## [$header_version] - date' section"
    echo "version $header_version in version.hpp, CMakeLists.txt, ports/bvh/vcpkg.json and CHANGELOG.md"
    ;;
*)
    fail "unknown mode '$mode'"
    ;;
esac
echo "consumer $mode: ok"
