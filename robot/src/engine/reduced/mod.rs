//! Reduced-coordinate rigid-body dynamics of a floating-base tree, with
//! velocity-level floor contacts, joint limits and implicit joint drives: the
//! [`ArticulationKind::Reduced`](crate::ArticulationKind::Reduced) engine behind
//! [`RobotWorld`](crate::RobotWorld), the default.
//!
//! Why it exists: rapier's impulse joints solve 6 constraint rows per joint in
//! every substep and pass, and rapier's multibody refactors its mass matrix in every
//! substep; for a 12-joint robot both stay far below the speed a study needs
//! (docs/simulation.md, "Performance"). A tree in reduced coordinates has no joint
//! constraints to solve: one mass-matrix factorisation per step, exploiting the
//! tree's sparsity, and a small contact problem.
//!
//! The method (one step t → t + dt, semi-implicit Euler, as in MuJoCo and Drake's
//! time-stepping schemes):
//!
//! 1. Forward kinematics: every body's pose, spatial velocity and spatial inertia,
//!    in world axes about the base origin O at time t (Featherstone, *Rigid Body
//!    Dynamics Algorithms*, 2008 (RBDA), ch. 2: spatial vectors (ω; v_O),
//!    forces (n_O; f)).
//! 2. Bias force C(q, u) (Coriolis, centrifugal, gravity, external forces) by the
//!    recursive Newton–Euler algorithm with q̈ = 0 (RBDA §5.3, gravity as a
//!    fictitious base acceleration −g).
//! 3. Mass matrix H(q) by the composite-rigid-body algorithm (RBDA §6.2), plus the
//!    armature and the implicit drive terms dt·(k_d + dt·k_p) on the joint diagonal.
//! 4. H = Lᵀ D L factorised in place with the tree's branch-induced sparsity
//!    (RBDA §6.5, Table 6.3): cost Σ depth², not n³.
//! 5. Unconstrained velocity u* = u + dt·H⁻¹(τ − C).
//! 6. Contacts (every collision shape's lowest points against the floor z = 0) and
//!    joint limits become velocity constraints J u⁺ ≥ b with Coulomb friction
//!    |λ_t| ≤ μ λ_n, solved for the impulses λ by projected Gauss–Seidel on the
//!    Delassus matrix A = J H⁻¹ Jᵀ = (L⁻ᵀJᵀ)ᵀ D⁻¹ (L⁻ᵀJᵀ), warm-started from the
//!    last step (Stewart & Trinkle 1996; Anitescu & Potra 1997). Per contact: the
//!    normal row, then the friction pair as a 2×2 block; a contact that cannot
//!    stick slides with λ_t = −μλ_n ŵ_t, opposite its slip (maximal dissipation).
//!    The normal target velocity b removes `erp` of the penetration beyond `slop_m`
//!    per step (Baumgarte), and lets a point within `margin_m` close its gap but
//!    not cross it (speculative contact); restitution is zero.
//! 7. u⁺ = u* + H⁻¹Jᵀλ, then positions from u⁺: p += dt·v, R ← exp(dt·ω)·R,
//!    q += dt·q̇.
//!
//! Where each step lives: 1–4 in [`dynamics`] (spatial algebra in [`spatial`]),
//! the contact candidates in [`contacts`], 6 and the first half of 7 in [`pgs`]
//! (one function per phase: rows, Jacobian, Delassus matrix, warm start,
//! Gauss–Seidel with friction, impulses, outputs), the implicit drives' effort
//! bound and the position update in [`ReducedArticulation::step`].
//!
//! The base's generalized velocity is (velocity of the base-frame origin, angular
//! velocity), both in world axes, so it integrates exactly as ṗ and needs no
//! conversion on output.

mod contacts;
mod dynamics;
mod pgs;
mod spatial;

pub use contacts::BodyContact;
pub use dynamics::DynamicsTerms;

use super::{Engine, EngineError, EngineSetup, ExternalForce, FootContact, JointDrive};
use crate::contact::ContactParams;
use crate::model::{JointKind, RobotModel};
use contacts::{Contact, ShapePoints};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use pgs::{ContactMemory, LimitMemory, RowKind};
use spatial::{Spatial, SpatialInertia};

/// One body of the tree: its joint to the parent and its inertia and shapes.
#[derive(Debug, Clone)]
struct Body {
    /// Parent body (None for the base).
    parent: Option<usize>,
    /// Generalized-coordinate index of this body's joint (None: base).
    dof: Option<usize>,
    /// Actuated-joint index of this body's joint.
    joint: Option<usize>,
    kind: JointKind,
    parent_from_joint: Isometry3<f64>,
    axis: Vector3<f64>,
    mass_kg: f64,
    com_m: Vector3<f64>,
    inertia_kgm2: Matrix3<f64>,
    shapes: Vec<(Isometry3<f64>, ShapePoints)>,
}

/// The tree's topology in generalized coordinates, as [`tree`] builds it.
struct Tree {
    bodies: Vec<Body>,
    order: Vec<usize>,
    dof_parent: Vec<Option<usize>>,
    dof_body: Vec<usize>,
    armature_kgm2: Vec<f64>,
    limits: Vec<(Option<f64>, Option<f64>)>,
}

/// A floating-base (or fixed-base) tree in reduced coordinates: parameters (the
/// model, fixed at construction) and state (base pose and twist, q, q̇), plus the
/// work buffers of a step.
#[derive(Debug, Clone)]
pub struct ReducedArticulation {
    bodies: Vec<Body>,
    /// Bodies in topological order (parents first).
    order: Vec<usize>,
    /// Number of generalized velocities (6 for a floating base + one per joint).
    n: usize,
    base_dofs: usize,
    /// Parent generalized coordinate of each (None: a root).
    dof_parent: Vec<Option<usize>>,
    /// Body of each generalized coordinate.
    dof_body: Vec<usize>,
    armature_kgm2: Vec<f64>,
    limits: Vec<(Option<f64>, Option<f64>)>,
    floor: bool,
    contact: ContactParams,
    /// The leaf links (feet), for [`Engine::foot_contacts`].
    feet: Vec<usize>,
    // --- state ---
    world_from_base: Isometry3<f64>,
    /// Generalized velocity: [v_base (3), ω_base (3)] if floating, then q̇.
    u: Vec<f64>,
    q: Vec<f64>,
    // --- kinematics at the current state ---
    world_from_link: Vec<Isometry3<f64>>,
    /// Per body: angular velocity and the velocity of the link-frame origin (world).
    link_twist: Vec<(Vector3<f64>, Vector3<f64>)>,
    contacts_out: Vec<BodyContact>,
    // --- work buffers ---
    origin_m: Vector3<f64>,
    motion: Vec<Spatial>,
    velocity: Vec<Spatial>,
    inertia: Vec<SpatialInertia>,
    h: Vec<f64>,
    h_factor: Vec<f64>,
    bias: Vec<f64>,
    rhs: Vec<f64>,
    u_free: Vec<f64>,
    jac: Vec<f64>,
    z: Vec<f64>,
    delassus: Vec<f64>,
    row_kind: Vec<RowKind>,
    row_target: Vec<f64>,
    lambda: Vec<f64>,
    contacts: Vec<Contact>,
    warm: ContactMemory,
    warm_limits: LimitMemory,
    drives: Vec<JointDrive>,
    tau_implicit: Vec<f64>,
    /// Gauss–Seidel sweeps of the last step's constraint solve.
    sweeps: usize,
    acc: Vec<Spatial>,
    force: Vec<Spatial>,
    composite: Vec<SpatialInertia>,
    inv_d: Vec<f64>,
    w0: Vec<f64>,
    w: Vec<f64>,
    du: Vec<f64>,
}

/// Errors of the reduced engine.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReducedError {
    /// The joints are not listed parents first.
    #[error("joint `{0}` is listed before its parent link's joint (or twice)")]
    NotTopological(String),
    /// Wrong number of joint drives or positions.
    #[error("expected {expected} joint values, got {got}")]
    Count {
        /// Expected.
        expected: usize,
        /// Got.
        got: usize,
    },
    /// The mass matrix lost positive definiteness (a zero-inertia chain).
    #[error("the mass matrix is singular at generalized coordinate {0} (a link without inertia?)")]
    Singular(usize),
}

/// The tree of a merged model with `base_dofs` base coordinates (6 floating, 0
/// welded): one body per link, each actuated joint one generalized coordinate
/// after the base's, parents first; armature on the revolute joints.
fn tree(model: &RobotModel, base_dofs: usize, armature_kgm2: f64) -> Result<Tree, ReducedError> {
    let nj = model.num_actuated();
    let mut bodies: Vec<Body> = model
        .links
        .iter()
        .map(|link| Body {
            parent: None,
            dof: None,
            joint: None,
            kind: JointKind::Fixed,
            parent_from_joint: Isometry3::identity(),
            axis: Vector3::z(),
            mass_kg: link.mass_kg,
            com_m: link.com_in_link_m,
            inertia_kgm2: link.inertia_kgm2,
            shapes: link.collisions.iter().map(ShapePoints::of).collect(),
        })
        .collect();
    let mut order = vec![0];
    let mut dof_parent: Vec<Option<usize>> = (0..base_dofs)
        .map(|d| if d == 0 { None } else { Some(d - 1) })
        .collect();
    let mut dof_body = vec![0; base_dofs];
    let mut limits = Vec::with_capacity(nj);
    let mut armature = Vec::with_capacity(nj);
    let mut placed = vec![false; model.links.len()];
    placed[0] = true;
    for (k, j) in model.actuated_joints().enumerate() {
        if !placed[j.parent] || placed[j.child] {
            return Err(ReducedError::NotTopological(j.name.clone()));
        }
        placed[j.child] = true;
        let dof = base_dofs + k;
        let parent_dof = bodies[j.parent].dof.or(if base_dofs > 0 {
            Some(base_dofs - 1)
        } else {
            None
        });
        let b = &mut bodies[j.child];
        b.parent = Some(j.parent);
        b.dof = Some(dof);
        b.joint = Some(k);
        b.kind = j.kind;
        b.parent_from_joint = j.parent_from_joint;
        b.axis = j.axis.into_inner();
        dof_parent.push(parent_dof);
        dof_body.push(j.child);
        order.push(j.child);
        // the rotor's reflected inertia, about revolute axes (as rapier's path)
        armature.push(if j.kind == JointKind::Prismatic {
            0.0
        } else {
            j.actuation.armature_kgm2.unwrap_or(armature_kgm2)
        });
        limits.push(if j.kind == JointKind::Continuous {
            (None, None)
        } else {
            (j.limits.lower, j.limits.upper)
        });
    }
    Ok(Tree {
        bodies,
        order,
        dof_parent,
        dof_body,
        armature_kgm2: armature,
        limits,
    })
}

impl ReducedArticulation {
    /// Build from `setup` (a merged model: no fixed joints, masses > 0), with the
    /// base at `world_from_base`, joints at `q0_rad` (model joint order), at rest.
    pub fn new(setup: &EngineSetup<'_>) -> Result<Self, ReducedError> {
        let model = setup.model;
        let q0 = setup.q0_rad;
        let nj = model.num_actuated();
        if q0.len() != nj {
            return Err(ReducedError::Count {
                expected: nj,
                got: q0.len(),
            });
        }
        let base_dofs = if setup.fixed_base { 0 } else { 6 };
        let n = base_dofs + nj;
        let t = tree(model, base_dofs, setup.armature_kgm2)?;
        let nb = t.bodies.len();
        let mut s = Self {
            bodies: t.bodies,
            order: t.order,
            n,
            base_dofs,
            dof_parent: t.dof_parent,
            dof_body: t.dof_body,
            armature_kgm2: t.armature_kgm2,
            limits: t.limits,
            floor: setup.floor,
            contact: setup.contact,
            feet: model.foot_links(),
            world_from_base: setup.world_from_base,
            u: vec![0.0; n],
            q: q0.to_vec(),
            world_from_link: vec![Isometry3::identity(); nb],
            link_twist: vec![(Vector3::zeros(), Vector3::zeros()); nb],
            contacts_out: vec![BodyContact::default(); nb],
            origin_m: Vector3::zeros(),
            motion: vec![Spatial::ZERO; n],
            velocity: vec![Spatial::ZERO; nb],
            inertia: vec![SpatialInertia::ZERO; nb],
            h: vec![0.0; n * n],
            h_factor: vec![0.0; n * n],
            bias: vec![0.0; n],
            rhs: vec![0.0; n],
            u_free: vec![0.0; n],
            jac: Vec::new(),
            z: Vec::new(),
            delassus: Vec::new(),
            row_kind: Vec::new(),
            row_target: Vec::new(),
            lambda: Vec::new(),
            contacts: Vec::new(),
            warm: Vec::new(),
            warm_limits: Vec::new(),
            drives: vec![JointDrive::default(); nj],
            tau_implicit: vec![0.0; nj],
            sweeps: 0,
            acc: vec![Spatial::ZERO; nb],
            force: vec![Spatial::ZERO; nb],
            composite: vec![SpatialInertia::ZERO; nb],
            inv_d: vec![0.0; n],
            w0: Vec::new(),
            w: Vec::new(),
            du: vec![0.0; n],
        };
        s.kinematics();
        // a factorization at the start state, for `point_inverse_mass_per_kg`
        // before the first step (every step refactors)
        s.bodies_in_origin_frame();
        s.mass_matrix();
        s.h_factor.copy_from_slice(&s.h);
        for k in 0..nj {
            let dof = base_dofs + k;
            s.h_factor[dof * n + dof] += s.armature_kgm2[k];
        }
        s.factor()?;
        Ok(s)
    }

    /// Number of generalized velocities.
    pub fn dofs(&self) -> usize {
        self.n
    }

    /// Joint positions (model joint order).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Joint velocities (model joint order).
    pub fn qd(&self) -> &[f64] {
        &self.u[self.base_dofs..]
    }

    /// Pose of every link, `world_from_link`.
    pub fn world_from_links(&self) -> &[Isometry3<f64>] {
        &self.world_from_link
    }

    /// (angular velocity, velocity of the link-frame origin) of link `l`, world.
    pub fn link_twist(&self, l: usize) -> (Vector3<f64>, Vector3<f64>) {
        self.link_twist[l]
    }

    /// The floor's force on each link in the last step.
    pub fn contacts(&self) -> &[BodyContact] {
        &self.contacts_out
    }

    /// The implicit part of each joint's drive in the last step, as applied
    /// (k_p (q_target − q⁺) − k_d q̇⁺, clamped).
    pub fn implicit_torques(&self) -> &[f64] {
        &self.tau_implicit
    }

    /// Gauss–Seidel sweeps the last step's contact and limit solve took (at most
    /// `max_iterations`; 0 with no constraint).
    pub fn last_sweeps(&self) -> usize {
        self.sweeps
    }

    /// Whether any state is non-finite; the first such link.
    pub fn non_finite_link(&self) -> Option<usize> {
        (0..self.bodies.len()).find(|&l| {
            let (w, v) = self.link_twist[l];
            !(self.world_from_link[l]
                .translation
                .vector
                .iter()
                .all(|x| x.is_finite())
                && w.iter().all(|x| x.is_finite())
                && v.iter().all(|x| x.is_finite()))
        })
    }

    /// Set the generalized velocity directly: base (v of the origin, ω; ignored on a
    /// welded base) and q̇ (model joint order).
    pub fn set_velocity(
        &mut self,
        v_base: Vector3<f64>,
        w_base: Vector3<f64>,
        qd: &[f64],
    ) -> Result<(), ReducedError> {
        if qd.len() != self.n - self.base_dofs {
            return Err(ReducedError::Count {
                expected: self.n - self.base_dofs,
                got: qd.len(),
            });
        }
        if self.base_dofs == 6 {
            self.u[0..3].copy_from_slice(v_base.as_slice());
            self.u[3..6].copy_from_slice(w_base.as_slice());
        }
        let b = self.base_dofs;
        self.u[b..].copy_from_slice(qd);
        self.kinematics();
        Ok(())
    }

    /// Advance one step of `dt_s` under `gravity_mps2`, the joint drives (model
    /// joint order) and external forces (link, world point, world force).
    pub fn step(
        &mut self,
        dt_s: f64,
        gravity_mps2: &Vector3<f64>,
        drives: &[JointDrive],
        external: &[ExternalForce],
    ) -> Result<(), ReducedError> {
        let nj = self.n - self.base_dofs;
        if drives.len() != nj {
            return Err(ReducedError::Count {
                expected: nj,
                got: drives.len(),
            });
        }
        self.drives.copy_from_slice(drives);
        self.bodies_in_origin_frame();
        self.bias_forces(gravity_mps2, external);
        self.mass_matrix();
        let b = self.base_dofs;
        for k in 0..nj {
            self.h[(b + k) * self.n + b + k] += self.armature_kgm2[k];
        }
        // implicit drives: at most two passes, the second with the drives that
        // saturated in the first replaced by their (explicit) effort bound
        for _pass in 0..2 {
            self.solve_step(dt_s)?;
            if !self.saturate_drives(dt_s, drives) {
                break;
            }
        }
        self.integrate_positions(dt_s);
        self.kinematics();
        Ok(())
    }

    /// After a solve: each implicit drive's torque at the new state into
    /// `tau_implicit`; a drive beyond its effort bound becomes that bound as an
    /// explicit force (for the next pass). Whether any saturated.
    fn saturate_drives(&mut self, dt_s: f64, drives: &[JointDrive]) -> bool {
        let b = self.base_dofs;
        let mut saturated = false;
        for k in 0..(self.n - b) {
            let d = self.drives[k];
            if d.kp == 0.0 && d.kd == 0.0 {
                if drives[k].kp == 0.0 && drives[k].kd == 0.0 {
                    self.tau_implicit[k] = 0.0;
                }
                // else: saturated in the first pass, `tau_implicit` holds the bound
                continue;
            }
            let qd1 = self.u_free[b + k];
            let q1 = self.q[k] + dt_s * qd1;
            let tau = d.kp * (d.target - q1) - d.kd * qd1;
            if tau.abs() > d.effort {
                let bound = d.effort.copysign(tau);
                self.drives[k] = JointDrive {
                    explicit_nm: d.explicit_nm + bound,
                    kp: 0.0,
                    kd: 0.0,
                    target: 0.0,
                    effort: f64::INFINITY,
                };
                self.tau_implicit[k] = bound;
                saturated = true;
            } else {
                self.tau_implicit[k] = tau;
            }
        }
        saturated
    }

    /// Positions from the new velocity: p += dt·v, R ← exp(dt·ω)·R, q += dt·q̇.
    fn integrate_positions(&mut self, dt_s: f64) {
        std::mem::swap(&mut self.u, &mut self.u_free);
        let b = self.base_dofs;
        if b == 6 {
            let v = Vector3::new(self.u[0], self.u[1], self.u[2]);
            let w = Vector3::new(self.u[3], self.u[4], self.u[5]);
            let base = self.world_from_base;
            self.world_from_base = Isometry3::from_parts(
                Translation3::from(base.translation.vector + v * dt_s),
                UnitQuaternion::from_scaled_axis(w * dt_s) * base.rotation,
            );
        }
        for k in 0..(self.n - b) {
            self.q[k] += dt_s * self.u[b + k];
        }
    }

    /// The unconstrained velocity u* = u + dt·H̃⁻¹(τ − C) into `u_free`, with
    /// H̃ = H + dt·(k_d + dt·k_p) on the implicit drives' diagonal (factorised in
    /// `h_factor`) and τ the drives' explicit forces plus their springs and
    /// dampers at the step's start.
    fn free_velocity(&mut self, dt_s: f64) -> Result<(), ReducedError> {
        let n = self.n;
        let b = self.base_dofs;
        self.h_factor.copy_from_slice(&self.h);
        for k in 0..n {
            self.rhs[k] = -self.bias[k];
        }
        for (k, d) in self.drives.iter().enumerate() {
            let dof = b + k;
            let damping = d.kd + dt_s * d.kp;
            self.h_factor[dof * n + dof] += dt_s * damping;
            self.rhs[dof] += d.explicit_nm + d.kp * (d.target - self.q[k]) - damping * self.u[dof];
        }
        self.factor()?;
        let mut a = std::mem::take(&mut self.rhs);
        self.solve_lt(&mut a);
        self.solve_dl(&mut a);
        for k in 0..n {
            self.u_free[k] = self.u[k] + dt_s * a[k];
        }
        self.rhs = a;
        Ok(())
    }

    /// One solve at the current kinematics, with `self.drives`: the new velocity
    /// into `self.u_free` and the contact forces into `contacts_out`.
    fn solve_step(&mut self, dt_s: f64) -> Result<(), ReducedError> {
        self.free_velocity(dt_s)?;
        self.solve_constraints(dt_s);
        Ok(())
    }
}

impl Engine for ReducedArticulation {
    fn step(
        &mut self,
        dt_s: f64,
        gravity_mps2: &Vector3<f64>,
        drives: &[JointDrive],
        external: &[ExternalForce],
    ) -> Result<(), EngineError> {
        Ok(ReducedArticulation::step(
            self,
            dt_s,
            gravity_mps2,
            drives,
            external,
        )?)
    }

    fn read_joint_state(&self, q_rad: &mut [f64], qd_radps: &mut [f64]) {
        q_rad.copy_from_slice(self.q());
        qd_radps.copy_from_slice(self.qd());
    }

    fn world_from_link(&self, link: usize) -> Isometry3<f64> {
        self.world_from_link[link]
    }

    fn world_from_links(&self) -> Vec<Isometry3<f64>> {
        self.world_from_link.to_vec()
    }

    fn link_twist(&self, link: usize) -> (Vector3<f64>, Vector3<f64>) {
        self.link_twist[link]
    }

    fn point_inverse_mass_per_kg(
        &self,
        link: usize,
        point_world_m: &Vector3<f64>,
    ) -> nalgebra::Matrix3<f64> {
        ReducedArticulation::point_inverse_mass_per_kg(self, link, point_world_m)
    }

    fn point_velocity(&self, link: usize, point_world_m: &Vector3<f64>) -> Vector3<f64> {
        let (w, v_origin) = self.link_twist[link];
        let origin = self.world_from_link[link].translation.vector;
        v_origin + w.cross(&(point_world_m - origin))
    }

    /// From the last solve's contact impulses (already divided by dt).
    fn foot_contacts(&self, _dt_s: f64) -> Vec<FootContact> {
        self.feet
            .iter()
            .map(|&link| {
                let c = self.contacts_out[link];
                let in_contact = c.normal_impulse_ns > 0.0;
                FootContact {
                    link,
                    in_contact,
                    force_world_n: c.force_world_n.into(),
                    point_world_m: if in_contact {
                        c.point_world_m.into()
                    } else {
                        self.world_from_link[link].translation.vector.into()
                    },
                }
            })
            .collect()
    }

    fn applied_implicit_torques(&self, _dt_s: f64, out: &mut [f64]) -> bool {
        out.copy_from_slice(&self.tau_implicit);
        true
    }

    fn non_finite_link(&self) -> Option<usize> {
        ReducedArticulation::non_finite_link(self)
    }

    fn set_velocity(
        &mut self,
        v_base_mps: Vector3<f64>,
        w_base_radps: Vector3<f64>,
        qd: &[f64],
    ) -> Result<(), EngineError> {
        Ok(ReducedArticulation::set_velocity(
            self,
            v_base_mps,
            w_base_radps,
            qd,
        )?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{CollisionShape, Geometry, Link};
    use nalgebra::Matrix3;

    /// A 5 kg box (0.4 × 0.3 × 0.05 m) at rest, its lower face on the floor.
    fn box_on_floor() -> (ReducedArticulation, f64, Matrix3<f64>, [f64; 3]) {
        let (mass, size) = (5.0, [0.4, 0.3, 0.05]);
        let inertia = Matrix3::from_diagonal(&Vector3::new(
            mass * (size[1] * size[1] + size[2] * size[2]) / 12.0,
            mass * (size[0] * size[0] + size[2] * size[2]) / 12.0,
            mass * (size[0] * size[0] + size[1] * size[1]) / 12.0,
        ));
        let link = Link {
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
        let model = RobotModel::new("box", vec![link], vec![], vec![], vec![]).unwrap();
        let setup = EngineSetup {
            model: &model,
            world_from_base: Isometry3::translation(0.0, 0.0, 0.5 * size[2]),
            q0_rad: &[],
            fixed_base: false,
            floor: true,
            contact: ContactParams::default(),
            armature_kgm2: 0.0,
        };
        (
            ReducedArticulation::new(&setup).unwrap(),
            mass,
            inertia,
            size,
        )
    }

    #[test]
    fn rows_jacobian_and_delassus_of_a_box_match_the_rigid_body_closed_form() {
        let (mut r, mass, inertia, size) = box_on_floor();
        let dt = 0.002;
        r.bodies_in_origin_frame();
        r.bias_forces(&Vector3::new(0.0, 0.0, -9.81), &[]);
        r.mass_matrix();
        r.free_velocity(dt).unwrap();
        // the four lower corners (at the floor) enter, the upper four (5 cm up) not
        let rows = r.assemble_rows(dt);
        assert_eq!(r.contacts.len(), 4);
        assert_eq!(rows, 12);
        assert!(r.contacts.iter().all(|c| c.point_world_m.z.abs() < 1e-12));
        assert_eq!(r.row_target, vec![0.0; 12], "no penetration, no gap");
        r.jacobian_rows(rows);
        r.delassus_and_free_velocities(rows);
        // impulse p at corner j changes corner i's velocity by
        // (1/m − [r_i]× I⁻¹ [r_j]×) p, rows in the order (z, x, y)
        let com = Vector3::new(0.0, 0.0, 0.5 * size[2]);
        let inv_i = inertia.try_inverse().unwrap();
        let skew = |v: Vector3<f64>| v.cross_matrix();
        let axes = [2, 0, 1];
        for (i, ci) in r.contacts.iter().enumerate() {
            for (j, cj) in r.contacts.iter().enumerate() {
                let (ri, rj) = (ci.point_world_m - com, cj.point_world_m - com);
                let block = Matrix3::identity() / mass - skew(ri) * inv_i * skew(rj);
                for (a, &ea) in axes.iter().enumerate() {
                    for (b, &eb) in axes.iter().enumerate() {
                        let got = r.delassus[(3 * i + a) * rows + 3 * j + b];
                        let want = block[(ea, eb)];
                        assert!(
                            (got - want).abs() < 1e-10,
                            "A[{i},{a};{j},{b}] = {got}, closed form {want}"
                        );
                    }
                }
            }
        }
        // at rest the free row velocities are gravity's dt·g downwards
        for c in 0..4 {
            assert!(
                (r.w0[3 * c] + 9.81 * dt).abs() < 1e-12,
                "w0 = {}",
                r.w0[3 * c]
            );
        }
    }

    #[test]
    fn a_box_at_rest_on_the_floor_carries_its_weight_in_normal_impulses() {
        let (mut r, mass, _, _) = box_on_floor();
        let dt = 0.002;
        let g = Vector3::new(0.0, 0.0, -9.81);
        for _ in 0..50 {
            ReducedArticulation::step(&mut r, dt, &g, &[], &[]).unwrap();
        }
        let c = r.contacts()[0];
        assert!(
            (c.force_world_n.z - mass * 9.81).abs() < 1e-6 * mass * 9.81,
            "floor force {} N, weight {} N",
            c.force_world_n.z,
            mass * 9.81
        );
        assert!(c.force_world_n.x.abs() < 1e-9 && c.force_world_n.y.abs() < 1e-9);
    }
}
