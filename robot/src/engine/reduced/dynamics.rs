//! The tree's dynamics at the current state: forward kinematics, the bias
//! forces C(q, u) by the recursive Newton–Euler algorithm (RBDA §5.3), the mass
//! matrix H(q) by the composite-rigid-body algorithm (RBDA §6.2), its
//! branch-sparse LᵀDL factorisation and solves (RBDA §6.5, Table 6.3), and the
//! Jacobian row of a point velocity.

use super::spatial::{Spatial, SpatialInertia};
use super::{ExternalForce, ReducedArticulation, ReducedError};
use crate::model::JointKind;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// H(q) and C(q, u) at one state ([`ReducedArticulation::dynamics_terms`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsTerms {
    /// Number of generalized velocities n.
    pub dofs: usize,
    /// The mass matrix, n × n row-major, kg / kg m² / kg m.
    pub mass_matrix: Vec<f64>,
    /// The bias forces C(q, u), N / N m.
    pub bias: Vec<f64>,
}

impl ReducedArticulation {
    /// Link poses and twists from the state (the base pose, q, u).
    pub(super) fn kinematics(&mut self) {
        let base = self.world_from_base;
        self.world_from_link[0] = base;
        let (w0, v0) = if self.base_dofs == 6 {
            (
                Vector3::new(self.u[3], self.u[4], self.u[5]),
                Vector3::new(self.u[0], self.u[1], self.u[2]),
            )
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        self.link_twist[0] = (w0, v0);
        for &l in &self.order[1..] {
            let b = &self.bodies[l];
            let (Some(p), Some(k)) = (b.parent, b.joint) else {
                continue;
            };
            let qk = self.q[k];
            let qd = self.u[self.base_dofs + k];
            let world_from_joint = self.world_from_link[p] * b.parent_from_joint;
            let a = world_from_joint.rotation * b.axis;
            let motion = match b.kind {
                JointKind::Prismatic => Isometry3::from_parts(
                    Translation3::from(b.axis * qk),
                    UnitQuaternion::identity(),
                ),
                _ => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_scaled_axis(b.axis * qk),
                ),
            };
            let pose = world_from_joint * motion;
            let (wp, vp) = self.link_twist[p];
            let p_parent = self.world_from_link[p].translation.vector;
            let o = pose.translation.vector;
            // parent's velocity carried to the child's origin, plus the joint's
            let mut w = wp;
            let mut v = vp + wp.cross(&(o - p_parent));
            match b.kind {
                JointKind::Prismatic => v += a * qd,
                _ => w += a * qd,
            }
            self.world_from_link[l] = pose;
            self.link_twist[l] = (w, v);
        }
    }

    /// From the link poses and twists: motion subspaces, body spatial velocities and
    /// inertias, about O = the base origin.
    pub(super) fn bodies_in_origin_frame(&mut self) {
        let o = self.world_from_link[0].translation.vector;
        self.origin_m = o;
        for d in 0..self.base_dofs {
            let mut e = Vector3::zeros();
            e[d % 3] = 1.0;
            self.motion[d] = if d < 3 {
                Spatial {
                    ang: Vector3::zeros(),
                    lin: e,
                }
            } else {
                Spatial {
                    ang: e,
                    lin: Vector3::zeros(),
                }
            };
        }
        for l in 0..self.bodies.len() {
            let b = &self.bodies[l];
            let pose = self.world_from_link[l];
            let (w, v) = self.link_twist[l];
            let r = pose.translation.vector - o;
            // velocity of the body point at O: v_O = v_origin + ω × (O − p)
            self.velocity[l] = Spatial {
                ang: w,
                lin: v - w.cross(&r),
            };
            let rot = pose.rotation.to_rotation_matrix();
            let c = rot * b.com_m + r;
            let ic = rot.matrix() * b.inertia_kgm2 * rot.matrix().transpose();
            let m = b.mass_kg;
            self.inertia[l] = SpatialInertia {
                mass_kg: m,
                h_kgm: c * m,
                i_kgm2: ic + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * m,
            };
            if let (Some(p), Some(dof)) = (b.parent, b.dof) {
                let world_from_joint = self.world_from_link[p] * b.parent_from_joint;
                let a = world_from_joint.rotation * b.axis;
                let pivot = world_from_joint.translation.vector - o;
                self.motion[dof] = match b.kind {
                    JointKind::Prismatic => Spatial {
                        ang: Vector3::zeros(),
                        lin: a,
                    },
                    _ => Spatial {
                        ang: a,
                        lin: pivot.cross(&a),
                    },
                };
            }
        }
    }

    /// The generalized velocity's entry for `dof`.
    pub(super) fn dof_velocity(&self, dof: usize) -> f64 {
        self.u[dof]
    }

    /// Bias forces C(q, u) − Jᵀ f_ext into `self.bias` (RNEA with q̈ = 0).
    pub(super) fn bias_forces(&mut self, gravity_mps2: &Vector3<f64>, external: &[ExternalForce]) {
        let nb = self.bodies.len();
        let mut acc = std::mem::take(&mut self.acc);
        let mut force = std::mem::take(&mut self.force);
        // gravity as a fictitious upward acceleration of the base (RBDA §5.3)
        let mut a0 = Spatial {
            ang: Vector3::zeros(),
            lin: -gravity_mps2,
        };
        if self.base_dofs == 6 {
            // d/dt (ω; v_p + (p − O) × ω) at p = O, beyond S u̇: (0; v_p × ω)
            let (w, v) = self.link_twist[0];
            a0.lin += v.cross(&w);
        }
        acc[0] = a0;
        for &l in &self.order[1..] {
            let b = &self.bodies[l];
            let (Some(p), Some(dof)) = (b.parent, b.dof) else {
                continue;
            };
            let s = self.motion[dof];
            let qd = self.dof_velocity(dof);
            acc[l] = acc[p].add(self.velocity[l].cross_motion(s).scale(qd));
        }
        for l in 0..nb {
            let v = self.velocity[l];
            let iv = self.inertia[l].apply(v);
            force[l] = self.inertia[l].apply(acc[l]).add(v.cross_force(iv));
        }
        let o = self.origin_m;
        for &(l, p, f) in external {
            force[l].ang -= (p - o).cross(&f);
            force[l].lin -= f;
        }
        for &l in self.order[1..].iter().rev() {
            let b = &self.bodies[l];
            let (Some(p), Some(dof)) = (b.parent, b.dof) else {
                continue;
            };
            self.bias[dof] = self.motion[dof].dot(force[l]);
            let f = force[l];
            force[p] = force[p].add(f);
        }
        for d in 0..self.base_dofs {
            self.bias[d] = self.motion[d].dot(force[0]);
        }
        self.acc = acc;
        self.force = force;
    }

    /// Mass matrix into `self.h` (CRBA), dense row-major, both triangles.
    pub(super) fn mass_matrix(&mut self) {
        let n = self.n;
        let mut composite = std::mem::take(&mut self.composite);
        composite.copy_from_slice(&self.inertia);
        for &l in self.order[1..].iter().rev() {
            if let Some(p) = self.bodies[l].parent {
                let c = composite[l];
                composite[p].add(&c);
            }
        }
        self.h.iter_mut().for_each(|x| *x = 0.0);
        for k in 0..n {
            let body = self.dof_body[k];
            let f = composite[body].apply(self.motion[k]);
            self.h[k * n + k] = self.motion[k].dot(f);
            let mut d = self.dof_parent[k];
            while let Some(p) = d {
                let v = self.motion[p].dot(f);
                self.h[k * n + p] = v;
                self.h[p * n + k] = v;
                d = self.dof_parent[p];
            }
        }
        self.composite = composite;
    }

    /// H = Lᵀ D L in place in `h_factor` (RBDA Table 6.3): afterwards the diagonal
    /// holds D and the entries (k, i), i an ancestor of k, hold L.
    pub(super) fn factor(&mut self) -> Result<(), ReducedError> {
        let n = self.n;
        let h = &mut self.h_factor;
        for k in (0..n).rev() {
            let dk = h[k * n + k];
            if !(dk > 0.0 && dk.is_finite()) {
                return Err(ReducedError::Singular(k));
            }
            let mut i = self.dof_parent[k];
            while let Some(ii) = i {
                let a = h[k * n + ii] / dk;
                let mut j = Some(ii);
                while let Some(jj) = j {
                    h[ii * n + jj] -= a * h[k * n + jj];
                    j = self.dof_parent[jj];
                }
                h[k * n + ii] = a;
                i = self.dof_parent[ii];
            }
        }
        Ok(())
    }

    /// x ← L⁻ᵀ x (the first half of a solve).
    pub(super) fn solve_lt(&self, x: &mut [f64]) {
        let n = self.n;
        for i in (0..n).rev() {
            let xi = x[i];
            if xi == 0.0 {
                continue;
            }
            let mut j = self.dof_parent[i];
            while let Some(jj) = j {
                x[jj] -= self.h_factor[i * n + jj] * xi;
                j = self.dof_parent[jj];
            }
        }
    }

    /// x ← L⁻¹ D⁻¹ x (the second half of a solve).
    pub(super) fn solve_dl(&self, x: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            x[i] /= self.h_factor[i * n + i];
        }
        for i in 0..n {
            let mut j = self.dof_parent[i];
            let mut s = x[i];
            while let Some(jj) = j {
                s -= self.h_factor[i * n + jj] * x[jj];
                j = self.dof_parent[jj];
            }
            x[i] = s;
        }
    }

    /// The Jacobian row of the velocity of world point `p` (of body `body`) along
    /// world direction `e`, into `row` (length n, zeroed first).
    pub(super) fn point_row(
        &self,
        body: usize,
        p: &Vector3<f64>,
        e: &Vector3<f64>,
        row: &mut [f64],
    ) {
        row.iter_mut().for_each(|x| *x = 0.0);
        // unit force e at p, as a spatial force about O: (r × e; e)
        let f = Spatial {
            ang: (p - self.origin_m).cross(e),
            lin: *e,
        };
        let mut d = self.bodies[body].dof.or(if self.base_dofs > 0 {
            Some(self.base_dofs - 1)
        } else {
            None
        });
        while let Some(k) = d {
            row[k] = self.motion[k].dot(f);
            d = self.dof_parent[k];
        }
    }

    /// The equations of motion's terms at the current state, H(q) u̇ + C(q, u) = τ:
    /// the mass matrix H (CRBA, RBDA §6.2) and the bias C (RNEA with u̇ = 0,
    /// RBDA §5.3: Coriolis, centrifugal, gyroscopic and gravity), without the
    /// armature, the drives and any contact. Coordinates as the engine's: for a
    /// floating base (velocity of the base-frame origin, angular velocity), both
    /// in world axes, then q̇ in model joint order. For inspection and for
    /// checking the engine against another (tools/oracle/).
    pub fn dynamics_terms(&mut self, gravity_mps2: &Vector3<f64>) -> DynamicsTerms {
        self.kinematics();
        self.bodies_in_origin_frame();
        self.bias_forces(gravity_mps2, &[]);
        self.mass_matrix();
        DynamicsTerms {
            dofs: self.n,
            mass_matrix: self.h.clone(),
            bias: self.bias.clone(),
        }
    }

    /// Inverse effective mass of the world point `p_world_m` fixed to body `body`,
    /// 1/kg (3×3, world axes): the point's velocity change per unit impulse
    /// applied at it, `J H⁻¹ Jᵀ`, with the factorized mass matrix of the last
    /// step's solve (armature and the implicit drives' `dt (kd + dt kp)`
    /// included; at the start state's without drives) and without contacts or
    /// limits, which can only make the point heavier.
    pub fn point_inverse_mass_per_kg(&self, body: usize, p_world_m: &Vector3<f64>) -> Matrix3<f64> {
        let n = self.n;
        let mut rows = vec![0.0; 3 * n];
        for (a, row) in rows.chunks_mut(n).enumerate() {
            let mut e = Vector3::zeros();
            e[a] = 1.0;
            self.point_row(body, p_world_m, &e, row);
            self.solve_lt(row);
        }
        Matrix3::from_fn(|a, b| {
            (0..n)
                .map(|k| rows[a * n + k] * rows[b * n + k] / self.h_factor[k * n + k])
                .sum()
        })
    }
}
