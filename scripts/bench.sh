#!/usr/bin/env bash
# Builds (Release) and runs the Google Benchmark binary bench/graspd_bench with repetitions, and
# writes under the build folder:
#   $BUILD_DIR/bench/results.json  Google Benchmark's JSON (--benchmark_out), every repetition and
#                                  the mean/median/stddev/cv aggregates
#   $BUILD_DIR/bench/results.md    one line per benchmark: the median of the repetitions
# Environment: BUILD_DIR (default build), BENCH_REPETITIONS (default 5), BENCH_FILTER (regex,
# default all), BENCH_MIN_TIME (seconds per repetition, default 0.2).
# The machine is shared: the load average at the start and the end is written into both files.
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR="${BUILD_DIR:-build}"
REPS="${BENCH_REPETITIONS:-5}"
FILTER="${BENCH_FILTER:-.}"
MIN_TIME="${BENCH_MIN_TIME:-0.2}"

if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]]; then
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
fi
if ! grep -q '^CMAKE_BUILD_TYPE:STRING=Release' "$BUILD_DIR/CMakeCache.txt"; then
  echo "bench: $BUILD_DIR is not a Release build (set BUILD_DIR to a Release build folder)" >&2
  exit 2
fi
cmake --build "$BUILD_DIR" -j2 --target graspd_bench

out="$BUILD_DIR/bench"
mkdir -p "$out"
load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "bench: load average before: $load_before"
"$BUILD_DIR/bench/graspd_bench" \
  --benchmark_filter="$FILTER" \
  --benchmark_repetitions="$REPS" \
  --benchmark_min_time="$MIN_TIME" \
  --benchmark_report_aggregates_only=true \
  --benchmark_out="$out/results.json" --benchmark_out_format=json \
  --benchmark_context=load_before="$load_before"
load_after="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "bench: load average after: $load_after"

node scripts/bench_table.mjs "$out/results.json" "$load_before" "$load_after" > "$out/results.md"
cat "$out/results.md"
echo "bench: wrote $out/results.json and $out/results.md"
