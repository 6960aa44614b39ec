#!/usr/bin/env python3
"""Black-box fuzzing of the offload-twin binary's commands (issue #17).

Generates hostile inputs of the kinds a user can give — `--set` overrides on
every key of the resolved scenarios for `check`, `run` and `calibrate`;
numbers for `errors`; CSV files and flags for `identify`; study files for
`sweep`; folders for `merge`; URDF files for `robot` — runs each with a time
limit and reports every panic (exit 101 or "panicked"), abort or signal, and
every input slower than the limit. Exit status 1 when any was found.

    python3 tools/fuzz_cli.py --bin target/release/offload-twin --cases 2000 --seed 7

Runs are short (`run --duration-s` at most 0.5 s, `--no-record`) so that the
time limit measures hangs and blow-ups, not legitimate work. Inputs that
failed are written to `--keep DIR` (default fuzz-findings/) as shell lines.
"""

import argparse
import json
import os
import random
import shlex
import subprocess
import sys
import tempfile
import tomllib

HOSTILE_NUMBERS = [
    "nan", "inf", "-inf", "-0.0", "0", "1e-320", "5e-324", "1e308", "-1e308",
    "1e400", "-1", "18446744073709551615", "9223372036854775807",
    "-9223372036854775808", "1e-300", "0.5", "2", "1000000", "3.14159",
    "1" + "0" * 400, "\"x\"", "[]", "[1, 2]", "{a = 1}", "true", "\"\"",
    "\"ü\u202e\"", "[nan, nan]", "[1e308, -1e308]",
]


def resolved_leaves(binary, scenario):
    out = subprocess.run([binary, "check", scenario], capture_output=True, text=True, timeout=30)
    doc = tomllib.loads(out.stdout)
    leaves = []

    def walk(v, p):
        if isinstance(v, dict):
            for k, x in v.items():
                walk(x, f"{p}.{k}" if p else k)
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for i, x in enumerate(v):
                walk(x, f"{p}[{i}]")
        else:
            leaves.append((p, v))

    walk(doc, "")
    return leaves


def near(rng, default):
    """A plausible value near a field's resolved default (runs that run)."""
    if isinstance(default, bool) or not isinstance(default, (int, float)):
        return None
    if isinstance(default, int):
        return str(max(0, int(default * rng.uniform(0.5, 2.0))))
    return repr(default * rng.uniform(0.5, 2.0))


def random_value(rng):
    r = rng.random()
    if r < 0.6:
        return rng.choice(HOSTILE_NUMBERS)
    if r < 0.8:
        return repr(rng.uniform(-1e3, 1e3))
    return str(rng.randint(-10, 10**6))


def case(rng, binary, leaves, tmp):
    kind = rng.choice(["check", "run", "calibrate", "errors", "identify", "sweep", "robot", "merge"])
    scenario = rng.choice(list(leaves))
    sets = []
    for _ in range(rng.randint(1, 3)):
        field, default = rng.choice(leaves[scenario])
        value = near(rng, default) if rng.random() < 0.5 else None
        sets += ["--set", f"{field}={value or random_value(rng)}"]
    if kind == "check":
        return [binary, "check", scenario] + sets
    if kind == "run":
        return [binary, "run", scenario, "--no-record", "--duration-s",
                rng.choice(["0.2", "0.5", "0", "-1", "nan", "1e300"]),
                "--out", os.path.join(tmp, "run")] + sets
    if kind == "calibrate":
        return [binary, "calibrate", "scenarios/paper-calibration.toml", "--json"] + sets
    if kind == "errors":
        return [binary, "errors", "--force-n", random_value(rng), "--height-m",
                random_value(rng), "--radius-m", random_value(rng)]
    if kind == "identify":
        path = os.path.join(tmp, f"id{rng.randrange(10**9)}.csv")
        header = rng.choice(["height_m,scale_n", "height_m,scale_n,direction",
                             "height_m,scale_n,weight_n", "x,y", ""])
        rows = []
        for _ in range(rng.choice([0, 1, 3, 20, 500])):
            rows.append(",".join(rng.choice(HOSTILE_NUMBERS[:20] + [repr(rng.uniform(0, 2))])
                                 for _ in range(header.count(",") + 1)))
        with open(path, "w") as f:
            f.write(header + "\n" + "\n".join(rows) + "\n")
        extra = []
        if rng.random() < 0.5:
            extra += ["--reference-height-m", random_value(rng)]
        if rng.random() < 0.5:
            extra += ["--robot-weight-n", random_value(rng)]
        return [binary, "identify", path] + extra
    if kind == "sweep":
        path = os.path.join(tmp, f"study{rng.randrange(10**9)}.toml")
        field = rng.choice(leaves[scenario])[0]
        axis = rng.choice([
            f'[[axis]]\npath = "{field}"\nvalues = [{random_value(rng)}, {random_value(rng)}]\n',
            f'[[axis]]\npath = "{field}"\nrange = {{ start = {random_value(rng)}, stop = {random_value(rng)}, count = {random_value(rng)} }}\n',
            f'[[axis]]\npath = "{field}"\nrange = {{ start = 0, stop = 1, step = {random_value(rng)} }}\n',
        ])
        with open(path, "w") as f:
            f.write(f'description = "fz"\nbase = "{os.path.abspath(scenario)}"\n'
                    f'set = ["sim.duration_s=0.2"]\n{axis}')
        return [binary, "sweep", path, "--quiet", "--out", os.path.join(tmp, "sweep"),
                "--jobs", rng.choice(["1", "2", "100000", "0"])]
    if kind == "merge":
        return [binary, "merge", os.path.join(tmp, "sweep"), tmp, "--out", os.path.join(tmp, "merged")]
    path = os.path.join(tmp, f"r{rng.randrange(10**9)}.urdf")
    n = rng.choice([1, 2, 5, 200])
    links = "".join(
        f'<link name="l{i}"><inertial><mass value="{random_value(rng).strip(chr(34))}"/>'
        f'<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        for i in range(n))
    joints = "".join(
        f'<joint name="j{i}" type="{rng.choice(["revolute", "prismatic", "fixed", "continuous", "bogus"])}">'
        f'<parent link="l{i - 1}"/><child link="l{i}"/><axis xyz="0 {random_value(rng).strip(chr(34))} 1"/>'
        f'<limit effort="{random_value(rng).strip(chr(34))}" velocity="1"/></joint>'
        for i in range(1, n))
    with open(path, "w") as f:
        f.write(f'<robot name="fz">{links}{joints}</robot>')
    return [binary, "robot", path] + (["--json"] if rng.random() < 0.5 else [])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="target/release/offload-twin")
    ap.add_argument("--cases", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit-s", type=float, default=5.0)
    ap.add_argument("--keep", default="fuzz-findings")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    scenarios = sorted(f"scenarios/{f}" for f in os.listdir("scenarios") if f.endswith(".toml"))
    leaves = {s: resolved_leaves(args.bin, s) for s in scenarios}
    findings = []
    slowest = (0.0, None)
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.cases):
            cmd = case(rng, args.bin, leaves, tmp)
            import time
            t0 = time.monotonic()
            try:
                out = subprocess.run(cmd, capture_output=True, text=True, timeout=args.time_limit_s)
                dt = time.monotonic() - t0
                bad = None
                if out.returncode == 101 or "panicked" in out.stderr:
                    bad = "panic"
                elif out.returncode < 0:
                    bad = f"signal {-out.returncode}"
                elif out.returncode not in (0, 1, 2):
                    bad = f"exit {out.returncode}"
            except subprocess.TimeoutExpired:
                dt = args.time_limit_s
                bad = f"slower than {args.time_limit_s} s"
                out = None
            if dt > slowest[0]:
                slowest = (dt, cmd)
            if bad:
                tail = (out.stderr.strip().splitlines() or [""])[-1][:300] if out else ""
                findings.append({"kind": bad, "cmd": shlex.join(cmd), "stderr": tail})
                print(f"[{i}] {bad}: {shlex.join(cmd)}\n    {tail}", flush=True)
    print(f"{args.cases} cases, {len(findings)} findings; slowest {slowest[0]:.2f} s: "
          f"{shlex.join(slowest[1]) if slowest[1] else '-'}")
    if findings:
        os.makedirs(args.keep, exist_ok=True)
        with open(os.path.join(args.keep, f"findings-{args.seed}.json"), "w") as f:
            json.dump(findings, f, indent=1)
    sys.exit(1 if findings else 0)


if __name__ == "__main__":
    main()
