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

# The browser client (web/ -> web/dist, served by `graspd serve --web web/dist`): type-checked and
# bundled by Vite when a source is newer than the last build.
if [[ -f web/package.json ]]; then
  if [[ ! -f web/dist/index.html ]] || [[ -n "$(find web/src web/index.html web/vite.config.ts web/tsconfig.json web/package-lock.json -newer web/dist/index.html -print -quit)" ]]; then
    echo "build: the web client (npm run build --prefix web)"
    npm run build --prefix web
  else
    echo "build: web/dist is up to date"
  fi
fi
