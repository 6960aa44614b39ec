//! Static inverse dynamics of a robot at rest on its feet: the joint torques that
//! hold every link below each joint against gravity and the floor's measured forces
//! on the feet. Engine-independent (link poses and contact forces only), so it is
//! the oracle against which the articulation's standing torques are checked
//! (tests/standing_torques.rs, examples/articulation_bench.rs).

use crate::articulation::FootContact;
use crate::model::{JointKind, RobotModel};
use nalgebra::{Isometry3, Point3, Vector3};

/// Static joint torques (N m, or N for prismatic joints), one per actuated joint in
/// model order, for link poses `world_from_link` (one per link of `model`), gravity
/// `gravity_mps2` (world) and the floor's forces on the feet `contacts`:
///
/// τ_j = −a_j · [Σ_{i below j} (c_i − p_j) × m_i g + Σ_{feet f below j} (x_f − p_j) × F_f],
///
/// a_j the joint's world axis through p_j, c_i the CoM of link i, x_f and F_f a
/// foot's contact point and force; i.e. the Jacobian transpose of the foot forces
/// plus the legs' own weight (prismatic: −a_j · [Σ m_i g + Σ F_f]). With no contacts
/// it equals [`crate::gravity_comp::leg_gravity_torques`]. A contact on a link not
/// below a joint does not load it.
pub fn static_joint_torques(
    model: &RobotModel,
    world_from_link: &[Isometry3<f64>],
    gravity_mps2: &Vector3<f64>,
    contacts: &[FootContact],
) -> Vec<f64> {
    let mut out = Vec::with_capacity(model.num_actuated());
    for j in model.actuated_joints() {
        let joint_in_world = world_from_link[j.parent] * j.parent_from_joint;
        let axis = joint_in_world.rotation * j.axis.into_inner();
        let p = joint_in_world.translation.vector;
        let below = model.subtree(j.child);
        let mut moment = Vector3::zeros();
        let mut force = Vector3::zeros();
        for &l in &below {
            let link = &model.links[l];
            let c = (world_from_link[l] * Point3::from(link.com_in_link_m)).coords;
            let f = link.mass_kg * gravity_mps2;
            moment += (c - p).cross(&f);
            force += f;
        }
        for c in contacts.iter().filter(|c| below.contains(&c.link)) {
            let f = Vector3::from(c.force_world_n);
            moment += (Vector3::from(c.point_world_m) - p).cross(&f);
            force += f;
        }
        out.push(match j.kind {
            JointKind::Prismatic => -axis.dot(&force),
            _ => -axis.dot(&moment),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gravity_comp::leg_gravity_torques;
    use approx::assert_relative_eq;

    #[test]
    fn static_torques_add_the_foot_force_lever_to_the_leg_weight() {
        let m = crate::magnecko::model().merged();
        let q = vec![0.0; m.num_actuated()];
        let poses = m.link_poses(&q).unwrap();
        let g = Vector3::new(0.0, 0.0, -9.81);
        // no contacts: the same as the leg weight alone
        let weight_only = leg_gravity_torques(&m, &poses, &g);
        let none = static_joint_torques(&m, &poses, &g, &[]);
        for (a, b) in none.iter().zip(&weight_only) {
            assert_relative_eq!(*a, *b, epsilon = 1e-12);
        }
        // an upward 10 N force at the end of the first leg's straight horizontal
        // shank: its knee and hip pitch gain −a·(r × F) with r the lever from the joint
        let shank = m.subtree(m.actuated_joints().nth(2).unwrap().child)[0];
        let tip = poses[shank] * Point3::new(crate::magnecko::SHANK_LENGTH_M, 0.0, 0.0);
        let foot = FootContact {
            link: shank,
            in_contact: true,
            force_world_n: [0.0, 0.0, 10.0],
            point_world_m: [tip.x, tip.y, tip.z],
        };
        let with = static_joint_torques(&m, &poses, &g, &[foot]);
        use crate::magnecko::{SHANK_LENGTH_M, THIGH_LENGTH_M};
        // about +y, an upward force at +x: r × F = (0, −x F, 0), so τ = +x F
        assert_relative_eq!(with[2] - none[2], 10.0 * SHANK_LENGTH_M, epsilon = 1e-9);
        assert_relative_eq!(
            with[1] - none[1],
            10.0 * (THIGH_LENGTH_M + SHANK_LENGTH_M),
            epsilon = 1e-9
        );
        // the hip yaw axis is parallel to the force: no load; other legs: none
        assert_relative_eq!(with[0], none[0], epsilon = 1e-9);
        for k in 3..with.len() {
            assert_relative_eq!(with[k], none[k], epsilon = 1e-12);
        }
    }
}
