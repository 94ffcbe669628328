#!/usr/bin/env python3
"""The physical lift (and track) over hands x objects x seeds: success, numerical faults, limit hits.

Runs `graspd run --scenario lift --config HAND --object O --seed S --summary F.json` for every pair,
at most --jobs processes at a time under `nice`, and prints one table per hand: per object the
successes, the runs the hand's feasibility check refused (with the reason), the numerical-fault
events, the limit-hit events (one event aggregates a second's hits of one dof and kind) and the
limit hits they count. `--track` adds the track scenario (the default hand, seeds 1-8).

  python3 scripts/lift_matrix.py --graspd build/server/graspd            # the whole matrix
  python3 scripts/lift_matrix.py --hands default --objects box --seeds 1-3

Run it from the repository root (the hand configurations are under tests/data/config).
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile

HANDS = {
    "default": "tests/data/config/default_hand_test_objects.json",
    "pinch2": "tests/data/config/pinch2.json",
    "quad3": "tests/data/config/quad3.json",
    "five_light": "tests/data/config/five_light.json",
}
OBJECTS = ["sphere", "box", "cylinder", "capsule", "ellipsoid", "bottle", "mug", "rock"]


def seeds_of(text):
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def run_one(graspd, scenario, hand, obj, seed, out_dir, extra, reuse):
    path = os.path.join(out_dir, f"{scenario}_{hand}_{obj}_{seed}.json")
    if not (reuse and os.path.exists(path)):
        cmd = ["nice", "-n", "10", graspd, "run", "--scenario", scenario, "--config", HANDS[hand], "--object", obj,
               "--seed", str(seed), "--summary", path + ".part"] + extra
        proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if not os.path.exists(path + ".part"):
            return {"error": proc.stderr.strip()[-300:] or f"exit {proc.returncode}"}
        os.replace(path + ".part", path)
    with open(path) as f:
        summary = json.load(f)
    events = summary.get("events", [])
    limit_events = [e for e in events if e["type"] == "limit_hit"]
    return {
        "success": bool(summary.get("success")),
        "refused": (summary.get("feasibility") or {}).get("feasible") is False,
        "reason": (summary.get("feasibility") or {}).get("reason", ""),
        "faults": sum(1 for e in events if e["type"] == "numerical_fault"),
        "limit_events": len(limit_events),
        # values[4] is the count of hits an aggregated event stands for (0 or 1 for the first).
        "limit_hits": sum(max(1, int(e["values"][4])) for e in limit_events),
        "lost": bool(summary.get("object_lost")),
        "phase": (summary.get("grasp") or {}).get("final_phase", ""),
        "criteria": (summary.get("grasp") or {}).get("criteria", {}),
    }


def table(title, results, hands, objects, seeds):
    print(f"\n## {title}")
    print(f"{'hand':<11} {'object':<10} {'success':>8} {'refused':>8} {'faults':>7} {'lim.ev':>7} {'lim.hits':>9} {'lost':>5}  notes")
    for hand in hands:
        ok_total = attempted_total = 0
        for obj in objects:
            rs = [results[(hand, obj, s)] for s in seeds]
            errors = [r["error"] for r in rs if "error" in r]
            rs = [r for r in rs if "error" not in r]
            refused = [r for r in rs if r["refused"]]
            tried = [r for r in rs if not r["refused"]]
            ok = sum(r["success"] for r in tried)
            ok_total += ok
            attempted_total += len(tried)
            failed = {}
            for r in tried:
                if not r["success"]:
                    key = ",".join(k for k, v in r["criteria"].items() if not v) or r["phase"] or "?"
                    failed[key] = failed.get(key, 0) + 1
            notes = "; ".join(f"{k} x{v}" for k, v in failed.items())
            if refused:
                notes = f"refused: {refused[0]['reason']}" + ("; " + notes if notes else "")
            if errors:
                notes += f" errors x{len(errors)}: {errors[0]}"
            print(f"{hand:<11} {obj:<10} {ok:>4}/{len(tried):<3} {len(refused):>8} {sum(r['faults'] for r in rs):>7} "
                  f"{sum(r['limit_events'] for r in rs):>7} {sum(r['limit_hits'] for r in rs):>9} "
                  f"{sum(r['lost'] for r in rs):>5}  {notes}")
        share = 100.0 * ok_total / attempted_total if attempted_total else 0.0
        print(f"{hand:<11} {'(all)':<10} {ok_total:>4}/{attempted_total:<3} {'':>8} {'':>7} {'':>7} {'':>9} {'':>5}  {share:.0f}% of attempted")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--graspd", default="build/server/graspd")
    ap.add_argument("--hands", default=",".join(HANDS))
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--seeds", default="1-12")
    ap.add_argument("--track", action="store_true", help="also track, the default hand, seeds 1-8")
    ap.add_argument("--no-lift", action="store_true")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], help="key=value passed to graspd run --set")
    ap.add_argument("--keep", help="folder for the summaries (default: a temporary one)")
    ap.add_argument("--reuse", action="store_true", help="take the summaries already in --keep instead of running them again")
    args = ap.parse_args()
    hands = args.hands.split(",")
    objects = args.objects.split(",")
    seeds = seeds_of(args.seeds)
    extra = [x for kv in args.set for x in ("--set", kv)]
    out_dir = args.keep or tempfile.mkdtemp(prefix="lift_matrix_")
    os.makedirs(out_dir, exist_ok=True)
    jobs = []
    if not args.no_lift:
        jobs += [("lift", h, o, s) for h in hands for o in objects for s in seeds]
    track_seeds = list(range(1, 9))
    if args.track:
        jobs += [("track", "default", o, s) for o in objects for s in track_seeds]
    results = {"lift": {}, "track": {}}
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = {pool.submit(run_one, args.graspd, sc, h, o, s, out_dir, extra, args.reuse): (sc, h, o, s) for sc, h, o, s in jobs}
        for f in concurrent.futures.as_completed(futures):
            sc, h, o, s = futures[f]
            results[sc][(h, o, s)] = f.result()
    if not args.no_lift:
        table(f"lift, seeds {args.seeds} ({args.graspd})", results["lift"], hands, objects, seeds)
    if args.track:
        table(f"track, default hand, seeds 1-8 ({args.graspd})", results["track"], ["default"], objects, track_seeds)
    print(f"\nsummaries in {out_dir}", file=sys.stderr)


if __name__ == "__main__":
    main()
