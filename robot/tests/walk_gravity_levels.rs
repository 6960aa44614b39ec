//! The built-in walking controller meets the paper's locomotion criterion on the
//! built-in robot in the ideal environment (uniform gravity, no rig): walking at a
//! commanded 0.4 m/s for 15 s without falling at each of the paper's gravity levels
//! (1.62, 3.73, 9.81, 19.62 m/s²), with a mean velocity error under 0.05 m/s and a
//! standard deviation of the velocity tracking error under 0.05 m/s.
//!
//! Metric (docs/controllers.md): at every control step (50 Hz) of the evaluation
//! window, e_k = v_xy,k − v*_xy, the base-origin velocity in the heading frame
//! minus the command, instantaneous and unfiltered. Mean error = mean_k |e_k|;
//! std = √(mean_k |e_k − ē|²). The command is 0.4 m/s from t = 0; the controller
//! rate-limits it (0.27 s); the first 2 s are settling, the next 15 s are evaluated.

use robot::control::VelocityPoseCommand;
use robot::control::runner::{ClosedLoop, LoopState, RunnerParams};
use robot::control::walk::{WalkController, WalkParams};
use robot::{ArticulationKind, WorldParams, magnecko};

const SETTLE_S: f64 = 2.0;
const EVAL_S: f64 = 15.0;
const V_CMD_MPS: f64 = 0.4;

struct Result {
    mean_mps: f64,
    std_mps: f64,
    distance_m: f64,
    max_tau_nm: f64,
}

fn walk(g: f64, articulation: ArticulationKind) -> Result {
    let params = WorldParams {
        articulation,
        ..magnecko::world_params(g)
    };
    let world = magnecko::standing_world(params).expect("world");
    let c =
        WalkController::new(world.model(), WalkParams::default(), &params.actuator).expect("walk");
    let mut lp =
        ClosedLoop::new(world, Box::new(c), RunnerParams::uniform_gravity(g)).expect("loop");
    lp.set_command(VelocityPoseCommand {
        vx_mps: V_CMD_MPS,
        ..Default::default()
    });
    let mut errors = Vec::new();
    let mut max_tau: f64 = 0.0;
    let x0 = lp.world().world_from_base().translation.x;
    loop {
        let r = lp.step().unwrap_or_else(|e| panic!("g = {g}: {e}"));
        assert_eq!(r.state, LoopState::Up, "g = {g}: fell at t = {}", r.t_s);
        if r.t_s > SETTLE_S + 1e-9 {
            errors.push((
                r.actual.vx_mps - r.command.vx_mps,
                r.actual.vy_mps - r.command.vy_mps,
            ));
            max_tau = r.tau_nm.iter().fold(max_tau, |a, t| a.max(t.abs()));
        }
        if r.t_s >= SETTLE_S + EVAL_S - 1e-9 {
            break;
        }
    }
    let n = errors.len() as f64;
    let mean_mps = errors.iter().map(|(x, y)| x.hypot(*y)).sum::<f64>() / n;
    let (mx, my) = (
        errors.iter().map(|e| e.0).sum::<f64>() / n,
        errors.iter().map(|e| e.1).sum::<f64>() / n,
    );
    let std_mps = (errors
        .iter()
        .map(|(x, y)| (x - mx).powi(2) + (y - my).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let distance_m = lp.world().world_from_base().translation.x - x0;
    Result {
        mean_mps,
        std_mps,
        distance_m,
        max_tau_nm: max_tau,
    }
}

/// The levels of `levels` where the walk misses the criterion.
fn failures(levels: &[f64], articulation: ArticulationKind) -> Vec<f64> {
    let mut failures = Vec::new();
    for &g in levels {
        let r = walk(g, articulation);
        println!(
            "{articulation:?} g = {g:5.2} m/s^2: mean velocity error {:.4} m/s, std {:.4} m/s, distance {:.2} m, max |tau| {:.1} N m",
            r.mean_mps, r.std_mps, r.distance_m, r.max_tau_nm
        );
        // the robot really walked: ≈ 0.4 m/s over 17 s (ramp included)
        if r.distance_m <= 0.9 * V_CMD_MPS * EVAL_S
            || r.distance_m.is_nan()
            || r.mean_mps >= 0.05
            || r.std_mps >= 0.05
        {
            failures.push(g);
        }
    }
    failures
}

/// On rapier's impulse joints, the engine the controller was tuned on: all four.
#[test]
fn walks_at_0p4_mps_for_15_s_at_the_four_gravity_levels_on_impulse_joints() {
    let missed = failures(&[1.62, 3.73, 9.81, 19.62], ArticulationKind::ImpulseJoints);
    assert!(missed.is_empty(), "criteria missed at g = {missed:?}");
}

/// On the reduced engine (the default): all four, with the default parameters
/// (torque-aware stance forces, taller stance above 9.81 m/s²; docs/controllers.md).
#[test]
fn walks_at_0p4_mps_for_15_s_at_the_four_gravity_levels_on_the_reduced_engine() {
    let missed = failures(&[1.62, 3.73, 9.81, 19.62], ArticulationKind::Reduced);
    assert!(missed.is_empty(), "criteria missed at g = {missed:?}");
}
