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
    error |twin − oracle| / |oracle| (or / `scale`), the tolerance and why it
    is that."""

    check: str
    quantity: str
    twin: float
    oracle: float
    tolerance: float
    reason: str
    # what the difference is relative to (default |oracle|), e.g. max |H| for
    # an entry of a matrix
    scale: float = 0.0
    # a defect found by this check and not fixed yet (its issue stays open):
    # the row is reported as failing, but does not fail the suite; if it
    # passes, the suite fails until the mark is removed (strict)
    open_defect: str = ""

    @property
    def error(self) -> float:
        scale = self.scale if self.scale > 0 else abs(self.oracle)
        return abs(self.twin - self.oracle) / max(scale, 1e-300)

    @property
    def passed(self) -> bool:
        return self.error <= self.tolerance

    @property
    def status(self) -> str:
        if self.open_defect:
            return "NO (open defect)" if not self.passed else "PASSES: remove the open-defect mark"
        return "yes" if self.passed else "NO"

    @property
    def counts_as_failure(self) -> bool:
        """Fails the suite: a failing row, or a marked defect that now passes."""
        return self.passed == bool(self.open_defect)

    def __post_init__(self):
        self.twin = float(self.twin)
        self.oracle = float(self.oracle)
        self.scale = float(self.scale)


def format_table(results) -> str:
    """The suite's report: one line per quantity."""
    lines = [
        "| check | quantity | twin | MuJoCo | rel. error | tolerance | pass | why this tolerance |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in results:
        lines.append(
            f"| {r.check} | {r.quantity} | {r.twin:.6g} | {r.oracle:.6g} | {r.error:.2e} | "
            f"{r.tolerance:.0e} | {r.status} | {r.reason}"
            + (f" **Open defect:** {r.open_defect}" if r.open_defect else "") + " |"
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


def run_engine(ctx: Context, request: dict) -> dict:
    """Answer one request of the robot engine's oracle example
    (robot/examples/oracle.rs, built beside the twin by `cargo test`)."""
    import json

    exe = ctx.twin.parent / "examples" / "oracle"
    if not exe.exists():
        raise FileNotFoundError(
            f"{exe} not found: build it with `cargo build --workspace --examples` "
            "(cargo test --workspace builds it too)")
    out = subprocess.run([str(exe)], input=json.dumps(request), check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout)


def public_robot(ctx: Context, relative: str):
    """A URDF of the example-robot-data wheel that robot/tests/public_urdfs.rs
    fetches into target/test-robots (None when it is not there)."""
    path = (ctx.root / "target" / "test-robots" / "cmeel.prefix" / "share"
            / "example-robot-data" / "robots" / relative)
    return path if path.exists() else None


def box_link_urdf(name: str, mass_kg: float, inertia, com=(0.0, 0.0, 0.0),
                  collisions: str = "") -> str:
    """One `<link>` with the given inertial (diagonal inertia about the CoM)
    and collision elements."""
    ixx, iyy, izz = inertia
    return (f'<link name="{name}"><inertial><origin xyz="{com[0]!r} {com[1]!r} {com[2]!r}"/>'
            f'<mass value="{mass_kg!r}"/><inertia ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" '
            f'iyz="0" izz="{izz!r}"/></inertial>{collisions}</link>')


def body_axes(quat_wxyz, w_world):
    """An angular velocity in body axes, from world axes and the body's rotation."""
    import numpy as np

    w, x, y, z = quat_wxyz
    r = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
    return r.T @ np.asarray(w_world)
