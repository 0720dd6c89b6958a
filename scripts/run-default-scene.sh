#!/bin/sh
# Renders the bundled default scene with the raycast example (the second half of `make run`).
# usage: scripts/run-default-scene.sh <build-dir> [raycast options...]
# Writes out/default.pgm (shaded) and out/default-cost.pgm (nodes visited per pixel).
set -eu
if [ $# -lt 1 ]; then
    echo "usage: $0 <build-dir> [raycast options...]" >&2
    exit 2
fi
build=$1
shift
root=$(cd "$(dirname "$0")/.." && pwd)
raycast=$build/examples/raycast
if [ ! -x "$raycast" ]; then
    echo "$0: $raycast not found; build it first: cmake --build $build --target raycast" >&2
    exit 1
fi
out=$root/out
mkdir -p "$out"
"$raycast" --out "$out/default.pgm" --heatmap "$out/default-cost.pgm" "$@"
echo
echo "Wrote $out/default.pgm (shaded) and $out/default-cost.pgm (nodes visited per pixel)."
echo "Convert for viewing, e.g.: convert $out/default.pgm default.png"
