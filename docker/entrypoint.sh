#!/bin/bash
# The graspd image's entry point. `docker run IMAGE [serve] [ARGS...]` serves the browser client
# and the API on 0.0.0.0:8080 for the host's browser; any other first argument runs that graspd
# subcommand (`run`, `scenarios`, `params`, ...), and `fake-robot ARGS` runs graspd-fake-robot.
#
# serve: graspd refuses a non-loopback address without a control token. Without GRASPD_TOKEN
# (or --token) this script makes one (128 random bits), prints it and the URL that carries it;
# a browser without the token watches read-only. GRASPD_ALLOW_ORIGIN (space-separated) adds
# --allow-origin for each: the WebSocket Origin allow-list otherwise admits only
# http://localhost:8080 and http://127.0.0.1:8080 (the container's port), so a browser behind
# another port mapping (-p 9000:8080) or a host name needs e.g. GRASPD_ALLOW_ORIGIN=http://myhost:9000
# (the list replaces the default: name http://localhost:8080 too if that is used as well).
set -euo pipefail

case "${1:-serve}" in
  serve) [[ $# -gt 0 ]] && shift ;;
  fake-robot) shift; exec graspd-fake-robot "$@" ;;
  -*) ;;  # options only: those of serve
  *) exec graspd "$@" ;;
esac

args=("$@")
has() { local a; for a in "${args[@]}"; do [[ "$a" == "$1" || "$a" == "$1="* ]] && return 0; done; return 1; }
port="${GRASPD_PORT:-8080}"
extra=()
has --host || extra+=(--host 0.0.0.0)
has --port || extra+=(--port "$port")
has --web || extra+=(--web /opt/graspd/web/dist)
for origin in ${GRASPD_ALLOW_ORIGIN:-}; do extra+=(--allow-origin "$origin"); done

if ! has --token && [[ -z "${GRASPD_TOKEN:-}" ]]; then
  GRASPD_TOKEN="$(od -An -tx1 -N16 /dev/urandom | tr -d ' \n')"
  export GRASPD_TOKEN
  echo "graspd: no GRASPD_TOKEN given: the control token of this container is $GRASPD_TOKEN"
  echo "graspd: open http://localhost:$port/?token=$GRASPD_TOKEN (without the token a browser watches read-only)"
fi
exec graspd serve "${extra[@]}" "${args[@]}"
