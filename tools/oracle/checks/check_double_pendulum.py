"""A double pendulum under gravity, against MuJoCo: two 1 kg links 0.5 m
long (centre of mass at their middle, inertia of a thin rod, m L²/12 about x
and y, 1e-4 kg m² about z), hinged about y, released at rest from
q = (1.2, 0.5) rad. Compared over 1 s: both joint angles.

Twin: the default engine on a welded base, dt = 2 ms (the default step) and
0.5 ms. MuJoCo: two hinge joints, RK4 at 0.05 ms (converged).
"""
import numpy as np

from .common import Result, box_link_urdf, run_engine

L = 0.5
M = 1.0
ROD = M * L * L / 12
Q0 = (1.2, 0.5)
DURATION_S = 1.0
SAMPLE_S = 0.01


def urdf() -> str:
    links = (box_link_urdf("base", 1.0, (0.01, 0.01, 0.01))
             + box_link_urdf("upper", M, (ROD, ROD, 1e-4), com=(0.0, 0.0, -L / 2))
             + box_link_urdf("lower", M, (ROD, ROD, 1e-4), com=(0.0, 0.0, -L / 2)))
    joints = (
        '<joint name="shoulder" type="continuous"><parent link="base"/><child link="upper"/>'
        '<origin xyz="0 0 0"/><axis xyz="0 1 0"/></joint>'
        f'<joint name="elbow" type="continuous"><parent link="upper"/><child link="lower"/>'
        f'<origin xyz="0 0 {-L}"/><axis xyz="0 1 0"/></joint>')
    return f'<robot name="double_pendulum">{links}{joints}</robot>'


def mujoco_run():
    import mujoco

    xml = f"""<mujoco><option timestep="0.00005" integrator="RK4" gravity="0 0 -9.81"/>
    <worldbody><body name="upper"><joint name="shoulder" axis="0 1 0"/>
      <inertial pos="0 0 {-L / 2}" mass="{M}" diaginertia="{ROD} {ROD} 1e-4"/>
      <body name="lower" pos="0 0 {-L}"><joint name="elbow" axis="0 1 0"/>
        <inertial pos="0 0 {-L / 2}" mass="{M}" diaginertia="{ROD} {ROD} 1e-4"/>
      </body></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qpos[:] = Q0
    every = round(SAMPLE_S / m.opt.timestep)
    out = [np.array(Q0)]
    for i in range(1, round(DURATION_S / m.opt.timestep) + 1):
        mujoco.mj_step(m, d)
        if i % every == 0:
            out.append(d.qpos.copy())
    return np.array(out)


def run(ctx):
    import pathlib
    import tempfile

    ref = mujoco_run()
    results = []
    errors = {}
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "pendulum.urdf"
        path.write_text(urdf())
        for dt_s, tol in ((0.002, 0.01), (0.0005, 0.0025)):
            answer = run_engine(ctx, {
                "robot": str(path), "task": "simulate", "fixed_base": True,
                "gravity_mps2": [0, 0, -9.81], "dt_s": dt_s,
                "steps": round(DURATION_S / dt_s), "sample_every": round(SAMPLE_S / dt_s),
                "states": [{"base_pos_m": [0, 0, 0], "base_quat_wxyz": [1, 0, 0, 0],
                            "q": list(Q0), "qd": [0, 0], "v_base_mps": [0, 0, 0],
                            "w_base_radps": [0, 0, 0]}],
            })
            assert answer["joints"] == ["shoulder", "elbow"], answer["joints"]
            q = np.array([s["q"] for s in answer["samples"]])
            diff = np.abs(q - ref)
            k, j = np.unravel_index(int(np.argmax(diff)), diff.shape)
            scale = np.abs(ref).max()
            errors[dt_s] = diff.max() / scale
            results.append(Result(
                "double pendulum",
                f"dt {dt_s * 1e3:g} ms: {answer['joints'][j]} angle at the worst sample "
                f"(t = {k * SAMPLE_S:.2f} s), rad, relative to max |q|",
                q[k, j], ref[k, j], tol,
                "first-order scheme (semi-implicit Euler): "
                f"{tol * 100:g} % at {dt_s * 1e3:g} ms, shrinking as dt (measured 0.59 % at 2 ms, 0.15 % at 0.5 ms)",
                scale=scale,
            ))
    results.append(Result(
        "double pendulum", "convergence: error at 2 ms / error at 0.5 ms (first order: 4)",
        errors[0.002] / errors[0.0005], 4.0, 0.25,
        "the twin's error must shrink as dt (order 1) towards MuJoCo's converged solution",
    ))
    return results
