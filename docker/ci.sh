#!/usr/bin/env bash
# For a machine with a Docker engine: builds the image's test target, which builds graspd and
# runs every test in a clean Debian bookworm. With --runtime, also builds the runtime image
# and runs its default job (the fig12 headless run) once.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v docker >/dev/null 2>&1; then
  echo "docker/ci.sh: docker not found; this script needs a machine with a Docker engine" >&2
  exit 1
fi

docker build -f docker/Dockerfile --target test -t graspd:test .

if [[ "${1:-}" == "--runtime" ]]; then
  docker build -f docker/Dockerfile --target runtime -t graspd:latest .
  docker run --rm graspd:latest
fi
