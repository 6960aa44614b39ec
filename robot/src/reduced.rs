//! Reduced-coordinate rigid-body dynamics of a floating-base tree, with
//! velocity-level floor contacts, joint limits and implicit joint drives: the
//! [`ArticulationKind::Reduced`](crate::ArticulationKind::Reduced) engine behind
//! [`RobotWorld`](crate::RobotWorld).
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
//! The base's generalized velocity is (velocity of the base-frame origin, angular
//! velocity), both in world axes, so it integrates exactly as ṗ and needs no
//! conversion on output.

use crate::model::{Geometry, JointKind, RobotModel};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Numerical parameters of the contact and limit solver. Not physical: a scheme's
/// settings, documented and swept in docs/robot-models.md.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactSolverParams {
    /// Fraction of the penetration (beyond `slop_m`) removed per step
    /// (Baumgarte error reduction), default 0.2; (0, 1].
    pub erp: f64,
    /// Penetration allowed without correction (m), default 0.0005; ≥ 0.
    pub slop_m: f64,
    /// Largest velocity of the penetration correction (m/s), default 0.5; > 0.
    pub max_correction_mps: f64,
    /// A point enters the contact problem when its height after the step, at its
    /// velocity at the step's start (descent only), is below this (m); one above
    /// the floor enters as a speculative contact (it may close the gap, not cross
    /// it). Default 0.001 (the gap a point descending at 0.5 m/s closes in one
    /// 2 ms step); ≥ 0.
    pub margin_m: f64,
    /// Gauss–Seidel sweeps at most, default 50; ≥ 1. (On the walk about 1 % of
    /// the steps, with sliding feet, cycle instead of converging and stop here.)
    pub max_iterations: usize,
    /// A sweep whose largest constraint-velocity change is below this (m/s or
    /// rad/s) ends the solve, default 1e-6; > 0.
    pub tolerance_mps: f64,
}

impl Default for ContactSolverParams {
    fn default() -> Self {
        Self {
            erp: 0.2,
            slop_m: 0.0005,
            max_correction_mps: 0.5,
            margin_m: 0.001,
            max_iterations: 50,
            tolerance_mps: 1e-6,
        }
    }
}

impl ContactSolverParams {
    /// Check the ranges; the first bad field's (name, value, allowed range).
    pub fn validate(&self) -> Result<(), (&'static str, f64, &'static str)> {
        if !(self.erp > 0.0 && self.erp <= 1.0) {
            return Err(("contact.erp", self.erp, "(0, 1]"));
        }
        if !(self.slop_m.is_finite() && self.slop_m >= 0.0) {
            return Err(("contact.slop_m", self.slop_m, ">= 0"));
        }
        if !(self.max_correction_mps.is_finite() && self.max_correction_mps > 0.0) {
            return Err(("contact.max_correction_mps", self.max_correction_mps, "> 0"));
        }
        if !(self.margin_m.is_finite() && self.margin_m >= 0.0) {
            return Err(("contact.margin_m", self.margin_m, ">= 0"));
        }
        if self.max_iterations == 0 {
            return Err(("contact.max_iterations", 0.0, ">= 1"));
        }
        if !(self.tolerance_mps.is_finite() && self.tolerance_mps > 0.0) {
            return Err(("contact.tolerance_mps", self.tolerance_mps, "> 0"));
        }
        Ok(())
    }

    /// Target velocity of a normal (or limit) row: a penetration `depth` (m or
    /// rad; < 0 is a gap) beyond `slop` is removed at `erp` per step, at most at
    /// `max_correction_mps` (Baumgarte); a gap may close in this step, not more.
    fn target(&self, depth: f64, slop: f64, dt_s: f64) -> f64 {
        if depth > slop {
            (self.erp * (depth - slop) / dt_s).min(self.max_correction_mps)
        } else if depth < 0.0 {
            depth / dt_s
        } else {
            0.0
        }
    }
}

/// What drives one joint during a step: an explicit generalized force plus an
/// implicit spring-damper τ = k_p (q_target − q⁺) − k_d q̇⁺ evaluated at the end of
/// the step (t + dt), clamped to ±`effort`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointDrive {
    /// Explicit generalized force (N m or N), applied as is.
    pub explicit_nm: f64,
    /// Implicit stiffness (N m/rad), ≥ 0 (0: no implicit part).
    pub kp: f64,
    /// Implicit damping (N m s/rad), ≥ 0.
    pub kd: f64,
    /// Implicit spring's rest position (rad or m).
    pub target: f64,
    /// Bound on the implicit part's magnitude (N m or N); infinite for none.
    pub effort: f64,
}

/// A spatial motion (ω; v_O) or force (n_O; f) vector, world axes, about O.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Spatial {
    ang: Vector3<f64>,
    lin: Vector3<f64>,
}

impl Spatial {
    const ZERO: Spatial = Spatial {
        ang: Vector3::new(0.0, 0.0, 0.0),
        lin: Vector3::new(0.0, 0.0, 0.0),
    };
    fn add(self, o: Spatial) -> Spatial {
        Spatial {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
    fn scale(self, s: f64) -> Spatial {
        Spatial {
            ang: self.ang * s,
            lin: self.lin * s,
        }
    }
    /// Motion cross motion, v ×ₘ m = (ω × m_ω; ω × m_v + v × m_ω) (RBDA eq. 2.31).
    fn cross_motion(self, m: Spatial) -> Spatial {
        Spatial {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }
    /// Motion cross force, v ×* f = (ω × n + v × f; ω × f) (RBDA eq. 2.32).
    fn cross_force(self, f: Spatial) -> Spatial {
        Spatial {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }
    /// The scalar product of a motion and a force vector (power).
    fn dot(self, o: Spatial) -> f64 {
        self.ang.dot(&o.ang) + self.lin.dot(&o.lin)
    }
}

/// Spatial inertia about O in world axes: mass m, first moment h = m (c − O), and
/// rotational inertia about O, Ī = I_c + m([c]×[c]×ᵀ) (RBDA eq. 2.63).
#[derive(Debug, Clone, Copy, PartialEq)]
struct SpatialInertia {
    mass_kg: f64,
    h_kgm: Vector3<f64>,
    i_kgm2: Matrix3<f64>,
}

impl SpatialInertia {
    const ZERO: SpatialInertia = SpatialInertia {
        mass_kg: 0.0,
        h_kgm: Vector3::new(0.0, 0.0, 0.0),
        i_kgm2: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
    /// I·v = (Ī ω + h × v_O; m v_O − h × ω).
    fn apply(&self, v: Spatial) -> Spatial {
        Spatial {
            ang: self.i_kgm2 * v.ang + self.h_kgm.cross(&v.lin),
            lin: v.lin * self.mass_kg - self.h_kgm.cross(&v.ang),
        }
    }
    fn add(&mut self, o: &SpatialInertia) {
        self.mass_kg += o.mass_kg;
        self.h_kgm += o.h_kgm;
        self.i_kgm2 += o.i_kgm2;
    }
}

/// A contact candidate: a point of a collision shape, in the shape's frame, or the
/// lowest point of a sphere or cylinder rim (found per step).
#[derive(Debug, Clone, Copy, PartialEq)]
enum ShapePoints {
    /// Box corners.
    Box { half_m: Vector3<f64> },
    /// Sphere: its lowest point.
    Sphere { radius_m: f64 },
    /// Cylinder along the shape's z: the lowest point of each end rim.
    Cylinder { radius_m: f64, half_length_m: f64 },
}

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

/// One constraint row's bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq)]
enum RowKind {
    /// Contact normal of contact `c` (its two friction rows follow it).
    Normal,
    /// Friction row (the first or second tangent).
    Tangent,
    /// Joint-limit row of joint `joint` (model joint order), at its upper bound
    /// (the row is −q̇) or its lower one (+q̇).
    Limit { joint: usize, upper: bool },
}

/// A contact key for warm starting: body, shape, point.
type ContactKey = (usize, usize, usize);

#[derive(Debug, Clone, Copy, PartialEq)]
struct Contact {
    key: ContactKey,
    body: usize,
    point_world_m: Vector3<f64>,
    /// First row (normal); rows +1, +2 are the tangents x, y.
    row: usize,
}

/// The floor's force on one body in the last step, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyContact {
    /// Force (N): the step's contact impulses / dt.
    pub force_world_n: Vector3<f64>,
    /// Sum of the normal impulses (N s) (0: no contact).
    pub normal_impulse_ns: f64,
    /// Normal-impulse-weighted contact point (m).
    pub point_world_m: Vector3<f64>,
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
    friction: f64,
    contact: ContactSolverParams,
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
    warm: Vec<(ContactKey, [f64; 3])>,
    warm_limits: Vec<((usize, bool), f64)>,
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

impl ReducedArticulation {
    /// Build from a merged model (no fixed joints; masses > 0), with the base at
    /// `world_from_base`, joints at `q0` (model joint order), at rest.
    pub fn new(
        model: &RobotModel,
        world_from_base: Isometry3<f64>,
        q0: &[f64],
        fixed_base: bool,
        floor: bool,
        friction: f64,
        armature_kgm2: f64,
        contact: ContactSolverParams,
    ) -> Result<Self, ReducedError> {
        let nj = model.num_actuated();
        if q0.len() != nj {
            return Err(ReducedError::Count {
                expected: nj,
                got: q0.len(),
            });
        }
        let base_dofs = if fixed_base { 0 } else { 6 };
        let n = base_dofs + nj;
        let shapes_of = |l: usize| -> Vec<(Isometry3<f64>, ShapePoints)> {
            model.links[l]
                .collisions
                .iter()
                .map(|s| {
                    let p = match s.geometry {
                        Geometry::Box { size_m } => ShapePoints::Box {
                            half_m: Vector3::from(size_m) * 0.5,
                        },
                        Geometry::Sphere { radius_m } => ShapePoints::Sphere { radius_m },
                        Geometry::Cylinder { radius_m, length_m } => ShapePoints::Cylinder {
                            radius_m,
                            half_length_m: 0.5 * length_m,
                        },
                    };
                    (s.link_from_shape, p)
                })
                .collect()
        };
        let mut bodies: Vec<Body> = model
            .links
            .iter()
            .enumerate()
            .map(|(l, link)| Body {
                parent: None,
                dof: None,
                joint: None,
                kind: JointKind::Fixed,
                parent_from_joint: Isometry3::identity(),
                axis: Vector3::z(),
                mass_kg: link.mass_kg,
                com_m: link.com_in_link_m,
                inertia_kgm2: link.inertia_kgm2,
                shapes: shapes_of(l),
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
                armature_kgm2
            });
            limits.push(if j.kind == JointKind::Continuous {
                (None, None)
            } else {
                (j.limits.lower, j.limits.upper)
            });
        }
        let nb = bodies.len();
        let mut s = Self {
            bodies,
            order,
            n,
            base_dofs,
            dof_parent,
            dof_body,
            armature_kgm2: armature,
            limits,
            floor,
            friction,
            contact,
            world_from_base,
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

    /// Link `l`'s spatial velocity and spatial inertia about the world origin, from
    /// the link poses and twists (always those of the current state).
    fn body_about_world_origin(&self, l: usize) -> (Spatial, SpatialInertia) {
        let b = &self.bodies[l];
        let pose = self.world_from_link[l];
        let (w, v_origin) = self.link_twist[l];
        let p = pose.translation.vector;
        let rot = pose.rotation.to_rotation_matrix();
        let c = rot * b.com_m + p;
        let ic = rot.matrix() * b.inertia_kgm2 * rot.matrix().transpose();
        let m = b.mass_kg;
        (
            Spatial {
                ang: w,
                lin: v_origin - w.cross(&p),
            },
            SpatialInertia {
                mass_kg: m,
                h_kgm: c * m,
                i_kgm2: ic + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * m,
            },
        )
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

    /// Kinetic energy ½ uᵀ H u (J) at the current state.
    pub fn kinetic_energy_j(&self) -> f64 {
        (0..self.bodies.len())
            .map(|l| {
                let (v, i) = self.body_about_world_origin(l);
                0.5 * v.dot(i.apply(v))
            })
            .sum()
    }

    /// Total (angular momentum about the world origin, linear momentum) (world).
    pub fn momentum(&self) -> (Vector3<f64>, Vector3<f64>) {
        let mut h = Spatial::ZERO;
        for l in 0..self.bodies.len() {
            let (v, i) = self.body_about_world_origin(l);
            h = h.add(i.apply(v));
        }
        (h.ang, h.lin)
    }

    /// Link poses and twists from the state (the base pose, q, u).
    fn kinematics(&mut self) {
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
    fn bodies_in_origin_frame(&mut self) {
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
    fn dof_velocity(&self, dof: usize) -> f64 {
        self.u[dof]
    }

    /// Bias forces C(q, u) − Jᵀ f_ext into `self.bias` (RNEA with q̈ = 0).
    fn bias_forces(
        &mut self,
        gravity_mps2: &Vector3<f64>,
        external: &[(usize, Vector3<f64>, Vector3<f64>)],
    ) {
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
    fn mass_matrix(&mut self) {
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
    fn factor(&mut self) -> Result<(), ReducedError> {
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
    fn solve_lt(&self, x: &mut [f64]) {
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
    fn solve_dl(&self, x: &mut [f64]) {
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
    fn point_row(&self, body: usize, p: &Vector3<f64>, e: &Vector3<f64>, row: &mut [f64]) {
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

    /// Contact candidates of every shape against the floor z = 0.
    fn collect_contacts(&mut self, dt_s: f64) {
        self.contacts.clear();
        if !self.floor {
            return;
        }
        let margin = self.contact.margin_m;
        for l in 0..self.bodies.len() {
            let pose = self.world_from_link[l];
            let (w, v_origin) = self.link_twist[l];
            let origin = pose.translation.vector;
            for (si, (link_from_shape, shape)) in self.bodies[l].shapes.iter().enumerate() {
                let world_from_shape = pose * link_from_shape;
                let mut push = |pi: usize, x: Vector3<f64>| {
                    // the point's height after this step at its present velocity
                    // (only a descent counts)
                    let vz = v_origin.z + w.cross(&(x - origin)).z;
                    if x.z + dt_s * vz.min(0.0) < margin {
                        self.contacts.push(Contact {
                            key: (l, si, pi),
                            body: l,
                            point_world_m: x,
                            row: 0,
                        });
                    }
                };
                match *shape {
                    ShapePoints::Sphere { radius_m } => {
                        let c = world_from_shape.translation.vector;
                        push(0, c - Vector3::z() * radius_m);
                    }
                    ShapePoints::Box { half_m } => {
                        for (pi, s) in [
                            (-1.0, -1.0, -1.0),
                            (1.0, -1.0, -1.0),
                            (-1.0, 1.0, -1.0),
                            (1.0, 1.0, -1.0),
                            (-1.0, -1.0, 1.0),
                            (1.0, -1.0, 1.0),
                            (-1.0, 1.0, 1.0),
                            (1.0, 1.0, 1.0),
                        ]
                        .into_iter()
                        .enumerate()
                        {
                            let local = Point3::new(s.0 * half_m.x, s.1 * half_m.y, s.2 * half_m.z);
                            push(pi, (world_from_shape * local).coords);
                        }
                    }
                    ShapePoints::Cylinder {
                        radius_m,
                        half_length_m,
                    } => {
                        let axis = world_from_shape.rotation * Vector3::z();
                        // the rim's lowest point: away from the axis, most downward
                        let down = -Vector3::z() + axis * axis.z;
                        let radial = if down.norm() > 1e-9 {
                            down.normalize() * radius_m
                        } else {
                            Vector3::zeros()
                        };
                        let c = world_from_shape.translation.vector;
                        for (pi, s) in [-1.0, 1.0].into_iter().enumerate() {
                            let cap = c + axis * (s * half_length_m);
                            if radial.norm() > 0.0 {
                                push(pi, cap + radial);
                            } else {
                                // axis vertical: four rim points
                                let (t1, t2) = (Vector3::x() * radius_m, Vector3::y() * radius_m);
                                for (qi, r) in [t1, -t1, t2, -t2].into_iter().enumerate() {
                                    push(2 + 4 * pi + qi, cap + r);
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// Advance one step of `dt_s` under `gravity_mps2`, the joint drives (model
    /// joint order) and external forces (link, world point, world force).
    pub fn step(
        &mut self,
        dt_s: f64,
        gravity_mps2: &Vector3<f64>,
        drives: &[JointDrive],
        external: &[(usize, Vector3<f64>, Vector3<f64>)],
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
            let mut saturated = false;
            for k in 0..nj {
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
            if !saturated {
                break;
            }
        }
        // integrate positions with the new velocity
        std::mem::swap(&mut self.u, &mut self.u_free);
        if b == 6 {
            let v = Vector3::new(self.u[0], self.u[1], self.u[2]);
            let w = Vector3::new(self.u[3], self.u[4], self.u[5]);
            let base = self.world_from_base;
            self.world_from_base = Isometry3::from_parts(
                Translation3::from(base.translation.vector + v * dt_s),
                UnitQuaternion::from_scaled_axis(w * dt_s) * base.rotation,
            );
        }
        for k in 0..nj {
            self.q[k] += dt_s * self.u[b + k];
        }
        self.kinematics();
        Ok(())
    }

    /// One solve at the current kinematics, with `self.drives`: the new velocity
    /// into `self.u_free` and the contact forces into `contacts_out`.
    fn solve_step(&mut self, dt_s: f64) -> Result<(), ReducedError> {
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

        // --- constraint rows ---
        self.collect_contacts(dt_s);
        self.row_kind.clear();
        self.row_target.clear();

        let nc = self.contacts.len();
        let mut rows = 3 * nc;
        let cp = self.contact;
        for ci in 0..nc {
            self.contacts[ci].row = 3 * ci;
            let z = self.contacts[ci].point_world_m.z;
            let target = cp.target(-z, cp.slop_m, dt_s);
            self.row_kind
                .extend([RowKind::Normal, RowKind::Tangent, RowKind::Tangent]);
            self.row_target.extend([target, 0.0, 0.0]);
        }
        // joint limits: a row when the joint is past, or predicted to pass, a bound
        for k in 0..(n - b) {
            let (lo, hi) = self.limits[k];
            let q = self.q[k];
            let q_next = q + dt_s * self.u_free[b + k];
            for (bound, sign) in [(lo, 1.0), (hi, -1.0)] {
                let Some(bound) = bound else { continue };
                // signed gap: > 0 inside the range
                let gap = sign * (q - bound);
                let gap_next = sign * (q_next - bound);
                if gap_next < 0.0 || gap < 0.0 {
                    // no slop on limits: they hold to the solver's correction
                    let target = cp.target(-gap, 0.0, dt_s);
                    self.row_kind.push(RowKind::Limit {
                        joint: k,
                        upper: sign < 0.0,
                    });
                    self.row_target.push(target);
                    rows += 1;
                }
            }
        }
        self.contacts_out
            .iter_mut()
            .for_each(|c| *c = BodyContact::default());
        if rows == 0 {
            self.sweeps = 0;
            self.warm.clear();
            self.warm_limits.clear();
            return Ok(());
        }
        // Jacobian rows, Z = L⁻ᵀ Jᵀ, Delassus A = Z D⁻¹ Zᵀ, free row velocities
        self.jac.resize(rows * n, 0.0);
        self.z.resize(rows * n, 0.0);
        let mut jac = std::mem::take(&mut self.jac);
        for ci in 0..nc {
            let c = self.contacts[ci];
            for (r, e) in [Vector3::z(), Vector3::x(), Vector3::y()]
                .iter()
                .enumerate()
            {
                let row = 3 * ci + r;
                self.point_row(
                    c.body,
                    &c.point_world_m,
                    e,
                    &mut jac[row * n..(row + 1) * n],
                );
            }
        }
        for r in 3 * nc..rows {
            let row = &mut jac[r * n..(r + 1) * n];
            row.iter_mut().for_each(|x| *x = 0.0);
            if let RowKind::Limit { joint, upper } = self.row_kind[r] {
                row[b + joint] = if upper { -1.0 } else { 1.0 };
            }
        }
        let mut z = std::mem::take(&mut self.z);
        z.copy_from_slice(&jac);
        for r in 0..rows {
            self.solve_lt(&mut z[r * n..(r + 1) * n]);
        }
        self.delassus.resize(rows * rows, 0.0);
        for k in 0..n {
            self.inv_d[k] = 1.0 / self.h_factor[k * n + k];
        }
        for r in 0..rows {
            for s in r..rows {
                let mut acc = 0.0;
                for k in 0..n {
                    acc += z[r * n + k] * z[s * n + k] * self.inv_d[k];
                }
                self.delassus[r * rows + s] = acc;
                self.delassus[s * rows + r] = acc;
            }
        }
        let mut w0 = std::mem::take(&mut self.w0);
        w0.clear();
        for r in 0..rows {
            w0.push((0..n).map(|k| jac[r * n + k] * self.u_free[k]).sum());
        }
        // warm start
        self.lambda.clear();
        self.lambda.resize(rows, 0.0);
        for ci in 0..nc {
            let key = self.contacts[ci].key;
            if let Some((_, l)) = self.warm.iter().find(|(k, _)| *k == key) {
                self.lambda[3 * ci..3 * ci + 3].copy_from_slice(l);
            }
        }
        for r in 3 * nc..rows {
            if let RowKind::Limit { joint, upper } = self.row_kind[r] {
                if let Some((_, l)) = self.warm_limits.iter().find(|(k, _)| *k == (joint, upper)) {
                    self.lambda[r] = *l;
                }
            }
        }
        let a_mat = &self.delassus;
        let mut w = std::mem::take(&mut self.w);
        w.clear();
        w.extend_from_slice(&w0);
        for r in 0..rows {
            for s in 0..rows {
                w[r] += a_mat[r * rows + s] * self.lambda[s];
            }
        }
        let mu = self.friction;
        self.sweeps = 0;
        for _ in 0..cp.max_iterations {
            self.sweeps += 1;
            let mut change = 0.0f64;
            let update = |r: usize, delta: f64, lambda: &mut [f64], w: &mut [f64]| {
                if delta == 0.0 {
                    return;
                }
                lambda[r] += delta;
                for s in 0..rows {
                    w[s] += a_mat[s * rows + r] * delta;
                }
            };
            for ci in 0..nc {
                let r = 3 * ci;
                // normal
                let ann = a_mat[r * rows + r];
                if ann <= 1e-12 {
                    // a point on a welded base: no velocity to constrain
                    continue;
                }
                let ln = self.lambda[r];
                let new_n = (ln - (w[r] - self.row_target[r]) / ann).max(0.0);
                change = change.max(((new_n - ln) * ann).abs());
                update(r, new_n - ln, &mut self.lambda, &mut w);
                // friction: the contact's 2×2 block, inside the disc |λ_t| ≤ μ λ_n
                let (t1, t2) = (r + 1, r + 2);
                let (a11, a12, a22) = (
                    a_mat[t1 * rows + t1],
                    a_mat[t1 * rows + t2],
                    a_mat[t2 * rows + t2],
                );
                let det = a11 * a22 - a12 * a12;
                let (l1, l2) = (self.lambda[t1], self.lambda[t2]);
                // the contact's slip velocity without its own friction
                let wf1 = w[t1] - (a11 * l1 + a12 * l2);
                let wf2 = w[t2] - (a12 * l1 + a22 * l2);
                // sticking: the friction that zeroes the slip, λ_t = −A_tt⁻¹ w_f
                let (mut n1, mut n2) = if det > 1e-14 * (a11 * a22).max(1e-300) {
                    (
                        -(a22 * wf1 - a12 * wf2) / det,
                        -(-a12 * wf1 + a11 * wf2) / det,
                    )
                } else {
                    (-wf1 / a11.max(1e-300), -wf2 / a22.max(1e-300))
                };
                let bound = mu * self.lambda[r];
                if bound <= 0.0 {
                    // no normal impulse (a speculative or separating point): no friction
                    n1 = 0.0;
                    n2 = 0.0;
                } else if n1 * n1 + n2 * n2 > bound * bound {
                    // sliding: maximal dissipation, λ_t = −μλ_n ŵ_t with ŵ_t the
                    // direction of the slip it leaves, w_t = w_f + A_tt λ_t (a few
                    // fixed-point passes; a radial projection of the sticking solution
                    // would tilt λ_t off the slip when A_tt is not isotropic)
                    let (mut d1, mut d2) = (wf1, wf2);
                    for _ in 0..4 {
                        let norm = (d1 * d1 + d2 * d2).sqrt();
                        if norm <= 1e-300 {
                            break;
                        }
                        n1 = -bound * d1 / norm;
                        n2 = -bound * d2 / norm;
                        d1 = wf1 + a11 * n1 + a12 * n2;
                        d2 = wf2 + a12 * n1 + a22 * n2;
                    }
                    let norm = (n1 * n1 + n2 * n2).sqrt();
                    if norm > bound {
                        n1 *= bound / norm;
                        n2 *= bound / norm;
                    }
                }
                change = change
                    .max(((n1 - l1) * a11).abs())
                    .max(((n2 - l2) * a22).abs());
                update(t1, n1 - l1, &mut self.lambda, &mut w);
                update(t2, n2 - l2, &mut self.lambda, &mut w);
            }
            for r in 3 * nc..rows {
                let arr = a_mat[r * rows + r];
                if arr <= 1e-12 {
                    continue;
                }
                let l = self.lambda[r];
                let new = (l - (w[r] - self.row_target[r]) / arr).max(0.0);
                change = change.max(((new - l) * arr).abs());
                update(r, new - l, &mut self.lambda, &mut w);
            }
            if change < cp.tolerance_mps {
                break;
            }
        }
        // u⁺ = u* + H⁻¹ Jᵀ λ = u* + L⁻¹ D⁻¹ (Σ_r Z_r λ_r)
        let mut du = std::mem::take(&mut self.du);
        du.iter_mut().for_each(|x| *x = 0.0);
        for r in 0..rows {
            let l = self.lambda[r];
            if l != 0.0 {
                for k in 0..n {
                    du[k] += z[r * n + k] * l;
                }
            }
        }
        self.solve_dl(&mut du);
        for k in 0..n {
            self.u_free[k] += du[k];
        }
        self.du = du;
        self.w0 = w0;
        self.w = w;
        // outputs and warm-start memory
        self.warm.clear();
        for ci in 0..nc {
            let c = self.contacts[ci];
            let l = [
                self.lambda[3 * ci],
                self.lambda[3 * ci + 1],
                self.lambda[3 * ci + 2],
            ];
            self.warm.push((c.key, l));
            let out = &mut self.contacts_out[c.body];
            out.force_world_n += Vector3::new(l[1], l[2], l[0]) / dt_s;
            out.point_world_m += c.point_world_m * l[0];
            out.normal_impulse_ns += l[0];
        }
        for out in &mut self.contacts_out {
            if out.normal_impulse_ns > 0.0 {
                out.point_world_m /= out.normal_impulse_ns;
            }
        }
        self.warm_limits.clear();
        for r in 3 * nc..rows {
            if let RowKind::Limit { joint, upper } = self.row_kind[r] {
                self.warm_limits.push(((joint, upper), self.lambda[r]));
            }
        }
        self.jac = jac;
        self.z = z;
        Ok(())
    }
}
