#!/usr/bin/env bash
# For a machine with a Docker engine: builds the image's test target, which builds graspd and
# runs every test in a clean Debian bookworm. With --runtime, also builds the runtime image,
# serves it on 127.0.0.1:18080 and asks it for /api/v1/health.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v docker >/dev/null 2>&1; then
  echo "docker/ci.sh: docker not found; this script needs a machine with a Docker engine" >&2
  exit 1
fi

docker build -f docker/Dockerfile --target test -t graspd:test .

if [[ "${1:-}" == "--runtime" ]]; then
  docker build -f docker/Dockerfile --target runtime -t graspd:latest .
  id="$(docker run -d --rm -p 127.0.0.1:18080:8080 graspd:latest)"
  trap 'docker rm -f "$id" >/dev/null 2>&1 || true' EXIT
  for _ in $(seq 1 30); do
    if curl -fsS "http://127.0.0.1:18080/api/v1/health"; then echo; docker logs "$id" | head -3; exit 0; fi
    sleep 1
  done
  echo "docker/ci.sh: the runtime image did not answer /api/v1/health" >&2
  docker logs "$id" >&2
  exit 1
fi
