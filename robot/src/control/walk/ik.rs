//! Leg kinematics of a hip-yaw (z) → hip-pitch (y) → knee-pitch (y) chain, read
//! from a [`RobotModel`]'s joint origins and axes: forward kinematics, the
//! closed-form inverse kinematics and the foot Jacobian.
//!
//! Geometry (all read from the model): the hip-yaw joint frame H sits at
//! `parent_from_joint` of the yaw joint in the base frame. In H, the hip-pitch
//! origin is at `a = (a_x, a_y, a_z)`; in the thigh frame the knee is at
//! `l1 = (l1_x, l1_y, l1_z)`; in the shank frame the foot point (centre of the
//! foot sphere, or the foot link origin) is at `l2`. Both pitch axes are ±y and
//! their frames are not rotated, so every y offset is constant:
//! `d = a_y + l1_y + l2_y` is the foot's lateral offset from the leg plane.
//!
//! Inverse kinematics for a foot point p_H = (x, y, z) in H:
//! - yaw: ψ = atan2(y, x) − asin(d / ρ), ρ = √(x² + y²) (the leg plane must
//!   pass at distance d from the yaw axis; the solution with the foot on +x);
//! - in the leg plane, u = (√(ρ² − d²) − a_x, z − a_z); write φ(v) = atan2(−v_z, v_x),
//!   the angle a rotation R_y(θ) adds to (φ(R_y(θ) v) = φ(v) + θ);
//! - knee: |L1 + R_y(θ₂) L2|² = |u|², i.e.
//!   cos(φ(L2) + θ₂ − φ(L1)) = (|u|² − |L1|² − |L2|²) / (2 |L1| |L2|), two branches,
//!   the one nearer the reference configuration is taken;
//! - hip pitch: θ₁ = φ(u) − φ(L1 + R_y(θ₂) L2).
//!
//! Out-of-reach targets are projected onto the workspace boundary (the cosine is clamped).

use crate::control::ControlError;
use crate::model::{Geometry, JointKind, RobotModel};
use nalgebra::{Isometry3, Matrix3, Point3, Vector2, Vector3};

/// One leg's chain: joint indices (actuated order), geometry and joint limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    /// Name of the foot link.
    pub foot_link_name: String,
    /// Foot link index in the merged model.
    pub foot_link: usize,
    /// Actuated-joint indices of hip yaw, hip pitch, knee.
    pub joint_index: [usize; 3],
    /// Sign of each joint's axis against the chain's (z, y, y): q_chain = sign · q.
    pub axis_sign: [f64; 3],
    /// Hip-yaw joint frame in the base frame (q = 0).
    pub base_from_hip: Isometry3<f64>,
    /// Hip-pitch origin in the hip-yaw frame (m).
    pub a_m: Vector3<f64>,
    /// Knee origin in the thigh frame (m).
    pub l1_m: Vector3<f64>,
    /// Foot point in the shank frame (m).
    pub l2_m: Vector3<f64>,
    /// Foot sphere radius (m); 0 if the foot has no sphere.
    pub foot_radius_m: f64,
    /// Joint limits (lower, upper) (rad), model sign convention.
    pub limits_rad: [(f64, f64); 3],
}

fn phi(v: Vector2<f64>) -> f64 {
    // v = (x, z)
    (-v.y).atan2(v.x)
}

fn rot_y(v: Vector2<f64>, theta: f64) -> Vector2<f64> {
    // R_y(θ)(x, z) = (x cosθ + z sinθ, −x sinθ + z cosθ)
    let (s, c) = theta.sin_cos();
    Vector2::new(v.x * c + v.y * s, -v.x * s + v.y * c)
}

fn wrap(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut a = a % two_pi;
    if a > std::f64::consts::PI {
        a -= two_pi;
    } else if a < -std::f64::consts::PI {
        a += two_pi;
    }
    a
}

fn chain_error(what: &str, leg: &str, detail: String) -> ControlError {
    ControlError::InvalidParameter {
        name: format!("leg ending in `{leg}`: {what}"),
        value: detail,
        allowed:
            "a hip-yaw (z) -> hip-pitch (y) -> knee-pitch (y) chain with unrotated pitch frames"
                .into(),
    }
}

impl Leg {
    /// Read every leg (leaf link) of `model` (merged internally). Errors name the leg
    /// and the part of the chain that does not fit.
    pub fn from_model(model: &RobotModel) -> Result<Vec<Leg>, ControlError> {
        let m = model.merged();
        let actuated: Vec<usize> = m
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.is_actuated())
            .map(|(i, _)| i)
            .collect();
        let mut legs = Vec::new();
        for foot in m.leaf_links() {
            let name = m.links[foot].name.clone();
            let mut chain = Vec::new();
            let mut link = foot;
            while let Some(j) = m.parent_joint(link) {
                let ji = m
                    .joints
                    .iter()
                    .position(|x| std::ptr::eq(x, j))
                    .unwrap_or(0);
                chain.push(ji);
                link = j.parent;
            }
            chain.reverse();
            if chain.len() != 3 {
                return Err(chain_error(
                    "joint count",
                    &name,
                    format!("{} joints from the base", chain.len()),
                ));
            }
            let js: Vec<_> = chain.iter().map(|&i| &m.joints[i]).collect();
            let expected = [Vector3::z(), Vector3::y(), Vector3::y()];
            let mut sign = [1.0; 3];
            for k in 0..3 {
                if js[k].kind != JointKind::Revolute && js[k].kind != JointKind::Continuous {
                    return Err(chain_error("joint kind", &name, js[k].kind.as_str().into()));
                }
                let d = js[k].axis.dot(&expected[k]);
                if (d.abs() - 1.0).abs() > 1e-6 {
                    return Err(chain_error(
                        "joint axis",
                        &name,
                        format!("{:?} of `{}`", js[k].axis.into_inner(), js[k].name),
                    ));
                }
                sign[k] = d.signum();
            }
            for j in &js[1..3] {
                if j.parent_from_joint.rotation.angle() > 1e-9 {
                    return Err(chain_error(
                        "joint frame rotation",
                        &name,
                        format!("`{}` is rotated", j.name),
                    ));
                }
            }
            let (foot_point, radius) = m.links[foot]
                .collisions
                .iter()
                .find_map(|c| match c.geometry {
                    Geometry::Sphere { radius_m } => {
                        Some((c.link_from_shape.translation.vector, radius_m))
                    }
                    _ => None,
                })
                .unwrap_or((Vector3::zeros(), 0.0));
            let joint_index =
                [0, 1, 2].map(|k| actuated.iter().position(|&a| a == chain[k]).unwrap_or(0));
            let limits_rad = [0, 1, 2].map(|k| {
                let l = js[k].limits;
                (
                    l.lower.unwrap_or(-std::f64::consts::PI),
                    l.upper.unwrap_or(std::f64::consts::PI),
                )
            });
            legs.push(Leg {
                foot_link_name: name,
                foot_link: foot,
                joint_index,
                axis_sign: sign,
                base_from_hip: js[0].parent_from_joint,
                a_m: js[1].parent_from_joint.translation.vector,
                l1_m: js[2].parent_from_joint.translation.vector,
                l2_m: foot_point,
                foot_radius_m: radius,
                limits_rad,
            });
        }
        Ok(legs)
    }

    /// This leg's joint angles (hip yaw, hip pitch, knee) from a full joint vector.
    pub fn leg_q(&self, q: &[f64]) -> [f64; 3] {
        self.joint_index.map(|i| q.get(i).copied().unwrap_or(0.0))
    }

    /// Foot point in the base frame at leg joint angles `q` (model sign convention).
    pub fn foot_in_base(&self, q: [f64; 3]) -> Vector3<f64> {
        let (psi, t1, t2) = (
            self.axis_sign[0] * q[0],
            self.axis_sign[1] * q[1],
            self.axis_sign[2] * q[2],
        );
        let l1 = Vector2::new(self.l1_m.x, self.l1_m.z);
        let l2 = Vector2::new(self.l2_m.x, self.l2_m.z);
        let p = rot_y(l1 + rot_y(l2, t2), t1) + Vector2::new(self.a_m.x, self.a_m.z);
        let d = self.a_m.y + self.l1_m.y + self.l2_m.y;
        let in_plane = Vector3::new(p.x, d, p.y);
        let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), psi);
        (self.base_from_hip * Point3::from(r * in_plane)).coords
    }

    /// Joint angles placing the foot point at `p_base` (base frame), choosing the knee
    /// branch nearer `q_ref`; angles are clamped into the joint limits.
    pub fn inverse(&self, p_base: &Vector3<f64>, q_ref: [f64; 3]) -> [f64; 3] {
        let p = self.base_from_hip.inverse() * Point3::from(*p_base);
        let d = self.a_m.y + self.l1_m.y + self.l2_m.y;
        let rho = (p.x * p.x + p.y * p.y).sqrt().max(d.abs() + 1e-6);
        let psi = p.y.atan2(p.x) - (d / rho).asin();
        let x_plane = (rho * rho - d * d).max(0.0).sqrt();
        let u = Vector2::new(x_plane - self.a_m.x, p.z - self.a_m.z);
        let l1 = Vector2::new(self.l1_m.x, self.l1_m.z);
        let l2 = Vector2::new(self.l2_m.x, self.l2_m.z);
        let (r1, r2) = (l1.norm(), l2.norm());
        let c = ((u.norm_squared() - r1 * r1 - r2 * r2) / (2.0 * r1 * r2)).clamp(-1.0, 1.0);
        let base = phi(l1) - phi(l2);
        let ref_t2 = self.axis_sign[2] * q_ref[2];
        let cands = [wrap(c.acos() + base), wrap(-c.acos() + base)];
        let t2 = if (cands[0] - ref_t2).abs() <= (cands[1] - ref_t2).abs() {
            cands[0]
        } else {
            cands[1]
        };
        let t1 = wrap(phi(u) - phi(l1 + rot_y(l2, t2)));
        let q = [
            self.axis_sign[0] * wrap(psi),
            self.axis_sign[1] * t1,
            self.axis_sign[2] * t2,
        ];
        [0, 1, 2].map(|k| q[k].clamp(self.limits_rad[k].0, self.limits_rad[k].1))
    }

    /// Foot Jacobian ∂p_base/∂q (base frame, columns hip yaw, hip pitch, knee).
    pub fn jacobian(&self, q: [f64; 3]) -> Matrix3<f64> {
        // central differences of the closed-form forward kinematics (exact to ~1e-10)
        let h = 1e-6;
        let mut jac = Matrix3::zeros();
        for k in 0..3 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            jac.set_column(
                k,
                &((self.foot_in_base(qp) - self.foot_in_base(qm)) / (2.0 * h)),
            );
        }
        jac
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::magnecko;
    use approx::assert_relative_eq;

    #[test]
    fn forward_kinematics_matches_the_model_link_poses() {
        let model = magnecko::model();
        let m = model.merged();
        let legs = Leg::from_model(&model).unwrap();
        assert_eq!(legs.len(), 4);
        let q: Vec<f64> = (0..12).map(|i| 0.3 * ((i as f64) * 1.7).sin()).collect();
        let poses = m.link_poses(&q).unwrap();
        for leg in &legs {
            let expected = poses[leg.foot_link] * Point3::from(leg.l2_m);
            assert_relative_eq!(
                leg.foot_in_base(leg.leg_q(&q)),
                expected.coords,
                epsilon = 1e-12
            );
        }
        assert_relative_eq!(legs[0].foot_radius_m, magnecko::FOOT_RADIUS_M);
    }

    #[test]
    fn inverse_kinematics_round_trips_inside_the_workspace() {
        let legs = Leg::from_model(&magnecko::model()).unwrap();
        for leg in &legs {
            for k in 0..20 {
                let f = k as f64;
                let q = [
                    0.5 * (0.7 * f).sin(),
                    -0.3 + 0.6 * (1.3 * f).cos(),
                    1.2 + 0.8 * (0.9 * f).sin(),
                ];
                let p = leg.foot_in_base(q);
                let back = leg.inverse(&p, magnecko::DEFAULT_LEG_Q_RAD);
                assert_relative_eq!(leg.foot_in_base(back), p, epsilon = 1e-9);
                for i in 0..3 {
                    assert_relative_eq!(back[i], q[i], epsilon = 1e-7);
                }
            }
        }
    }

    #[test]
    fn jacobian_columns_are_axis_cross_lever() {
        // revolute joint k: column = a_k × (p_foot − p_k), a closed form independent of the FD
        let model = magnecko::model();
        let m = model.merged();
        let leg = &Leg::from_model(&model).unwrap()[1];
        let q = magnecko::model().default_q;
        let poses = m.link_poses(&q).unwrap();
        let foot = leg.foot_in_base(leg.leg_q(&q));
        let jac = leg.jacobian(leg.leg_q(&q));
        let actuated: Vec<_> = m.actuated_joints().collect();
        for k in 0..3 {
            let j = actuated[leg.joint_index[k]];
            let f = poses[j.parent] * j.parent_from_joint;
            let a = f.rotation * j.axis.into_inner();
            let col = a.cross(&(foot - f.translation.vector));
            assert_relative_eq!(jac.column(k).into_owned(), col, epsilon = 1e-8);
        }
    }
}
