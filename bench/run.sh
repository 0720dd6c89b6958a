#!/usr/bin/env bash
# Runs bvh_bench and turns its JSON into the CSV table, the plots and a summary.
#   bench/run.sh <build-dir> [--full] [bvh_bench options, e.g. --off=mesh.off --scenes=bunny]
# BENCH=full in the environment (e.g. `make bench BENCH=full`) is the same as --full.
# Results go to bench/results/ (or $BENCH_OUT): bench.json (Google Benchmark, median
# aggregates of repeated runs), results.csv, scaling.csv, *.png, summary.md, machine.txt.
set -euo pipefail
build=${1:?usage: bench/run.sh <build-dir> [--full] [bvh_bench options]}
shift
here=$(cd "$(dirname "$0")" && pwd)
out=${BENCH_OUT:-$here/results}
binary=$build/bench/bvh_bench
[ -x "$binary" ] || { echo "error: $binary not found; build the bvh_bench target first" >&2; exit 1; }

args=("$@")
mode=quick
for a in "$@"; do [ "$a" = --full ] && mode=full; done
if [ "${BENCH:-quick}" = full ] && [ $mode = quick ]; then mode=full; args+=(--full); fi
# Quick: 3 repetitions of >= 0.05 s; full: 5 of >= 0.2 s. Figures are the medians.
if [ $mode = full ]; then repetitions=5; min_time=0.2; else repetitions=3; min_time=0.05; fi

mkdir -p "$out"
{
    echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
    echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
    echo "cores: $(nproc)"
    echo "memory: $(free -g | awk '/Mem:/ {print $2 " GiB"}')"
    echo "os: $(. /etc/os-release && echo "$PRETTY_NAME")"
    echo "kernel: $(uname -r)"
    echo "compiler: $(${CXX:-c++} --version | head -1)"
    echo "source: $(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$here" diff --quiet HEAD -- ../include 2>/dev/null || echo ' + uncommitted library changes')"
    echo "mode: $mode (repetitions $repetitions, min time $min_time s)"
    echo "command: bench/run.sh $build ${args[*]:-}"
    echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
} > "$out/machine.txt"

start=$(date +%s)
"$binary" "${args[@]}" \
    --benchmark_repetitions=$repetitions --benchmark_min_time=$min_time \
    --benchmark_report_aggregates_only=true \
    --benchmark_out="$out/bench.json" --benchmark_out_format=json

# The default tree compiled with -march=native and with no -m flags (dispatching to AVX2 at
# run time), in 8 alternating pairs of processes: flags.txt, a table in summary.md.
scenes_dir=${BVH_SCENES_DIR:-$here/../../shared/scenes}
probe=$build/bench/bvh_trace_probe
: > "$out/flags.txt"
if [ -x "$probe" ] && [ -x "${probe}_baseline" ]; then
    for scene in "$scenes_dir/stanford-bunny.off" "$scenes_dir/armadillo.off"; do
        [ -f "$scene" ] || scene=$here/../scenes/stanford-bunny.off
        for round in 1 2 3 4 5 6 7 8; do
            for build_flags in native baseline; do
                binary=$probe; [ $build_flags = baseline ] && binary=${probe}_baseline
                echo "== $build_flags $(basename "$scene" .off) round $round" >> "$out/flags.txt"
                "$binary" "$scene" 128 5 >> "$out/flags.txt"
            done
        done
        [ -f "$scenes_dir/armadillo.off" ] || break
    done
fi
# An animated bunny, 100 frames: refit against rebuild against Embree's refit (animate.csv).
animate=$build/bench/bvh_animate
if [ -x "$animate" ]; then
    scene=$scenes_dir/stanford-bunny.off
    [ -f "$scene" ] || scene=$here/../scenes/stanford-bunny.off
    "$animate" "$scene" 100 128 "$out/animate.csv" | tee "$out/animate.txt"
fi
# Instances: 16 bunnies and a 10,000-instance forest of three meshes against Embree's
# instances, and the top-level build (instances.txt).
instances=$build/bench/bvh_instances
if [ -x "$instances" ]; then
    meshes=("$here/../scenes/stanford-bunny.off")
    for m in armadillo fandisk_large; do [ -f "$scenes_dir/$m.off" ] && meshes+=("$scenes_dir/$m.off"); done
    "$instances" "${meshes[@]}" --rounds 15 | tee "$out/instances.txt"
fi
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/machine.txt"
echo "run time: $(( $(date +%s) - start )) s" >> "$out/machine.txt"

# Debian's matplotlib lives in the system python, whatever python3 is first on PATH.
/usr/bin/python3 "$here/plot.py" "$out"
echo "results in $out"
