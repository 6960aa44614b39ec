//! The reduced engine against closed forms and invariants:
//! - a free-floating robot whose joints are driven (internal forces only) keeps its
//!   linear and angular momentum, and its centre of mass moves on a straight line;
//! - a limp robot spinning in free flight keeps its kinetic energy, and in free
//!   fall its centre of mass falls as ½ g t²;
//! - Coulomb friction: a box pushed at ½μW stays put, pushed at 2μW it slides at
//!   (F − μW)/m;
//! - joint limits hold a limp robot hanging from a welded base.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use robot::actuator::{ActuatorModel, ActuatorParams, JointCommand};
use robot::model::{CollisionShape, Geometry, Link, RobotModel};
use robot::{ArticulationKind, RobotWorld, WorldParams, magnecko};

fn limp_actuator() -> ActuatorParams {
    ActuatorParams {
        model: ActuatorModel::Explicit,
        kp_nm_per_rad: 0.0,
        kd_nms_per_rad: 0.0,
        armature_kgm2: 0.0,
        coulomb_friction_nm: 0.0,
        viscous_friction_nms_per_rad: 0.0,
        ..ActuatorParams::default()
    }
}

/// Centre of mass of the whole robot (world, m) and its mass (kg).
fn com(w: &RobotWorld) -> (Vector3<f64>, f64) {
    let poses = w.world_from_links();
    let mut m = 0.0;
    let mut mc = Vector3::zeros();
    for (l, link) in w.model().links.iter().enumerate() {
        m += link.mass_kg;
        mc += link.mass_kg * (poses[l] * Point3::from(link.com_in_link_m)).coords;
    }
    (mc / m, m)
}

/// `m` floating 2 m up (no floor), base and joints spinning.
fn floating_model(m: &RobotModel, gravity: f64, actuator: ActuatorParams, dt_s: f64) -> RobotWorld {
    let params = WorldParams {
        articulation: ArticulationKind::Reduced,
        floor: false,
        dt_s,
        gravity_mps2: [0.0, 0.0, -gravity],
        actuator,
        ..WorldParams::default()
    };
    let mut w = RobotWorld::new(
        m,
        params,
        Isometry3::translation(0.3, -0.2, 2.0),
        &m.default_q,
    )
    .unwrap();
    let n = m.default_q.len();
    let qd: Vec<f64> = (0..n).map(|k| 2.0 * ((k as f64) * 1.7).sin()).collect();
    w.set_velocity(
        Vector3::new(0.2, -0.1, 0.05),
        Vector3::new(0.3, 0.5, -0.4),
        &qd,
    )
    .unwrap();
    assert_eq!(w.joint_velocities(), qd, "the readout follows");
    w
}

fn floating(gravity: f64, actuator: ActuatorParams, dt_s: f64) -> RobotWorld {
    floating_model(&magnecko::model(), gravity, actuator, dt_s)
}

#[test]
fn driven_joints_in_free_flight_keep_the_momentum_and_the_com_line() {
    let actuator = ActuatorParams {
        kp_nm_per_rad: 25.0,
        kd_nms_per_rad: 0.6,
        ..limp_actuator()
    };
    let mut w = floating(0.0, actuator, 0.0005);
    let (c0, mass) = com(&w);
    let (l0, p0) = w.momentum();
    let v0 = p0 / mass;
    assert!(
        l0.norm() > 0.05 && p0.norm() > 0.5,
        "a trivial start: {l0} {p0}"
    );
    let q_default = w.model().default_q.clone();
    let steps = 2000;
    for s in 0..steps {
        // the legs flail: internal torques only
        let t = s as f64 * w.dt_s();
        let target: Vec<f64> = q_default
            .iter()
            .enumerate()
            .map(|(k, q)| q + 0.4 * (6.0 * t + k as f64).sin())
            .collect();
        w.set_command(JointCommand::new(target, vec![0.0; q_default.len()]))
            .unwrap();
        w.step().unwrap();
    }
    let (l1, p1) = w.momentum();
    let (c1, _) = com(&w);
    let t = steps as f64 * w.dt_s();
    assert!(
        (p1 - p0).norm() < 1e-3 * p0.norm(),
        "linear momentum {p0} -> {p1}"
    );
    assert!(
        (l1 - l0).norm() < 1e-2 * l0.norm(),
        "angular momentum {l0} -> {l1}"
    );
    let line = c0 + v0 * t;
    assert!(
        (c1 - line).norm() < 1e-3,
        "CoM at {c1}, the straight line gives {line}"
    );
    // the joints did move: the check is not of a rigid body
    let moved = w
        .joint_positions()
        .iter()
        .zip(&q_default)
        .any(|(q, d)| (q - d).abs() > 0.1);
    assert!(moved);
}

/// Relative change of the kinetic energy of the limp robot, its joint limits taken
/// out (their inelastic stops would take energy), spinning in free flight for 1 s.
fn kinetic_energy_drift(dt_s: f64) -> f64 {
    let mut m = magnecko::model();
    for j in &mut m.joints {
        j.limits.lower = None;
        j.limits.upper = None;
    }
    let mut w = floating_model(&m, 0.0, limp_actuator(), dt_s);
    let e0 = w.kinetic_energy_j();
    assert!(e0 > 0.5, "a trivial start: {e0} J");
    let q0 = w.joint_positions();
    for _ in 0..(1.0 / dt_s).round() as usize {
        w.step().unwrap();
    }
    let moved = w
        .joint_positions()
        .iter()
        .zip(&q0)
        .any(|(q, d)| (q - d).abs() > 0.5);
    assert!(moved, "the legs did not spin");
    (w.kinetic_energy_j() - e0) / e0
}

#[test]
fn a_limp_robot_spinning_in_free_flight_keeps_its_kinetic_energy_to_first_order_in_dt() {
    let coarse = kinetic_energy_drift(0.001);
    let fine = kinetic_energy_drift(0.0005);
    assert!(
        fine.abs() < 2e-3,
        "kinetic energy drifts {fine} in 1 s at 0.5 ms"
    );
    // semi-implicit Euler: the error halves with the step (a missing or wrong
    // force term would leave an offset that does not)
    let ratio = coarse / fine;
    assert!(
        (1.6..2.4).contains(&ratio),
        "drift {coarse} at 1 ms, {fine} at 0.5 ms: ratio {ratio}"
    );
}

#[test]
fn a_limp_robot_in_free_fall_falls_at_g() {
    let g = 9.81;
    let mut w = floating(g, limp_actuator(), 0.0005);
    let (c0, mass) = com(&w);
    let (_, p0) = w.momentum();
    let v0 = p0 / mass;
    let steps = 2000;
    for _ in 0..steps {
        w.step().unwrap();
    }
    let t = steps as f64 * w.dt_s();
    let (c1, _) = com(&w);
    let expected = c0 + v0 * t + Vector3::new(0.0, 0.0, -0.5 * g * t * t);
    // symplectic Euler under constant g lands ½ g dt t low (2.5 mm here)
    let tol = 0.5 * g * w.dt_s() * t + 1e-4;
    assert!(
        (c1 - expected).norm() < tol,
        "CoM at {c1}, ½ g t² gives {expected} (tolerance {tol} m)"
    );
    let (_, p1) = w.momentum();
    let dp = (p1 - p0) / (mass * t);
    assert!(
        (dp - Vector3::new(0.0, 0.0, -g)).norm() < 1e-3 * g,
        "momentum rate {dp} m/s² per kg"
    );
}

/// A rigid box (0.4 × 0.3 × 0.05 m, 5 kg, no joints) resting on the floor with
/// friction μ, pushed at its centre by a horizontal force of
/// `push_fraction_of_mu_w`·μW for 0.4 s after settling: (its acceleration over the
/// push (m/s²), its speed at the end (m/s)).
fn pushed_box(mu: f64, push_fraction_of_mu_w: f64) -> (f64, f64) {
    let (g, mass, size) = (9.81, 5.0, [0.4, 0.3, 0.05]);
    let inertia = Matrix3::from_diagonal(&Vector3::new(
        mass * (size[1] * size[1] + size[2] * size[2]) / 12.0,
        mass * (size[0] * size[0] + size[2] * size[2]) / 12.0,
        mass * (size[0] * size[0] + size[1] * size[1]) / 12.0,
    ));
    let block = Link {
        name: "box".into(),
        mass_kg: mass,
        com_in_link_m: Vector3::zeros(),
        inertia_kgm2: inertia,
        collisions: vec![CollisionShape {
            link_from_shape: Isometry3::identity(),
            geometry: Geometry::Box { size_m: size },
        }],
        visuals: vec![],
        removable: false,
    };
    let model = RobotModel::new("box", vec![block], vec![], vec![], vec![]).unwrap();
    let params = WorldParams {
        articulation: ArticulationKind::Reduced,
        contact: robot::ContactParams {
            friction: mu,
            ..Default::default()
        },
        gravity_mps2: [0.0, 0.0, -g],
        ..WorldParams::default()
    };
    let mut w =
        RobotWorld::new(&model, params, Isometry3::translation(0.0, 0.0, 0.026), &[]).unwrap();
    for _ in 0..250 {
        w.step().unwrap();
    }
    let x0 = w.world_from_base().translation.x;
    let push = push_fraction_of_mu_w * mu * mass * g;
    let steps = 200;
    for _ in 0..steps {
        let c = w.world_from_base().translation.vector;
        w.apply_external_force(0, c, Vector3::new(push, 0.0, 0.0))
            .unwrap();
        w.step().unwrap();
    }
    let speed = w.base_twist().0.norm();
    let t = steps as f64 * w.dt_s();
    let x = w.world_from_base().translation.x - x0;
    // x = ½ a t² from rest; symplectic Euler's x_n = a dt² n(n+1)/2
    (2.0 * x / (t * (t + w.dt_s())), speed)
}

#[test]
fn coulomb_friction_holds_a_box_below_mu_w_and_slides_it_at_the_closed_form_above() {
    let g = 9.81;
    for mu in [0.1, 0.8] {
        // stuck: at rest at the end; the solver's first steps after the push sets
        // in let it creep by at most 0.1 mm (a < 1e-3 m/s² over 0.4 s)
        let (a, speed) = pushed_box(mu, 0.5);
        assert!(
            a.abs() < 1e-3 && speed < 1e-9,
            "μ = {mu}, pushed at ½μW: a = {a} m/s², speed at the end {speed} m/s"
        );
        let (a, _) = pushed_box(mu, 2.0);
        // (F − μW)/m = (2 − 1) μ g
        let expected = mu * g;
        assert!(
            (a - expected).abs() < 1e-3 * expected,
            "μ = {mu}, pushed at 2μW: a = {a} m/s², closed form {expected}"
        );
    }
}

/// The robot on a welded base, no gravity, every joint pushed by a constant torque
/// of `push_nm` (damped by kd, no stiffness): its joint positions after 3 s.
fn pushed_to_the_stops(push_nm: f64) -> (Vec<f64>, Vec<f64>) {
    let m = magnecko::model();
    let params = WorldParams {
        articulation: ArticulationKind::Reduced,
        fixed_base: true,
        floor: false,
        gravity_mps2: [0.0; 3],
        actuator: ActuatorParams {
            kd_nms_per_rad: 0.3,
            ..limp_actuator()
        },
        ..WorldParams::default()
    };
    let mut w = RobotWorld::new(
        &m,
        params,
        Isometry3::translation(0.0, 0.0, 1.0),
        &m.default_q,
    )
    .unwrap();
    let n = m.default_q.len();
    w.set_command(JointCommand::new(m.default_q.clone(), vec![push_nm; n]))
        .unwrap();
    for _ in 0..1500 {
        w.step().unwrap();
    }
    (w.joint_positions(), w.joint_velocities())
}

#[test]
fn joint_limits_stop_joints_pushed_against_them() {
    let m = magnecko::model();
    let limits: Vec<(f64, f64)> = m
        .actuated_joints()
        .map(|j| (j.limits.lower.unwrap(), j.limits.upper.unwrap()))
        .collect();
    for (push, upper) in [(2.0, true), (-2.0, false)] {
        let (q, v) = pushed_to_the_stops(push);
        for (k, (lo, hi)) in limits.iter().enumerate() {
            let stop = if upper { *hi } else { *lo };
            // at the stop within the solver's slop-free correction (no penetration
            // allowance on limits), and at rest
            assert!(
                (q[k] - stop).abs() < 2e-3,
                "pushed with {push} N m, joint {k} at {} (stop {stop})",
                q[k]
            );
            assert!(v[k].abs() < 1e-3, "joint {k} still moves at {} rad/s", v[k]);
        }
    }
}
