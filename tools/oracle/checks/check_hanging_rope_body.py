"""The hanging rope body: a 12 kg box on the rig's constant-force rope,
released 0.15 m off the vertical under a fixed guide exit, against a MuJoCo
free body pulled by a constant-tension spatial tendon through the exit.

Twin: `tests/fixtures/hanging_box.urdf` tied at its centre of mass, every rig
imperfection off but the rope geometry, the spring force equal to its weight,
the default step (2 ms), with the elastic and with the inextensible rope.
MuJoCo: the same body and inertia, a `motor` on the tendon with ctrl = −F,
RK4 at 0.1 ms (converged: halving it moves no figure below in its 6th digit).
Compared over 10 s: the period of the swing (mean of the x zero crossings'
spacing) and the peak horizontal rope force F_r in each half swing.
"""
import math

import numpy as np

from .common import Result, run_twin

MASS_KG = 12.0
INERTIA = (0.13, 0.2, 0.25)
G = 9.81
FORCE_N = MASS_KG * G
HEIGHT_M = 1.9
OFFSET_M = 0.15
Z0_M = 1.0
DURATION_S = 10.0


# Both simulators' series are sampled at the twin's default output rate
# (250 Hz, `output.sample_rate_hz`), at the same instants.
SAMPLE_S = 0.004


def twin_scenario(ctx, elastic: bool) -> str:
    urdf = ctx.root / "tests" / "fixtures" / "hanging_box.urdf"
    return f"""
[environment]
mode = "rig"
target_gravity_mps2 = 1.62
[robot]
urdf = "{urdf}"
initial_base_height_m = {Z0_M}
attachment_link = "base"
attachment_offset_m = [0.0, 0.0, 0.0]
[rig.spring]
total_force_n = {FORCE_N}
[rig.mount]
mount_height_m = {HEIGHT_M}
[rig.gantry]
mode = "fixed"
initial_offset_m = [{-OFFSET_M}, 0.0]
[rig.switches]
spring_shortfall = true
spring_trend = false
spring_hysteresis = false
guide_friction = false
rope_elasticity = {"true" if elastic else "false"}
gantry_lag = true
operator_noise = false
parasitic_mass = false
off_vertical = true
legs_feel_earth_gravity = true
[controller]
kind = "hold"
[sim]
dt_s = 0.002
[output]
sample_rate_hz = {1.0 / SAMPLE_S}
"""


def mujoco_run(sample_s: float):
    import mujoco

    exit_m = (-OFFSET_M, 0.0, Z0_M + HEIGHT_M)
    xml = f"""
<mujoco>
  <option timestep="0.0001" integrator="RK4" gravity="0 0 {-G}"/>
  <worldbody>
    <site name="exit" pos="{exit_m[0]} {exit_m[1]} {exit_m[2]}"/>
    <body name="box" pos="0 0 {Z0_M}">
      <freejoint/>
      <inertial pos="0 0 0" mass="{MASS_KG}" diaginertia="{INERTIA[0]} {INERTIA[1]} {INERTIA[2]}"/>
      <site name="tie" pos="0 0 0"/>
    </body>
  </worldbody>
  <tendon><spatial name="rope"><site site="exit"/><site site="tie"/></spatial></tendon>
  <actuator><motor tendon="rope" gear="1"/></actuator>
</mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.ctrl[0] = -FORCE_N
    per_sample = round(sample_s / model.opt.timestep)
    t, x, fr = [], [], []
    for i in range(1, round(DURATION_S / model.opt.timestep) + 1):
        mujoco.mj_step(model, data)
        if i % per_sample == 0:
            p = data.xpos[1]
            d = np.array(exit_m) - p
            t.append(data.time)
            x.append(p[0])
            fr.append(FORCE_N * math.hypot(d[0], d[1]) / np.linalg.norm(d))
    return np.array(t), np.array(x), np.array(fr)


def period_s(t, x) -> float:
    """Twice the mean spacing of the zero crossings of x − mean(x)."""
    y = x - (x.min() + x.max()) / 2
    crossings = [
        t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])
        for k in range(len(y) - 1)
        if y[k] == 0 or y[k] * y[k + 1] < 0
    ]
    return 2 * (crossings[-1] - crossings[0]) / (len(crossings) - 1)


def half_swing_peaks(t, f, window_s):
    n = round(DURATION_S / window_s)
    return [f[(t > k * window_s) & (t <= (k + 1) * window_s)].max() for k in range(n)]


def run(ctx):
    results = []
    t_ref, x_ref, fr_ref = mujoco_run(SAMPLE_S)
    rho0 = math.hypot(OFFSET_M, HEIGHT_M)
    window_s = math.pi * math.sqrt(rho0 / G)
    ref_period = period_s(t_ref, x_ref)
    ref_peaks = half_swing_peaks(t_ref, fr_ref, window_s)
    for elastic in (True, False):
        rope = "elastic rope" if elastic else "inextensible rope"
        rows = run_twin(ctx, twin_scenario(ctx, elastic), DURATION_S)
        t = np.array([r["t_s"] for r in rows])
        x = np.array([r["base_x_m"] for r in rows])
        fr = np.array([r["radial_error_n"] for r in rows])
        results.append(Result(
            "hanging rope body", f"{rope}: swing period, s", period_s(t, x), ref_period, 1e-3,
            "0.1 %: the swing is resolved by 1400 steps a period; symplectic Euler's "
            "period error is O((ω dt)²) ≈ 1e-5",
        ))
        peaks = half_swing_peaks(t, fr, window_s)
        worst = max(range(len(peaks)), key=lambda k: abs(peaks[k] - ref_peaks[k]) / ref_peaks[k])
        results.append(Result(
            "hanging rope body", f"{rope}: peak F_r, worst of {len(peaks)} half swings "
            f"(#{worst}), N", peaks[worst], ref_peaks[worst], 0.02,
            "2 % (issue 14): both sample F_r every 4 ms at a step's start, at the same "
            "instants; the peak between samples differs by up to 0.1 %",
        ))
    return results
