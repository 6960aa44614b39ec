//! System-level invariants of the whole rig as one force element: static
//! equilibrium (tension settles to the spring force), the paper's off-vertical
//! closed form with a fixed gantry, the direction-dependent offload of friction
//! and capstan, Newton's third law between robot and gantry, that the rope never
//! pushes, that end stops and slack are reported, and that the sub-stepped
//! integration is stable and step-size independent at Dyneema stiffness.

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
    let mut rig = Rig::new(RigParams::default(), START).expect("valid");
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
        let mut rig = Rig::new(fixed_gantry(), START).expect("valid");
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
        let mut rig = Rig::new(params.clone(), START).expect("valid");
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
    let mut rig = Rig::new(RigParams::default(), START).expect("valid");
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
    let mut rig = Rig::new(fixed_gantry(), START + Vector3::new(0.0, 0.0, 0.7)).expect("valid");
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
    let mut rig = Rig::new(fixed_gantry(), START).expect("valid");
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
        let sample = |dt_s: f64| {
            let mut rig = Rig::new(params.clone(), START).expect("valid");
            let mut tensions = Vec::new();
            let steps = (0.5 / dt_s).round() as usize;
            for i in 1..=steps {
                let t_s = i as f64 * dt_s;
                let p = START + Vector3::new(0.05 * t_s, 0.0, 0.03 * (12.0 * t_s).sin());
                let v = Vector3::new(0.05, 0.0, 0.36 * (12.0 * t_s).cos());
                let out = rig.step(dt_s, p, v).expect("stable");
                if i % (0.05 / dt_s).round() as usize == 0 {
                    tensions.push(out.tension_robot_side_n);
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
        let mut rig = Rig::new(params.clone(), START).expect("valid");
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
    let mut rig = Rig::new(params, START).expect("valid");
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
    let mut rig = Rig::new(params.clone(), START).expect("valid");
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
    let mut rig = Rig::new(params, START).expect("valid");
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
    let mut rig = Rig::new(RigParams::default(), START).expect("valid");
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
    let message = Rig::new(params, START)
        .expect_err("inconsistent")
        .to_string();
    assert!(message.contains("guide.route_length_m"), "{message}");
}
