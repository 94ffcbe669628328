#!/usr/bin/env bash
# Prints, one a line, the Debian packages that hold the shared libraries BINARY... load
# (from ldd, mapped to packages with dpkg -S). The Dockerfile's build stage runs it on the
# built graspd so that the runtime stage installs exactly those runtime libraries.
set -euo pipefail

(($# > 0)) || { echo "usage: $0 BINARY..." >&2; exit 2; }

for bin in "$@"; do
  ldd "$bin" | awk '/=> \// { print $3 } /^\t\// { print $1 }'
done | sort -u | while read -r lib; do
  # Debian's merged /usr: ldd may name /lib/... while dpkg knows /usr/lib/..., or the reverse.
  for path in "$lib" "$(readlink -f "$lib")" "/usr$lib" "${lib#/usr}"; do
    if owner="$(dpkg -S "$path" 2>/dev/null)"; then
      printf '%s\n' "${owner%%: *}" | tr ',' '\n' | sed 's/^ *//; s/:.*$//'
      break
    fi
  done
done | sort -u
