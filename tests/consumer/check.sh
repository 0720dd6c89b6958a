#!/usr/bin/env bash
# Configures, builds and runs the consumer project: $1 = install | subdirectory.
set -euo pipefail
mode=$1 source=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
if [ "$mode" = install ]; then
    cmake -S "$source" -B "$work/lib" -DBVH_BUILD_TESTS=OFF -DBVH_BUILD_EXAMPLES=OFF -DBVH_BUILD_BENCH=OFF >/dev/null
    cmake --install "$work/lib" --prefix "$work/prefix" >/dev/null
    cmake -S "$source/tests/consumer" -B "$work/app" -DBVH_CONSUME=install -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
else
    cmake -S "$source/tests/consumer" -B "$work/app" -DBVH_CONSUME=subdirectory -DBVH_SOURCE_DIR="$source" >/dev/null
fi
cmake --build "$work/app" >/dev/null
"$work/app/consumer"
