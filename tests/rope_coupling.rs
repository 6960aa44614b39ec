//! The rope coupling of rig and robot against closed forms and invariants
//! (docs/simulation.md, "The rope coupling"):
//!
//! - energy: a box hanging from the constant-force rope, released from a
//!   5 cm offset, keeps kinetic + gravitational + rope energy within 1 % of
//!   its oscillation energy over 30 s at the default step, with the elastic and
//!   with the inextensible rope;
//! - swing: the peak horizontal rope force F_r of a 0.15 m offset swing is
//!   within 2 % of an independent reference, a fine RK4 integration of a point
//!   mass on a constant-tension rope through the fixed guide exit, in every
//!   half swing over 10 s, with both rope models;
//! - stability: the hanging robot's rope tension, every imperfection on, has
//!   no period-2 content at any step accepted in mode rig.
//!
//! The conservative set-up: every rig imperfection off except the rope's
//! geometry (`off_vertical`, with `gantry_lag` on and the gantry fixed: the
//! exit stays where it starts), the spring force equal to the box's weight.

use nalgebra::{Point3, Vector3};
use offload_twin::scenario::Scenario;
use offload_twin::sim::{BlowUpLimits, CoupledSim, build_sim};

const G_MPS2: f64 = 9.81;
const BOX_KG: f64 = 12.0;
/// The fixture's principal inertia, kg·m².
const BOX_INERTIA_KGM2: [f64; 3] = [0.13, 0.2, 0.25];

/// The fixture box on the rig, tied at `tie_m` (box frame), the exit starting
/// `offset_m` to −x of the tie point.
fn hanging_box(elastic: bool, tie_m: [f64; 3], offset_m: f64) -> CoupledSim {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/hanging_box.urdf"
    );
    let text = format!(
        r#"
[environment]
mode = "rig"
target_gravity_mps2 = 1.62
[robot]
urdf = "{urdf}"
initial_base_height_m = 1.0
attachment_link = "base"
attachment_offset_m = [{}, {}, {}]
[rig.spring]
total_force_n = {}
[rig.gantry]
mode = "fixed"
initial_offset_m = [{}, 0.0]
[rig.switches]
spring_shortfall = true
spring_trend = false
spring_hysteresis = false
guide_friction = false
rope_elasticity = {elastic}
gantry_lag = true
operator_noise = false
parasitic_mass = false
off_vertical = true
legs_feel_earth_gravity = true
[controller]
kind = "hold"
"#,
        tie_m[0],
        tie_m[1],
        tie_m[2],
        BOX_KG * G_MPS2,
        -offset_m
    );
    let scenario = Scenario::from_str(&text, "hanging-box.toml", &[]).expect("valid scenario");
    CoupledSim::new(
        build_sim(&scenario).expect("builds"),
        BlowUpLimits::default(),
    )
    .expect("sim")
}

/// Kinetic energy of the box, J.
fn kinetic_j(sim: &CoupledSim) -> f64 {
    let w = sim.world();
    let (v, omega) = w.base_twist();
    let r = w.world_from_base().rotation.to_rotation_matrix();
    let inertia = r.matrix()
        * nalgebra::Matrix3::from_diagonal(&Vector3::from(BOX_INERTIA_KGM2))
        * r.matrix().transpose();
    0.5 * BOX_KG * v.norm_squared() + 0.5 * omega.dot(&(inertia * omega))
}

/// Kinetic + gravitational + rope energy, J: the constant pull F stores F·x
/// in the springs (x their extension), the elastic rope ½ k s² (s its
/// stretch); the 1 g numerical coil mass ½ m ẋ².
fn energy_j(sim: &CoupledSim) -> f64 {
    let link = sim.rig().expect("rig");
    let rig = &link.rig;
    let params = rig.params();
    let pose = sim.world().world_from_base();
    let p = (pose * Point3::from(link.attachment_in_link_m)).coords;
    let (rho_m, _) = rig.robot_side_rope(&p);
    let state = rig.spring_state();
    let l0 = rig.unstretched_rope_length_m();
    let stretch_m = params.guide.route_length_m - state.extension_m + rho_m - l0;
    let rope_j = if params.switches.rope_elasticity {
        0.5 * params.rope.ea_n / l0 * stretch_m.max(0.0).powi(2)
    } else {
        0.0
    };
    kinetic_j(sim)
        + BOX_KG * G_MPS2 * pose.translation.z
        + BOX_KG * G_MPS2 * state.extension_m
        + rope_j
        + 0.5 * rig.tensioner_mass_kg() * state.velocity_mps.powi(2)
}

#[test]
fn hanging_body_energy_is_conserved_with_both_rope_models() {
    for elastic in [true, false] {
        // tied 10 cm above the centre of mass: a swing with a little rocking
        let mut sim = hanging_box(elastic, [0.0, 0.0, 0.1], 0.05);
        let command = Scenario::builtin("magnecko-moon-rig-walk")
            .expect("builtin")
            .command
            .at(0.0);
        let e0 = energy_j(&sim);
        let (mut worst_j, mut peak_kinetic_j): (f64, f64) = (0.0, 0.0);
        while sim.time_s() < 30.0 - 1e-9 {
            sim.step_control(&command).expect("steps");
            worst_j = worst_j.max((energy_j(&sim) - e0).abs());
            peak_kinetic_j = peak_kinetic_j.max(kinetic_j(&sim));
        }
        eprintln!(
            "elastic {elastic}: largest energy error {worst_j:.6} J over 30 s, \
             oscillation energy (peak kinetic) {peak_kinetic_j:.5} J"
        );
        assert!(peak_kinetic_j > 0.05, "the box swings: {peak_kinetic_j} J");
        assert!(
            worst_j < 0.01 * peak_kinetic_j,
            "elastic {elastic}: energy error {worst_j} J vs 1 % of {peak_kinetic_j} J"
        );
    }
}

/// Horizontal rope force F r/ρ of a point mass on a rope of constant tension
/// F = m g through the fixed point `exit_m`, released at rest from `p0_m`:
/// ṗ = v, v̇ = −g ẑ + g (e − p)/|e − p|, integrated by classical RK4 with
/// h = 0.1 ms and sampled every `sample_s`.
fn constant_tension_reference(
    p0_m: Vector3<f64>,
    exit_m: Vector3<f64>,
    sample_s: f64,
    duration_s: f64,
) -> Vec<(f64, f64)> {
    let accel = |p: &Vector3<f64>| {
        let d = exit_m - p;
        d * (G_MPS2 / d.norm()) - Vector3::z() * G_MPS2
    };
    let h_s = 1e-4;
    let per_sample = (sample_s / h_s).round() as usize;
    let (mut p, mut v) = (p0_m, Vector3::zeros());
    let mut out = Vec::new();
    let steps = (duration_s / h_s).round() as usize;
    for i in 1..=steps {
        let (k1p, k1v) = (v, accel(&p));
        let (k2p, k2v) = (v + k1v * (h_s / 2.0), accel(&(p + k1p * (h_s / 2.0))));
        let (k3p, k3v) = (v + k2v * (h_s / 2.0), accel(&(p + k2p * (h_s / 2.0))));
        let (k4p, k4v) = (v + k3v * h_s, accel(&(p + k3p * h_s)));
        p += (k1p + k2p * 2.0 + k3p * 2.0 + k4p) * (h_s / 6.0);
        v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h_s / 6.0);
        if i % per_sample == 0 {
            let d = exit_m - p;
            out.push((i as f64 * h_s, BOX_KG * G_MPS2 * d.xy().norm() / d.norm()));
        }
    }
    out
}

/// Largest value of each `window_s` of a sampled series.
fn window_peaks(series: &[(f64, f64)], window_s: f64, duration_s: f64) -> Vec<f64> {
    let n = (duration_s / window_s).round() as usize;
    (0..n)
        .map(|k| {
            series
                .iter()
                .filter(|(t, _)| *t > k as f64 * window_s && *t <= (k + 1) as f64 * window_s)
                .map(|(_, f)| *f)
                .fold(0.0, f64::max)
        })
        .collect()
}

#[test]
fn offset_swing_peak_radial_force_matches_a_constant_tension_reference() {
    let (offset_m, duration_s) = (0.15, 10.0);
    for elastic in [true, false] {
        // tied at the centre of mass: the box is a point mass on the rope
        let mut sim = hanging_box(elastic, [0.0, 0.0, 0.0], offset_m);
        let exit_m = sim.rig().expect("rig").rig.guide_exit_world_m();
        let p0_m = sim.world().world_from_base().translation.vector;
        let command = Scenario::builtin("magnecko-moon-rig-walk")
            .expect("builtin")
            .command
            .at(0.0);
        let mut twin = Vec::new();
        while sim.time_s() < duration_s - 1e-9 {
            let record = sim.step_control(&command).expect("steps");
            // the sample's geometry is at the start of the control period's
            // last physics step
            let t_s = record.t_s - sim.dt_s();
            twin.push((t_s, record.rig.as_ref().expect("rig").output.radial_error_n));
        }
        let reference = constant_tension_reference(p0_m, exit_m, sim.dt_s(), duration_s);
        // half the pendulum period 2π √(ρ/g): each window holds one peak
        let window_s = std::f64::consts::PI * ((exit_m - p0_m).norm() / G_MPS2).sqrt();
        let reference = window_peaks(&reference, window_s, duration_s);
        let all: Vec<(f64, f64)> = twin.clone();
        let twin_peaks = window_peaks(&all, window_s, duration_s);
        for (k, (a, b)) in twin_peaks.iter().zip(&reference).enumerate() {
            eprintln!("elastic {elastic}: half swing {k}: peak F_r {a:.4} N, reference {b:.4} N");
            assert!(
                ((a - b) / b).abs() < 0.02,
                "elastic {elastic}, half swing {k}: peak F_r {a} N vs reference {b} N"
            );
        }
    }
}

/// Amplitude of the period-2 (Nyquist) component of a sampled series, with
/// its mean removed: |(1/N) Σ (−1)^k (x_k − x̄)|.
fn nyquist_amplitude(x: &[f64]) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let sum: f64 = x
        .iter()
        .enumerate()
        .map(|(k, v)| if k % 2 == 0 { v - mean } else { mean - v })
        .sum();
    (sum / x.len() as f64).abs()
}

#[test]
fn rope_tension_has_no_period_two_content_at_any_accepted_step() {
    // Magnecko hanging with its feet off the floor, every imperfection on
    // (guide friction, spring hysteresis and trend, elastic rope, coil and
    // hardware mass, the operator pushing the gantry with noise); the control
    // runs every physics step, so that every step's tension is sampled.
    let weight = |overrides: &[String]| {
        let s =
            Scenario::builtin_with_overrides("magnecko-moon-rig-walk", overrides).expect("valid");
        build_sim(&s).expect("builds").rigged_mass_kg * G_MPS2
    };
    for dt_s in [0.002_f64, 0.004, 0.005, 0.008] {
        let mut overrides = vec![
            "controller.kind=\"hold\"".to_owned(),
            "robot.initial_base_height_m=1.0".to_owned(),
            format!("sim.dt_s={dt_s}"),
            format!("controller.policy_rate_hz={}", (1.0 / dt_s).round()),
        ];
        let w = weight(&overrides);
        overrides.push(format!("rig.spring.total_force_n={w}"));
        let scenario =
            Scenario::builtin_with_overrides("magnecko-moon-rig-walk", &overrides).expect("valid");
        let mut sim = CoupledSim::new(
            build_sim(&scenario).expect("builds"),
            BlowUpLimits::default(),
        )
        .expect("sim");
        let command = scenario.command.at(0.0);
        let mut tensions = Vec::new();
        while sim.time_s() < 2.0 - 1e-9 {
            let record = sim.step_control(&command).expect("steps");
            if record.t_s > 0.5 {
                tensions.push(
                    record
                        .rig
                        .as_ref()
                        .expect("rig")
                        .output
                        .tension_robot_side_n,
                );
            }
        }
        let a_n = nyquist_amplitude(&tensions);
        let d2: f64 = tensions
            .windows(3)
            .map(|t| (t[2] - 2.0 * t[1] + t[0]).abs())
            .sum::<f64>()
            / (tensions.len() - 2) as f64;
        eprintln!("dt {dt_s}: period-2 amplitude {a_n:.6} N, mean |ΔT²| {d2:.6} N");
        // A period-2 oscillation has no physical source here: the rig's fastest
        // mode (the coils on the rope, ≈ 22 Hz) lies below the Nyquist
        // frequency of every accepted step (≥ 62.5 Hz). The bound is a tenth of
        // the springs' friction band (1 N), the finest tension feature of the
        // model; the ring the issue measured at 8–10 ms was ±14–20 N.
        assert!(a_n < 0.1, "dt {dt_s}: period-2 amplitude {a_n} N");
    }
}
