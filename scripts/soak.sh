#!/usr/bin/env bash
# The soak of issue 16: a real `graspd serve` with 8 physical sessions, 20 WebSocket clients,
# periodic REST exports and reconnecting clients for DURATION seconds (default 150); reports RSS
# over time, missed ticks and telemetry rates; fails on RSS growth above 5% after the warm-up or a
# lost client (tests/server/soak.mjs).   scripts/soak.sh [DURATION_S]
# GRASPD_BIN (default $BUILD_DIR/server/graspd), SOAK_JSON (write the figures there).
set -euo pipefail
cd "$(dirname "$0")/.."
duration="${1:-150}"
[[ "$duration" =~ ^[0-9]+$ && "$duration" -ge 60 ]] || { echo "soak: DURATION must be an integer >= 60 (s)" >&2; exit 2; }
export GRASPD_BIN="${GRASPD_BIN:-${BUILD_DIR:-build}/server/graspd}"
[[ -x "$GRASPD_BIN" ]] || { echo "soak: $GRASPD_BIN not built (cmake --build build --target graspd)" >&2; exit 2; }
[[ -d tests/server/node_modules ]] || npm ci --prefix tests/server --no-audit --no-fund
exec node tests/server/soak.mjs "$duration"
