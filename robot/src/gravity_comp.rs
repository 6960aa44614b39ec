//! Leg gravity compensation: the feed-forward τ_ff = g_legs(q) that holds each leg's
//! own weight, computed over each leg's links only (the base is excluded), for a
//! configurable gravity vector (paper, MDP: on the rig the legs feel Earth gravity
//! and are compensated for it; in the ideal target-gravity sim, for the target).
//!
//! For joint j with world axis a_j through p_j, the torque that balances the weight
//! of the links below it is τ_j = −a_j · Σ_{i ∈ below(j)} (c_i − p_j) × m_i g,
//! c_i the CoM of link i. Engine-independent: it uses the link poses only.

use crate::model::RobotModel;
use nalgebra::{Isometry3, Point3, Vector3};

/// Leg gravity-compensation torques (N m), one per actuated joint in model order,
/// for link poses `world_from_link` (one per link of `model`, e.g. from the
/// articulation or [`RobotModel::link_poses`]) and gravity `gravity_mps2` (world).
/// Prismatic joints get the force −a_j · Σ m_i g (N).
pub fn leg_gravity_torques(
    model: &RobotModel,
    world_from_link: &[Isometry3<f64>],
    gravity_mps2: &Vector3<f64>,
) -> Vec<f64> {
    // Σ_{i ∈ below(j)} (c_i − p_j) × m_i g = (Σ m_i c_i − M_j p_j) × g, with the
    // subtree sums M_j = Σ m_i and Σ m_i c_i accumulated leaf-to-root in one pass:
    // the joints are depth-first from the base, so in reverse order every child's
    // subtree is complete before it is added to its parent.
    let n = model.links.len();
    let mut mass_kg = vec![0.0; n];
    let mut first_moment_kgm = vec![Vector3::zeros(); n];
    for (l, link) in model.links.iter().enumerate() {
        mass_kg[l] = link.mass_kg;
        first_moment_kgm[l] =
            link.mass_kg * (world_from_link[l] * Point3::from(link.com_in_link_m)).coords;
    }
    for j in model.joints.iter().rev() {
        mass_kg[j.parent] += mass_kg[j.child];
        let child = first_moment_kgm[j.child];
        first_moment_kgm[j.parent] += child;
    }
    let mut out = Vec::with_capacity(model.num_actuated());
    for j in model.actuated_joints() {
        let joint_in_world = world_from_link[j.parent] * j.parent_from_joint;
        let axis = joint_in_world.rotation * j.axis.into_inner();
        let p = joint_in_world.translation.vector;
        let m = mass_kg[j.child];
        let weight = m * gravity_mps2;
        let moment = (first_moment_kgm[j.child] - m * p).cross(gravity_mps2);
        out.push(match j.kind {
            crate::model::JointKind::Prismatic => -axis.dot(&weight),
            _ => -axis.dot(&moment),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn horizontal_thigh_knee_torque_matches_lever_arm() {
        let m = crate::magnecko::model().merged();
        // all legs straight and horizontal: knee holds the shank, hip pitch holds thigh + shank
        let q = vec![0.0; m.num_actuated()];
        let poses = m.link_poses(&q).unwrap();
        let g = Vector3::new(0.0, 0.0, -9.81);
        let tau = leg_gravity_torques(&m, &poses, &g);
        use crate::magnecko::*;
        let knee = SHANK_MASS_KG * 9.81 * 0.5 * SHANK_LENGTH_M;
        let pitch = THIGH_MASS_KG * 9.81 * 0.7 * THIGH_LENGTH_M
            + SHANK_MASS_KG * 9.81 * (THIGH_LENGTH_M + 0.5 * SHANK_LENGTH_M);
        // pitch about +y: holding a leg along +x against −z gravity needs a negative torque
        assert_relative_eq!(tau[2], -knee, epsilon = 1e-9);
        assert_relative_eq!(tau[1], -pitch, epsilon = 1e-9);
        assert_relative_eq!(tau[0], 0.0, epsilon = 1e-9); // yaw axis parallel to gravity
        // linear in g
        let tau2 = leg_gravity_torques(&m, &poses, &(g * 0.5));
        assert_relative_eq!(tau2[1], 0.5 * tau[1], epsilon = 1e-9);
    }
}
