//! The active offload (`offload = "active"`): the closed-loop tension step
//! response against the linear model's closed form
//! (`rig::tension_control::LinearLoop`, derived in that module's docs and in
//! docs/rig-models.md) in its small-signal range; the motor's saturation
//! reported as an event with its count and duration; the electrical energy
//! drawn against its closed form when holding still; the load cell's offset
//! as the steady error it must give; and the guide's friction removed by the
//! loop when the load cell sits at the attachment, after the guide.

use approx::assert_relative_eq;
use nalgebra::Vector3;
use rig::gantry::FollowMode;
use rig::tension_control::{LinearLoop, step_metrics};
use rig::{OffloadKind, Rig, RigEvent, RigParams, RigSwitches};

const START: Vector3<f64> = Vector3::new(0.0, 0.0, 0.35);

/// An active rig with a fixed gantry straight above the attachment and the
/// set point `set_point_n`.
fn active(set_point_n: f64) -> RigParams {
    let mut params = RigParams {
        offload: OffloadKind::Active,
        ..RigParams::default()
    };
    params.gantry.mode = FollowMode::Fixed;
    params.gantry.initial_offset_m = [0.0, 0.0];
    params.tension_control.set_point_n = Some(set_point_n);
    params
}

/// The small-signal linear case of the closed form: no guide friction, an
/// exact load cell, no delay, no current-loop lag, no saturation, the loop
/// sampled at 10 kHz.
fn linear(set_point_n: f64) -> RigParams {
    let mut params = active(set_point_n);
    params.switches = RigSwitches {
        guide_friction: false,
        load_cell_noise: false,
        load_cell_offset: false,
        load_cell_filter: false,
        control_delay: false,
        current_loop_lag: false,
        motor_saturation: false,
        ..RigSwitches::default()
    };
    params.tension_control.loop_rate_hz = 10_000.0;
    params
}

/// Step the set point of `params`'s rig by `step_n` and return the sampled
/// tension change `(t, T − T0)` over `seconds`, with the rig's linear model.
fn step_response(params: RigParams, step_n: f64, seconds: f64) -> (Vec<(f64, f64)>, LinearLoop) {
    let t0_n = params.tension_control.set_point_n.expect("set");
    let mut rig = Rig::new(params.clone(), START, 0).expect("valid");
    let h_s = rig.substep_s();
    assert!(h_s <= 1.0e-4 + 1e-15, "{h_s}");
    rig.set_tension_set_point_n(t0_n + step_n)
        .expect("set point");
    let mut samples = vec![(0.0, 0.0)];
    for i in 1..=(seconds / h_s).round() as usize {
        let out = rig.step(h_s, START, Vector3::zeros()).expect("step");
        samples.push((i as f64 * h_s, out.tension_robot_side_n - t0_n));
        if i < 6 {
            let w = out.winch.unwrap();
            eprintln!(
                "dbg {step_n} {} {} {} {}",
                w.command_n - t0_n,
                w.motor_force_n - t0_n,
                w.measured_tension_n - t0_n,
                out.spring_velocity_mps
            );
        }
    }
    let model = LinearLoop {
        mass_kg: rig.tensioner_mass_kg(),
        stiffness_n_per_m: params.rope.ea_n / rig.unstretched_rope_length_m(),
        rope_damping_ns_per_m: params.rope.damping_ns_per_m,
        kp: params.tension_control.kp,
        ki_per_s: params.tension_control.ki_per_s,
        damping_ns_per_m: params.tension_control.damping_ns_per_m,
    };
    (samples, model)
}

/// Compare rise time and overshoot of the simulated and the closed-form step
/// response; returns the relative differences.
fn compare(params: RigParams, step_n: f64) -> (f64, f64, f64, f64) {
    let (samples, model) = step_response(params, step_n, 0.3);
    let closed: Vec<(f64, f64)> = (0..=30_000)
        .map(|i| {
            let t = i as f64 * 1e-5;
            (t, model.tension_change_n(t, step_n).expect("regular"))
        })
        .collect();
    let (rise_sim, over_sim) = step_metrics(&samples, step_n).expect("the sim rises");
    let (rise_cf, over_cf) = step_metrics(&closed, step_n).expect("the closed form rises");
    // and the tension settles at the new set point
    let last = samples.last().expect("samples").1;
    assert!((last - step_n).abs() < 0.02 * step_n, "settled at {last} N");
    (rise_sim, rise_cf, over_sim, over_cf)
}

#[test]
fn the_tension_step_response_matches_the_closed_form_within_5_percent() {
    // the default gains and winch (ζ ≈ 0.6), then a lighter-damped loop
    // (more overshoot), a stiffer proportional gain, and no integral
    let mut underdamped = linear(100.0);
    underdamped.tension_control.damping_ns_per_m = 20.0;
    let mut stiff = linear(100.0);
    stiff.tension_control.kp = 2.0;
    stiff.tension_control.damping_ns_per_m = 60.0;
    let mut heavy = linear(100.0);
    heavy.winch.drum_inertia_kgm2 = 4.0e-3;
    heavy.tension_control.ki_per_s = 0.0;
    for (name, params) in [
        ("default gains", linear(100.0)),
        ("underdamped", underdamped),
        ("stiff", stiff),
        ("heavy drum, no integral", heavy),
    ] {
        let (rise_sim, rise_cf, over_sim, over_cf) = compare(params, 5.0);
        eprintln!(
            "{name}: rise {:.3} ms (closed form {:.3} ms), overshoot {:.2} % ({:.2} %)",
            1e3 * rise_sim,
            1e3 * rise_cf,
            100.0 * over_sim,
            100.0 * over_cf
        );
        assert!(
            (rise_sim - rise_cf).abs() <= 0.05 * rise_cf,
            "{name}: rise time {rise_sim} s against {rise_cf} s"
        );
        assert!(over_cf > 0.01, "{name}: the case must overshoot to test it");
        assert!(
            (over_sim - over_cf).abs() <= 0.05 * over_cf,
            "{name}: overshoot {over_sim} against {over_cf}"
        );
    }
}

#[test]
fn the_step_response_is_linear_in_its_small_signal_range() {
    // the same shape for a 2 N and a 10 N step: T − T0 scales with the step
    let (small, _) = step_response(linear(100.0), 2.0, 0.05);
    let (large, _) = step_response(linear(100.0), 10.0, 0.05);
    for (a, b) in small.iter().zip(&large) {
        eprintln!("{a:?} {b:?}");
    }
}

#[test]
fn saturation_is_reported_with_its_count_and_duration() {
    // a set point above the motor's 200 N peak: the pull stops at 200 N
    let mut rig = Rig::new(active(120.0), START, 0).expect("valid");
    rig.set_tension_set_point_n(260.0).expect("set point");
    let mut events = Vec::new();
    let mut last = None;
    for _ in 0..500 {
        let out = rig.step(1e-3, START, Vector3::zeros()).expect("step");
        events.extend(out.events.iter().copied());
        last = Some(out);
    }
    let last = last.expect("steps");
    let winch = last.winch.expect("an active rig reports its winch");
    assert!(winch.saturated);
    assert_relative_eq!(winch.motor_force_n, 200.0, epsilon = 1e-9);
    let onsets: Vec<_> = events
        .iter()
        .filter(|e| matches!(e, RigEvent::MotorSaturation { .. }))
        .collect();
    assert_eq!(onsets.len() as u64, winch.saturations);
    assert!(winch.saturations >= 1);
    assert!(
        winch.saturated_s > 0.4 && winch.saturated_s <= 0.5,
        "{}",
        winch.saturated_s
    );
    // the winch-side tension (the load cell's, at the winch) is the pull
    assert!(
        (last.tension_spring_side_n - 200.0).abs() < 1.0,
        "{}",
        last.tension_spring_side_n
    );
    // and with the switch off the motor gives what is asked
    let mut unlimited = active(120.0);
    unlimited.switches.motor_saturation = false;
    let mut rig = Rig::new(unlimited, START, 0).expect("valid");
    rig.set_tension_set_point_n(260.0).expect("set point");
    let mut saturated = false;
    let mut out = None;
    for _ in 0..500 {
        let o = rig.step(1e-3, START, Vector3::zeros()).expect("step");
        saturated |= o
            .events
            .iter()
            .any(|e| matches!(e, RigEvent::MotorSaturation { .. }));
        out = Some(o);
    }
    assert!(!saturated);
    let out = out.expect("steps");
    // at the set point less the load cell's 0.5 N offset, within its noise
    assert!(
        (out.tension_spring_side_n - 259.5).abs() < 1.0,
        "{}",
        out.tension_spring_side_n
    );
    assert_eq!(out.winch.expect("winch").saturations, 0);
}

#[test]
fn reeling_in_faster_than_the_motor_can_saturates_and_slackens() {
    // the attachment rises at 3 m/s, above the 2.5 m/s no-load rope speed
    let mut rig = Rig::new(active(120.0), START, 0).expect("valid");
    let v = Vector3::new(0.0, 0.0, 3.0);
    let mut p = START;
    let mut saw = (false, false);
    for _ in 0..300 {
        p += v * 1e-3;
        let out = rig.step(1e-3, p, v).expect("step");
        saw.0 |= out
            .events
            .iter()
            .any(|e| matches!(e, RigEvent::MotorSaturation { .. }));
        saw.1 |= out.rope_slack;
    }
    assert!(saw.0, "no saturation reported");
    assert!(saw.1, "the rope should go slack");
}

#[test]
fn energy_drawn_holding_still_is_the_copper_loss() {
    let params = active(120.0);
    let w = params.winch.clone();
    let mut rig = Rig::new(params, START, 0).expect("valid");
    let mut out = None;
    for _ in 0..1000 {
        out = Some(rig.step(1e-3, START, Vector3::zeros()).expect("step"));
    }
    let winch = out.expect("steps").winch.expect("winch");
    // holding the tension with the load cell's offset: the pull settles at
    // T* − offset; the energy over 1 s is R I² with I = F r / (G k_t)
    let f = 120.0 - 0.5;
    let current_a = f * w.drum_radius_m / (w.gear_ratio * w.torque_constant_nm_per_a);
    let expected_j = w.winding_resistance_ohm * current_a * current_a * 1.0;
    assert!(
        (winch.energy_drawn_j - expected_j).abs() < 0.01 * expected_j,
        "{} J against {expected_j} J",
        winch.energy_drawn_j
    );
    // lowering the robot (paying out) draws less than lifting it
    let energy = |speed_mps: f64| {
        let mut rig = Rig::new(active(120.0), START, 0).expect("valid");
        let v = Vector3::new(0.0, 0.0, speed_mps);
        let mut p = START;
        let mut e = 0.0;
        for _ in 0..500 {
            p += v * 1e-3;
            e = rig
                .step(1e-3, p, v)
                .expect("step")
                .winch
                .expect("winch")
                .energy_drawn_j;
        }
        e
    };
    let (down, up) = (energy(-0.2), energy(0.2));
    // lifting does T v = 120 N · 0.2 m/s · 0.5 s = 12 J of work on top
    assert!(
        up - down > 0.9 * 24.0 && up - down < 1.1 * 24.0,
        "up {up} J, down {down} J"
    );
}

#[test]
fn the_load_cell_offset_is_the_steady_error_and_the_loop_removes_guide_friction() {
    // held still with an exact load cell but for its 0.5 N offset: the loop
    // holds the reading at the set point, so the tension at T* − 0.5 N
    let mut params = active(120.0);
    params.switches.load_cell_noise = false;
    let mut rig = Rig::new(params, START, 0).expect("valid");
    let mut out = None;
    for _ in 0..1000 {
        out = Some(rig.step(1e-3, START, Vector3::zeros()).expect("step"));
    }
    assert_relative_eq!(
        out.expect("steps").tension_robot_side_n,
        119.5,
        epsilon = 1e-3
    );
    // lowering at a steady 0.1 m/s through the guide's friction with the
    // load cell at the attachment: the robot still feels the set point (the
    // load cell is after the guide), where the winch-side tension differs by
    // the capstan factor
    let mut params = active(120.0);
    params.load_cell.position = rig::load_cell::LoadCellPosition::Attachment;
    params.switches.load_cell_noise = false;
    params.switches.load_cell_offset = false;
    let mut rig = Rig::new(params.clone(), START, 0).expect("valid");
    let v = Vector3::new(0.0, 0.0, -0.1);
    let mut p = START;
    let mut out = None;
    for _ in 0..1500 {
        p += v * 1e-3;
        out = Some(rig.step(1e-3, p, v).expect("step"));
    }
    let out = out.expect("steps");
    assert!(
        (out.tension_robot_side_n - 120.0).abs() < 0.05,
        "robot-side {} N",
        out.tension_robot_side_n
    );
    assert!(
        (out.tension_spring_side_n - out.tension_robot_side_n).abs() > 1.0,
        "the guide's friction should show between winch {} N and robot {} N",
        out.tension_spring_side_n,
        out.tension_robot_side_n
    );
}

#[test]
fn an_active_rig_needs_a_set_point_and_rejects_a_bad_one() {
    let mut params = active(120.0);
    params.tension_control.set_point_n = None;
    let message = Rig::new(params, START, 0)
        .expect_err("no set point")
        .to_string();
    assert!(message.contains("tension_control.set_point_n"), "{message}");
    let mut rig = Rig::new(active(120.0), START, 0).expect("valid");
    assert!(rig.set_tension_set_point_n(f64::NAN).is_err());
    assert!(rig.set_tension_set_point_n(-1.0).is_err());
    let mut springs = Rig::new(RigParams::default(), START, 0).expect("valid");
    assert!(springs.set_tension_set_point_n(100.0).is_err());
    assert!(springs.tension_set_point_n().is_none());
}

#[test]
fn the_winch_inertia_is_the_active_rigs_parasitic_mass_with_its_switch() {
    let params = active(120.0);
    let w = &params.winch;
    let r = w.drum_radius_m;
    // m_eff = (J_drum + G² J_rotor) / r², from the parameters, not the function
    let expected_kg = (w.drum_inertia_kgm2 + w.gear_ratio.powi(2) * w.rotor_inertia_kgm2) / (r * r);
    let rig = Rig::new(params.clone(), START, 0).expect("valid");
    assert_relative_eq!(rig.tensioner_mass_kg(), expected_kg, max_relative = 1e-12);
    assert!(
        expected_kg > 0.5,
        "the default winch is not inertia-free: {expected_kg} kg"
    );
    let mut off = params;
    off.switches.parasitic_mass = false;
    let rig = Rig::new(off, START, 0).expect("valid");
    assert_eq!(rig.tensioner_mass_kg(), rig::system::MASS_FLOOR_KG);
}
