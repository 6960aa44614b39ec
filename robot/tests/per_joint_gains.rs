//! Per-joint PD gains in `JointCommand` are honoured by both actuator models in both
//! articulations: a fixed-base robot held under Earth gravity without feed-forward
//! settles where every joint's torque is its own kp_j (q*_j − q_j) − kd_j q̇_j
//! (within 1 % of the largest torque), and the stiffened joint deflects less than
//! with the global gain.

use nalgebra::Isometry3;
use robot::actuator::{ActuatorModel, JointCommand};
use robot::{ArticulationKind, RobotWorld, WorldParams, magnecko};

/// Settle for 2 s with `kp`, `kd` per joint (empty = global); returns (q, τ, q̇).
fn settle(
    kind: ArticulationKind,
    model_kind: ActuatorModel,
    kp: &[f64],
    kd: &[f64],
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let model = magnecko::model();
    let mut params = WorldParams {
        articulation: kind,
        fixed_base: true,
        floor: false,
        ..WorldParams::default()
    };
    params.actuator = magnecko::actuator_params();
    params.actuator.model = model_kind;
    // friction off so that the joint torque is the PD torque alone
    params.actuator.coulomb_friction_nm = 0.0;
    params.actuator.viscous_friction_nms_per_rad = 0.0;
    let start = Isometry3::translation(0.0, 0.0, 0.5);
    let mut w = RobotWorld::new(&model, params, start, &model.default_q).unwrap();
    let n = model.default_q.len();
    w.set_command(
        JointCommand::new(model.default_q.clone(), vec![0.0; n])
            .with_gains(kp.to_vec(), kd.to_vec()),
    )
    .unwrap();
    for _ in 0..1000 {
        w.step().unwrap();
    }
    (
        w.joint_positions(),
        w.joint_torques().to_vec(),
        w.joint_velocities(),
    )
}

/// `check_law`: compare τ with the law on the read state (not for impulse joints +
/// implicit: there rapier's motor holds a state offset from q, ≈ 13 % of the torque
/// here, see docs/robot-models.md; only the deflection is checked).
fn check(kind: ArticulationKind, model_kind: ActuatorModel, check_law: bool) {
    let p = magnecko::actuator_params();
    let q_def = magnecko::model().default_q;
    let n = q_def.len();
    // stiffen the front-left hip pitch (joint 1) threefold, soften the knee (joint 2)
    let mut kp = vec![p.kp_nm_per_rad; n];
    kp[1] *= 3.0;
    kp[2] *= 0.5;
    let mut kd = vec![p.kd_nms_per_rad; n];
    kd[1] *= 2.0;
    let (q_g, _, _) = settle(kind, model_kind, &[], &[]);
    let (q, tau, qd) = settle(kind, model_kind, &kp, &kd);
    let scale = tau.iter().fold(0.0_f64, |a, t| a.max(t.abs()));
    assert!(scale > 1.0, "no gravity load: {tau:?}");
    for k in (0..n).filter(|_| check_law) {
        let law = kp[k] * (q_def[k] - q[k]) - kd[k] * qd[k];
        assert!(
            (tau[k] - law).abs() < 0.01 * scale,
            "{kind:?} {model_kind:?} joint {k}: τ = {} vs kp_j(q*−q) − kd_j q̇ = {law} (q̇ = {})",
            tau[k],
            qd[k]
        );
    }
    let (d_global, d_stiff) = ((q_def[1] - q_g[1]).abs(), (q_def[1] - q[1]).abs());
    assert!(
        d_stiff < 0.5 * d_global,
        "{kind:?} {model_kind:?}: stiffened joint deflects {d_stiff} vs {d_global} rad"
    );
}

#[test]
fn per_joint_gains_explicit_every_articulation() {
    check(
        ArticulationKind::ImpulseJoints,
        ActuatorModel::Explicit,
        true,
    );
    check(ArticulationKind::Multibody, ActuatorModel::Explicit, true);
    check(ArticulationKind::Reduced, ActuatorModel::Explicit, true);
}

#[test]
fn per_joint_gains_implicit_every_articulation() {
    check(
        ArticulationKind::ImpulseJoints,
        ActuatorModel::Implicit,
        false,
    );
    check(ArticulationKind::Multibody, ActuatorModel::Implicit, true);
    check(ArticulationKind::Reduced, ActuatorModel::Implicit, true);
}

#[test]
fn per_joint_gain_vectors_of_wrong_length_are_rejected() {
    let model = magnecko::model();
    let mut w = RobotWorld::new(
        &model,
        WorldParams::default(),
        Isometry3::translation(0.0, 0.0, 0.5),
        &model.default_q,
    )
    .unwrap();
    let n = model.default_q.len();
    let c =
        JointCommand::new(model.default_q.clone(), vec![0.0; n]).with_gains(vec![1.0; 3], vec![]);
    assert!(w.set_command(c).is_err());
}
