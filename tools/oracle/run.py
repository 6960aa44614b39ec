#!/usr/bin/env python3
"""offload-twin against MuJoCo: the oracle suite.

Runs every check in tools/oracle/checks/ (one module per check, each with a
`run(ctx) -> list[Result]` function), prints one table in a common format and
exits 1 when a check fails. A row marked as an open defect (a defect a check
found, not fixed yet, listed in docs/validation.md) is shown as failing
without failing the suite, and fails the suite once it passes, so that the
mark cannot outlive the defect. Without MuJoCo (`pip install mujoco`) it says so
and exits 0, so that CI without network passes.

    python3 tools/oracle/run.py [--twin PATH] [--only NAME] [--json FILE]

`--twin` is the offload-twin binary (default: target/release/offload-twin if
it exists, else target/debug/offload-twin). Add a check by dropping a
`check_<name>.py` into checks/ (see checks/common.py for `Result` and the
helpers to run the twin).
"""
import argparse
import importlib
import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--twin", help="offload-twin binary")
    parser.add_argument("--only", help="run only the check module of this name")
    parser.add_argument("--json", help="also write the results to this JSON file")
    args = parser.parse_args()
    try:
        import mujoco  # noqa: F401
    except ImportError:
        print("oracle suite SKIPPED: MuJoCo is not installed (pip install mujoco)")
        return 0
    from checks.common import Context, format_table

    twin = pathlib.Path(args.twin) if args.twin else None
    if twin is None:
        for profile in ("release", "debug"):
            candidate = ROOT / "target" / profile / "offload-twin"
            if candidate.exists():
                twin = candidate
                break
    if twin is None or not twin.exists():
        print("error: no offload-twin binary; build it (cargo build) or pass --twin", file=sys.stderr)
        return 2
    ctx = Context(root=ROOT, twin=twin)
    print(f"oracle suite: MuJoCo {mujoco.__version__}, twin {twin.relative_to(ROOT) if twin.is_relative_to(ROOT) else twin}")
    names = sorted(p.stem for p in (pathlib.Path(__file__).parent / "checks").glob("check_*.py"))
    if args.only:
        names = [n for n in names if n == args.only or n == f"check_{args.only}"]
    results = []
    for name in names:
        module = importlib.import_module(f"checks.{name}")
        results.extend(module.run(ctx))
    print(format_table(results))
    failed = [r for r in results if r.counts_as_failure]
    defects = [r for r in results if r.open_defect and not r.passed]
    passed = len(results) - len(failed) - len(defects)
    print(f"{passed} passed, {len(failed)} failed, {len(defects)} open defects (docs/validation.md)")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps([r.__dict__ for r in results], indent=2))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
