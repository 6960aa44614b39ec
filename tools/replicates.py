#!/usr/bin/env python3
"""Replicate runs of one scenario, with means and 95 % intervals.

The walk is chaotic (~1 % from run to run), so one run is not a result.
Replicate k (k = 0 .. N-1) runs the scenario with `sim.seed = k` (the rig's
random draws: the operator's push noise) and the robot started
`k * 0.25 mm` higher than the built-in start height (0.30303 m for magnecko:
the default pose's height + 1 mm), which makes ideal runs differ too (an ideal
run draws nothing from the seed). Prints, for every summary figure asked for,
the mean, the Student-t 95 % interval of the mean and the min/max.

  tools/replicates.py --bin target/debug/offload-twin scenarios/magnecko-earth-walk-efficient.toml -n 8
  tools/replicates.py ... --set controller.walk.gait_period_s=0.5 --json out.json
"""
import argparse, json, math, os, statistics, subprocess, tempfile
from concurrent.futures import ThreadPoolExecutor

# two-sided 95 % Student t quantiles, by degrees of freedom
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
       9: 2.262, 10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131,
       19: 2.093, 24: 2.064, 29: 2.045}
START_M = 0.30303
STEP_M = 0.00025
FIELDS = ["settled_mean_power_w", "settled_velocity_error_mean_mps",
          "settled_velocity_error_std_mps", "mean_power_w"]


def t95(df):
    keys = sorted(k for k in T95 if k <= df)
    return T95[keys[-1]] if keys else float("nan")


def run(args, k):
    with tempfile.TemporaryDirectory() as out:
        cmd = [args.bin, "run", args.scenario, "--out", out, "--no-record",
               "--set", "output.timeseries=false", "--set", f"sim.seed={k}",
               "--set", f"robot.initial_base_height_m={START_M + k * STEP_M:.5f}"]
        for s in args.set:
            cmd += ["--set", s]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"replicate {k} failed: {r.stderr}")
        return json.load(open(os.path.join(out, "summary.json")))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario")
    ap.add_argument("-n", type=int, default=8)
    ap.add_argument("--bin", default="target/debug/offload-twin")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--field", action="append", default=[])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json")
    args = ap.parse_args()
    with ThreadPoolExecutor(args.jobs) as pool:
        sums = list(pool.map(lambda k: run(args, k), range(args.n)))
    fell = sum(1 for s in sums if s["fell"] or s["blow_up"])
    print(f"{args.scenario} {' '.join(args.set)}: {args.n} replicates, {fell} fell")
    result = {"scenario": args.scenario, "set": args.set, "n": args.n, "fell": fell, "figures": {}}
    for f in args.field or FIELDS:
        v = [s[f] for s in sums if s.get(f) is not None]
        if not v:
            continue
        m = statistics.fmean(v)
        half = t95(len(v) - 1) * statistics.stdev(v) / math.sqrt(len(v)) if len(v) > 1 else float("nan")
        result["figures"][f] = {"mean": m, "ci95": half, "min": min(v), "max": max(v), "values": v}
        print(f"  {f:34s} {m:10.4f} ± {half:.4f} (95 %)   [{min(v):.4f}, {max(v):.4f}]")
    if args.json:
        json.dump(result, open(args.json, "w"), indent=1)


if __name__ == "__main__":
    main()
