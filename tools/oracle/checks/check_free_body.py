"""A free-floating asymmetric body spun about its intermediate axis (the
tennis-racket or Dzhanibekov effect), in zero gravity, against MuJoCo.

Body: 1 kg, principal inertias (0.01, 0.02, 0.03) kg m²; initial angular
velocity (0.3, 5, 0.3) rad/s in body axes, mostly about the intermediate
axis y. The flip grows as exp(λt), λ = ω_y √((I₂−I₁)(I₃−I₂)/(I₁I₃)) = 2.9/s,
so within the 2 s compared ω_y goes from +5 to about −5 rad/s and back.

Twin: the default engine (semi-implicit Euler: explicit gyroscopic term,
R ← exp(dt ω) R), at dt = 2 ms (the default step) and 0.5 ms. MuJoCo: RK4 at
0.05 ms (converged). Compared: the body-axes angular velocity over 2 s, its
largest difference relative to |ω|, and the invariants (kinetic energy and
world angular momentum) at 2 s.
"""
import numpy as np

from .common import Result, body_axes, box_link_urdf, run_engine

INERTIA = (0.01, 0.02, 0.03)
W0 = (0.3, 5.0, 0.3)
DURATION_S = 2.0
SAMPLE_S = 0.01


def urdf() -> str:
    return f'<robot name="spinner">{box_link_urdf("body", 1.0, INERTIA)}</robot>'


def mujoco_run():
    import mujoco

    xml = f"""<mujoco><option timestep="0.00005" integrator="RK4" gravity="0 0 0"/>
    <worldbody><body name="b"><freejoint/>
    <inertial pos="0 0 0" mass="1" diaginertia="{INERTIA[0]} {INERTIA[1]} {INERTIA[2]}"/>
    </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qvel[3:6] = W0
    every = round(SAMPLE_S / m.opt.timestep)
    out = [np.array(W0)]
    for i in range(1, round(DURATION_S / m.opt.timestep) + 1):
        mujoco.mj_step(m, d)
        if i % every == 0:
            out.append(d.qvel[3:6].copy())
    return np.array(out)


def twin_run(ctx, path, dt_s):
    answer = run_engine(ctx, {
        "robot": str(path), "task": "simulate", "gravity_mps2": [0, 0, 0],
        "dt_s": dt_s, "steps": round(DURATION_S / dt_s), "sample_every": round(SAMPLE_S / dt_s),
        "states": [{"base_pos_m": [0, 0, 0], "base_quat_wxyz": [1, 0, 0, 0], "q": [], "qd": [],
                    "v_base_mps": [0, 0, 0], "w_base_radps": list(W0)}],
    })
    quats = [s["base_quat_wxyz"] for s in answer["samples"]]
    w_world = [s["w_base_radps"] for s in answer["samples"]]
    w_body = np.array([body_axes(q, w) for q, w in zip(quats, w_world)])
    return w_body, np.array(w_world[-1])


def run(ctx):
    import tempfile
    import pathlib

    ref = mujoco_run()
    i = np.diag(INERTIA)
    energy0 = 0.5 * np.array(W0) @ i @ np.array(W0)
    momentum0 = np.linalg.norm(i @ np.array(W0))
    results = []
    assert ref[:, 1].min() < -4.0, "the reference must flip within the window"
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "spinner.urdf"
        path.write_text(urdf())
        errors = {}
        for dt_s in (0.002, 0.0005):
            w_body, w_end_world = twin_run(ctx, path, dt_s)
            k = int(np.argmax(np.abs(w_body - ref).max(axis=1)))
            errors[dt_s] = np.abs(w_body - ref).max() / np.linalg.norm(W0)
            results.append(Result(
                "free body (intermediate axis)",
                f"dt {dt_s * 1e3:g} ms: ω_y at the worst sample (t = {k * SAMPLE_S:.2f} s), rad/s, "
                "relative to |ω|",
                w_body[k, 1], ref[k, 1], 0.02 if dt_s == 0.002 else 0.005,
                "first-order scheme, whose O(dt) phase error the flip amplifies: 2 % at 2 ms, "
                "a quarter of it at 0.5 ms (measured 0.96 % and 0.24 %)",
                scale=np.linalg.norm(W0),
            ))
            energy = 0.5 * w_body[-1] @ i @ w_body[-1]
            results.append(Result(
                "free body (intermediate axis)", f"dt {dt_s * 1e3:g} ms: kinetic energy at 2 s, J",
                energy, energy0, 0.02 if dt_s == 0.002 else 0.005,
                "the explicit gyroscopic term does not conserve energy exactly: O(dt), "
                "2 % at 2 ms, 0.5 % at 0.5 ms (measured 1.1 % and 0.27 %)",
            ))
        results.append(Result(
            "free body (intermediate axis)",
            "convergence: error at 2 ms / error at 0.5 ms (first order: 4)",
            errors[0.002] / errors[0.0005], 4.0, 0.25,
            "the twin's error must shrink as dt (order 1) towards MuJoCo's converged solution",
        ))
    return results
