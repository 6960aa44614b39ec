#!/usr/bin/env python3
"""Compare an imported scenario's walk with MuJoCo's, seed by seed, from the same start.

    python3 tools/compare_import.py --scenario out/g1.toml --binary target/release/offload-twin \
        --urdf g1.urdf --deploy deploy.yaml --policy policy.onnx --seeds 8 --json out/g1-compare.json

Runs tools/mujoco_reference.py (the oracle; same URDF, ONNX and deploy.yaml
conventions), takes the perturbed initial joint positions it drew for each seed,
runs `offload-twin run SCENARIO` from exactly those positions (`--set
robot.initial_joint_pos_rad.J=...`), and reports each simulator's mean forward
velocity over the second half of the run with a 95 % Student-t interval over the
seeds, and their ratio. Extra arguments after `--` go to the MuJoCo harness.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from mujoco_reference import t_quantile_975  # noqa: E402


def interval(values):
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, float("nan"), float("nan")
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return mean, t_quantile_975(n - 1) * sd / math.sqrt(n), sd


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", required=True)
    p.add_argument("--binary", default="target/release/offload-twin")
    p.add_argument("--urdf", required=True)
    p.add_argument("--deploy", required=True)
    p.add_argument("--policy", required=True)
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--duration-s", type=float, default=20.0)
    p.add_argument("--vx", type=float, default=0.5)
    p.add_argument("--mujoco-dt-s", type=float, default=0.001)
    p.add_argument("--json", default=None)
    p.add_argument("--mujoco-json", default=None,
                   help="reuse the MuJoCo side of an earlier --json output (its seeds and starts) "
                        "instead of running MuJoCo again")
    p.add_argument("twin_set", nargs="*", help="extra --set PATH=VALUE for the twin")
    args = p.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        if args.mujoco_json:
            with open(args.mujoco_json) as f:
                ref = json.load(f)["mujoco"]
        else:
            ref_json = os.path.join(tmp, "mujoco.json")
            cmd = [sys.executable, os.path.join(HERE, "mujoco_reference.py"), "--urdf", args.urdf,
                   "--deploy", args.deploy, "--policy", args.policy, "--seeds", str(args.seeds),
                   "--duration-s", str(args.duration_s), "--vx", str(args.vx),
                   "--dt-s", str(args.mujoco_dt_s), "--json", ref_json]
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            with open(ref_json) as f:
                ref = json.load(f)
        twin = []
        for r in ref["per_seed"]:
            out = os.path.join(tmp, f"twin-{r['seed']}")
            sets = []
            for j, q in r["initial_joint_pos_rad"].items():
                sets += ["--set", f"robot.initial_joint_pos_rad.{j}={q!r}"]
            for s in args.twin_set:
                sets += ["--set", s]
            run = subprocess.run([args.binary, "run", args.scenario, "--no-record", "--out", out,
                                  "--duration-s", str(args.duration_s), "--set", f"sim.seed={r['seed']}",
                                  "--set", f"command.schedule[0].vx_mps={args.vx}"] + sets,
                                 capture_output=True, text=True)
            if run.returncode != 0:
                print(run.stdout, run.stderr, file=sys.stderr)
                raise SystemExit(f"the twin failed on seed {r['seed']}")
            with open(os.path.join(out, "summary.json")) as f:
                s = json.load(f)
            twin.append({"seed": r["seed"], "forward_velocity_mean_mps": s["forward_velocity_mean_mps"],
                         "fell": s["fell"]})
            print(f"seed {r['seed']}: MuJoCo {r['mean_forward_velocity_mps']:.4f} m/s"
                  f" (fell {r['fell_at_s']}), twin {s['forward_velocity_mean_mps']:.4f} m/s (fell {s['fell']})",
                  flush=True)
    mj = [r["mean_forward_velocity_mps"] for r in ref["per_seed"] if r["fell_at_s"] is None]
    tw = [t["forward_velocity_mean_mps"] for t in twin if not t["fell"]]
    m_mean, m_half, m_sd = interval(mj)
    t_mean, t_half, t_sd = interval(tw)
    ratio = t_mean / m_mean
    falls = (len(ref["per_seed"]) - len(mj), len(twin) - len(tw))
    print(f"MuJoCo: {m_mean:.4f} ± {m_half:.4f} m/s (95 %, {len(mj)} seeds, sd {m_sd:.4f}); "
          f"twin: {t_mean:.4f} ± {t_half:.4f} m/s ({len(tw)} seeds, sd {t_sd:.4f}); "
          f"twin / MuJoCo = {ratio:.4f} ({100 * (ratio - 1):+.1f} %)")
    if any(falls):
        # a fall is a result, not noise: the means above leave those seeds out
        print(f"FELL: MuJoCo {falls[0]} of {len(ref['per_seed'])} seeds, twin {falls[1]} of "
              f"{len(twin)} seeds; the means above are over the seeds that did not fall")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"mujoco": ref, "twin": twin, "mujoco_mean_mps": m_mean, "mujoco_ci95_mps": m_half,
                       "twin_mean_mps": t_mean, "twin_ci95_mps": t_half, "ratio": ratio,
                       "twin_falls": len(twin) - len(tw), "mujoco_falls": len(ref["per_seed"]) - len(mj)},
                      f, indent=1)


if __name__ == "__main__":
    main()
