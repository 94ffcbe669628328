#!/bin/bash
# The image's HEALTHCHECK: GET /api/v1/health on the served port answers 200 (bash's /dev/tcp:
# the runtime image has no curl). A container that runs another subcommand than serve has no
# server: it reports healthy while it runs.
set -euo pipefail
if ! tr '\0' ' ' </proc/1/cmdline | grep -q ' serve'; then exit 0; fi
port="${GRASPD_PORT:-8080}"
exec 3<>"/dev/tcp/127.0.0.1/$port"
printf 'GET /api/v1/health HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' >&3
IFS= read -r -t 5 status <&3
[[ "$status" == *" 200 "* ]]
