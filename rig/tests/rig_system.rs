//! System-level invariants of the whole rig as one force element: static
//! equilibrium (tension settles to the spring force), the paper's off-vertical
//! closed form with a fixed gantry, the direction-dependent offload of friction
//! and capstan, Newton's third law between robot and gantry, that the rope never
//! pushes, that end stops and slack are reported, and that the sub-stepped
//! integration is stable and step-size independent at Dyneema stiffness; that
//! the operator's push noise is a function of the seed and its switch removes
//! exactly it; and that an inextensible rope transmits the robot's motion to
//! the springs one to one (no stretch) where the elastic rope stretches by T/k.

use approx::assert_relative_eq;
use nalgebra::Vector3;
use rig::gantry::FollowMode;
use rig::guide::capstan_ratio;
use rig::off_vertical::radial_error_n;
use rig::spring::EndStopSide;
use rig::{OffloadKind, Rig, RigEvent, RigParams};

const START: Vector3<f64> = Vector3::new(0.0, 0.0, 0.35);

/// Hold the attachment at `p` for `seconds`; returns the last output.
fn hold(rig: &mut Rig, p: Vector3<f64>, dt_s: f64, seconds: f64) -> rig::RigOutput {
    let mut last = None;
    for _ in 0..(seconds / dt_s).round() as usize {
        last = Some(rig.step(dt_s, p, Vector3::zeros()).expect("step"));
    }
    last.expect("at least one step")
}

/// Move the attachment at constant vertical speed for `seconds`.
fn move_vertically(
    rig: &mut Rig,
    from: Vector3<f64>,
    speed_mps: f64,
    dt_s: f64,
    seconds: f64,
) -> (Vector3<f64>, Vec<rig::RigOutput>) {
    let mut p = from;
    let v = Vector3::new(0.0, 0.0, speed_mps);
    let mut outputs = Vec::new();
    for _ in 0..(seconds / dt_s).round() as usize {
        p += v * dt_s;
        outputs.push(rig.step(dt_s, p, v).expect("step"));
    }
    (p, outputs)
}

fn fixed_gantry() -> RigParams {
    let mut params = RigParams::default();
    params.gantry.mode = FollowMode::Fixed;
    params
}

#[test]
fn held_still_the_tension_settles_to_the_spring_force() {
    let mut rig = Rig::new(RigParams::default(), START, 0).expect("valid");
    let out = hold(&mut rig, START, 1e-3, 1.0);
    assert!(out.events.is_empty());
    assert!(!out.rope_slack);
    // Pre-tensioned at static equilibrium: nothing moves, the force is rated.
    assert_relative_eq!(out.tension_spring_side_n, 117.2, epsilon = 1e-6);
    assert_relative_eq!(out.tension_robot_side_n, 117.2, epsilon = 1e-6);
    assert_relative_eq!(
        out.force_on_robot_world_n,
        Vector3::new(0.0, 0.0, 117.2),
        epsilon = 1e-6
    );

    // After a disturbance (a 5 cm dip and back), it settles again within the band.
    let (p, _) = move_vertically(&mut rig, START, -0.25, 1e-3, 0.2);
    let (p, _) = move_vertically(&mut rig, p, 0.25, 1e-3, 0.2);
    let out = hold(&mut rig, p, 1e-3, 3.0);
    let band_n = RigParams::default().spring.friction_n;
    let law = rig::spring::SpringLaw::new(&RigParams::default().spring, true, false);
    let f_static_n = law.pull(out.spring_extension_m, 0.0).0;
    assert!(
        (out.tension_spring_side_n - f_static_n).abs() <= band_n,
        "{out:?}"
    );
    assert!(
        (out.tension_robot_side_n - f_static_n).abs() <= band_n * 1.2,
        "{out:?}"
    );
    assert!(out.spring_velocity_mps.abs() < 1e-3);
}

#[test]
fn fixed_gantry_horizontal_force_matches_paper_closed_form() {
    for r_m in [0.05, 0.15, 0.3] {
        let mut rig = Rig::new(fixed_gantry(), START, 0).expect("valid");
        let target = START + Vector3::new(r_m * 0.6, r_m * 0.8, 0.0);
        // Walk the attachment slowly sideways, then hold it.
        let n = 500;
        for i in 1..=n {
            let p = START + (target - START) * (f64::from(i) / f64::from(n));
            rig.step(2e-3, p, (target - START) / 1.0).expect("step");
        }
        let out = hold(&mut rig, target, 2e-3, 2.0);
        assert_relative_eq!(out.radial_offset_m, r_m, epsilon = 1e-12);
        let expected_n = radial_error_n(out.tension_robot_side_n, 1.9, r_m);
        assert_relative_eq!(out.radial_error_n, expected_n, max_relative = 1e-9);
        assert_relative_eq!(
            out.force_on_robot_world_n.xy().norm(),
            expected_n,
            max_relative = 1e-9
        );
        // Close to the paper's figure with the rig's own tension (117.2 N ± band).
        assert_relative_eq!(
            out.radial_error_n,
            radial_error_n(117.2, 1.9, r_m),
            max_relative = 0.03
        );
        // It pulls the robot back towards below the exit.
        assert!(out.force_on_robot_world_n.x < 0.0 && out.force_on_robot_world_n.y < 0.0);
    }
}

#[test]
fn offload_depends_on_direction_of_motion() {
    let mut params = fixed_gantry();
    params.switches.spring_trend = false;
    let speed_mps = 0.1;
    let run = |params: &RigParams, speed_mps: f64| {
        let mut rig = Rig::new(params.clone(), START, 0).expect("valid");
        let (_, outputs) = move_vertically(&mut rig, START, speed_mps, 1e-3, 1.0);
        outputs.last().cloned().expect("outputs")
    };
    let down = run(&params, -speed_mps);
    let up = run(&params, speed_mps);
    // Moving down pays rope out: spring friction and capstan both add.
    let ratio = capstan_ratio(
        params.guide.friction_coefficient,
        params.guide.bend_wrap_total_rad(),
    );
    let band_n = params.spring.friction_n;
    assert_relative_eq!(
        down.tension_robot_side_n,
        (117.2 + band_n) * ratio,
        max_relative = 1e-3
    );
    assert_relative_eq!(
        up.tension_robot_side_n,
        (117.2 - band_n) / ratio,
        max_relative = 1e-3
    );
    assert!(down.force_on_robot_world_n.z - up.force_on_robot_world_n.z > 30.0);

    // With guide friction and spring hysteresis off the direction disappears.
    params.switches.guide_friction = false;
    params.switches.spring_hysteresis = false;
    let down = run(&params, -speed_mps);
    let up = run(&params, speed_mps);
    assert!((down.tension_robot_side_n - up.tension_robot_side_n).abs() < 0.5);
}

#[test]
fn newtons_third_law_and_rope_never_pushes() {
    let mut rig = Rig::new(RigParams::default(), START, 0).expect("valid");
    let dt_s = 2e-3;
    for i in 0..2000 {
        let t_s = f64::from(i) * dt_s;
        let p = START + Vector3::new(0.4 * t_s, 0.1 * (3.0 * t_s).sin(), 0.05 * (9.0 * t_s).sin());
        let v = Vector3::new(0.4, 0.3 * (3.0 * t_s).cos(), 0.45 * (9.0 * t_s).cos());
        let out = rig.step(dt_s, p, v).expect("step");
        assert_eq!(
            out.force_on_robot_world_n + out.force_on_gantry_world_n,
            Vector3::zeros()
        );
        assert!(out.tension_robot_side_n >= 0.0 && out.tension_spring_side_n >= 0.0);
        // The rope pulls the robot towards the exit, never away from it.
        let to_exit = out.guide_exit_world_m - p;
        assert!(out.force_on_robot_world_n.dot(&to_exit) >= 0.0);
    }
    // The passive gantry was dragged along by the robot.
    assert!(rig.gantry_state().position_m.x > 0.5);
}

#[test]
fn end_stop_is_reported() {
    // 0.6 m start extension, 1.5 m maximum: lower by 1.0 m.
    let mut rig = Rig::new(fixed_gantry(), START + Vector3::new(0.0, 0.0, 0.7), 0).expect("valid");
    let (_, outputs) = move_vertically(
        &mut rig,
        START + Vector3::new(0.0, 0.0, 0.7),
        -0.5,
        1e-3,
        2.0,
    );
    let stops: Vec<_> = outputs
        .iter()
        .flat_map(|o| o.events.iter())
        .filter(|e| {
            matches!(
                e,
                RigEvent::EndStop {
                    side: EndStopSide::Extended,
                    ..
                }
            )
        })
        .collect();
    assert_eq!(stops.len(), 1, "reported once at its onset");
    let last = outputs.last().expect("outputs");
    assert_eq!(last.at_end_stop, Some(EndStopSide::Extended));
    // Not clamped: the extension passes the stop a little and the stop pushes back hard.
    assert!(last.spring_extension_m > 1.5);
    assert!(last.tension_robot_side_n > 150.0);
}

#[test]
fn slack_is_reported_when_the_robot_rises_faster_than_the_spring_can_follow() {
    let mut rig = Rig::new(fixed_gantry(), START, 0).expect("valid");
    // Jump upwards at 3 m/s: the spring (1.2 kg, ~117 N) needs time to catch up.
    let (_, outputs) = move_vertically(&mut rig, START, 3.0, 1e-3, 0.05);
    assert!(outputs.iter().any(|o| o.rope_slack));
    assert!(
        outputs
            .iter()
            .any(|o| o.events.iter().any(|e| matches!(e, RigEvent::Slack { .. })))
    );
    assert!(outputs.iter().all(|o| o.tension_robot_side_n >= 0.0));
}

#[test]
fn stable_and_step_size_independent_at_dyneema_stiffness() {
    let mut params = RigParams::default();
    params.gantry.mode = FollowMode::Fixed;
    for parasitic_mass in [true, false] {
        params.switches.parasitic_mass = parasitic_mass;
        // The mean tension over each 50 ms (the impulse the robot receives):
        // each output is its step's mean, over a window that depends on the
        // step, and the tension switches by ±17 N within about a millisecond
        // when the capstan friction reverses; the rig extrapolates a
        // prescribed motion over a step from its velocity and last
        // acceleration, which moves that switch by up to a step.
        let sample = |dt_s: f64| {
            let mut rig = Rig::new(params.clone(), START, 0).expect("valid");
            let per_window = (0.05 / dt_s).round() as usize;
            let per_sample = (0.05 / dt_s).round() as usize;
            let mut tensions = Vec::new();
            let mut window = Vec::new();
            let steps = (0.505 / dt_s).round() as usize;
            for i in 1..=steps {
                let t_s = i as f64 * dt_s;
                let p = START + Vector3::new(0.05 * t_s, 0.0, 0.03 * (12.0 * t_s).sin());
                let v = Vector3::new(0.05, 0.0, 0.36 * (12.0 * t_s).cos());
                let out = rig.step(dt_s, p, v).expect("stable");
                if i >= per_sample && i % per_sample < per_window {
                    window.push(out.tension_robot_side_n);
                    if window.len() == per_window {
                        tensions.push(window.iter().sum::<f64>() / per_window as f64);
                        window.clear();
                    }
                }
            }
            tensions
        };
        let fine = sample(1e-3);
        let coarse = sample(5e-3);
        assert_eq!(fine.len(), coarse.len());
        for (a, b) in fine.iter().zip(&coarse) {
            assert!(a.is_finite() && (80.0..160.0).contains(a), "{a}");
            assert!((a - b).abs() < 1.5, "dt 1 ms: {a} N, dt 5 ms: {b} N");
        }
    }
}

#[test]
fn passive_gantry_follows_only_beyond_breakaway() {
    let params = RigParams::default();
    let f_rr_n = params.gantry.rolling_resistance_n();
    // Offset whose horizontal force is below / above the rolling resistance.
    let r_break_m = 1.9 * f_rr_n / 117.2;
    for (r_m, moves) in [(0.7 * r_break_m, false), (1.5 * r_break_m, true)] {
        let mut rig = Rig::new(params.clone(), START, 0).expect("valid");
        let target = START + Vector3::new(r_m, 0.0, 0.0);
        for i in 1..=100 {
            let p = START + (target - START) * (f64::from(i) / 100.0);
            rig.step(1e-3, p, Vector3::new(r_m / 0.1, 0.0, 0.0))
                .expect("step");
        }
        let out = hold(&mut rig, target, 1e-3, 2.0);
        let moved_m = out.gantry_position_m.x;
        if moves {
            assert!(moved_m > 0.1 * r_m, "gantry should follow: {moved_m}");
            // It stops once the pull falls below the breakaway force again.
            assert!(
                out.radial_error_n <= f_rr_n * 1.05 + 0.5,
                "{}",
                out.radial_error_n
            );
        } else {
            assert_eq!(moved_m, 0.0, "gantry crept below breakaway");
        }
    }
}

#[test]
fn inextensible_rope_holds_rated_force() {
    let mut params = fixed_gantry();
    params.switches.rope_elasticity = false;
    let mut rig = Rig::new(params, START, 0).expect("valid");
    let out = hold(&mut rig, START, 1e-3, 0.5);
    assert_relative_eq!(out.tension_robot_side_n, 117.2, epsilon = 1e-6);
    let (_, outputs) = move_vertically(&mut rig, START, -0.1, 1e-3, 0.5);
    let out = outputs.last().expect("outputs");
    let ratio = capstan_ratio(0.1, std::f64::consts::FRAC_PI_2);
    let x = out.spring_extension_m;
    let f_static = rig::spring::SpringLaw::new(&RigParams::default().spring, true, false)
        .pull(x, 0.0)
        .0;
    assert_relative_eq!(
        out.tension_robot_side_n,
        (f_static + 1.0) * ratio,
        max_relative = 1e-3
    );
}

#[test]
fn counterweight_adds_its_inertia() {
    let mut params = fixed_gantry();
    params.offload = OffloadKind::Counterweight;
    params.switches.guide_friction = false;
    params.switches.spring_hysteresis = false;
    let mut rig = Rig::new(params.clone(), START, 0).expect("valid");
    // Accelerate the attachment downwards, ramping the acceleration up smoothly
    // over 0.5 s (so as not to excite the rope-counterweight mode), then hold
    // it at 1 m/s² for 0.5 s.
    let (a_max_mps2, dt_s) = (1.0, 1e-3);
    let (mut p, mut v) = (START, Vector3::zeros());
    let mut out = None;
    for i in 1..=1000 {
        let t_s = f64::from(i) * dt_s;
        let s = (t_s / 0.5).min(1.0);
        let a = -a_max_mps2 * s * s * (3.0 - 2.0 * s);
        v += Vector3::new(0.0, 0.0, a * dt_s);
        p += v * dt_s;
        out = Some(rig.step(dt_s, p, v).expect("step"));
    }
    let a_mps2 = a_max_mps2;
    let out = out.expect("output");
    let cw = &params.counterweight;
    let expected_n = cw.weight_n() + cw.effective_mass_kg() * a_mps2;
    assert_relative_eq!(out.tension_robot_side_n, expected_n, max_relative = 5e-3);
}

#[test]
fn ideal_offload_is_exactly_vertical_and_constant() {
    let params = RigParams {
        offload: OffloadKind::Ideal,
        ..RigParams::default()
    };
    let mut rig = Rig::new(params, START, 0).expect("valid");
    let (_, outputs) = move_vertically(
        &mut rig,
        START + Vector3::new(0.3, 0.0, 0.0),
        -0.2,
        1e-3,
        0.2,
    );
    for out in outputs {
        assert_eq!(out.force_on_robot_world_n, Vector3::new(0.0, 0.0, 117.2));
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut rig = Rig::new(RigParams::default(), START, 0).expect("valid");
    assert!(rig.step(0.0, START, Vector3::zeros()).is_err());
    assert!(
        rig.step(1e-3, Vector3::new(f64::NAN, 0.0, 0.35), Vector3::zeros())
            .is_err()
    );
    assert!(
        rig.step(1e-3, START + Vector3::new(0.0, 0.0, 2.0), Vector3::zeros())
            .is_err()
    );
    let mut params = RigParams::default();
    params.guide.route_length_m = 1.0;
    let message = Rig::new(params, START, 0)
        .expect_err("inconsistent")
        .to_string();
    assert!(message.contains("guide.route_length_m"), "{message}");
}

/// The guide exit's path under an operator-pushed gantry, the robot walking
/// along x at 0.4 m/s for 2 s.
fn operator_walk(params: &RigParams, seed: u64) -> Vec<rig::RigOutput> {
    let mut rig = Rig::new(params.clone(), START, seed).expect("valid");
    let v = Vector3::new(0.4, 0.0, 0.0);
    (1..=2000)
        .map(|i| {
            let p = START + v * (f64::from(i) * 1e-3);
            rig.step(1e-3, p, v).expect("step")
        })
        .collect()
}

fn operator_rig() -> RigParams {
    let mut params = RigParams::default();
    params.gantry.mode = FollowMode::Operator;
    params
}

#[test]
fn operator_push_noise_follows_the_seed() {
    let params = operator_rig();
    let a = operator_walk(&params, 11);
    assert_eq!(a, operator_walk(&params, 11), "same seed, other run");
    let b = operator_walk(&params, 12);
    let gap_m = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x.gantry_position_m - y.gantry_position_m).norm())
        .fold(0.0, f64::max);
    // σ = 0.05 m/s over θ = 0.5 s moves the exit by centimetres, not by
    // rounding.
    assert!(gap_m > 1e-3, "seeds 11 and 12 differ by only {gap_m} m");
}

#[test]
fn operator_noise_switch_gives_the_noiseless_operator() {
    let mut off = operator_rig();
    off.switches.operator_noise = false;
    let mut noiseless = operator_rig();
    noiseless.gantry.operator.noise_std_mps = 0.0;
    let reference = operator_walk(&noiseless, 0);
    assert_eq!(operator_walk(&off, 1), reference);
    assert_eq!(
        operator_walk(&off, 2),
        reference,
        "the seed matters when off"
    );
    assert_ne!(operator_walk(&operator_rig(), 1), reference);
    // The noiseless operator lags a steady walk by a constant offset.
    let last = reference.last().expect("outputs");
    assert!(last.gantry_position_m.y == 0.0 && last.gantry_position_m.x > 0.3);
}

/// The rig shaken vertically by `u = A (1 − cos ωt)` (starting at rest, so
/// the springs keep up and the rope stays taut) for 1 s at 1 ms steps.
struct Shaken {
    /// Amplitude of the spring-side tension's component at ω over the last
    /// 5 periods (the free axial mode has decayed by then), N.
    tension_ripple_n: f64,
    /// Amplitude at ω of the rope's stretch change `(x − x0) + u` (the
    /// spring's extension minus the rope path's lengthening), m.
    stretch_ripple_m: f64,
    /// Largest `|(x − x0) + u|` over the run, m.
    max_stretch_change_m: f64,
}

fn shake(params: &RigParams, amplitude_m: f64, omega_radps: f64) -> Shaken {
    let mut rig = Rig::new(params.clone(), START, 0).expect("valid");
    let x0_m = rig.spring_state().extension_m;
    let dt_s = 1e-3;
    let (mut t_sin, mut t_cos, mut s_sin, mut s_cos, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut max_stretch_change_m: f64 = 0.0;
    for i in 0..=1000 {
        // the attachment's state at the start of the step, where the output's
        // tensioner state is given
        let t_s = f64::from(i) * dt_s;
        let (s, c) = (omega_radps * t_s).sin_cos();
        let u_m = amplitude_m * (1.0 - c);
        let p = START + Vector3::new(0.0, 0.0, u_m);
        let v = Vector3::new(0.0, 0.0, amplitude_m * omega_radps * s);
        let out = rig.step(dt_s, p, v).expect("step");
        assert!(!out.rope_slack, "slack at {t_s} s");
        // Rising by u shortens the rope path by u: the springs retract by u.
        let stretch_change_m = (out.spring_extension_m - x0_m) + u_m;
        max_stretch_change_m = max_stretch_change_m.max(stretch_change_m.abs());
        if t_s > 0.5 {
            t_sin += out.tension_spring_side_n * s;
            t_cos += out.tension_spring_side_n * c;
            s_sin += stretch_change_m * s;
            s_cos += stretch_change_m * c;
            n += 1.0;
        }
    }
    Shaken {
        tension_ripple_n: 2.0 * t_sin.hypot(t_cos) / n,
        stretch_ripple_m: 2.0 * s_sin.hypot(s_cos) / n,
        max_stretch_change_m,
    }
}

/// The rig with only the springs' inertia, their constant pull F and the rope
/// between them and the robot (fixed gantry; friction and trend off).
fn inertia_and_rope() -> RigParams {
    let mut params = fixed_gantry();
    params.switches.spring_hysteresis = false;
    params.switches.spring_trend = false;
    params.switches.guide_friction = false;
    params
}

const SHAKE_AMPLITUDE_M: f64 = 0.002;
const SHAKE_OMEGA_RADPS: f64 = std::f64::consts::TAU * 10.0;

/// Switching `rope_elasticity` off removes the rope's compliance between the
/// robot and the springs' effective mass m. Shaking the attachment by
/// `u = A (1 − cos ωt)`:
///
/// - inextensible: the coils follow the rope path one to one, `x − x0 = −u`
///   (no stretch);
/// - elastic (`k = EA/L0`, rope damping c): `m ẍ = k (s) + c ṡ − F` with the
///   stretch change `s = (x − x0) + u`, so with `z = k + i c ω` the tension
///   ripple is `m ω² A |z| / |z − m ω²|` (the axial resonance `√(k/m)` ≈ 20 Hz
///   amplifies the inertial `m ω² A`) and the stretch ripple is that over `|z|`.
#[test]
fn rope_elasticity_off_makes_the_springs_follow_the_robot_one_to_one() {
    let mut params = inertia_and_rope();
    let (a_m, omega) = (SHAKE_AMPLITUDE_M, SHAKE_OMEGA_RADPS);
    let m_kg = params.spring.effective_mass_kg;
    let l0_m = Rig::new(params.clone(), START, 0)
        .expect("valid")
        .unstretched_rope_length_m();
    let z = nalgebra::Complex::new(
        params.rope.ea_n / l0_m,
        params.rope.damping_ns_per_m * omega,
    );
    let m_w2 = m_kg * omega * omega;
    let amplification = z.norm() / (z - m_w2).norm();
    assert!(amplification > 1.2, "the test needs a visible resonance");
    let elastic = shake(&params, a_m, omega);
    let predicted_n = m_w2 * a_m * amplification;
    eprintln!(
        "elastic: ripple {} N (predicted {predicted_n}), stretch ripple {} m (predicted {})",
        elastic.tension_ripple_n,
        elastic.stretch_ripple_m,
        predicted_n / z.norm()
    );
    // Backward Euler's numerical damping at ω h ≈ 0.05 and the half-step
    // sampling shift stay within 4 %.
    assert_relative_eq!(elastic.tension_ripple_n, predicted_n, max_relative = 0.04);
    assert_relative_eq!(
        elastic.stretch_ripple_m,
        predicted_n / z.norm(),
        max_relative = 0.04
    );

    params.switches.rope_elasticity = false;
    let inextensible = shake(&params, a_m, omega);
    eprintln!(
        "inextensible: largest stretch change {} m (elastic {} m)",
        inextensible.max_stretch_change_m, elastic.max_stretch_change_m
    );
    assert!(elastic.max_stretch_change_m > 1e-4);
    assert!(
        inextensible.max_stretch_change_m < 1e-9,
        "an inextensible rope stretched by {} m",
        inextensible.max_stretch_change_m
    );
}

/// With an inextensible rope the springs' inertia reaches the robot
/// undiminished: the tension ripple is `m ω² A` (the springs accelerate with
/// the robot). `Rig::step` reports, and the coupled simulation applies, the
/// step's mean tension, in which the coils follow the attachment's
/// extrapolated motion over the step.
#[test]
fn inextensible_rope_passes_the_coil_inertia_to_the_robot() {
    let mut params = inertia_and_rope();
    params.switches.rope_elasticity = false;
    let (a_m, omega) = (SHAKE_AMPLITUDE_M, SHAKE_OMEGA_RADPS);
    let inertial_n = params.spring.effective_mass_kg * omega * omega * a_m;
    let shaken = shake(&params, a_m, omega);
    assert_relative_eq!(shaken.tension_ripple_n, inertial_n, max_relative = 0.02);
}
