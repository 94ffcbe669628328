#!/usr/bin/env bash
# Installs what graspd needs to build (and, with --tests, to test), on Debian bookworm.
# Idempotent and non-interactive: it asks dpkg which packages are missing and installs only those
# (running `apt-get update` first, and only then). GRASPD_SKIP_APT=1 skips the apt step.
#   bash scripts/setup.sh           the build: compiler, libraries, Node packages of web/
#   bash scripts/setup.sh --tests   also what only the tests use: chromium (tests/web), a
#                                   single-node Slurm (tests/study), nginx (tests/server/proxy);
#                                   scripts/test.sh passes it
# GRASPD_BROWSER_TESTS=1 is the same as --tests (build.sh and run.sh install no browser).
set -euo pipefail

WITH_TESTS="${GRASPD_BROWSER_TESTS:-0}"
for arg in "$@"; do
  case "$arg" in
    --tests) WITH_TESTS=1 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "setup: unknown argument '$arg' (try --tests)" >&2; exit 2 ;;
  esac
done

# --- Debian packages: one a line, with what uses it. Extend these lists. -----------------------
PACKAGES=(
  build-essential cmake pkg-config git ca-certificates  # the toolchain
  libeigen3-dev          # linear algebra (engine/)
  libode-dev             # the physics (engine/world)
  liburdfdom-dev         # URDF robots (engine/model)
  libassimp-dev          # mesh files: OBJ, STL, PLY, glTF (engine/geometry)
  libqhull-dev           # convex hulls (engine/geometry)
  libbullet-extras-dev   # HACD: convex decomposition of non-convex object meshes (engine/geometry)
  libboost-dev           # Beast/Asio (server/), Boost.DLL (plugins): header-only
  nlohmann-json3-dev     # JSON
  libspdlog-dev          # logging
  libcli11-dev           # the command line (server/main.cpp)
  libgtest-dev libgmock-dev  # the C++ tests (tests/; CMake builds them by default)
  libbenchmark-dev       # the benchmarks (bench/; CMake builds them by default)
  libyaml-cpp-dev        # graspd study reads YAML study files
  librsvg2-bin           # graspd study report turns its SVG figures into PNG (rsvg-convert)
  libzstd-dev            # MCAP recordings: zstd-compressed chunks (engine/recording)
  python3 python3-websockets  # the Python client (api/python)
)
# Only with --tests: what the tests use and the build does not.
TEST_PACKAGES=(
  chromium               # the browser tests (tests/web) drive Debian's chromium with playwright-core
  slurm-wlm munge        # tests/study/slurm_test.sh runs a real single-node Slurm
  nginx-light            # tests/server/proxy.test.mjs: two serve instances behind a real reverse proxy (docker/k8s)
  zstd                   # web/src/mcap.test.ts compresses its MCAP chunks with the zstd command (the client reads them with fzstd)
)
if [[ "$WITH_TESTS" == "1" ]]; then PACKAGES+=("${TEST_PACKAGES[@]}"); fi

cd "$(dirname "$0")/.."

log() { printf 'setup: %s\n' "$*"; }

install_apt_packages() {
  if [[ "${GRASPD_SKIP_APT:-0}" == "1" ]]; then
    log "GRASPD_SKIP_APT=1: skipping the apt step"
    return 0
  fi
  if ! command -v dpkg-query >/dev/null 2>&1; then
    log "dpkg-query not found: this script expects Debian (bookworm); install by hand: ${PACKAGES[*]}" >&2
    return 1
  fi

  local missing=() pkg
  for pkg in "${PACKAGES[@]}"; do
    if [[ "$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)" != "install ok installed" ]]; then
      missing+=("$pkg")
    fi
  done
  if ((${#missing[@]} == 0)); then
    log "all ${#PACKAGES[@]} Debian packages already installed"
    return 0
  fi
  log "missing Debian packages: ${missing[*]}"

  local as_root=()
  if [[ "$(id -u)" -ne 0 ]]; then
    if command -v sudo >/dev/null 2>&1; then
      as_root=(sudo)
    else
      log "not root and sudo is not available; as root, run:" >&2
      log "  apt-get update && apt-get install -y --no-install-recommends ${missing[*]}" >&2
      return 1
    fi
  fi

  local apt=("${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=300)
  log "running apt-get update"
  "${apt[@]}" update
  log "installing: ${missing[*]}"
  "${apt[@]}" install -y --no-install-recommends "${missing[@]}"
  log "installed ${#missing[@]} package(s)"
}

install_apt_packages

# --- the web client's npm packages (web/package-lock.json), when they are missing or older than
#     the lock file. Node 20 and npm are expected on the machine already.
install_web_packages() {
  [[ -f web/package-lock.json ]] || return 0  # (the Docker package layer may come without web/)
  if ! command -v npm >/dev/null 2>&1; then
    log "npm not found: install Node 20 and npm to build the web client" >&2
    return 1
  fi
  if [[ -f web/node_modules/.package-lock.json && ! web/package-lock.json -nt web/node_modules/.package-lock.json ]]; then
    log "web/node_modules is up to date"
    return 0
  fi
  log "installing the web client's npm packages (npm ci --prefix web)"
  npm ci --prefix web --no-audit --no-fund
}
install_web_packages

log "done"
