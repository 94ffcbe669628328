#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."

export BUILD_DIR="${BUILD_DIR:-build}"

bash scripts/build.sh

# The server tests (tests/server, run by ctest) drive a real graspd serve with node's ws client.
echo "test: npm packages of the server tests"
npm ci --prefix tests/server --no-audit --no-fund

echo "test: C++ tests (ctest)"
# --no-tests=error: a run that finds no test at all is a failure, not a pass.
ctest --test-dir "$BUILD_DIR" --output-on-failure -j2 --timeout 600 --no-tests=error

# --- LATER: further test suites (web/ client, browser tests) go here.
