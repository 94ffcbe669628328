#!/usr/bin/env bash
# Runs a libFuzzer target of tests/fuzz for a given time, on its corpus in tests/fuzz/<target>/.
#   scripts/fuzz.sh TARGET SECONDS     TARGET: command_parser http_request urdf hand_json mesh mesh_geometry, or all
# Builds the targets with Debian's clang (ASan + UBSan + libFuzzer) in $FUZZ_BUILD_DIR
# (default build-fuzz), installing clang and its runtime first when they are missing (root only).
# New inputs go to $FUZZ_BUILD_DIR/corpus/<target> (not into the repository); a crash, a leak or a
# timeout leaves its input in $FUZZ_BUILD_DIR/artifacts/ and fails the run: copy it into
# tests/fuzz/<target>/ once fixed, where fuzz_replay_test replays it in every build.
set -euo pipefail
cd "$(dirname "$0")/.."

target="${1:?usage: scripts/fuzz.sh TARGET|all SECONDS}"
seconds="${2:?usage: scripts/fuzz.sh TARGET|all SECONDS}"
all_targets=(command_parser http_request urdf hand_json mesh mesh_geometry)
if [[ "$target" == all ]]; then targets=("${all_targets[@]}"); else targets=("$target"); fi
for t in "${targets[@]}"; do
  [[ " ${all_targets[*]} " == *" $t "* ]] || { echo "fuzz: unknown target '$t' (${all_targets[*]}, all)" >&2; exit 2; }
done
[[ "$seconds" =~ ^[0-9]+$ && "$seconds" -ge 1 ]] || { echo "fuzz: SECONDS must be a positive integer" >&2; exit 2; }

BUILD="${FUZZ_BUILD_DIR:-build-fuzz}"
fuzzer_runtime() { ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a 2>/dev/null | head -1; }
if ! command -v clang++ >/dev/null || [[ -z "$(fuzzer_runtime)" ]]; then
  if [[ $(id -u) -ne 0 ]]; then echo "fuzz: needs clang and libclang-rt-14-dev (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; fi
  echo "fuzz: installing clang and libclang-rt-14-dev"
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends clang libclang-rt-14-dev >/dev/null \
    || { apt-get update >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends clang libclang-rt-14-dev >/dev/null; }
fi

flags="-fsanitize=address,undefined -fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
if [[ ! -f "$BUILD/CMakeCache.txt" ]]; then
  CC=clang CXX=clang++ cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRASPD_FUZZ=ON \
    -DGRASPD_BUILD_TESTS=OFF -DGRASPD_BUILD_BENCH=OFF "${launcher[@]}" \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
else
  cmake "$BUILD" >/dev/null  # a target added since the last configure (make knows no rule for it otherwise)
fi
nice cmake --build "$BUILD" -j2 --target "${targets[@]/#/fuzz_}"

status=0
for t in "${targets[@]}"; do
  corpus="$BUILD/corpus/$t" artifacts="$BUILD/artifacts"
  mkdir -p "$corpus" "$artifacts"
  log="$BUILD/fuzz_$t.log"
  echo "fuzz: $t for $seconds s (log $log)"
  # -rss_limit_mb: a target that grows beyond 2 GiB is a finding; -timeout: one input over 10 s is one.
  if ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1 \
     LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp" \
     nice "$BUILD/tests/fuzz/fuzz_$t" "$corpus" "tests/fuzz/$t" -max_total_time="$seconds" -timeout=10 \
       -rss_limit_mb=2048 -max_len=65536 -artifact_prefix="$artifacts/$t-" -print_final_stats=1 >"$log" 2>&1; then
    runs=$(grep -o 'Done [0-9]* runs' "$log" | tail -1 || true)
    echo "fuzz: $t: ok, ${runs:-no summary} ($(grep -o 'cov: [0-9]*' "$log" | tail -1 || true))"
  else
    status=1
    echo "fuzz: $t: FAILED (finding in $artifacts):" >&2
    grep -E 'ERROR|SUMMARY|fuzz finding|Test unit written' "$log" | head -20 >&2 || tail -30 "$log" >&2
  fi
done
exit $status
