"""Mass matrix and bias forces of two robots against MuJoCo's, at random
states of a floating base: the built-in robot (exported to URDF by
`offload-twin robot magnecko --export-urdf`) and Unitree Go1 (third-party,
from the example-robot-data wheel, 12 joints and 44 fixed rotor/camera/IMU
links).

Both simulators load the same file. The check first writes a copy in which
nothing needs repair, so that neither side changes an inertial: visuals,
collisions and `<dynamics>` removed (they do not enter H or C), every
massless link given 1 g with a 1e-7 kg m² isotropic inertia, every inertia
that is not physically valid (Go1's base: all six entries 1e-6) replaced by
its diagonal. The twin must then report no repair. MuJoCo's compiler is told
to fuse nothing (`fusestatic="false"`), take no inertia from geometry, balance
no inertia; the root body gets a free joint. Total masses are compared with
the file's sum.

Coordinates: MuJoCo's free joint has (velocity of the body origin in world
axes, angular velocity in body axes); the twin's base has both in world axes.
With u_twin = T v_mj, T = diag(I, R, P) (R the base's rotation, P the joint
order), H_mj = Tᵀ H_twin T and C_mj = Tᵀ C_twin (Ṫ v_mj = Ṙ ω_body = ω × ω = 0).
"""
import math
import re
import subprocess
import tempfile
import pathlib

import numpy as np

from .common import Result, public_robot, run_engine

STATES = 6
SEED = 14
TOLERANCE = 1e-8
WHY = ("1e-8 (issue 14): both evaluate the same closed expressions in double "
       "precision; only summation order differs")


def sanitized(urdf_text: str) -> tuple[str, float]:
    """The copy both simulators load (see the module doc), and its total mass."""
    text = re.sub(r"<visual\b.*?</visual>", "", urdf_text, flags=re.S)
    text = re.sub(r"<collision\b.*?</collision>", "", text, flags=re.S)
    text = re.sub(r"<dynamics\b[^>]*/>", "", text)
    total = 0.0

    def fix(m):
        nonlocal total
        block = m.group(0)
        mass = float(re.search(r'<mass\s+value="([^"]+)"', block).group(1))
        a = {k: float(v) for k, v in re.findall(r'\b(i[xyz]{2})="([^"]+)"', block)}
        full = np.array([[a["ixx"], a["ixy"], a["ixz"]],
                         [a["ixy"], a["iyy"], a["iyz"]],
                         [a["ixz"], a["iyz"], a["izz"]]])
        eig = np.linalg.eigvalsh(full)
        valid = eig.min() > 0 and all(
            eig[i] + eig[j] >= eig[k] for i, j, k in ((0, 1, 2), (1, 2, 0), (0, 2, 1)))
        if mass <= 0:
            mass, full = 1e-3, np.eye(3) * 1e-7
        elif not valid:
            full = np.diag(np.maximum(np.diag(full), 1e-9))
        total += mass
        origin = re.search(r"<origin[^>]*/>", block)
        origin = origin.group(0) if origin else ""
        e = [repr(float(full[i, j])) for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))]
        return (f'<inertial>{origin}<mass value="{float(mass)!r}"/><inertia ixx="{e[0]}" '
                f'ixy="{e[1]}" ixz="{e[2]}" iyy="{e[3]}" iyz="{e[4]}" izz="{e[5]}"/></inertial>')

    text = re.sub(r"<inertial>.*?</inertial>", fix, text, flags=re.S)
    # links with no <inertial> at all: 1 g, as for massless ones
    def add_inertial(m):
        nonlocal total
        total += 1e-3
        return (f'{m.group(1)}<inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" '
                f'ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>')
    text = re.sub(r'(<link\s+name="[^"]+"\s*>)\s*</link>', add_inertial, text)
    text = re.sub(r'<link\s+name="([^"]+)"\s*/>',
                  lambda m: add_inertial(re.match(r"(.*)", f'<link name="{m.group(1)}">')),
                  text)
    return text, total


def mujoco_model(urdf_text: str):
    import mujoco

    i = urdf_text.index(">", urdf_text.index("<robot")) + 1
    text = (urdf_text[:i] + '<mujoco><compiler fusestatic="false" discardvisual="true" '
            'balanceinertia="false" inertiafromgeom="false" autolimits="true"/></mujoco>'
            + urdf_text[i:])
    spec = mujoco.MjSpec.from_string(text)
    spec.worldbody.first_body().add_freejoint()
    return spec.compile()


def worst_entry(twin, oracle):
    """(error relative to max |oracle|, twin's entry, oracle's entry, max |oracle|)
    at the entry where they differ most."""
    twin, oracle = np.ravel(twin), np.ravel(oracle)
    k = int(np.argmax(np.abs(twin - oracle)))
    scale = float(np.abs(oracle).max())
    return (abs(twin[k] - oracle[k]) / scale, float(twin[k]), float(oracle[k]), scale)


def random_states(rng, joint_limits):
    states = []
    for _ in range(STATES):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        q = [rng.uniform(lo, hi) if lo is not None else rng.uniform(-math.pi, math.pi)
             for lo, hi in joint_limits]
        states.append({
            "base_pos_m": list(rng.uniform(-1, 1, 3)),
            "base_quat_wxyz": list(quat),
            "q": q,
            "v_base_mps": list(rng.normal(size=3)),
            "w_base_radps": list(rng.normal(size=3) * 2),
            "qd": list(rng.normal(size=len(q)) * 3),
        })
    return states


def compare(ctx, label, urdf_path: pathlib.Path):
    import mujoco

    text, file_mass = sanitized(urdf_path.read_text())
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        clean = pathlib.Path(tmp) / "clean.urdf"
        clean.write_text(text)
        model = mujoco_model(text)
        probe = run_engine(ctx, {"robot": str(clean), "task": "terms",
                                 "gravity_mps2": [0, 0, -9.81], "states": []})
        joints = probe["joints"]
        if probe["repairs"]:
            raise AssertionError(f"{label}: the twin repaired the clean copy: {probe['repairs']}")
        mj_joint = [model.joint(name) for name in joints]
        limits = [(float(j.range[0]), float(j.range[1])) if model.jnt_limited[j.id]
                  else (None, None) for j in mj_joint]
        states = random_states(np.random.default_rng(SEED), limits)
        answer = run_engine(ctx, {"robot": str(clean), "task": "terms",
                                  "gravity_mps2": [0, 0, -9.81], "states": states})
    results.append(Result(f"dynamics terms, {label}", "total mass, kg",
                          answer["total_mass_kg"], file_mass, 1e-12,
                          "1e-12: the same numbers summed"))
    results.append(Result(f"dynamics terms, {label}", "MuJoCo's total mass against the file's, kg",
                          float(model.body_mass.sum()), file_mass, 1e-12,
                          "1e-12: nothing fused or re-inertia'd"))
    data = mujoco.MjData(model)
    model.opt.gravity[:] = (0, 0, -9.81)
    n = model.nv
    worst_h = worst_c = (-1.0, 0.0, 0.0, 1.0)  # (error, twin, MuJoCo, scale) of the worst entry
    for state, terms in zip(states, answer["terms"]):
        assert terms["n"] == n, f"{label}: twin has {terms['n']} dofs, MuJoCo {n}"
        h_twin = np.array(terms["H"]).reshape(n, n)
        c_twin = np.array(terms["C"])
        w, x, y, z = state["base_quat_wxyz"]
        data.qpos[:3] = state["base_pos_m"]
        data.qpos[3:7] = state["base_quat_wxyz"]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.array([w, x, y, z]))
        rot = rot.reshape(3, 3)
        data.qvel[:3] = state["v_base_mps"]
        data.qvel[3:6] = rot.T @ np.array(state["w_base_radps"])
        T = np.zeros((n, n))
        T[:3, :3] = np.eye(3)
        T[3:6, 3:6] = rot
        for k, j in enumerate(mj_joint):
            data.qpos[model.jnt_qposadr[j.id]] = state["q"][k]
            data.qvel[model.jnt_dofadr[j.id]] = state["qd"][k]
            T[6 + k, model.jnt_dofadr[j.id]] = 1.0
        mujoco.mj_forward(model, data)
        h_mj = np.zeros((n, n))
        mujoco.mj_fullM(model, data, h_mj)
        h_pred = T.T @ h_twin @ T
        c_pred = T.T @ c_twin
        worst_h = max(worst_h, worst_entry(h_pred, h_mj))
        worst_c = max(worst_c, worst_entry(c_pred, data.qfrc_bias))
    results.append(Result(f"dynamics terms, {label}",
                          f"mass matrix H ({n}×{n}), worst entry of {STATES} states, relative to max |H|",
                          worst_h[1], worst_h[2], TOLERANCE, WHY, scale=worst_h[3]))
    results.append(Result(f"dynamics terms, {label}",
                          f"bias C (Coriolis, gyroscopic, gravity), worst entry of {STATES} states, "
                          "relative to max |C|",
                          worst_c[1], worst_c[2], TOLERANCE, WHY, scale=worst_c[3]))
    return results


def run(ctx):
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        exported = pathlib.Path(tmp) / "magnecko.urdf"
        subprocess.run([str(ctx.twin), "robot", "magnecko", "--export-urdf", str(exported)],
                       check=True, capture_output=True, text=True)
        results += compare(ctx, "built-in robot (exported URDF)", exported)
    go1 = public_robot(ctx, "go1_description/urdf/go1.urdf")
    if go1 is None:
        print("dynamics terms, Go1: SKIPPED (target/test-robots not fetched: run cargo test first)")
    else:
        results += compare(ctx, "Unitree Go1 (example-robot-data)", go1)
    return results
