#!/usr/bin/env bash
# Installs what is missing (scripts/setup.sh), then configures and builds graspd.
# BUILD_DIR (default: build) and BUILD_TYPE (default: Release) can be overridden.
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR="${BUILD_DIR:-build}"
BUILD_TYPE="${BUILD_TYPE:-Release}"

bash scripts/setup.sh

echo "build: configuring ${BUILD_DIR} (${BUILD_TYPE})"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE="$BUILD_TYPE"
echo "build: building with $(nproc) jobs"
cmake --build "$BUILD_DIR" -j"$(nproc)"
