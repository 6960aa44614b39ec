//! Steps/s and standing accuracy of the two articulations with the built-in robot
//! standing under PD + leg gravity compensation at dt = 2 ms.
//! Run: `cargo run --release -p robot --example articulation_bench`.

use nalgebra::{Isometry3, Vector3};
use robot::actuator::{ActuatorModel, JointCommand};
use robot::gravity_comp::leg_gravity_torques;
use robot::{ArticulationKind, RobotWorld, WorldParams, magnecko};
use std::time::Instant;

fn main() {
    let model = magnecko::model();
    for kind in [ArticulationKind::ImpulseJoints, ArticulationKind::Multibody] {
        for act in [ActuatorModel::Implicit, ActuatorModel::Explicit] {
            let mut params = WorldParams {
                articulation: kind,
                ..WorldParams::default()
            };
            params.actuator = magnecko::actuator_params();
            params.actuator.model = act;
            let start = Isometry3::translation(0.0, 0.0, magnecko::default_base_height_m() + 0.002);
            let mut w = RobotWorld::new(&model, params, start, &model.default_q).expect("world");
            let g = Vector3::new(0.0, 0.0, -9.81);
            let steps = 10_000;
            let t0 = Instant::now();
            for k in 0..steps {
                if k % 10 == 0 {
                    // 50 Hz policy rate at dt = 2 ms
                    let ff = leg_gravity_torques(w.model(), &w.world_from_links(), &g);
                    w.set_command(JointCommand::new(w.model().default_q.clone(), ff))
                        .expect("cmd");
                }
                w.step().expect("step");
            }
            let el = t0.elapsed().as_secs_f64();
            let q = w.joint_positions();
            let err = q
                .iter()
                .zip(&w.model().default_q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let h = w.world_from_base().translation.z;
            println!(
                "{kind:?} {act:?}: {:.0} steps/s ({:.0}x real time), max |q - q_def| = {:.2e} rad, base height {:.4} m",
                steps as f64 / el,
                steps as f64 * w.dt_s() / el,
                err,
                h
            );
        }
    }
}
