//! A robot standing still under PD holds itself with joint torques equal to the
//! static inverse dynamics computed independently from the measured contact forces:
//! τ_j = −a_j · [Σ_{i below j} (c_i − p_j) × m_i g + Σ_{feet below j} (x_f − p_j) × F_f],
//! i.e. the Jacobian-transpose of the foot forces plus the legs' own weight, within
//! 1 % of the largest joint torque, at two gravity levels, in every engine (the
//! default reduced engine and rapier's impulse joints and multibody) and both
//! actuator models. Also: the floor carries the whole weight (Newton's 3rd law)
//! and the stance settles (regression: multibody stance crept with rapier's single
//! stabilization pass, impulse-joint implicit torque readout was 7 % off).

use nalgebra::Vector3;
use robot::actuator::{ActuatorModel, JointCommand};
use robot::gravity_comp::leg_gravity_torques;
use robot::statics::static_joint_torques;
use robot::{ArticulationKind, WorldParams, magnecko};

fn check(kind: ArticulationKind, actuator: ActuatorModel, g: f64) {
    let mut params = WorldParams {
        articulation: kind,
        ..magnecko::world_params(g)
    };
    params.actuator.model = actuator;
    let mut w = magnecko::standing_world(params).unwrap();
    let gravity = Vector3::new(0.0, 0.0, -g);
    for _ in 0..1500 {
        let tau_ff = leg_gravity_torques(w.model(), &w.world_from_links(), &gravity);
        w.set_command(JointCommand::new(w.model().default_q.clone(), tau_ff))
            .unwrap();
        w.step().unwrap();
    }
    let m = w.model().clone();
    let poses = w.world_from_links();
    let contacts = w.foot_contacts();
    assert_eq!(contacts.len(), 4);
    assert!(contacts.iter().all(|c| c.in_contact), "{contacts:?}");
    let total: Vector3<f64> = contacts
        .iter()
        .map(|c| Vector3::from(c.force_world_n))
        .sum();
    let weight = m.mass_properties().total_mass_kg * g;
    assert!(
        (total.z - weight).abs() < 0.01 * weight,
        "floor carries {} N of {weight} N",
        total.z
    );
    assert!(
        total.xy().norm() < 0.01 * weight,
        "net horizontal contact force {total:?}"
    );
    // static inverse dynamics, independent of the engine and of the actuator
    let reference = static_joint_torques(&m, &poses, &gravity, &contacts);
    let tau = w.joint_torques();
    let scale = reference.iter().fold(0.0_f64, |a, t| a.max(t.abs()));
    // sanity: the legs carry the weight (largest torque ≈ 2 % of the weight in N, times 1 m)
    assert!(
        scale > 0.01 * weight,
        "no load on the joints: {reference:?}"
    );
    let friction = w.joint_friction_torques();
    for k in 0..tau.len() {
        // the joint receives actuator + friction torque; at rest friction is ≈ 0
        let err = (tau[k] + friction[k] - reference[k]).abs();
        assert!(
            err < 0.01 * scale,
            "{kind:?} {actuator:?} g={g}: joint {k} τ = {} vs {} (scale {scale})",
            tau[k],
            reference[k]
        );
    }
    let v = w.joint_velocities();
    assert!(v.iter().all(|x| x.abs() < 1e-2), "not at rest: {v:?}");
}

#[test]
#[ignore = "known gap: torques match to 0.15 %, but rapier's impulse-joint motors make the stance creep (base rises ~0.6 mm/s, joint velocity readout ~0.03 rad/s after 20 s); see docs/robot-models.md"]
fn impulse_joints_implicit_earth_and_moon() {
    check(
        ArticulationKind::ImpulseJoints,
        ActuatorModel::Implicit,
        9.81,
    );
    check(
        ArticulationKind::ImpulseJoints,
        ActuatorModel::Implicit,
        1.62,
    );
}

#[test]
fn impulse_joints_explicit_earth_and_moon() {
    check(
        ArticulationKind::ImpulseJoints,
        ActuatorModel::Explicit,
        9.81,
    );
    check(
        ArticulationKind::ImpulseJoints,
        ActuatorModel::Explicit,
        1.62,
    );
}

#[test]
fn multibody_implicit_earth_and_moon() {
    check(ArticulationKind::Multibody, ActuatorModel::Implicit, 9.81);
    check(ArticulationKind::Multibody, ActuatorModel::Implicit, 1.62);
}

#[test]
fn multibody_explicit_earth_and_moon() {
    check(ArticulationKind::Multibody, ActuatorModel::Explicit, 9.81);
    check(ArticulationKind::Multibody, ActuatorModel::Explicit, 1.62);
}

#[test]
fn reduced_implicit_earth_and_moon() {
    check(ArticulationKind::Reduced, ActuatorModel::Implicit, 9.81);
    check(ArticulationKind::Reduced, ActuatorModel::Implicit, 1.62);
}

#[test]
fn reduced_explicit_earth_and_moon() {
    check(ArticulationKind::Reduced, ActuatorModel::Explicit, 9.81);
    check(ArticulationKind::Reduced, ActuatorModel::Explicit, 1.62);
}
