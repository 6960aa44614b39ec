//! The robot engines behind one interface.
//!
//! An [`Engine`] steps one robot (a floating- or fixed-base tree built from a
//! merged [`RobotModel`]) on a floor, given per joint a [`JointDrive`] (an
//! explicit generalized force plus an optional implicit spring-damper), gravity
//! and external forces, and reports its state: link poses and twists, joint
//! positions and velocities, foot contacts. Everything that does not depend on
//! the engine — the actuator and joint-friction laws, the joint-state cache, the
//! external-force buffer, energy and momentum — lives once in
//! [`RobotWorld`](crate::RobotWorld), which owns one engine.
//!
//! One module per engine:
//!
//! - [`reduced`]: offload-twin's own reduced-coordinate engine (the default);
//! - [`rapier`]: rapier's impulse joints (maximal coordinates) or its
//!   multibody (reduced coordinates).

pub mod rapier;
pub mod reduced;

use crate::contact::ContactParams;
use crate::model::{ModelError, RobotModel};
use nalgebra::{Isometry3, Matrix3, Vector3};
use serde::Serialize;
use thiserror::Error;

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

/// A force acting during one step: (link index, application point in the
/// world (m), force in the world (N)).
pub type ExternalForce = (usize, Vector3<f64>, Vector3<f64>);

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

/// Errors of an engine.
#[derive(Debug, Error, PartialEq)]
pub enum EngineError {
    /// The engine cannot represent the model.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The reduced engine refused the model or a step.
    #[error("reduced articulation: {0}")]
    Reduced(#[from] reduced::ReducedError),
    /// The engine does not offer this.
    #[error("not supported by this engine: {0}")]
    Unsupported(&'static str),
}

/// What every engine is built from.
#[derive(Debug, Clone, Copy)]
pub struct EngineSetup<'a> {
    /// The model with its fixed joints merged (`RobotModel::merged`), every
    /// link's mass > 0.
    pub model: &'a RobotModel,
    /// Initial base pose.
    pub world_from_base: Isometry3<f64>,
    /// Initial joint positions (model joint order); the robot starts at rest.
    pub q0_rad: &'a [f64],
    /// Whether the base is welded to the world.
    pub fixed_base: bool,
    /// Whether there is a floor at z = 0.
    pub floor: bool,
    /// Floor friction and the contact solver's settings.
    pub contact: ContactParams,
    /// Reflected rotor inertia on every revolute joint whose model gives
    /// none (`Joint::actuation.armature_kgm2`), kg m².
    pub armature_kgm2: f64,
}

/// One robot engine: steps the robot and reports its state. Link indices are
/// those of the merged model the engine was built from; joint vectors are in
/// model joint order.
pub trait Engine: Send {
    /// Advance one step of `dt_s` under uniform gravity, with one drive per
    /// joint and the external forces of this step.
    fn step(
        &mut self,
        dt_s: f64,
        gravity_mps2: &Vector3<f64>,
        drives: &[JointDrive],
        external: &[ExternalForce],
    ) -> Result<(), EngineError>;

    /// Joint positions (rad or m) and velocities (rad/s or m/s) at the current
    /// state, written into the two slices.
    fn read_joint_state(&self, q_rad: &mut [f64], qd_radps: &mut [f64]);

    /// Pose of link `link` (`world_from_link`).
    fn world_from_link(&self, link: usize) -> Isometry3<f64>;

    /// Pose of every link.
    fn world_from_links(&self) -> Vec<Isometry3<f64>>;

    /// (angular velocity (rad/s), velocity of the link-frame origin (m/s)) of
    /// link `link`, world frame.
    fn link_twist(&self, link: usize) -> (Vector3<f64>, Vector3<f64>);

    /// Velocity of the point of link `link` at `point_world_m` (m/s, world).
    fn point_velocity(&self, link: usize, point_world_m: &Vector3<f64>) -> Vector3<f64>;

    /// Inverse effective mass of the world point `point_world_m` fixed to link
    /// `link`, 1/kg (3×3, world axes): the point's velocity change per unit
    /// impulse applied at it in the next step, without contacts (they can only
    /// make it heavier).
    fn point_inverse_mass_per_kg(&self, link: usize, point_world_m: &Vector3<f64>) -> Matrix3<f64>;

    /// Contact state of every foot (leaf link) in the last step of `dt_s`.
    fn foot_contacts(&self, dt_s: f64) -> Vec<FootContact>;

    /// The implicit part of each joint's drive as the engine applied it in the
    /// last step of `dt_s`, written into `out`; `false` when the engine does not
    /// report it (the caller then evaluates the drive law on the end-of-step
    /// state, which is what the engine solved for).
    fn applied_implicit_torques(&self, dt_s: f64, out: &mut [f64]) -> bool;

    /// The first link whose pose or velocity is not finite.
    fn non_finite_link(&self) -> Option<usize>;

    /// Set the base twist (velocity of the base-frame origin, angular velocity,
    /// world) and the joint velocities.
    fn set_velocity(
        &mut self,
        v_base_mps: Vector3<f64>,
        w_base_radps: Vector3<f64>,
        qd: &[f64],
    ) -> Result<(), EngineError>;
}
