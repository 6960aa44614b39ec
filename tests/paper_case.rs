//! The paper's calibrated lunar case, from the built simulation (not from
//! constants): the flagship rig scenario (battery removed, 117.2 N measured
//! at the attachment with the hardware hanging) presses on the ground with
//! 14.85 kg × 9.81 − 117.2 N = 28.48 N at rest, within 0.5 N, and the ideal
//! run that `gap` derives from it (the original 15.65 kg model + 1.9 kg at
//! 1.62 m/s²) with 17.55 kg × 1.62 = 28.43 N.

use offload_twin::gap;
use offload_twin::scenario::{EARTH_GRAVITY_MPS2, Scenario};
use offload_twin::sim::{RunOptions, build::build_sim, run_scenario};

/// The flagship standing still: hold controller, no start perturbation, no
/// operator pushing, the rest of the rig as shipped.
fn at_rest(extra: &[&str]) -> Scenario {
    let mut overrides: Vec<String> = [
        "controller.kind=\"hold\"",
        "sim.perturbation.joint_offset_rad=0",
        "sim.perturbation.base_yaw_rad=0",
        "sim.perturbation.base_position_m=0",
        "rig.gantry.mode=\"fixed\"",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    overrides.extend(extra.iter().map(|s| s.to_string()));
    Scenario::builtin_with_overrides("magnecko-moon-rig-walk", &overrides).unwrap()
}

/// How long the robot is left to settle, s. The guide's capstan friction is
/// regularised (`tanh(v / v_s)`, docs/rig-models.md): below v_s it damps
/// the rope like a c = μφ·T/v_s ≈ 3.8 kN·s/m dashpot and holds nothing at
/// rest, so the robot dropped 1 mm onto its feet sinks into its legs with a
/// time constant of about 0.7 s (measured: 27.59 N at 2 s, 28.43 N at 4 s,
/// 28.466 N from 6 s on, the frictionless balance).
const SETTLE_S: f64 = 6.0;

/// Mean vertical ground load over the last 0.5 s of a [`SETTLE_S`] run, N,
/// after checking that the robot is at rest there (base and rope still to
/// 10 µm/s).
fn ground_load_at_rest_n(scenario: &Scenario) -> f64 {
    let r = run_scenario(
        scenario,
        &RunOptions {
            duration_s: Some(SETTLE_S),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let window: Vec<_> = r
        .samples
        .iter()
        .filter(|s| s.t_s > SETTLE_S - 0.5)
        .collect();
    assert!(window.len() > 10);
    for s in &window {
        let vz_mps = s.base_lin_vel_world_mps[2];
        let rope_mps = s.rig.as_ref().map_or(0.0, |r| r.output.spring_velocity_mps);
        assert!(
            vz_mps.abs() < 1e-5 && rope_mps.abs() < 1e-5,
            "not at rest at {} s: the base sinks at {vz_mps} m/s, the rope moves at {rope_mps} m/s",
            s.t_s
        );
    }
    window.iter().map(|s| s.ground_load_n).sum::<f64>() / window.len() as f64
}

#[test]
fn the_flagship_rig_run_presses_with_the_papers_28_48_n_at_rest() {
    let scenario = at_rest(&[]);
    assert!(
        scenario.rig.switches.guide_friction && scenario.rig.guide.friction_coefficient > 0.0,
        "the flagship as shipped, guide friction included"
    );
    let built = build_sim(&scenario).unwrap();
    // the robot as rigged: 14.85 kg without its battery + the hardware
    let hardware_kg = scenario.rig.attachment_mass_kg();
    assert!(hardware_kg > 0.0, "the flagship simulates the hardware");
    let robot_kg = built.rigged_mass_kg - hardware_kg;
    assert!((robot_kg - 14.85).abs() < 0.01, "robot {robot_kg} kg");
    let measured_n = scenario.rig.spring.rated_total_force_n();
    let expected_n = robot_kg * EARTH_GRAVITY_MPS2 - measured_n; // 28.48 N
    assert!((expected_n - 28.48).abs() < 0.01, "{expected_n}");
    // the flagship as shipped, every imperfection on
    let load_n = ground_load_at_rest_n(&scenario);
    assert!(
        (load_n - expected_n).abs() < 0.5,
        "net vertical load at rest {load_n:.3} N, paper {expected_n:.2} N"
    );
    // at rest the guide's friction holds nothing: the same as without it
    let frictionless_n = ground_load_at_rest_n(&at_rest(&["rig.switches.guide_friction=false"]));
    assert!(
        (load_n - frictionless_n).abs() < 0.05,
        "with guide friction {load_n:.3} N against {frictionless_n:.3} N without"
    );
    // measured at the spring instead, the hardware's weight comes off the
    // pull: the load rises by its weight (0.3 kg × 9.81 = 2.9 N)
    let at_spring = ground_load_at_rest_n(&at_rest(&["rig.spring.measured_at=\"spring\""]));
    let hardware_n = hardware_kg * EARTH_GRAVITY_MPS2;
    assert!(
        (at_spring - load_n - hardware_n).abs() < 0.5,
        "at the spring {at_spring:.2} N, at the attachment {load_n:.2} N, hardware {hardware_n:.2} N"
    );
}

#[test]
fn the_flagship_ideal_run_is_the_papers_training_model_at_28_43_n() {
    let rig = at_rest(&[]);
    let envs = gap::environments(&rig).unwrap();
    let built = build_sim(&envs.ideal).unwrap();
    let g = built.target_gravity_mps2;
    assert_eq!(g, 1.62);
    assert_eq!(built.world_gravity_mps2, 1.62, "the ideal run has no rig");
    // the original model (battery kept) + the 1.9 kg of the paper's training
    assert!(
        (built.rigged_mass_kg - 17.55).abs() < 0.01,
        "{} kg",
        built.rigged_mass_kg
    );
    let weight_n = built.rigged_mass_kg * g;
    assert!((weight_n - 28.43).abs() < 0.01, "{weight_n}");
    let load_n = ground_load_at_rest_n(&envs.ideal);
    assert!(
        (load_n - weight_n).abs() < 0.2,
        "ideal load at rest {load_n:.3} N, weight {weight_n:.3} N"
    );
}
