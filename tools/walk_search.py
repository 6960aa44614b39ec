#!/usr/bin/env python3
"""Local search for a power-efficient built-in walk at one gravity level.

Drives `offload-twin run` with `--set` overrides (the same path a user's
scenario takes), scores each candidate on replicate runs that differ only in
the start height (a chaotic walk: ~1 % spread), and keeps the candidate with
the least mean settled power that meets the walk criterion with a margin
(settled velocity error mean and spread both below --limit, on every
replicate). A (1+lambda) evolution strategy in the box of PARAMS, step size by
the 1/5 rule. Writes every evaluation as a JSON line to --log.

  tools/walk_search.py --bin target/debug/offload-twin --base scenarios/magnecko-earth-walk.toml \
      --gravity 9.81 --start '{"controller.walk.base_height_m": 0.4}' --iters 60 --log /tmp/earth.jsonl

This is how the presets in docs/controllers.md were found; the shipped
scenarios and the study files in scenarios/studies/ reproduce the results
without it.
"""
import argparse, json, math, os, random, subprocess, sys, tempfile
from concurrent.futures import ThreadPoolExecutor

# path: (lo, hi, log-scale)
PARAMS = {
    "controller.walk.gait_period_s": (0.15, 1.2, True),
    "controller.walk.duty_factor": (0.5, 0.7, False),
    "controller.walk.step_height_m": (0.008, 0.06, True),
    "controller.walk.base_height_m": (0.28, 0.47, False),
    "controller.walk.foot_reach": (0.4, 1.5, False),
    "controller.walk.high_gravity_reach": (0.4, 1.5, False),
    "controller.walk.high_gravity_duty_factor": (0.5, 0.7, False),
    "controller.walk.high_gravity_height_factor": (1.0, 1.6, False),
    "controller.walk.period_gravity_exponent": (0.0, 0.6, False),
    "controller.walk.velocity_gain_per_s": (0.5, 30.0, True),
    "controller.walk.placement_gain": (0.3, 2.0, True),
    "controller.walk.velocity_integral_gain_per_s": (0.2, 6.0, True),
    "controller.walk.stance_kd_nms_per_rad": (0.2, 8.0, True),
    "controller.walk.torque_weight": (0.1, 30.0, True),
    "controller.kp_nm_per_rad": (4.0, 40.0, True),
    "controller.kd_nms_per_rad": (0.1, 2.0, True),
}
START_HEIGHTS_M = [0.30303, 0.30353, 0.30403]


def to_unit(path, v):
    lo, hi, lg = PARAMS[path]
    return (math.log(v / lo) / math.log(hi / lo)) if lg else (v - lo) / (hi - lo)


def from_unit(path, u):
    lo, hi, lg = PARAMS[path]
    u = min(max(u, 0.0), 1.0)
    return lo * (hi / lo) ** u if lg else lo + u * (hi - lo)


def run_one(args, point, h0, base=None, gravity=None, extra=()):
    base = base or args.base
    gravity = gravity if gravity is not None else args.gravity
    with tempfile.TemporaryDirectory() as out:
        cmd = [args.bin, "run", base, "--out", out, "--no-record",
               "--set", "output.timeseries=false", "--set", f"sim.duration_s={args.duration}",
               "--set", f"robot.initial_base_height_m={h0}"]
        if gravity is not None:
            cmd += ["--set", f"environment.gravity_mps2={gravity}"]
        for k, v in {**args.fixed, **point}.items():
            cmd += ["--set", f"{k}={v}"]
        for kv in extra:
            cmd += ["--set", kv]
        r = subprocess.run(cmd, capture_output=True, text=True)
        try:
            s = json.load(open(os.path.join(out, "summary.json")))
        except Exception:
            return {"fell": True, "error": r.stderr[-300:]}
        return {"fell": s["fell"] or s["blow_up"] is not None,
                "p": s["settled_mean_power_w"], "err": s["settled_velocity_error_mean_mps"],
                "std": s["settled_velocity_error_std_mps"]}


def score_levels(args, pool, point):
    """All levels must pass; then the mean of power / the paper's figure."""
    jobs = [(lv, h) for lv in args.levels for h in START_HEIGHTS_M[: args.reps]]
    reps = list(pool.map(lambda j: run_one(args, point, j[1], j[0][0], j[0][1], j[0][3]), jobs))
    if any(r["fell"] or r.get("p") is None for r in reps):
        return 1e4, reps
    worst = max(max(r["err"], r["std"]) for r in reps)
    rel = sum(r["p"] / lv[2] for (lv, _), r in zip(jobs, reps)) / len(reps)
    penalty = 0.0 if worst < args.limit else 4000.0 * (worst - args.limit) + 5.0
    return rel + penalty, reps


def score(args, pool, point):
    if args.levels:
        return score_levels(args, pool, point)
    reps = list(pool.map(lambda h: run_one(args, point, h), START_HEIGHTS_M[: args.reps]))
    if any(r["fell"] or r.get("p") is None for r in reps):
        return 1e4, reps
    p = sum(r["p"] for r in reps) / len(reps)
    worst = max(max(r["err"], r["std"]) for r in reps)
    penalty = 0.0 if worst < args.limit else 4000.0 * (worst - args.limit) + 5.0
    return p + penalty, reps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/debug/offload-twin")
    ap.add_argument("--base")
    ap.add_argument("--levels", default="",
                    help="several levels at once: BASE:GRAVITY:PAPER_W[:PATH=V,PATH=V];... (all must pass)")
    ap.add_argument("--gravity", type=float)
    ap.add_argument("--start", default="{}")
    ap.add_argument("--fixed", default="{}")
    ap.add_argument("--free", default=",".join(p for p in PARAMS if "high_gravity" not in p),
                    help="comma-separated paths to vary (default: all but the high_gravity_ ones)")
    ap.add_argument("--iters", type=int, default=40)
    ap.add_argument("--lam", type=int, default=2)
    ap.add_argument("--sigma", type=float, default=0.15)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--limit", type=float, default=0.044)
    ap.add_argument("--duration", type=float, default=17.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--log", required=True)
    args = ap.parse_args()
    args.fixed = json.loads(args.fixed)
    # BASE:GRAVITY:PAPER_W[:k=v,k=v]
    args.levels = [(f[0], float(f[1]), float(f[2]), tuple(f[3].split(",")) if len(f) > 3 else ())
                   for f in (lv.split(":") for lv in args.levels.split(";") if lv)]
    free = [p for p in args.free.split(",") if p]
    start = json.loads(args.start)
    rng = random.Random(args.seed)
    pool = ThreadPoolExecutor(args.jobs)
    best = {p: start[p] for p in start if p in free}
    for p in free:
        best.setdefault(p, None)
    # parameters without a start value keep the scenario's default: leave them out until moved
    unit = {p: (to_unit(p, v) if v is not None else None) for p, v in best.items()}
    point = {p: round(from_unit(p, u), 5) for p, u in unit.items() if u is not None}
    f_best, reps = score(args, pool, point)
    log = open(args.log, "a")
    log.write(json.dumps({"it": 0, "f": f_best, "point": point, "reps": reps}) + "\n")
    log.flush()
    print(f"start f={f_best:.3f} {point}", flush=True)
    sigma = args.sigma
    defaults = {p: 0.5 for p in free}
    for it in range(1, args.iters + 1):
        improved = False
        for _ in range(args.lam):
            cand_u = {}
            for p in free:
                u = unit[p] if unit[p] is not None else None
                if u is None:
                    if rng.random() < 0.3:
                        u = defaults[p]
                    else:
                        continue
                cand_u[p] = min(max(u + rng.gauss(0, sigma), 0.0), 1.0) if rng.random() < 0.6 else u
            cand = {p: round(from_unit(p, u), 5) for p, u in cand_u.items()}
            f, reps = score(args, pool, cand)
            log.write(json.dumps({"it": it, "f": f, "point": cand, "reps": reps}) + "\n")
            log.flush()
            if f < f_best:
                f_best, point, improved = f, cand, True
                unit = {p: cand_u.get(p) for p in free}
                print(f"it {it} f={f:.3f} {cand} {[(round(r.get('p',0),2), round(r.get('err',0),4), round(r.get('std',0),4)) for r in reps]}", flush=True)
        sigma = min(0.4, sigma * 1.5) if improved else max(0.02, sigma * 0.85)
    print(json.dumps({"best_f": f_best, "best": point}))


if __name__ == "__main__":
    main()
