#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job: the fig12 scenario, headless.
# With arguments, runs `graspd ARGS...` instead, e.g. `bash scripts/run.sh scenarios`.
set -euo pipefail
cd "$(dirname "$0")/.."

export BUILD_DIR="${BUILD_DIR:-build}"
GRASPD="$BUILD_DIR/server/graspd"

bash scripts/build.sh

if (($# > 0)); then
  exec "$GRASPD" "$@"
fi

OUT_DIR="$BUILD_DIR/out"
mkdir -p "$OUT_DIR"
"$GRASPD" run --scenario fig12 --physics none --duration 6 \
  --csv "$OUT_DIR/fig12.csv" --summary "$OUT_DIR/fig12.json"
echo "run: time series (CSV): $OUT_DIR/fig12.csv"
echo "run: summary (JSON):    $OUT_DIR/fig12.json"
