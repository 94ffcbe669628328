#!/usr/bin/env bash
# Compares the CSVs of two graspd binaries byte for byte: the headless fig12 run (--physics none:
# the hand follows the plan) of every built-in object, the same physical (FIG12_PHYSICAL=1), and
# the physical lift of sphere, box and bottle for seeds 1-3 (the bit-identity
# set of a restructuring that must not change results). Each pair is run side by side from the
# repository root (the assets resolve) and compared with cmp; the summaries are compared too,
# but for the wall-time stage means ("stage_mean_us"), which no two runs share.
#   bash scripts/compare_runs.sh BEFORE_BIN AFTER_BIN [OUT_DIR]
# Environment: OBJECTS (default: every built-in object), LIFT_OBJECTS (sphere box bottle; empty:
# none), SEEDS (1 2 3), FIG12_PHYSICAL (0), JOBS (parallel runs, default 2).
# Prints one line per pair and a tally; exits 1 when a pair differs.
set -euo pipefail
cd "$(dirname "$0")/.."
BEFORE="${1:?usage: compare_runs.sh BEFORE_BIN AFTER_BIN [OUT_DIR]}"
AFTER="${2:?usage: compare_runs.sh BEFORE_BIN AFTER_BIN [OUT_DIR]}"
OUT="${3:-$(mktemp -d /tmp/graspd-compare.XXXXXX)}"
OBJECTS="${OBJECTS:-$(python3 -c 'import json; print(" ".join(o["name"] for o in json.load(open("assets/objects/objects.json"))))')}"
LIFT_OBJECTS="${LIFT_OBJECTS-sphere box bottle}"
SEEDS="${SEEDS:-1 2 3}"
JOBS="${JOBS:-2}"
mkdir -p "$OUT/before" "$OUT/after"

runs=()
for o in $OBJECTS; do runs+=("fig12_${o}|--scenario fig12 --physics none --object $o"); done
if [[ "${FIG12_PHYSICAL:-0}" == 1 ]]; then
  for o in $OBJECTS; do runs+=("fig12_ode_${o}|--scenario fig12 --physics ode --object $o"); done
fi
for o in $LIFT_OBJECTS; do
  for s in $SEEDS; do runs+=("lift_${o}_seed${s}|--scenario lift --object $o --seed $s"); done
done

run_one() {  # NAME ARGS...: both binaries, CSV and summary each
  local name="$1"; shift
  "$BEFORE" run "$@" --csv "$OUT/before/$name.csv" --summary "$OUT/before/$name.json" >"$OUT/before/$name.out" 2>&1
  "$AFTER" run "$@" --csv "$OUT/after/$name.csv" --summary "$OUT/after/$name.json" >"$OUT/after/$name.out" 2>&1
}
export -f run_one
export BEFORE AFTER OUT
printf '%s\n' "${runs[@]}" | nice -n 10 xargs -P "$JOBS" -I{} bash -c 'entry="{}"; run_one "${entry%%|*}" ${entry#*|}'

strip_wall() { python3 -c '
import json, sys
def drop(x):
    if isinstance(x, dict): return {k: drop(v) for k, v in x.items() if k != "stage_mean_us"}
    if isinstance(x, list): return [drop(v) for v in x]
    return x
print(json.dumps(drop(json.load(open(sys.argv[1]))), sort_keys=True))' "$1"; }

same=0 differ=0
for entry in "${runs[@]}"; do
  name="${entry%%|*}"
  if cmp -s "$OUT/before/$name.csv" "$OUT/after/$name.csv"; then csv=equal; else csv=DIFFER; fi
  if [[ "$(strip_wall "$OUT/before/$name.json")" == "$(strip_wall "$OUT/after/$name.json")" ]]; then sum=equal; else sum=DIFFER; fi
  rows=$(($(wc -l <"$OUT/after/$name.csv") - 1))
  printf '%-24s csv %-6s (%s rows)  summary %s\n' "$name" "$csv" "$rows" "$sum"
  if [[ "$csv" == equal && "$sum" == equal ]]; then same=$((same + 1)); else differ=$((differ + 1)); fi
done
echo "compare_runs: $same equal, $differ differ (files in $OUT)"
((differ == 0))
