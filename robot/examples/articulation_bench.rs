//! Steps/s, stability and standing accuracy of the four articulation × actuator
//! combinations with the built-in robot standing under PD + leg gravity compensation
//! (command refreshed at 50 Hz), at several physics steps.
//! Run: `cargo run --release -p robot --example articulation_bench [dt_ms ...]`.

use nalgebra::Vector3;
use robot::actuator::{ActuatorModel, JointCommand};
use robot::gravity_comp::leg_gravity_torques;
use robot::statics::static_joint_torques;
use robot::{ArticulationKind, RobotWorld, WorldParams, magnecko};
use std::time::Instant;

/// Largest |τ + τ_f − τ_ref| / max |τ_ref|, τ_ref the static inverse dynamics from
/// the measured foot forces ([`static_joint_torques`], as in tests/standing_torques.rs).
fn torque_error(w: &RobotWorld, g: &Vector3<f64>) -> f64 {
    let reference = static_joint_torques(w.model(), &w.world_from_links(), g, &w.foot_contacts());
    let scale = reference.iter().fold(0.0_f64, |a, t| a.max(t.abs()));
    let (tau, fr) = (w.joint_torques(), w.joint_friction_torques());
    (0..tau.len())
        .map(|k| (tau[k] + fr[k] - reference[k]).abs() / scale)
        .fold(0.0, f64::max)
}

fn main() {
    let dts_ms: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let dts_ms = if dts_ms.is_empty() {
        vec![2.0, 4.0, 5.0, 8.0]
    } else {
        dts_ms
    };
    let g = Vector3::new(0.0, 0.0, -9.81);
    println!(
        "| kind | actuator | dt (ms) | steps/s | x real time | stands | torque error | max abs qdot (rad/s) |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for &dt_ms in &dts_ms {
        for kind in [ArticulationKind::ImpulseJoints, ArticulationKind::Multibody] {
            for act in [ActuatorModel::Explicit, ActuatorModel::Implicit] {
                let mut params = WorldParams {
                    articulation: kind,
                    dt_s: dt_ms * 1e-3,
                    ..magnecko::world_params(-g.z)
                };
                params.actuator.model = act;
                let mut w = magnecko::standing_world(params).expect("world");
                let decimation = ((0.02 / params.dt_s).round() as usize).max(1);
                // 4 s simulated: 2 s to settle, 2 s timed
                let steps = (4.0 / params.dt_s).round() as usize;
                let mut t0 = Instant::now();
                let mut ok = true;
                for k in 0..steps {
                    if k == steps / 2 {
                        t0 = Instant::now();
                    }
                    if k % decimation == 0 {
                        let ff = leg_gravity_torques(w.model(), &w.world_from_links(), &g);
                        w.set_command(JointCommand::new(w.model().default_q.clone(), ff))
                            .expect("cmd");
                    }
                    if w.step().is_err() {
                        ok = false;
                        break;
                    }
                }
                let timed = steps - steps / 2;
                let el = t0.elapsed().as_secs_f64();
                let h = w.world_from_base().translation.z;
                let contacts = w.foot_contacts();
                let stands = ok && h > 0.2 && h < 0.32 && contacts.iter().all(|c| c.in_contact);
                let vmax = w
                    .joint_velocities()
                    .iter()
                    .fold(0.0_f64, |a, v| a.max(v.abs()));
                let err = if stands {
                    format!("{:.2} %", 100.0 * torque_error(&w, &g))
                } else {
                    "-".into()
                };
                println!(
                    "| {kind:?} | {act:?} | {dt_ms} | {:.0} | {:.0} | {} | {err} | {vmax:.1e} |",
                    timed as f64 / el,
                    timed as f64 * params.dt_s / el,
                    if stands { "yes" } else { "no" },
                );
            }
        }
    }
}
