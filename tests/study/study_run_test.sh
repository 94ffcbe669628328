#!/usr/bin/env bash
# graspd study end to end on a quick study (tests/study/data/hold_small.yaml, 8 runs): a run
# writes one row per run; a rerun skips what is done; an interrupted run resumes to the same
# table; shards merged by collect equal the whole run; a crash and a timeout are rows with
# their error; the report is written. Usage: GRASPD_BIN=build/server/graspd study_run_test.sh
set -euo pipefail
graspd=${GRASPD_BIN:?set GRASPD_BIN to the graspd binary}
here=$(cd "$(dirname "$0")" && pwd)
study=$here/data/hold_small.yaml
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
rows() { tail -n +2 "$1/results.csv" | wc -l; }
# The values of column $2 of $1/results.csv (the columns up to `error` hold no commas).
column() { awk -F, -v name="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i; next } { print $c }' "$1/results.csv"; }
# The table without its last column (wall_s): what must be equal between two runs of a study.
table() { sed -E 's/,[^,]*$//' "$1/results.csv"; }

echo "== a full run"
"$graspd" study run "$study" --out "$T/full" --jobs 2 2> "$T/full.err" || fail "study run exited $? : $(cat "$T/full.err")"
[[ $(rows "$T/full") == 8 ]] || fail "expected 8 rows, got $(rows "$T/full")"
[[ $(column "$T/full" status | sort -u) == ok ]] || fail "not every run is ok: $(column "$T/full" status | sort | uniq -c)"
grep -q '8/8 (100.0%)' "$T/full.err" || fail "no final progress line: $(cat "$T/full.err")"
grep -q 'runs/s, ETA' "$T/full.err" || fail "the progress line has no rate and ETA"
[[ -s $T/full/summary.csv && -s $T/full/summary.json && -s $T/full/study.json && -s $T/full/study.yaml ]] || fail "summaries missing"
[[ $(tail -n +2 "$T/full/summary.csv" | wc -l) == 4 ]] || fail "expected 4 groups (2 rates x 2 latencies) in summary.csv"
[[ $(ls "$T/full/runs/"*.trace.csv | wc -l) == 4 ]] || fail "expected traces of the 4 seed-1 runs"
head -1 "$T/full/runs/"*.trace.csv | grep -q '^t,eps_grasp,eps_contact' || fail "a trace lacks eps_grasp, eps_contact"
ls "$T/full/runs/" | grep -qv -E '^r[0-9a-f]{16}\.(json|trace\.csv)$' && fail "scratch files left in runs/: $(ls "$T/full/runs")"

echo "== a rerun skips what is done"
"$graspd" study run "$study" --out "$T/full" --jobs 2 2> "$T/rerun.err"
grep -q '8 done before, 0 to run' "$T/rerun.err" || fail "the rerun ran again: $(cat "$T/rerun.err")"

echo "== deterministic per seed: a second run in another folder gives the same table"
"$graspd" study run "$study" --out "$T/again" --jobs 1 2> /dev/null
diff <(table "$T/full") <(table "$T/again") || fail "two runs of the study differ"

echo "== shards, merged by collect, equal the whole run"
for i in 0 1 2; do "$graspd" study run "$study" --out "$T/shard$i" --shard "$i/3" --jobs 2 2> /dev/null; done
[[ $(( $(rows "$T/shard0") + $(rows "$T/shard1") + $(rows "$T/shard2") )) == 8 ]] || fail "shards do not partition the runs"
"$graspd" study collect "$T/shard0" "$T/shard1" "$T/shard2" --out "$T/merged" 2> "$T/collect.err"
diff <(table "$T/full") <(table "$T/merged") || fail "the merged shards differ from the whole run"
grep -q 'collected 8 runs (0 failed)' "$T/collect.err" || fail "collect: $(cat "$T/collect.err")"

echo "== an interrupted run resumes and finishes only the rest"
"$graspd" study run "$study" --out "$T/int" --jobs 1 2> "$T/int1.err" &
pid=$!
for _ in $(seq 600); do
  (( $(ls "$T/int/runs/" 2> /dev/null | grep -c -E '^r[0-9a-f]{16}\.json$') >= 3 )) && break
  sleep 0.1
done
kill -INT "$pid"
status=0
wait "$pid" || status=$?
[[ $status == 130 ]] || fail "interrupted study exited $status, expected 130: $(cat "$T/int1.err")"
done_before=$(rows "$T/int")
(( done_before >= 3 && done_before < 8 )) || fail "expected 3..7 runs done at the interruption, got $done_before"
[[ $(column "$T/int" status | sort -u) == ok ]] || fail "the interruption was recorded as a failure"
"$graspd" study run "$study" --out "$T/int" --jobs 2 2> "$T/int2.err"
grep -q "$done_before done before, $((8 - done_before)) to run" "$T/int2.err" || fail "resume: $(cat "$T/int2.err")"
diff <(table "$T/full") <(table "$T/int") || fail "the resumed study differs from the whole run"

echo "== a crash is a row with its signal"
status=0
"$graspd" study run "$study" --out "$T/crash" --graspd "$here/data/crash.sh" --jobs 2 2> "$T/crash.err" || status=$?
[[ $status == 1 ]] || fail "a study with crashed runs exited $status, expected 1"
[[ $(rows "$T/crash") == 8 && $(column "$T/crash" status | sort -u) == crash ]] || fail "crash rows: $(cat "$T/crash/results.csv")"
grep -q 'killed by signal 11' "$T/crash/results.csv" || fail "the crash row does not name the signal"
grep -q '8 failed' "$T/crash.err" || fail "the progress line does not count failures"
"$graspd" study run "$study" --out "$T/crash" --jobs 2 --retry-failed 2> "$T/retry.err"
grep -q '0 done before, 8 to run' "$T/retry.err" || fail "--retry-failed: $(cat "$T/retry.err")"
diff <(table "$T/full") <(table "$T/crash") || fail "the retried study differs from the whole run"

echo "== a timeout is a row, and the study goes on"
start=$SECONDS
status=0
"$graspd" study run "$study" --out "$T/hang" --graspd "$here/data/hang.sh" --timeout 1 --shard 0/8 --jobs 2 2> /dev/null || status=$?
[[ $status == 1 ]] || fail "a study with timed out runs exited $status"
(( SECONDS - start < 30 )) || fail "the timeout did not stop the runs"
[[ $(column "$T/hang" status | sort -u) == timeout ]] || fail "timeout rows: $(cat "$T/hang/results.csv")"

echo "== a bad study file is refused with its problem"
printf 'name: bad\ngrid: {vision.rate: [1]}\n' > "$T/bad.yaml"
status=0
"$graspd" study run "$T/bad.yaml" --out "$T/bad" 2> "$T/bad.err" || status=$?
[[ $status != 0 ]] && grep -q "unknown parameter 'vision.rate'" "$T/bad.err" || fail "bad file: $(cat "$T/bad.err")"

echo "== the report"
"$graspd" study report "$T/full" > /dev/null
for f in report.html heatmap.svg traces.svg distribution_0.svg; do [[ -s $T/full/report/$f ]] || fail "report: no $f"; done
grep -q 'data-figure="heatmap"' "$T/full/report/report.html" || fail "the report has no heat map"
if command -v rsvg-convert > /dev/null; then
  [[ $(head -c 8 "$T/full/report/heatmap.png" | od -An -c | tr -d ' ') == '211PNG\r\n032\n' ]] || fail "heatmap.png is not a PNG"
fi
echo "PASS"
