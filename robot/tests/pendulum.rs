//! A single rigid link on a revolute joint swings with the closed-form compound-
//! pendulum period T = 2π √(I_O / (m g L)) (small angle) in both articulations:
//! protects the inertia, joint-frame and integration conventions.

use nalgebra::{Isometry3, Matrix3, Vector3};
use robot::actuator::ActuatorParams;
use robot::model::{Joint, JointKind, JointLimits, Link, RobotModel};
use robot::{ArticulationKind, RobotWorld, WorldParams};

fn pendulum() -> (RobotModel, f64) {
    let (m, l, r) = (2.0, 0.4, 0.02);
    let ic = Matrix3::from_diagonal(&Vector3::new(
        m * l * l / 12.0,
        0.5 * m * r * r,
        m * l * l / 12.0,
    ));
    let base = Link {
        name: "stand".into(),
        mass_kg: 1.0,
        com_in_link_m: Vector3::zeros(),
        inertia_kgm2: Matrix3::identity() * 0.01,
        collisions: vec![],
        visuals: vec![],
        removable: false,
    };
    // rod hanging along −z in its frame, CoM at L/2 below the pivot
    let rod = Link {
        name: "rod".into(),
        mass_kg: m,
        com_in_link_m: Vector3::new(0.0, 0.0, -0.5 * l),
        inertia_kgm2: Matrix3::from_diagonal(&Vector3::new(ic[(0, 0)], ic[(0, 0)], ic[(1, 1)])),
        collisions: vec![],
        visuals: vec![],
        removable: false,
    };
    let j = Joint {
        name: "pivot".into(),
        kind: JointKind::Continuous,
        parent: 0,
        child: 1,
        parent_from_joint: Isometry3::identity(),
        axis: Vector3::y_axis(),
        limits: JointLimits {
            lower: None,
            upper: None,
            effort: f64::INFINITY,
            velocity: f64::INFINITY,
        },
        actuation: Default::default(),
    };
    let model = RobotModel::new("pendulum", vec![base, rod], vec![j], vec![], vec![0.0]).unwrap();
    let i_pivot = ic[(0, 0)] + m * (0.5 * l) * (0.5 * l);
    let period = 2.0 * std::f64::consts::PI * (i_pivot / (m * 9.81 * 0.5 * l)).sqrt();
    (model, period)
}

fn measured_period(kind: ArticulationKind) -> (f64, f64) {
    let (model, expected) = pendulum();
    let actuator = ActuatorParams {
        model: robot::actuator::ActuatorModel::Explicit,
        kp_nm_per_rad: 0.0,
        kd_nms_per_rad: 0.0,
        armature_kgm2: 0.0,
        coulomb_friction_nm: 0.0,
        viscous_friction_nms_per_rad: 0.0,
        ..ActuatorParams::default()
    };
    let params = WorldParams {
        articulation: kind,
        fixed_base: true,
        floor: false,
        dt_s: 0.001,
        actuator,
        ..WorldParams::default()
    };
    let q0 = 0.05;
    let mut w =
        RobotWorld::new(&model, params, Isometry3::translation(0.0, 0.0, 1.0), &[q0]).unwrap();
    // upward zero crossings of q
    let mut crossings = Vec::new();
    let mut prev = w.joint_positions()[0];
    for _ in 0..6000 {
        w.step().unwrap();
        let q = w.joint_positions()[0];
        if prev < 0.0 && q >= 0.0 {
            let frac = prev / (prev - q);
            crossings.push(w.time_s() - w.dt_s() * (1.0 - frac));
        }
        prev = q;
    }
    assert!(
        crossings.len() >= 3,
        "pendulum did not swing: {crossings:?}"
    );
    let periods = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    (periods, expected)
}

#[test]
fn impulse_joint_pendulum_period_matches_closed_form_within_half_a_percent() {
    let (t, expected) = measured_period(ArticulationKind::ImpulseJoints);
    // finite-amplitude correction at 0.05 rad is 1.6e-4, well inside the tolerance
    assert!(
        ((t - expected) / expected).abs() < 0.005,
        "T = {t}, expected {expected}"
    );
}

#[test]
fn multibody_pendulum_period_matches_closed_form_within_half_a_percent() {
    let (t, expected) = measured_period(ArticulationKind::Multibody);
    assert!(
        ((t - expected) / expected).abs() < 0.005,
        "T = {t}, expected {expected}"
    );
}

#[test]
fn reduced_pendulum_period_matches_closed_form_within_half_a_percent() {
    let (t, expected) = measured_period(ArticulationKind::Reduced);
    assert!(
        ((t - expected) / expected).abs() < 0.005,
        "T = {t}, expected {expected}"
    );
}
