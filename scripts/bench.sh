#!/usr/bin/env bash
# Builds (Release) and runs the Google Benchmark binary bench/graspd_bench with repetitions, and
# writes under the build folder:
#   $BUILD_DIR/bench/results.json  Google Benchmark's JSON (--benchmark_out), every repetition and
#                                  the mean/median/stddev/cv aggregates
#   $BUILD_DIR/bench/results.md    one line per benchmark: the median of the repetitions
#   $BUILD_DIR/bench/peer.json     the MuJoCo comparison (below), and peer.md its table
# Environment: BUILD_DIR (default build), BENCH_REPETITIONS (default 5), BENCH_FILTER (regex,
# default all), BENCH_MIN_TIME (seconds per repetition, default 0.2), BENCH_PEER (1: after the
# benchmarks, the MuJoCo comparison; 0: skip it; only: the comparison alone), BENCH_PEER_ROUNDS
# (default 5), BENCH_PEER_STEPS (mujoco-testspeed steps per round, default 20000).
#
# The MuJoCo comparison: graspd's whole physical lift tick (BM_PhysicalTickLift), its ODE step
# alone (BM_WorldStep) and MuJoCo's bare step of the same world (mujoco-testspeed, from Debian's
# libmujoco-samples, installed here when missing, on bench/peer/graspd_world.xml), one after the
# other in each round, rounds interleaved; the medians and the ratios in peer.md.
# The machine is shared: the load average at the start and the end is written into both files.
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR="${BUILD_DIR:-build}"
REPS="${BENCH_REPETITIONS:-5}"
FILTER="${BENCH_FILTER:-.}"
MIN_TIME="${BENCH_MIN_TIME:-0.2}"
PEER="${BENCH_PEER:-1}"
PEER_ROUNDS="${BENCH_PEER_ROUNDS:-5}"
PEER_STEPS="${BENCH_PEER_STEPS:-20000}"

# mujoco-testspeed for the comparison (not part of the core setup: scripts/setup.sh).
if [[ "$PEER" != 0 ]] && ! command -v mujoco-testspeed >/dev/null; then
  if [[ "${GRASPD_SKIP_APT:-0}" == 1 ]]; then
    echo "bench: mujoco-testspeed is missing (apt-get install libmujoco-samples), and GRASPD_SKIP_APT=1" >&2
    exit 2
  fi
  apt-get install -y libmujoco-samples || { apt-get update && apt-get install -y libmujoco-samples; }
fi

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
peer_compare() {
  local rounds_dir="$out/peer-rounds" dirs=() i
  rm -rf "$rounds_dir"
  echo "bench: MuJoCo comparison, $PEER_ROUNDS interleaved rounds (load $(cut -d' ' -f1-3 /proc/loadavg))"
  for ((i = 1; i <= PEER_ROUNDS; i++)); do
    mkdir -p "$rounds_dir/$i"
    "$BUILD_DIR/bench/graspd_bench" --benchmark_filter='^(BM_PhysicalTickLift|BM_WorldStep)(/.*)?$' \
      --benchmark_repetitions=1 --benchmark_min_time="$MIN_TIME" \
      --benchmark_out="$rounds_dir/$i/graspd.json" --benchmark_out_format=json >/dev/null
    mujoco-testspeed bench/peer/graspd_world.xml "$PEER_STEPS" 1 0.01 > "$rounds_dir/$i/mujoco.txt"
    dirs+=("$rounds_dir/$i")
  done
  node bench/peer/compare.mjs "$out/peer.json" "${dirs[@]}" > "$out/peer.md"
  echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/peer.md"
  cat "$out/peer.md"
  echo "bench: wrote $out/peer.json and $out/peer.md"
}

if [[ "$PEER" == only ]]; then
  peer_compare
  exit 0
fi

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
if [[ "$PEER" != 0 ]]; then peer_compare; fi
