#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job: the fig12 scenario headless (its CSV
# and summary), then `graspd serve` with the default scene and the browser client (web/dist) on
# 127.0.0.1 (prints the URL; Ctrl+C stops it). With arguments, runs `graspd ARGS...` instead, e.g. `bash scripts/run.sh scenarios`.
# GRASPD_SERVE=0 skips the server; GRASPD_PORT picks its port (default 8080).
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

if [[ "${GRASPD_SERVE:-1}" != "0" ]]; then
  echo "run: starting graspd serve (the REST and WebSocket API under /api/v1; Ctrl+C stops it)"
  echo "run: open http://127.0.0.1:${GRASPD_PORT:-8080}/ for the browser client (web/dist)"
  exec "$GRASPD" serve --host 127.0.0.1 --port "${GRASPD_PORT:-8080}" --web web/dist
fi
