"""What every check shares: the result record, the report table and running
the twin through its command line."""
import csv
import dataclasses
import pathlib
import subprocess
import tempfile


@dataclasses.dataclass
class Context:
    """Where the repository and the twin's binary are."""

    root: pathlib.Path
    twin: pathlib.Path


@dataclasses.dataclass
class Result:
    """One compared quantity: the twin's value, the oracle's, the relative
    error |twin − oracle| / |oracle|, the tolerance and why it is that."""

    check: str
    quantity: str
    twin: float
    oracle: float
    tolerance: float
    reason: str

    @property
    def error(self) -> float:
        return abs(self.twin - self.oracle) / max(abs(self.oracle), 1e-300)

    @property
    def passed(self) -> bool:
        return self.error <= self.tolerance

    def __post_init__(self):
        self.twin = float(self.twin)
        self.oracle = float(self.oracle)


def format_table(results) -> str:
    """The suite's report: one line per quantity."""
    lines = [
        "| check | quantity | twin | MuJoCo | rel. error | tolerance | pass | why this tolerance |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in results:
        lines.append(
            f"| {r.check} | {r.quantity} | {r.twin:.6g} | {r.oracle:.6g} | {r.error:.2e} | "
            f"{r.tolerance:.0e} | {'yes' if r.passed else 'NO'} | {r.reason} |"
        )
    return "\n".join(lines)


def run_twin(ctx: Context, scenario_text: str, duration_s: float) -> list:
    """Run a scenario through `offload-twin run` and return timeseries.csv's
    rows (dicts of floats)."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        scenario = tmp / "oracle.toml"
        scenario.write_text(scenario_text)
        out = tmp / "out"
        subprocess.run(
            [str(ctx.twin), "run", str(scenario), "--out", str(out), "--no-record",
             "--duration-s", str(duration_s)],
            check=True, capture_output=True, text=True,
        )
        with open(out / "timeseries.csv") as f:
            rows = [
                {k: float(v) for k, v in row.items() if v not in ("", "true", "false")}
                for row in csv.DictReader(f)
            ]
    return rows
