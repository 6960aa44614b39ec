//! The robot in rapier: a floating-base articulation built from a [`RobotModel`],
//! in one of two kinds, on a floor, inside a [`RobotWorld`] that owns the rapier
//! pipeline and steps it, applies the actuators and reports the state.
//!
//! - [`ArticulationKind::ImpulseJoints`] (default): maximal coordinates, one rigid
//!   body per link held together by impulse-joint constraints.
//! - [`ArticulationKind::Multibody`]: reduced coordinates (Featherstone-style
//!   multibody), joints exact by construction, slower (mass-matrix factorisation).
//!
//! Public state is in nalgebra types and SI units; rapier's glam types stay inside.
//! Joint state is read the same way for both kinds, from the link bodies' poses and
//! velocities: q is the twist angle of the child joint frame about the axis of the
//! parent joint frame, q̇ = a·(ω_child − ω_parent).

use crate::actuator::{
    ActuatorError, ActuatorModel, ActuatorParams, JointCommand, friction_torque_nm,
    implicit_target_and_force, pd_torque_nm,
};
use crate::model::{Geometry, JointKind, ModelError, RobotModel};
use crate::reduced::{ContactSolverParams, JointDrive, ReducedArticulation, ReducedError};
use nalgebra::{Isometry3, Matrix3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors building or stepping a [`RobotWorld`].
#[derive(Debug, Error, PartialEq)]
pub enum WorldError {
    /// The model is unusable.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Bad actuator parameters or command.
    #[error(transparent)]
    Actuator(#[from] ActuatorError),
    /// A parameter was out of range.
    #[error("world parameter {name} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// Name.
        name: &'static str,
        /// Value.
        value: f64,
        /// Allowed range.
        allowed: &'static str,
    },
    /// A link with non-positive mass cannot be simulated.
    #[error(
        "link `{0}` has non-positive mass after merging fixed joints; load it through `urdf` to repair it"
    )]
    Massless(String),
    /// The simulation produced a non-finite state.
    #[error(
        "simulation unstable at step {step} (t = {time_s} s): non-finite state of link `{link}`"
    )]
    Unstable {
        /// Step index.
        step: u64,
        /// Simulated time (s).
        time_s: f64,
        /// Link whose state went non-finite.
        link: String,
    },
    /// An index was out of range.
    #[error("no link with index {0}")]
    NoLink(usize),
    /// The reduced engine refused the model or a step.
    #[error("reduced articulation: {0}")]
    Reduced(#[from] ReducedError),
    /// The engine in use does not offer this.
    #[error("not supported by this articulation: {0}")]
    Unsupported(&'static str),
}

/// Which rapier articulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArticulationKind {
    /// rapier's reduced-coordinate multibody joints.
    Multibody,
    /// rapier's maximal-coordinate impulse joints.
    ImpulseJoints,
    /// offload-twin's own reduced-coordinate engine ([`crate::reduced`]), the
    /// default: joints exact, one sparse mass-matrix factorisation per step, floor
    /// contacts and joint limits by projected Gauss–Seidel; about 4× the speed of
    /// impulse joints (docs/simulation.md). Not rapier.
    #[default]
    Reduced,
}

/// Parameters of the simulated world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldParams {
    /// Articulation kind, default the reduced engine.
    pub articulation: ArticulationKind,
    /// Physics step (s), default 0.002 (the prototype's); (0, 0.02].
    pub dt_s: f64,
    /// Gravity in the world frame (m/s²), default (0, 0, −9.81).
    pub gravity_mps2: [f64; 3],
    /// Whether the base is welded to the world (test stands, pendulums), default false.
    pub fixed_base: bool,
    /// Whether there is a floor at z = 0, default true.
    pub floor: bool,
    /// Friction coefficient of robot and floor (combined by rapier's average rule),
    /// default 0.8 (*estimate*: rubber/magnetic pad on concrete); ≥ 0.
    pub friction: f64,
    /// Solver iterations per step, default 4 (rapier's default); 1..=100. In rapier
    /// 0.36 each one is a substep of dt / n (TGS-soft).
    pub solver_iterations: usize,
    /// Unbiased (stabilization) solver passes per substep, default 2; 0..=100.
    /// rapier solves friction only in these passes; with its default of 1 a
    /// multibody's contact friction (one coupled generalized-coordinate block)
    /// does not converge and the stance creeps (feet slide ≈ 2 cm/s, joints
    /// ≈ 0.05 rad/s after 10 s). 2 settles both articulations (docs/robot-models.md).
    pub stabilization_iterations: usize,
    /// Actuators.
    pub actuator: ActuatorParams,
    /// Contact and limit solver of the `reduced` articulation (ignored by rapier's).
    pub contact: ContactSolverParams,
}

impl Default for WorldParams {
    fn default() -> Self {
        Self {
            articulation: ArticulationKind::default(),
            dt_s: 0.002,
            gravity_mps2: [0.0, 0.0, -9.81],
            fixed_base: false,
            floor: true,
            friction: 0.8,
            solver_iterations: 4,
            stabilization_iterations: 2,
            actuator: ActuatorParams::default(),
            contact: ContactSolverParams::default(),
        }
    }
}

/// The contact state of one foot (leaf link).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootContact {
    /// Link index (merged model).
    pub link: usize,
    /// Whether the foot touches the floor (positive normal impulse).
    pub in_contact: bool,
    /// Force of the floor on the foot, world frame (N), normal + friction.
    pub force_world_n: [f64; 3],
    /// Impulse-weighted contact point, world frame (m).
    pub point_world_m: [f64; 3],
}

#[derive(Debug, Clone, Copy)]
enum JointHandle {
    Impulse(ImpulseJointHandle),
    Multibody(MultibodyJointHandle),
    /// A joint of the reduced engine (no rapier object).
    Reduced,
}

#[derive(Debug, Clone, Copy)]
struct SimJoint {
    handle: JointHandle,
    parent: usize,
    child: usize,
    kind: JointKind,
    /// parent link frame → rapier joint frame 1 (x along the axis)
    link1_from_frame: Isometry3<f64>,
    /// child link frame → rapier joint frame 2
    link2_from_frame: Isometry3<f64>,
    effort: f64,
    axis_index: JointAxis,
}

fn v2g(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}
fn g2v(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}
fn i2p(i: &Isometry3<f64>) -> Pose {
    let q = i.rotation.quaternion();
    Pose::from_parts(
        v2g(&i.translation.vector),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w),
    )
}
fn p2i(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    Isometry3::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::new_normalize(Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

/// The simulated world with one robot: the engine (rapier's pipeline and sets, or
/// the reduced engine), the floor, the actuators.
pub struct RobotWorld {
    /// The rapier world. Private: only [`Self::step`] moves the bodies, so the
    /// joint state cached after each step stays true. Empty with the reduced engine.
    physics: PhysicsWorld,
    /// The reduced engine, for [`ArticulationKind::Reduced`].
    reduced: Option<Box<ReducedArticulation>>,
    /// Per-step drive buffer of the reduced engine.
    drives: Vec<JointDrive>,
    model: RobotModel,
    params: WorldParams,
    bodies: Vec<RigidBodyHandle>,
    joints: Vec<SimJoint>,
    feet: Vec<(usize, Vec<ColliderHandle>)>,
    floor: Option<ColliderHandle>,
    command: JointCommand,
    torque_nm: Vec<f64>,
    friction_nm: Vec<f64>,
    external: Vec<(usize, Vector3<f64>, Vector3<f64>)>,
    step_count: u64,
    /// Joint positions and velocities, model order, as of the end of the last step
    /// (or construction): computed once per step, read by every accessor.
    q_rad: Vec<f64>,
    qd_radps: Vec<f64>,
    /// Wall-clock time spent in rapier's step so far, s (timing only).
    physics_wall_s: f64,
}

impl RobotWorld {
    /// Build the world: the model (fixed joints merged) placed at `world_from_base`
    /// with joint positions `q0_rad` (model joint order), at rest. The command is
    /// initialised to hold `q0_rad` with no feed-forward.
    pub fn new(
        model: &RobotModel,
        params: WorldParams,
        world_from_base: Isometry3<f64>,
        q0_rad: &[f64],
    ) -> Result<Self, WorldError> {
        params.actuator.validate()?;
        if !(params.dt_s > 0.0 && params.dt_s <= 0.02) {
            return Err(WorldError::OutOfRange {
                name: "dt_s",
                value: params.dt_s,
                allowed: "(0, 0.02]",
            });
        }
        if !(params.friction.is_finite() && params.friction >= 0.0) {
            return Err(WorldError::OutOfRange {
                name: "friction",
                value: params.friction,
                allowed: ">= 0",
            });
        }
        if !(1..=100).contains(&params.solver_iterations) {
            return Err(WorldError::OutOfRange {
                name: "solver_iterations",
                value: params.solver_iterations as f64,
                allowed: "1..=100",
            });
        }
        if params.stabilization_iterations > 100 {
            return Err(WorldError::OutOfRange {
                name: "stabilization_iterations",
                value: params.stabilization_iterations as f64,
                allowed: "0..=100",
            });
        }
        if params.gravity_mps2.iter().any(|g| !g.is_finite()) {
            return Err(WorldError::OutOfRange {
                name: "gravity_mps2",
                value: f64::NAN,
                allowed: "finite",
            });
        }
        let model = model.merged();
        if let Some(l) = model
            .links
            .iter()
            .find(|l| !(l.mass_kg > 0.0 && l.mass_kg.is_finite()))
        {
            return Err(WorldError::Massless(l.name.clone()));
        }
        let poses = model.link_poses(q0_rad)?;
        if params.articulation == ArticulationKind::Reduced {
            return Self::new_reduced(model, params, world_from_base, q0_rad);
        }
        let mut physics = PhysicsWorld::new();
        physics.gravity = v2g(&Vector3::from(params.gravity_mps2));
        physics.integration_parameters.dt = params.dt_s;
        physics.integration_parameters.num_solver_iterations = params.solver_iterations;
        physics
            .integration_parameters
            .num_internal_stabilization_iterations = params.stabilization_iterations;
        // no CCD: the only thing to collide with is the floor, a half-space, which
        // nothing can tunnel through (CCD's fast-body checks cost every step)
        physics.integration_parameters.max_ccd_substeps = 0;
        // per-point Coulomb friction: its solver impulses are written back per contact,
        // so the foot forces (and the torque check against them) are exact
        physics.integration_parameters.friction_model =
            rapier3d_f64::dynamics::FrictionModel::Coulomb;

        let robot_group =
            InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
        let floor_group =
            InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
        let mut bodies = Vec::new();
        let mut feet = Vec::new();
        let leaves = model.leaf_links();
        for (i, link) in model.links.iter().enumerate() {
            let world_from_link = world_from_base * poses[i];
            let builder = if i == 0 && params.fixed_base {
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::dynamic()
            };
            let mut inertia = link.inertia_kgm2;
            // impulse joints: armature as extra inertia about the parent joint axis
            if params.articulation == ArticulationKind::ImpulseJoints
                && params.actuator.armature_kgm2 > 0.0
            {
                if let Some(j) = model
                    .parent_joint(i)
                    .filter(|j| j.kind != JointKind::Prismatic)
                {
                    let a = j.axis.into_inner();
                    inertia += params.actuator.armature_kgm2 * a * a.transpose();
                }
            }
            let m = glam_mat(&inertia);
            let mprops =
                MassProperties::with_inertia_matrix(v2g(&link.com_in_link_m), link.mass_kg, m);
            let rb = builder
                .pose(i2p(&world_from_link))
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .build();
            let h = physics.bodies.insert(rb);
            let mut colliders = Vec::new();
            for s in &link.collisions {
                let (shape_builder, fix) = match s.geometry {
                    Geometry::Box { size_m } => (
                        ColliderBuilder::cuboid(0.5 * size_m[0], 0.5 * size_m[1], 0.5 * size_m[2]),
                        Isometry3::identity(),
                    ),
                    Geometry::Sphere { radius_m } => {
                        (ColliderBuilder::ball(radius_m), Isometry3::identity())
                    }
                    // parry cylinders are along y; URDF's along z
                    Geometry::Cylinder { radius_m, length_m } => (
                        ColliderBuilder::cylinder(0.5 * length_m, radius_m),
                        Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2),
                    ),
                };
                let c = shape_builder
                    .position(i2p(&(s.link_from_shape * fix)))
                    .density(0.0)
                    .friction(params.friction)
                    .collision_groups(robot_group)
                    .solver_groups(robot_group)
                    .build();
                colliders.push(
                    physics
                        .colliders
                        .insert_with_parent(c, h, &mut physics.bodies),
                );
            }
            if leaves.contains(&i) {
                feet.push((i, colliders));
            }
            bodies.push(h);
        }
        let floor = if params.floor {
            let ground = physics.bodies.insert(RigidBodyBuilder::fixed().build());
            // the half-space z ≤ 0 (parry's ball/convex-vs-half-space contact is
            // cheaper than a box's, and has no edges to fall off)
            let c = ColliderBuilder::halfspace(rapier3d_f64::na::Unit::new_unchecked(Vector::Z))
                .friction(params.friction)
                .collision_groups(floor_group)
                .solver_groups(floor_group)
                .build();
            Some(
                physics
                    .colliders
                    .insert_with_parent(c, ground, &mut physics.bodies),
            )
        } else {
            None
        };

        let mut joints = Vec::new();
        for j in model.actuated_joints() {
            let rot =
                UnitQuaternion::rotation_between(&Vector3::x(), &j.axis).unwrap_or_else(|| {
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
                });
            let r = Isometry3::from_parts(Translation3::identity(), rot);
            let link1_from_frame = j.parent_from_joint * r;
            let link2_from_frame = r;
            let (locked, axis_index) = match j.kind {
                JointKind::Prismatic => (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX),
                _ => (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX),
            };
            let mut b = GenericJointBuilder::new(locked)
                .local_frame1(i2p(&link1_from_frame))
                .local_frame2(i2p(&link2_from_frame))
                .contacts_enabled(false);
            if let (Some(lo), Some(hi)) = (j.limits.lower, j.limits.upper) {
                if j.kind != JointKind::Continuous {
                    b = b.limits(axis_index, [lo, hi]);
                }
            }
            let data = b.build();
            let (p, c) = (bodies[j.parent], bodies[j.child]);
            let handle = match params.articulation {
                ArticulationKind::ImpulseJoints => {
                    JointHandle::Impulse(physics.impulse_joints.insert(p, c, data, true))
                }
                ArticulationKind::Multibody => JointHandle::Multibody(
                    physics
                        .multibody_joints
                        .insert(p, c, data, true)
                        .ok_or_else(|| {
                            ModelError::NotATree(format!(
                                "rapier refused multibody joint `{}`",
                                j.name
                            ))
                        })?,
                ),
                // built by `new_reduced`, never here
                ArticulationKind::Reduced => JointHandle::Reduced,
            };
            joints.push(SimJoint {
                handle,
                parent: j.parent,
                child: j.child,
                kind: j.kind,
                link1_from_frame,
                link2_from_frame,
                effort: j.limits.effort,
                axis_index,
            });
        }
        if params.articulation == ArticulationKind::Multibody {
            // multibody link poses come from the joint coordinates: set them to q0
            for (k, sj) in joints.iter().enumerate() {
                if let JointHandle::Multibody(h) = sj.handle {
                    if let Some((mb, id)) = physics.multibody_joints.get_mut(h) {
                        if let Some(l) = mb.link_mut(id) {
                            l.joint.apply_displacement(&[q0_rad[k]]);
                        }
                        mb.forward_kinematics(&physics.bodies, true);
                        mb.update_rigid_bodies(&mut physics.bodies, true);
                    }
                }
            }
        }
        if params.articulation == ArticulationKind::Multibody {
            // rapier gives every free angular DoF a default damping of 0.1 N m s/rad,
            // the floating base's too (a drag against the world); damping and friction
            // are the actuator model's, so remove it
            if let Some(JointHandle::Multibody(h)) = joints.first().map(|j| j.handle) {
                if let Some((mb, _)) = physics.multibody_joints.get_mut(h) {
                    mb.damping_mut().fill(0.0);
                }
            }
        }
        if params.articulation == ArticulationKind::Multibody && params.actuator.armature_kgm2 > 0.0
        {
            for sj in &joints {
                if let JointHandle::Multibody(h) = sj.handle {
                    if let Some((mb, id)) = physics.multibody_joints.get_mut(h) {
                        let dof = mb.link(id).map(|l| l.assembly_id());
                        if let Some(dof) = dof {
                            if mb.armature().len() > dof {
                                mb.armature_mut()[dof] = params.actuator.armature_kgm2;
                            }
                        }
                    }
                }
            }
        }
        let n = joints.len();
        let mut world = Self {
            physics,
            reduced: None,
            drives: Vec::new(),
            model,
            params,
            bodies,
            joints,
            feet,
            floor,
            command: JointCommand::new(q0_rad.to_vec(), vec![0.0; n]),
            torque_nm: vec![0.0; n],
            friction_nm: vec![0.0; n],
            external: Vec::new(),
            step_count: 0,
            q_rad: vec![0.0; n],
            qd_radps: vec![0.0; n],
            physics_wall_s: 0.0,
        };
        world.physics.integration_parameters.dt = params.dt_s;
        world.refresh_joint_state();
        Ok(world)
    }

    /// The reduced-engine world (no rapier objects; `physics` stays empty).
    fn new_reduced(
        model: RobotModel,
        params: WorldParams,
        world_from_base: Isometry3<f64>,
        q0_rad: &[f64],
    ) -> Result<Self, WorldError> {
        params
            .contact
            .validate()
            .map_err(|(name, value, allowed)| WorldError::OutOfRange {
                name,
                value,
                allowed,
            })?;
        let engine = ReducedArticulation::new(
            &model,
            world_from_base,
            q0_rad,
            params.fixed_base,
            params.floor,
            params.friction,
            params.actuator.armature_kgm2,
            params.contact,
        )?;
        let joints: Vec<SimJoint> = model
            .actuated_joints()
            .map(|j| SimJoint {
                handle: JointHandle::Reduced,
                parent: j.parent,
                child: j.child,
                kind: j.kind,
                link1_from_frame: j.parent_from_joint,
                link2_from_frame: Isometry3::identity(),
                effort: j.limits.effort,
                axis_index: JointAxis::AngX,
            })
            .collect();
        let feet = model
            .leaf_links()
            .into_iter()
            .map(|l| (l, Vec::new()))
            .collect();
        let n = joints.len();
        let mut world = Self {
            physics: PhysicsWorld::new(),
            reduced: Some(Box::new(engine)),
            drives: vec![JointDrive::default(); n],
            model,
            params,
            bodies: Vec::new(),
            joints,
            feet,
            floor: None,
            command: JointCommand::new(q0_rad.to_vec(), vec![0.0; n]),
            torque_nm: vec![0.0; n],
            friction_nm: vec![0.0; n],
            external: Vec::new(),
            step_count: 0,
            q_rad: vec![0.0; n],
            qd_radps: vec![0.0; n],
            physics_wall_s: 0.0,
        };
        world.refresh_joint_state();
        Ok(world)
    }

    /// The reduced engine, when this world runs it (its energy, momentum, solver
    /// statistics).
    pub fn reduced(&self) -> Option<&ReducedArticulation> {
        self.reduced.as_deref()
    }

    /// Set the base twist (velocity of the base-frame origin, angular velocity,
    /// world) and the joint velocities (model order) of the reduced engine's robot,
    /// e.g. to start a momentum or energy check; the joint state readout follows.
    /// rapier's engines: [`WorldError::Unsupported`].
    pub fn set_velocity(
        &mut self,
        v_base_mps: Vector3<f64>,
        w_base_radps: Vector3<f64>,
        qd: &[f64],
    ) -> Result<(), WorldError> {
        let Some(engine) = self.reduced.as_deref_mut() else {
            return Err(WorldError::Unsupported("set_velocity on rapier's engines"));
        };
        engine.set_velocity(v_base_mps, w_base_radps, qd)?;
        self.refresh_joint_state();
        Ok(())
    }

    /// Pose of link `link` in the world.
    fn link_pose(&self, link: usize) -> Isometry3<f64> {
        match &self.reduced {
            Some(r) => r.world_from_links()[link],
            None => p2i(self.body(link).position()),
        }
    }

    /// The simulated (merged) model: link indices of every per-link output refer to it.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The parameters.
    pub fn params(&self) -> &WorldParams {
        &self.params
    }

    /// Physics step (s).
    pub fn dt_s(&self) -> f64 {
        self.params.dt_s
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.step_count as f64 * self.params.dt_s
    }

    /// Set gravity (world, m/s²).
    pub fn set_gravity(&mut self, gravity_mps2: Vector3<f64>) {
        self.params.gravity_mps2 = gravity_mps2.into();
        self.physics.gravity = v2g(&gravity_mps2);
    }

    /// Gravity (world, m/s²).
    pub fn gravity(&self) -> Vector3<f64> {
        Vector3::from(self.params.gravity_mps2)
    }

    /// The rapier body of link `link` (merged-model index); None with the reduced
    /// engine.
    pub fn body_handle(&self, link: usize) -> Option<RigidBodyHandle> {
        self.bodies.get(link).copied()
    }

    /// The floor collider, if any.
    pub fn floor_collider(&self) -> Option<ColliderHandle> {
        self.floor
    }

    fn body(&self, link: usize) -> &RigidBody {
        &self.physics.bodies[self.bodies[link]]
    }

    /// Pose of every link (`world_from_link`), merged-model order.
    pub fn world_from_links(&self) -> Vec<Isometry3<f64>> {
        if let Some(r) = &self.reduced {
            return r.world_from_links().to_vec();
        }
        (0..self.bodies.len())
            .map(|i| p2i(self.body(i).position()))
            .collect()
    }

    /// Base pose `world_from_base`.
    pub fn world_from_base(&self) -> Isometry3<f64> {
        self.link_pose(0)
    }

    /// (velocity of the centre of mass (m/s), angular velocity (rad/s)) of link `link`
    /// in the world frame at the end of the last step. Impulse joints: the rigid
    /// body's. Multibody: J_link · v from the multibody's generalized velocities,
    /// because rapier refreshes the link bodies' velocities from them only at the start
    /// of each substep, so after a step they lag by one substep.
    fn link_velocity(&self, link: usize) -> (Vector3<f64>, Vector3<f64>) {
        let h = self.bodies[link];
        if self.params.articulation == ArticulationKind::Multibody {
            if let Some(id) = self.physics.multibody_joints.rigid_body_link(h) {
                if let Some(mb) = self.physics.multibody_joints.get_multibody(id.multibody) {
                    let jac = mb.body_jacobian(id.id);
                    let v = mb.generalized_velocity();
                    if jac.ncols() == v.len() {
                        let mut out = [0.0; 6];
                        for (r, o) in out.iter_mut().enumerate() {
                            *o = (0..v.len()).map(|c| jac[(r, c)] * v[c]).sum();
                        }
                        return (
                            Vector3::new(out[0], out[1], out[2]),
                            Vector3::new(out[3], out[4], out[5]),
                        );
                    }
                }
            }
        }
        let b = &self.physics.bodies[h];
        (g2v(b.linvel()), g2v(b.angvel()))
    }

    fn link_point_velocity(&self, link: usize, point_world_m: &Vector3<f64>) -> Vector3<f64> {
        if let Some(r) = &self.reduced {
            let (w, v_origin) = r.link_twist(link);
            let origin = r.world_from_links()[link].translation.vector;
            return v_origin + w.cross(&(point_world_m - origin));
        }
        let (v, w) = self.link_velocity(link);
        let com = g2v(self.body(link).center_of_mass());
        v + w.cross(&(point_world_m - com))
    }

    /// Base twist in the world frame: (linear velocity of the base-frame origin (m/s),
    /// angular velocity (rad/s)).
    pub fn base_twist(&self) -> (Vector3<f64>, Vector3<f64>) {
        if let Some(r) = &self.reduced {
            let (w, v) = r.link_twist(0);
            return (v, w);
        }
        let origin = g2v(self.body(0).position().translation);
        (
            self.link_point_velocity(0, &origin),
            self.link_velocity(0).1,
        )
    }

    /// Velocity of a point fixed to link `link`, given in world coordinates (m/s).
    pub fn point_velocity(&self, link: usize, point_world_m: &Vector3<f64>) -> Vector3<f64> {
        self.link_point_velocity(link, point_world_m)
    }

    /// Inverse effective mass of the world point `point_world_m` fixed to link
    /// `link`, 1/kg (3×3, world axes): the point's velocity change per unit
    /// impulse applied at it in the next step, without contacts (they can only
    /// make it heavier). The reduced engine: `J H⁻¹ Jᵀ` of the whole
    /// articulation, with its implicit joint drives, as factorized in the last
    /// step. rapier's engines: the link alone as a free rigid body,
    /// `I/m − [r]× I⁻¹ [r]×` (r from its centre of mass), an upper bound: the
    /// joints and the other links can only make the point heavier (zero for a
    /// welded base).
    pub fn point_inverse_mass_per_kg(
        &self,
        link: usize,
        point_world_m: &Vector3<f64>,
    ) -> Result<Matrix3<f64>, WorldError> {
        if link >= self.model.links.len() {
            return Err(WorldError::NoLink(link));
        }
        if let Some(r) = &self.reduced {
            return Ok(r.point_inverse_mass_per_kg(link, point_world_m));
        }
        if link == 0 && self.params.fixed_base {
            return Ok(Matrix3::zeros());
        }
        let l = &self.model.links[link];
        let pose = self.link_pose(link);
        let rot = pose.rotation.to_rotation_matrix();
        let inertia = rot.matrix() * l.inertia_kgm2 * rot.matrix().transpose();
        let r = point_world_m - (pose * Point3::from(l.com_in_link_m)).coords;
        let rx = r.cross_matrix();
        let inv = inertia.try_inverse().unwrap_or_else(Matrix3::zeros);
        Ok(Matrix3::identity() / l.mass_kg - rx * inv * rx)
    }

    /// Pose of the named model frame (e.g. `rope_attachment`) in the world.
    pub fn world_from_frame(&self, name: &str) -> Option<Isometry3<f64>> {
        let f = self.model.frame(name)?;
        Some(self.link_pose(f.link) * f.link_from_frame)
    }

    fn joint_frames(&self, j: &SimJoint) -> (Isometry3<f64>, Isometry3<f64>) {
        let f1 = p2i(self.body(j.parent).position()) * j.link1_from_frame;
        let f2 = p2i(self.body(j.child).position()) * j.link2_from_frame;
        (f1, f2)
    }

    fn joint_state(&self, j: &SimJoint) -> (f64, f64) {
        let (f1, f2) = self.joint_frames(j);
        let rel = f1.inverse() * f2;
        let axis_w = f1.rotation * Vector3::x();
        match j.kind {
            JointKind::Prismatic => {
                let p = f2.translation.vector;
                let v =
                    self.link_point_velocity(j.child, &p) - self.link_point_velocity(j.parent, &p);
                (rel.translation.vector.x, axis_w.dot(&v))
            }
            _ => {
                let q = rel.rotation.quaternion();
                let mut angle = 2.0 * q.i.atan2(q.w);
                if angle > std::f64::consts::PI {
                    angle -= 2.0 * std::f64::consts::PI;
                } else if angle < -std::f64::consts::PI {
                    angle += 2.0 * std::f64::consts::PI;
                }
                let w = self.link_velocity(j.child).1 - self.link_velocity(j.parent).1;
                (angle, axis_w.dot(&w))
            }
        }
    }

    /// Recompute the cached joint state from the bodies (after anything moves them).
    fn refresh_joint_state(&mut self) {
        if let Some(r) = &self.reduced {
            self.q_rad.copy_from_slice(r.q());
            self.qd_radps.copy_from_slice(r.qd());
            return;
        }
        for k in 0..self.joints.len() {
            let (q, qd) = self.joint_state(&self.joints[k]);
            self.q_rad[k] = q;
            self.qd_radps[k] = qd;
        }
    }

    /// Joint positions (rad or m), model joint order.
    pub fn joint_positions(&self) -> Vec<f64> {
        self.q_rad.clone()
    }

    /// Joint velocities (rad/s or m/s), model joint order.
    pub fn joint_velocities(&self) -> Vec<f64> {
        self.qd_radps.clone()
    }

    /// Joint positions (rad or m), model joint order, borrowed (no allocation).
    pub fn joint_positions_rad(&self) -> &[f64] {
        &self.q_rad
    }

    /// Joint velocities (rad/s or m/s), model joint order, borrowed (no allocation).
    pub fn joint_velocities_radps(&self) -> &[f64] {
        &self.qd_radps
    }

    /// Set the joint command (targets, feed-forward, optional per-joint gains), held
    /// until changed.
    pub fn set_command(&mut self, command: JointCommand) -> Result<(), WorldError> {
        command.validate(self.joints.len())?;
        self.command = command;
        Ok(())
    }

    /// The current joint command.
    pub fn command(&self) -> &JointCommand {
        &self.command
    }

    /// Apply `force_world_n` at `point_world_m` on link `link` during the next step only
    /// (call before every step, e.g. with the rope force).
    pub fn apply_external_force(
        &mut self,
        link: usize,
        point_world_m: Vector3<f64>,
        force_world_n: Vector3<f64>,
    ) -> Result<(), WorldError> {
        if link >= self.model.links.len() {
            return Err(WorldError::NoLink(link));
        }
        self.external.push((link, point_world_m, force_world_n));
        Ok(())
    }

    /// Actuator torque each joint received in the last step (N m or N), model order:
    /// explicit: exactly the applied torque; implicit: impulse joints −λ·n/dt from
    /// the last substep's motor impulse, multibody the PD law evaluated on the
    /// end-of-step state the motor solved for (see docs/robot-models.md).
    /// Joint friction is not included (see [`Self::joint_friction_torques`]).
    pub fn joint_torques(&self) -> &[f64] {
        &self.torque_nm
    }

    /// Wall-clock time spent inside rapier's step since the world was built, s
    /// (machine-dependent; for profiling, e.g. `offload-twin bench`).
    pub fn physics_wall_s(&self) -> f64 {
        self.physics_wall_s
    }

    /// Joint friction torque applied in the last step (N m or N), model order.
    pub fn joint_friction_torques(&self) -> &[f64] {
        &self.friction_nm
    }

    /// Advance one step of `dt_s`: actuators, friction, external forces, physics.
    pub fn step(&mut self) -> Result<(), WorldError> {
        if self.reduced.is_some() {
            return self.step_reduced();
        }
        let act = self.params.actuator;
        for &h in &self.bodies {
            if let Some(b) = self.physics.bodies.get_mut(h) {
                b.reset_forces(false);
                b.reset_torques(false);
            }
        }
        // every joint's state is the one cached at the end of the last step (forces do
        // not move bodies before the step)
        for k in 0..self.joints.len() {
            let j = self.joints[k];
            let JointLaw {
                q,
                qd,
                qt,
                ff,
                kp,
                kd,
                friction_nm: fr,
            } = self.joint_law(k);
            let mut explicit = fr;
            match act.model {
                ActuatorModel::Explicit => {
                    let tau = pd_torque_nm(kp, kd, qt, q, qd, ff, j.effort);
                    self.torque_nm[k] = tau;
                    explicit += tau;
                }
                ActuatorModel::Implicit => {
                    let (target, rest_ff) = implicit_target_and_force(kp, qt, ff);
                    explicit += rest_ff;
                    let effort = if j.effort.is_finite() {
                        j.effort
                    } else {
                        Real::MAX
                    };
                    let set = |data: &mut GenericJoint| {
                        data.set_motor_model(j.axis_index, MotorModel::ForceBased);
                        data.set_motor_position(j.axis_index, target, kp, kd);
                        data.set_motor_max_force(j.axis_index, effort);
                    };
                    match j.handle {
                        JointHandle::Impulse(h) => {
                            if let Some(ij) = self.physics.impulse_joints.get_mut(h, false) {
                                set(&mut ij.data);
                            }
                        }
                        JointHandle::Multibody(h) => {
                            if let Some((mb, id)) = self.physics.multibody_joints.get_mut(h) {
                                if let Some(l) = mb.link_mut(id) {
                                    set(&mut l.joint.data);
                                }
                            }
                        }
                        JointHandle::Reduced => {}
                    }
                }
            }
            self.apply_joint_effort(&j, explicit);
        }
        for (link, p, f) in std::mem::take(&mut self.external) {
            let h = self.bodies[link];
            if let Some(b) = self.physics.bodies.get_mut(h) {
                b.add_force_at_point(v2g(&f), v2g(&p), false);
            }
        }
        let start = std::time::Instant::now();
        self.physics.step();
        self.physics_wall_s += start.elapsed().as_secs_f64();
        self.step_count += 1;
        self.refresh_joint_state();
        if act.model == ActuatorModel::Implicit {
            // impulse joints: rapier writes back the motor impulse of the last substep
            // (of dt / n); the torque the joint received in that substep is −λ n / dt
            // (exact for that substep, and for the step when the load is steady).
            // Multibody: rapier writes no motor impulse back; the motor solves the PD law
            // on the end-of-step state, so evaluate that law on it.
            let substeps = self
                .physics
                .integration_parameters
                .num_solver_iterations
                .max(1);
            let per_s = substeps as f64 / self.params.dt_s;
            for k in 0..self.joints.len() {
                let (kp, kd) = self.command.gains(k, &act);
                if let JointHandle::Impulse(h) = self.joints[k].handle {
                    if let Some(ij) = self.physics.impulse_joints.get(h) {
                        let axis = self.joints[k].axis_index as usize;
                        let (_, rest_ff) =
                            implicit_target_and_force(kp, 0.0, self.command.tau_ff_nm[k]);
                        self.torque_nm[k] = -ij.data.motors[axis].impulse * per_s + rest_ff;
                        continue;
                    }
                }
                let (q, qd) = (self.q_rad[k], self.qd_radps[k]);
                let ff = self.command.tau_ff_nm[k];
                let effort = self.joints[k].effort;
                self.torque_nm[k] = if kp > 0.0 {
                    pd_torque_nm(kp, kd, self.command.q_target_rad[k], q, qd, ff, effort)
                } else {
                    pd_torque_nm(0.0, kd, 0.0, 0.0, qd, 0.0, effort) + ff
                };
            }
        }
        for (i, &h) in self.bodies.iter().enumerate() {
            let b = &self.physics.bodies[h];
            let t = b.position().translation;
            if !(t.is_finite() && b.linvel().is_finite() && b.angvel().is_finite()) {
                return Err(WorldError::Unstable {
                    step: self.step_count,
                    time_s: self.time_s(),
                    link: self.model.links[i].name.clone(),
                });
            }
        }
        Ok(())
    }

    /// Joint `k`'s state (cached at the end of the last step: forces do not move
    /// bodies before the step), command, gains and friction torque, which is also
    /// stored for [`Self::joint_friction_torques`].
    fn joint_law(&mut self, k: usize) -> JointLaw {
        let act = self.params.actuator;
        let qd = self.qd_radps[k];
        let (kp, kd) = self.command.gains(k, &act);
        let friction_nm = friction_torque_nm(
            qd,
            act.coulomb_friction_nm,
            act.viscous_friction_nms_per_rad,
            act.coulomb_smoothing_radps,
        );
        self.friction_nm[k] = friction_nm;
        JointLaw {
            q: self.q_rad[k],
            qd,
            qt: self.command.q_target_rad[k],
            ff: self.command.tau_ff_nm[k],
            kp,
            kd,
            friction_nm,
        }
    }

    /// [`Self::step`] with the reduced engine: the same actuator and friction laws,
    /// handed to the engine as explicit forces and implicit spring-dampers.
    fn step_reduced(&mut self) -> Result<(), WorldError> {
        let act = self.params.actuator;
        let gravity = self.gravity();
        for k in 0..self.joints.len() {
            let j = self.joints[k];
            let JointLaw {
                q,
                qd,
                qt,
                ff,
                kp,
                kd,
                friction_nm: fr,
            } = self.joint_law(k);
            self.drives[k] = match act.model {
                ActuatorModel::Explicit => {
                    let tau = pd_torque_nm(kp, kd, qt, q, qd, ff, j.effort);
                    self.torque_nm[k] = tau;
                    JointDrive {
                        explicit_nm: fr + tau,
                        ..JointDrive::default()
                    }
                }
                ActuatorModel::Implicit => {
                    // as rapier's motor: the feed-forward folds into the target
                    let (target, rest_ff) = implicit_target_and_force(kp, qt, ff);
                    JointDrive {
                        explicit_nm: fr + rest_ff,
                        kp,
                        kd,
                        target,
                        effort: if j.effort.is_finite() {
                            j.effort
                        } else {
                            f64::INFINITY
                        },
                    }
                }
            };
        }
        let external = std::mem::take(&mut self.external);
        let start = std::time::Instant::now();
        let Some(engine) = self.reduced.as_deref_mut() else {
            return Ok(());
        };
        engine.step(self.params.dt_s, &gravity, &self.drives, &external)?;
        self.physics_wall_s += start.elapsed().as_secs_f64();
        self.external = external;
        self.external.clear();
        self.step_count += 1;
        if act.model == ActuatorModel::Implicit {
            if let Some(engine) = self.reduced.as_deref() {
                for k in 0..self.joints.len() {
                    let (kp, _) = self.command.gains(k, &act);
                    let (_, rest_ff) =
                        implicit_target_and_force(kp, 0.0, self.command.tau_ff_nm[k]);
                    self.torque_nm[k] = engine.implicit_torques()[k] + rest_ff;
                }
            }
        }
        self.refresh_joint_state();
        if let Some(l) = self.reduced.as_deref().and_then(|r| r.non_finite_link()) {
            return Err(WorldError::Unstable {
                step: self.step_count,
                time_s: self.time_s(),
                link: self.model.links[l].name.clone(),
            });
        }
        Ok(())
    }

    fn apply_joint_effort(&mut self, j: &SimJoint, effort: f64) {
        if effort == 0.0 {
            return;
        }
        let (f1, f2) = self.joint_frames(j);
        let axis_w = f1.rotation * Vector3::x();
        let (hp, hc) = (self.bodies[j.parent], self.bodies[j.child]);
        match j.kind {
            JointKind::Prismatic => {
                let p = v2g(&f2.translation.vector);
                if let Some(b) = self.physics.bodies.get_mut(hc) {
                    b.add_force_at_point(v2g(&(axis_w * effort)), p, false);
                }
                if let Some(b) = self.physics.bodies.get_mut(hp) {
                    b.add_force_at_point(v2g(&(-axis_w * effort)), p, false);
                }
            }
            _ => {
                if let Some(b) = self.physics.bodies.get_mut(hc) {
                    b.add_torque(v2g(&(axis_w * effort)), false);
                }
                if let Some(b) = self.physics.bodies.get_mut(hp) {
                    b.add_torque(v2g(&(-axis_w * effort)), false);
                }
            }
        }
    }

    /// Contact state of each foot (leaf link) with the floor, from the solver's last
    /// normal and friction impulses divided by dt.
    pub fn foot_contacts(&self) -> Vec<FootContact> {
        if let Some(r) = &self.reduced {
            return self
                .feet
                .iter()
                .map(|(link, _)| {
                    let c = r.contacts()[*link];
                    let in_contact = c.normal_impulse_ns > 0.0;
                    FootContact {
                        link: *link,
                        in_contact,
                        force_world_n: c.force_world_n.into(),
                        point_world_m: if in_contact {
                            c.point_world_m.into()
                        } else {
                            r.world_from_links()[*link].translation.vector.into()
                        },
                    }
                })
                .collect();
        }
        let dt = self.params.dt_s;
        let mut out = Vec::with_capacity(self.feet.len());
        for (link, colliders) in &self.feet {
            let mut force = Vector3::zeros();
            let mut moment_pt = Vector3::zeros();
            let mut weight = 0.0;
            if let Some(floor) = self.floor {
                for &c in colliders {
                    let Some(pair) = self.physics.narrow_phase.contact_pair(c, floor) else {
                        continue;
                    };
                    let foot_is_1 = pair.collider1 == c;
                    // the solver stores the impulse with the sign it applies along the normal from 1 to 2
                    let sign = if foot_is_1 { -1.0 } else { 1.0 };
                    let Some(rigid) = pair.rigid() else { continue };
                    let foot_pose = p2i(self.physics.colliders[c].position());
                    for m in rigid.solver_manifolds() {
                        let n = g2v(m.data.normal);
                        for pt in &m.points {
                            // `impulse`/`tangent_impulse` are the step totals (summed over
                            // substeps); the world direction of the friction impulse is known
                            // only for the last substep (`warmstart_tangent_world`), so the
                            // total is that direction scaled to the total's magnitude: exact
                            // when the friction direction is constant within the step.
                            let last = pt.data.warmstart_tangent_impulse;
                            let total = pt.data.tangent_impulse;
                            let w = g2v(pt.data.warmstart_tangent_world);
                            let friction = if last.norm() > 0.0 {
                                w * (total.dot(&last).signum() * total.norm() / last.norm())
                            } else {
                                Vector3::zeros()
                            };
                            let imp = n * pt.data.impulse - friction;
                            let local = if foot_is_1 { pt.local_p1 } else { pt.local_p2 };
                            let p = (foot_pose * Point3::from(g2v(local))).coords;
                            force += sign * imp / dt;
                            moment_pt += p * pt.data.impulse.abs();
                            weight += pt.data.impulse.abs();
                        }
                    }
                }
            }
            let pos = if weight > 0.0 {
                moment_pt / weight
            } else {
                g2v(self.body(*link).position().translation)
            };
            out.push(FootContact {
                link: *link,
                in_contact: weight > 0.0,
                force_world_n: force.into(),
                point_world_m: pos.into(),
            });
        }
        out
    }
}

/// One joint's inputs to the actuator law in a step.
struct JointLaw {
    q: f64,
    qd: f64,
    qt: f64,
    ff: f64,
    kp: f64,
    kd: f64,
    friction_nm: f64,
}

fn glam_mat(m: &nalgebra::Matrix3<f64>) -> rapier3d_f64::math::Matrix {
    rapier3d_f64::math::Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}
