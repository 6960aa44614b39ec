"""Floor contacts against MuJoCo and closed forms: the load sharing of a box
on four spheres, the stick–slip threshold on a tilted plane (tan θ = μ), and
the velocity after a drop impact.

Twin: the default engine's contacts (velocity-level, Coulomb friction,
restitution zero) at dt = 2 ms, the default step. MuJoCo: the same bodies,
`cone="elliptic"`, `noslip_iterations="30"` (so that a sticking contact does
not creep, as its soft friction otherwise does), RK4 at 0.5 ms. A tilted plane
is the level floor under gravity tilted by θ about y, in both simulators.
"""
import math

import numpy as np

from .common import Result, body_axes, box_link_urdf, run_engine

G = 9.81
# the box: 2 kg, 0.4 × 0.2 m, on spheres of 2 cm radius at (±0.15, ±0.08) m
BOX_KG = 2.0
BOX_INERTIA = (0.0083, 0.0283, 0.0333)
FEET = [(sx * 0.15, sy * 0.08) for sx in (1, -1) for sy in (1, -1)]
FOOT_R = 0.02
SPHERE_R = 0.05


def box_urdf(com_x: float) -> str:
    spheres = "".join(
        f'<collision><origin xyz="{x} {y} 0"/><geometry><sphere radius="{FOOT_R}"/></geometry>'
        "</collision>" for x, y in FEET)
    return (f'<robot name="box">{box_link_urdf("base", BOX_KG, BOX_INERTIA, com=(com_x, 0, 0), collisions=spheres)}'
            "</robot>")


def box_xml(com_x: float, mu: float, gravity) -> str:
    spheres = "".join(f'<geom type="sphere" size="{FOOT_R}" pos="{x} {y} 0" friction="{mu} 0 0"/>'
                      for x, y in FEET)
    return f"""<mujoco><option timestep="0.0005" integrator="RK4" cone="elliptic"
      noslip_iterations="30" gravity="{gravity[0]} {gravity[1]} {gravity[2]}"/>
    <worldbody><geom type="plane" size="5 5 0.1" friction="{mu} 0 0"/>
    <body name="box" pos="0 0 {FOOT_R}"><freejoint/>
      <inertial pos="{com_x} 0 0" mass="{BOX_KG}" diaginertia="{BOX_INERTIA[0]} {BOX_INERTIA[1]} {BOX_INERTIA[2]}"/>
      {spheres}</body></worldbody></mujoco>"""


def rest(z_m, v=(0, 0, 0), w=(0, 0, 0)):
    return {"base_pos_m": [0, 0, z_m], "base_quat_wxyz": [1, 0, 0, 0], "q": [], "qd": [],
            "v_base_mps": list(v), "w_base_radps": list(w)}


def twin(ctx, tmp, name, urdf, mu, gravity, state, duration_s, sample_s=0.01, dt_s=0.002):
    path = tmp / f"{name}.urdf"
    path.write_text(urdf)
    return run_engine(ctx, {
        "robot": str(path), "task": "simulate", "floor": True, "friction": mu,
        "gravity_mps2": list(gravity), "dt_s": dt_s, "steps": round(duration_s / dt_s),
        "sample_every": round(sample_s / dt_s), "states": [state]})["samples"]


def mujoco_samples(xml, duration_s, sample_s=0.01, init=None):
    import mujoco

    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    if init:
        init(d)
    every = round(sample_s / m.opt.timestep)
    out = []
    for i in range(1, round(duration_s / m.opt.timestep) + 1):
        mujoco.mj_step(m, d)
        if i % every == 0:
            forces = []
            for c in range(d.ncon):
                f = np.zeros(6)
                mujoco.mj_contactForce(m, d, c, f)
                forces.append((d.contact[c].pos.copy(), f[0]))  # normal force
            out.append({"t": d.time, "qpos": d.qpos.copy(), "qvel": d.qvel.copy(), "forces": forces})
    return out


def load_sharing(ctx, tmp):
    """Box on four spheres, CoM 5 cm ahead of the middle: the front pair
    carries (x_c + 0.15) / 0.3 = 2/3 of the weight (moments about the rear
    pair; the two spheres of a pair share equally by symmetry)."""
    com_x = 0.05
    exact = (com_x + 0.15) / 0.30
    samples = twin(ctx, tmp, "box", box_urdf(com_x), 0.8, (0, 0, -G), rest(FOOT_R), 1.0)
    last = [s for s in samples if s["t_s"] >= 0.8]
    force = np.mean([s["contacts"][0]["force_n"][2] for s in last])
    cop_x = np.mean([s["contacts"][0]["point_m"][0] for s in last])
    twin_front = (cop_x + 0.15) / 0.30
    ref = mujoco_samples(box_xml(com_x, 0.8, (0, 0, -G)), 1.0)
    ref_last = [s for s in ref if s["t"] >= 0.8]
    front = np.mean([sum(f for p, f in s["forces"] if p[0] > 0) for s in ref_last])
    total = np.mean([sum(f for _, f in s["forces"]) for s in ref_last])
    why = "statics of a rigid body on its supports: the step's impulses / dt at rest"
    return [
        Result("contacts: box on four spheres", "total normal force at rest, N", force,
               BOX_KG * G, 1e-6, "Newton: the floor carries the weight exactly at rest; " + why),
        Result("contacts: box on four spheres", "front pair's share of the weight (closed form 2/3)",
               twin_front, exact, 1e-4, "moments about the rear pair; " + why),
        Result("contacts: box on four spheres", "front pair's share of the weight, against MuJoCo",
               twin_front, front / total, 1e-3,
               "MuJoCo's soft contacts settle to the rigid statics within 0.1 %"),
    ]


def tilted_plane(ctx, tmp):
    """Box on four spheres, μ = 0.5 (θ_c = atan μ = 26.57°): at 10°, 2° and
    0.5° below θ_c it sticks; at 0.5° and 2° above it slides with
    a = g (sin θ − μ cos θ)."""
    mu = 0.5
    theta_c = math.atan(mu)
    results = []
    # θ_c − 2° and − 0.5° once showed the box creeping at 3–7 mm/s (an
    # approximate friction projection made Gauss–Seidel cycle; docs/validation.md)
    for label, below_deg in (("stick", 10), ("stick", 2), ("stick", 0.5), ("slide", -0.5), ("slide", -2)):
        theta = theta_c - math.radians(below_deg)
        gravity = (G * math.sin(theta), 0.0, -G * math.cos(theta))
        samples = twin(ctx, tmp, "box", box_urdf(0.0), mu, gravity, rest(FOOT_R), 1.0)
        ref = mujoco_samples(box_xml(0.0, mu, gravity), 1.0)
        t = np.array([s["t_s"] for s in samples])
        x = np.array([s["base_pos_m"][0] for s in samples])
        t_ref = np.array([s["t"] for s in ref])
        x_ref = np.array([s["qpos"][0] for s in ref])
        if label == "stick":
            results.append(Result(
                "contacts: tilted plane", f"θ = θ_c − {below_deg}° = {math.degrees(theta):.2f}°: "
                "slip over 1 s, m (relative to 1 µm)", x[-1], 0.0, 1.0,
                "sticks: less than 1 µm in 1 s (rigid Coulomb contact: none)", scale=1e-6))
            results.append(Result(
                "contacts: tilted plane", f"MuJoCo's slip over 1 s at θ_c − {below_deg}°, m "
                "(relative to 1 mm)", x_ref[-1], 0.0, 1.0, "the oracle sticks (noslip)", scale=1e-3))
        else:
            exact = G * (math.sin(theta) - mu * math.cos(theta))
            fit = lambda tt, xx: 2 * np.polyfit(tt[tt >= 0.3], xx[tt >= 0.3], 2)[0]
            results.append(Result(
                "contacts: tilted plane", f"θ = θ_c + {-below_deg}° = {math.degrees(theta):.2f}°: sliding "
                "acceleration, m/s² (closed form g (sin θ − μ cos θ))", fit(t, x), exact, 0.01,
                "1 %: Coulomb sliding in the velocity-level solve; fitted over 0.3–1 s"))
            results.append(Result(
                "contacts: tilted plane", f"sliding acceleration at θ_c + {-below_deg}° against MuJoCo's, m/s²",
                fit(t, x), fit(t_ref, x_ref), 0.01, "1 %, as against the closed form"))
    return results


def drop_impact(ctx, tmp):
    """A 1 kg solid sphere (r = 5 cm) dropped from 0.25 m above the floor at
    1 m/s sideways, μ = 1: the impact is inelastic (restitution zero, v_z = 0
    after it), and its friction impulse (≤ μ m |v_z| = 2.2 N s, more than the
    2/7 m v_x needed) brings it to rolling: v_x = 5/7 m/s, ω_y = v_x / r."""
    r = SPHERE_R
    inertia = 0.4 * r * r
    ball = f'<collision><geometry><sphere radius="{r}"/></geometry></collision>'
    urdf = f'<robot name="ball">{box_link_urdf("base", 1.0, (inertia,) * 3, collisions=ball)}</robot>'
    z0 = r + 0.25
    samples = twin(ctx, tmp, "ball", urdf, 1.0, (0, 0, -G), rest(z0, v=(1.0, 0, 0)), 0.5)
    # MuJoCo's contact is soft: at its default stiffness (solref 0.02) the ball
    # sinks 6 mm into the floor during the impact and leaves at 0.689 m/s; it
    # tends to the rigid 5/7 as the contact stiffens (0.7116 at 0.002 s, 0.7138
    # at 0.0004 s), so the oracle uses the stiffest its step allows
    xml = f"""<mujoco><option timestep="0.0001" integrator="RK4" cone="elliptic"
      noslip_iterations="30"/>
    <default><geom solref="0.0004 1"/></default>
    <worldbody><geom type="plane" size="5 5 0.1" friction="1 0 0"/>
    <body name="ball" pos="0 0 {z0}"><freejoint/>
      <inertial pos="0 0 0" mass="1" diaginertia="{inertia} {inertia} {inertia}"/>
      <geom type="sphere" size="{r}" friction="1 0 0"/></body></worldbody></mujoco>"""

    def init(d):
        d.qvel[0] = 1.0

    ref = mujoco_samples(xml, 0.5, init=init)
    after = samples[-1]
    v = after["v_base_mps"]
    w_body = body_axes(after["base_quat_wxyz"], after["w_base_radps"])
    v_impact = math.sqrt(2 * G * 0.25)
    why = "rigid inelastic impact with friction: one step's impulse in the twin"
    return [
        Result("contacts: drop impact", "v_x after the impact (t = 0.5 s), m/s (closed form 5/7)",
               v[0], 5 / 7, 0.005, "0.5 %: " + why),
        Result("contacts: drop impact", "v_z after the impact, m/s (relative to the impact speed 2.2 m/s)",
               v[2], 0.0, 0.005, "0.5 % of the impact speed: restitution zero", scale=v_impact),
        Result("contacts: drop impact", "ω_y after the impact, rad/s (rolling: v_x / r)",
               w_body[1], v[0] / r, 0.005, "0.5 %: rolling without slip after the impact"),
        Result("contacts: drop impact", "v_x after the impact against MuJoCo's, m/s",
               v[0], ref[-1]["qvel"][0], 0.005,
               "0.5 %: MuJoCo's stiffest contact is still soft (0.07 % from 5/7)"),
    ]


def run(ctx):
    import pathlib
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        return load_sharing(ctx, tmp) + tilted_plane(ctx, tmp) + drop_impact(ctx, tmp)
