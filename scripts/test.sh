#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."

export BUILD_DIR="${BUILD_DIR:-build}"

# What the tests use besides the build (chromium for tests/web); build.sh then finds it installed.
bash scripts/setup.sh --tests
bash scripts/build.sh

# The server tests (tests/server, run by ctest) drive a real graspd serve with node's ws client.
echo "test: npm packages of the server tests"
npm ci --prefix tests/server --no-audit --no-fund
# The study tests validate the Kubernetes manifests with kubernetes-models (tests/study).
npm ci --prefix tests/study --no-audit --no-fund
# The recording tests (tests/recording: @mcap/core, @foxglove/ws-protocol) and the spec lint.
npm ci --prefix tests/recording --no-audit --no-fund
npm ci --prefix tests/api --no-audit --no-fund

# The API specifications the server serves, linted with @redocly/cli (its recommended rules).
echo "test: lint api/openapi.yaml and api/asyncapi.yaml (redocly)"
npm run lint --prefix tests/api

echo "test: C++ tests (ctest)"
# --no-tests=error: a run that finds no test at all is a failure, not a pass. As root, setup.sh has
# installed slurm-wlm and munge, so the Slurm test must run, not skip.
if [[ $(id -u) == 0 ]]; then export GRASPD_REQUIRE_SLURM=1; fi
ctest --test-dir "$BUILD_DIR" --output-on-failure -j2 --timeout 600 --no-tests=error

# Hardening (docs/hardening.md): ctest replays every fuzz corpus and regression (fuzz_replay_test),
# and a 2-minute soak (8 physical sessions, 20 clients, exports, reconnects) fails on memory growth
# above 5% after its warm-up, a lost client or a failed export (GRASPD_SOAK_SECONDS=N for another
# length, 0 to skip). Then every libFuzzer target runs briefly on its corpus (10 s each,
# GRASPD_FUZZ_SECONDS=N for another length, 0 to skip) in a clang ASan + UBSan build of its own
# (build-fuzz; about as long as the normal build the first time, installing clang when missing);
# scripts/fuzz.sh runs them longer.
fuzz_seconds="${GRASPD_FUZZ_SECONDS:-10}"
if [[ "$fuzz_seconds" != "0" ]]; then
  echo "test: fuzz targets, $fuzz_seconds s each (scripts/fuzz.sh)"
  bash scripts/fuzz.sh all "$fuzz_seconds"
fi
soak_seconds="${GRASPD_SOAK_SECONDS:-120}"
if [[ "$soak_seconds" != "0" ]]; then
  echo "test: soak, $soak_seconds s (scripts/soak.sh)"
  bash scripts/soak.sh "$soak_seconds"
fi

# The browser client: its unit tests (Vitest: protocol handling, plot buffers, reconnects), then
# the end-to-end tests in headless Debian chromium against a real graspd serve (tests/web).
echo "test: web client unit tests (vitest)"
npm test --prefix web
echo "test: browser end-to-end tests (headless chromium, screenshots in $BUILD_DIR/screenshots)"
GRASPD_BIN="$BUILD_DIR/server/graspd" GRASPD_WEB_DIST="$PWD/web/dist" \
GRASPD_SCREENSHOTS="$BUILD_DIR/screenshots" GRASPD_WEB_FIGURES="$BUILD_DIR/web_figures.json" \
  node --test --test-concurrency=1 tests/web/
