//! rapier's engines: the robot as one rigid body per merged link, held together
//! either by impulse-joint constraints (maximal coordinates) or as a rapier
//! multibody (reduced coordinates, Featherstone-style), on a floor half-space.
//!
//! - [`RapierJoints::Impulse`]: one rigid body per link, 6 constraint rows per
//!   joint solved with the contacts in every substep; joints may drift slightly.
//! - [`RapierJoints::Multibody`]: joints exact by construction, slower (the
//!   mass matrix is factorised in every substep).
//!
//! Public state is in nalgebra types and SI units; rapier's glam types stay
//! inside. Joint state is read the same way for both, from the link bodies'
//! poses and velocities: q is the twist angle of the child joint frame about the
//! axis of the parent joint frame, q̇ = a·(ω_child − ω_parent). Explicit drive
//! forces are applied as torque (force) pairs on parent and child; implicit
//! drives are rapier's force-based joint motors (target, stiffness, damping, max
//! force). Settings and measured behaviour: docs/robot-models.md.

use super::{Engine, EngineError, EngineSetup, ExternalForce, FootContact, JointDrive};
use crate::model::{Geometry, JointKind, ModelError, RobotModel};
use nalgebra::{Isometry3, Matrix3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::*;

/// Which of rapier's articulations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RapierJoints {
    /// Maximal coordinates: rigid bodies tied by impulse joints.
    Impulse,
    /// Reduced coordinates: a rapier multibody.
    Multibody,
}

/// Settings of rapier's engines beyond the common [`EngineSetup`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RapierSettings {
    /// Impulse joints or multibody.
    pub joints: RapierJoints,
    /// Substeps per step (rapier's `num_solver_iterations`; in rapier 0.36 each
    /// is a TGS-soft substep of dt / n).
    pub solver_iterations: usize,
    /// Unbiased (stabilization) passes per substep, in which rapier solves
    /// friction.
    pub stabilization_iterations: usize,
    /// Whether the drives' implicit parts are rapier joint motors (the
    /// implicit actuator); otherwise the motors stay off and only the explicit
    /// force is applied.
    pub implicit_drives: bool,
}

#[derive(Debug, Clone, Copy)]
enum JointHandle {
    Impulse(ImpulseJointHandle),
    Multibody(MultibodyJointHandle),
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
fn glam_mat(m: &nalgebra::Matrix3<f64>) -> rapier3d_f64::math::Matrix {
    rapier3d_f64::math::Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

/// The robot in a rapier world: pipeline and sets, one body per link, the
/// floor.
pub struct RapierEngine {
    /// The rapier world. Only [`Engine::step`] moves the bodies.
    physics: PhysicsWorld,
    settings: RapierSettings,
    bodies: Vec<RigidBodyHandle>,
    joints: Vec<SimJoint>,
    feet: Vec<(usize, Vec<ColliderHandle>)>,
    floor: Option<ColliderHandle>,
    /// Each link's (mass (kg), centre of mass in the link (m), inertia about it
    /// (kg m², link axes)), for [`Engine::point_inverse_mass_per_kg`].
    link_inertia: Vec<(f64, Vector3<f64>, Matrix3<f64>)>,
    fixed_base: bool,
}

/// The collision groups: the robot collides with the floor only.
fn robot_group() -> InteractionGroups {
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And)
}
fn floor_group() -> InteractionGroups {
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And)
}

impl RapierEngine {
    /// Build the rapier world for `setup` with `settings`.
    pub fn new(setup: &EngineSetup<'_>, settings: RapierSettings) -> Result<Self, EngineError> {
        let mut physics = pipeline(&settings);
        let (bodies, feet) = insert_links(&mut physics, setup, &settings)?;
        let floor = if setup.floor {
            Some(insert_floor(&mut physics, setup.contact.friction))
        } else {
            None
        };
        let joints = insert_joints(&mut physics, setup.model, &bodies, settings.joints)?;
        if settings.joints == RapierJoints::Multibody {
            let armature: Vec<f64> = setup
                .model
                .actuated_joints()
                .map(|j| j.actuation.armature_kgm2.unwrap_or(setup.armature_kgm2))
                .collect();
            init_multibody(&mut physics, &joints, setup.q0_rad, &armature);
        }
        Ok(Self {
            physics,
            settings,
            bodies,
            joints,
            feet,
            floor,
            link_inertia: setup
                .model
                .links
                .iter()
                .map(|l| (l.mass_kg, l.com_in_link_m, l.inertia_kgm2))
                .collect(),
            fixed_base: setup.fixed_base,
        })
    }

    fn body(&self, link: usize) -> &RigidBody {
        &self.physics.bodies[self.bodies[link]]
    }

    /// (velocity of the centre of mass (m/s), angular velocity (rad/s)) of link
    /// `link` in the world frame at the end of the last step. Impulse joints: the
    /// rigid body's. Multibody: J_link · v from the multibody's generalized
    /// velocities, because rapier refreshes the link bodies' velocities from them
    /// only at the start of each substep, so after a step they lag by one substep.
    fn link_velocity(&self, link: usize) -> (Vector3<f64>, Vector3<f64>) {
        let h = self.bodies[link];
        if self.settings.joints == RapierJoints::Multibody {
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
                let v = self.point_velocity(j.child, &p) - self.point_velocity(j.parent, &p);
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

    /// Set joint `j`'s force-based motor to the drive's implicit spring-damper.
    fn set_motor(&mut self, j: &SimJoint, d: &JointDrive) {
        let effort = if d.effort.is_finite() {
            d.effort
        } else {
            Real::MAX
        };
        let set = |data: &mut GenericJoint| {
            data.set_motor_model(j.axis_index, MotorModel::ForceBased);
            data.set_motor_position(j.axis_index, d.target, d.kp, d.kd);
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
        }
    }

    /// Apply a generalized force `effort` on joint `j` as a torque (force) pair
    /// on its child and parent.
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
}

/// An empty rapier world with the solver settings.
fn pipeline(settings: &RapierSettings) -> PhysicsWorld {
    let mut physics = PhysicsWorld::new();
    physics.integration_parameters.num_solver_iterations = settings.solver_iterations;
    physics
        .integration_parameters
        .num_internal_stabilization_iterations = settings.stabilization_iterations;
    // no CCD: the only thing to collide with is the floor, a half-space, which
    // nothing can tunnel through (CCD's fast-body checks cost every step)
    physics.integration_parameters.max_ccd_substeps = 0;
    // per-point Coulomb friction: its solver impulses are written back per contact,
    // so the foot forces (and the torque check against them) are exact
    physics.integration_parameters.friction_model = rapier3d_f64::dynamics::FrictionModel::Coulomb;
    physics
}

/// One rigid body per link with its mass properties (and, for impulse joints,
/// the armature about the parent joint axis) and colliders; the leaf links'
/// colliders as the feet.
#[allow(clippy::type_complexity)]
fn insert_links(
    physics: &mut PhysicsWorld,
    setup: &EngineSetup<'_>,
    settings: &RapierSettings,
) -> Result<(Vec<RigidBodyHandle>, Vec<(usize, Vec<ColliderHandle>)>), EngineError> {
    let model = setup.model;
    let poses = model.link_poses(setup.q0_rad)?;
    let mut bodies = Vec::new();
    let mut feet = Vec::new();
    let leaves = model.foot_links();
    for (i, link) in model.links.iter().enumerate() {
        let world_from_link = setup.world_from_base * poses[i];
        let builder = if i == 0 && setup.fixed_base {
            RigidBodyBuilder::fixed()
        } else {
            RigidBodyBuilder::dynamic()
        };
        let mut inertia = link.inertia_kgm2;
        // impulse joints: armature as extra inertia about the parent joint axis
        if settings.joints == RapierJoints::Impulse {
            if let Some(j) = model
                .parent_joint(i)
                .filter(|j| j.kind != JointKind::Prismatic)
            {
                let a = j.axis.into_inner();
                let armature = j.actuation.armature_kgm2.unwrap_or(setup.armature_kgm2);
                inertia += armature * a * a.transpose();
            }
        }
        let m = glam_mat(&inertia);
        let mprops = MassProperties::with_inertia_matrix(v2g(&link.com_in_link_m), link.mass_kg, m);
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
                .friction(setup.contact.friction)
                .collision_groups(robot_group())
                .solver_groups(robot_group())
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
    Ok((bodies, feet))
}

/// The floor: the half-space z ≤ 0 (parry's ball/convex-vs-half-space contact is
/// cheaper than a box's, and has no edges to fall off).
fn insert_floor(physics: &mut PhysicsWorld, friction: f64) -> ColliderHandle {
    let ground = physics.bodies.insert(RigidBodyBuilder::fixed().build());
    let c = ColliderBuilder::halfspace(rapier3d_f64::na::Unit::new_unchecked(Vector::Z))
        .friction(friction)
        .collision_groups(floor_group())
        .solver_groups(floor_group())
        .build();
    physics
        .colliders
        .insert_with_parent(c, ground, &mut physics.bodies)
}

/// One rapier joint per actuated joint (x of the joint frames along the axis;
/// limits unless continuous; no contacts between the joined bodies).
fn insert_joints(
    physics: &mut PhysicsWorld,
    model: &RobotModel,
    bodies: &[RigidBodyHandle],
    kind: RapierJoints,
) -> Result<Vec<SimJoint>, EngineError> {
    let mut joints = Vec::new();
    for j in model.actuated_joints() {
        let rot = UnitQuaternion::rotation_between(&Vector3::x(), &j.axis).unwrap_or_else(|| {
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
        let handle = match kind {
            RapierJoints::Impulse => {
                JointHandle::Impulse(physics.impulse_joints.insert(p, c, data, true))
            }
            RapierJoints::Multibody => JointHandle::Multibody(
                physics
                    .multibody_joints
                    .insert(p, c, data, true)
                    .ok_or_else(|| {
                        ModelError::NotATree(format!("rapier refused multibody joint `{}`", j.name))
                    })?,
            ),
        };
        joints.push(SimJoint {
            handle,
            parent: j.parent,
            child: j.child,
            kind: j.kind,
            link1_from_frame,
            link2_from_frame,
            axis_index,
        });
    }
    Ok(joints)
}

/// The multibody's initial state: link poses from the joint coordinates q0,
/// rapier's default joint damping removed, the armature on every joint DoF.
fn init_multibody(
    physics: &mut PhysicsWorld,
    joints: &[SimJoint],
    q0_rad: &[f64],
    armature: &[f64],
) {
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
    // rapier gives every free angular DoF a default damping of 0.1 N m s/rad,
    // the floating base's too (a drag against the world); damping and friction
    // are the actuator model's, so remove it
    if let Some(JointHandle::Multibody(h)) = joints.first().map(|j| j.handle) {
        if let Some((mb, _)) = physics.multibody_joints.get_mut(h) {
            mb.damping_mut().fill(0.0);
        }
    }
    for (sj, &armature) in joints.iter().zip(armature) {
        if armature > 0.0 {
            if let JointHandle::Multibody(h) = sj.handle {
                if let Some((mb, id)) = physics.multibody_joints.get_mut(h) {
                    let dof = mb.link(id).map(|l| l.assembly_id());
                    if let Some(dof) = dof {
                        if mb.armature().len() > dof {
                            mb.armature_mut()[dof] = armature;
                        }
                    }
                }
            }
        }
    }
}

impl Engine for RapierEngine {
    fn step(
        &mut self,
        dt_s: f64,
        gravity_mps2: &Vector3<f64>,
        drives: &[JointDrive],
        external: &[ExternalForce],
    ) -> Result<(), EngineError> {
        for &h in &self.bodies {
            if let Some(b) = self.physics.bodies.get_mut(h) {
                b.reset_forces(false);
                b.reset_torques(false);
            }
        }
        for k in 0..self.joints.len() {
            let j = self.joints[k];
            let d = drives[k];
            if self.settings.implicit_drives {
                self.set_motor(&j, &d);
            }
            self.apply_joint_effort(&j, d.explicit_nm);
        }
        for &(link, p, f) in external {
            let h = self.bodies[link];
            if let Some(b) = self.physics.bodies.get_mut(h) {
                b.add_force_at_point(v2g(&f), v2g(&p), false);
            }
        }
        self.physics.gravity = v2g(gravity_mps2);
        self.physics.integration_parameters.dt = dt_s;
        self.physics.step();
        Ok(())
    }

    fn read_joint_state(&self, q_rad: &mut [f64], qd_radps: &mut [f64]) {
        for k in 0..self.joints.len() {
            let (q, qd) = self.joint_state(&self.joints[k]);
            q_rad[k] = q;
            qd_radps[k] = qd;
        }
    }

    fn world_from_link(&self, link: usize) -> Isometry3<f64> {
        p2i(self.body(link).position())
    }

    fn world_from_links(&self) -> Vec<Isometry3<f64>> {
        (0..self.bodies.len())
            .map(|i| p2i(self.body(i).position()))
            .collect()
    }

    fn link_twist(&self, link: usize) -> (Vector3<f64>, Vector3<f64>) {
        let origin = g2v(self.body(link).position().translation);
        (
            self.link_velocity(link).1,
            self.point_velocity(link, &origin),
        )
    }

    /// The link alone as a free rigid body, `I/m − [r]× I⁻¹ [r]×` (r from its
    /// centre of mass): an upper bound, since the joints and the other links can
    /// only make the point heavier (zero for a welded base).
    fn point_inverse_mass_per_kg(&self, link: usize, point_world_m: &Vector3<f64>) -> Matrix3<f64> {
        if link == 0 && self.fixed_base {
            return Matrix3::zeros();
        }
        let (mass_kg, com_in_link_m, inertia_kgm2) = self.link_inertia[link];
        let pose = self.world_from_link(link);
        let rot = pose.rotation.to_rotation_matrix();
        let inertia = rot.matrix() * inertia_kgm2 * rot.matrix().transpose();
        let r = point_world_m - (pose * Point3::from(com_in_link_m)).coords;
        let rx = r.cross_matrix();
        let inv = inertia.try_inverse().unwrap_or_else(Matrix3::zeros);
        Matrix3::identity() / mass_kg - rx * inv * rx
    }

    fn point_velocity(&self, link: usize, point_world_m: &Vector3<f64>) -> Vector3<f64> {
        let (v, w) = self.link_velocity(link);
        let com = g2v(self.body(link).center_of_mass());
        v + w.cross(&(point_world_m - com))
    }

    /// From the solver's last normal and friction impulses divided by dt.
    fn foot_contacts(&self, dt_s: f64) -> Vec<FootContact> {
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
                            force += sign * imp / dt_s;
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

    /// Impulse joints: rapier writes back the motor impulse λ of the last substep
    /// (of dt / n); the torque the joint received in that substep is −λ n / dt
    /// (exact for that substep, and for the step when the load is steady).
    /// Multibody: rapier writes no motor impulse back (`false`).
    fn applied_implicit_torques(&self, dt_s: f64, out: &mut [f64]) -> bool {
        if self.settings.joints != RapierJoints::Impulse {
            return false;
        }
        let substeps = self
            .physics
            .integration_parameters
            .num_solver_iterations
            .max(1);
        let per_s = substeps as f64 / dt_s;
        for (k, j) in self.joints.iter().enumerate() {
            if let JointHandle::Impulse(h) = j.handle {
                if let Some(ij) = self.physics.impulse_joints.get(h) {
                    let axis = j.axis_index as usize;
                    out[k] = -ij.data.motors[axis].impulse * per_s;
                }
            }
        }
        true
    }

    fn non_finite_link(&self) -> Option<usize> {
        self.bodies.iter().position(|&h| {
            let b = &self.physics.bodies[h];
            let t = b.position().translation;
            !(t.is_finite() && b.linvel().is_finite() && b.angvel().is_finite())
        })
    }

    fn set_velocity(
        &mut self,
        _v_base_mps: Vector3<f64>,
        _w_base_radps: Vector3<f64>,
        _qd: &[f64],
    ) -> Result<(), EngineError> {
        Err(EngineError::Unsupported("set_velocity on rapier's engines"))
    }
}
