//! Controllers: the one interface every controller implements, the
//! observation builder, and learned policies loaded from ONNX files.
//!
//! A controller runs at the policy rate (default 50 Hz, the paper's action
//! rate). At each control step the simulation hands it a [`ControlInput`]
//! (the base pose and twist, the joint state in the robot model's joint
//! order, the foot contacts and the operator's command) and gets back
//! [`JointTargets`]: per-joint position targets, PD gains and feed-forward
//! torques, again in the robot model's joint order. The actuator layer turns
//! them into torques,
//!
//! τ = kp (q* − q) + kd (0 − q̇) + τ_ff + g_leg(q),
//!
//! where the leg gravity compensation g_leg(q) is added by the
//! simulation/actuator layer, never by a controller (the paper feeds the
//! legs' gravity torques forward both in training and on the rig).
//!
//! Built-in model-based controllers and learned policies
//! ([`policy::PolicyController`]) implement the same [`Controller`] trait, so
//! the rest of the twin cannot tell them apart.
//!
//! Controllers may adapt to the gravity they are configured for
//! ([`ControlInput::configured_gravity_mps2`]), never to knowledge of the rig.

pub mod hold;
pub mod joint_map;
pub mod observation;
pub mod policy;
pub mod pose;
pub mod runner;
pub mod walk;

use nalgebra::{Isometry3, Vector3};
use thiserror::Error;

/// The operator's command to a controller. Locomotion controllers read the
/// planar velocities and the yaw rate; base-pose controllers read the base
/// height, the pitch and the yaw rate.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VelocityPoseCommand {
    /// Forward velocity of the base in its heading frame, m/s. Default 0.
    pub vx_mps: f64,
    /// Lateral (leftward) velocity of the base in its heading frame, m/s. Default 0.
    pub vy_mps: f64,
    /// Yaw rate about the world z axis, rad/s. Default 0.
    pub yaw_rate_radps: f64,
    /// Base height above the floor for base-pose control, m; `None` (default)
    /// leaves it to the controller.
    pub base_height_m: Option<f64>,
    /// Base pitch for base-pose control, rad, positive nose down (rotation
    /// about the base y axis); `None` (default) leaves it to the controller.
    pub pitch_rad: Option<f64>,
}

/// What a controller sees at each control step (policy rate, default 50 Hz).
/// Joint arrays are in the robot model's joint order.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// Simulation time at this control step, s.
    pub t_s: f64,
    /// Pose of the base link in the world frame.
    pub world_from_base: Isometry3<f64>,
    /// Linear velocity of the base origin, in world coordinates, m/s.
    pub base_lin_vel_world_mps: Vector3<f64>,
    /// Angular velocity of the base, in world coordinates, rad/s.
    pub base_ang_vel_world_radps: Vector3<f64>,
    /// Joint positions, rad, one per actuated joint in model order.
    pub q_rad: &'a [f64],
    /// Joint velocities, rad/s, one per actuated joint in model order.
    pub qd_radps: &'a [f64],
    /// Whether each foot touches the ground, in the model's foot order.
    pub foot_contacts: &'a [bool],
    /// The operator's command.
    pub command: &'a VelocityPoseCommand,
    /// The gravity the controller is configured for (the target gravity),
    /// m/s², positive; controllers may adapt to it, never to the rig.
    pub configured_gravity_mps2: f64,
}

/// A controller's output for one control step, in the robot model's joint
/// order. Every vector has one entry per actuated joint.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointTargets {
    /// Joint position targets q*, rad.
    pub q_target_rad: Vec<f64>,
    /// Joint PD stiffness kp, N·m/rad, non-negative.
    pub kp_nm_per_rad: Vec<f64>,
    /// Joint PD damping kd, N·m·s/rad, non-negative.
    pub kd_nms_per_rad: Vec<f64>,
    /// Feed-forward torque, N·m (leg gravity compensation is added on top by
    /// the actuator layer, not included here).
    pub tau_ff_nm: Vec<f64>,
}

impl JointTargets {
    /// Number of joints the targets are for.
    pub fn len(&self) -> usize {
        self.q_target_rad.len()
    }

    /// Whether the targets are for no joint at all.
    pub fn is_empty(&self) -> bool {
        self.q_target_rad.is_empty()
    }
}

/// The interface every controller implements, built-in or learned.
///
/// The simulation calls [`Controller::reset`] once at the start of a run (and
/// after any reset of the robot), then [`Controller::step`] once per control
/// period. Controllers keep their own state (histories, gait phase, last
/// action) between steps.
pub trait Controller: Send {
    /// A short name for logs and reports, e.g. `"policy:walk.onnx"`.
    fn name(&self) -> &str;

    /// Clears the controller's state and initialises it from `input`
    /// (observation histories are filled with the first values, Isaac Lab's
    /// convention).
    fn reset(&mut self, input: &ControlInput) -> Result<(), ControlError>;

    /// Computes the joint targets for this control step.
    fn step(&mut self, input: &ControlInput) -> Result<JointTargets, ControlError>;

    /// The control period this controller was designed for, s, if it has
    /// one (a policy trained at `decimation × sim_dt`); `None` (default)
    /// means it runs at whatever policy rate the scenario sets.
    fn control_period_s(&self) -> Option<f64> {
        None
    }
}

/// Errors of controllers, observation building and policy loading.
#[derive(Debug, Error)]
pub enum ControlError {
    /// A parameter is outside its allowed range.
    #[error("invalid parameter {name} = {value}: allowed {allowed}")]
    InvalidParameter {
        /// Parameter name, as written in the scenario.
        name: String,
        /// The value given.
        value: String,
        /// The allowed range or set.
        allowed: String,
    },
    /// An array has the wrong number of entries.
    #[error("{what} has {actual} entries but {expected} were expected")]
    LengthMismatch {
        /// What the array is.
        what: String,
        /// The number of entries expected.
        expected: usize,
        /// The number of entries given.
        actual: usize,
    },
    /// A joint name that the robot does not have.
    #[error("{context}: joint '{name}' is not a joint of the robot (its joints: {known})")]
    UnknownJoint {
        /// Where the name was given.
        context: String,
        /// The name given.
        name: String,
        /// The robot's joint names, comma-separated.
        known: String,
    },
    /// A joint name given twice.
    #[error("{context}: joint '{name}' is listed more than once")]
    DuplicateJoint {
        /// Where the name was given.
        context: String,
        /// The repeated name.
        name: String,
    },
    /// A robot joint that a per-joint table does not cover.
    #[error("{context}: robot joint '{name}' is missing")]
    MissingJoint {
        /// Where the table was given.
        context: String,
        /// The joint left out.
        name: String,
    },
    /// The command lacks a value an observation term needs.
    #[error("the command has no {field}, which the observation term {term} needs")]
    MissingCommand {
        /// The command field, e.g. `base_height_m`.
        field: &'static str,
        /// The observation term needing it.
        term: &'static str,
    },
    /// A policy file could not be read or prepared for inference.
    #[error("cannot load policy {path}: {message}")]
    PolicyLoad {
        /// The policy file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The policy's input width differs from the declared observation.
    #[error(
        "{path} expects obs of {model_dim} values but the declared observation has {declared_dim} ({layout})"
    )]
    ObservationDimMismatch {
        /// The policy file.
        path: String,
        /// The input width the file declares.
        model_dim: usize,
        /// The width of the declared observation layout.
        declared_dim: usize,
        /// The declared layout, term by term.
        layout: String,
    },
    /// The policy's output width differs from the number of mapped joints.
    #[error(
        "{path} outputs actions of {model_dim} values but the policy drives {joint_count} joints"
    )]
    ActionDimMismatch {
        /// The policy file.
        path: String,
        /// The output width the file declares.
        model_dim: usize,
        /// The number of joints in the policy's joint mapping.
        joint_count: usize,
    },
    /// Running the policy failed.
    #[error("policy {path} inference failed: {message}")]
    Inference {
        /// The policy file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A non-finite value (NaN or infinity) appeared.
    #[error("non-finite value in {what} at index {index} (t = {t_s} s)")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// The first offending index.
        index: usize,
        /// Simulation time, s.
        t_s: f64,
    },
}

/// A controller parameter: its field name (as written in the scenario), its
/// value and its allowed range (the one statement of that range).
pub type NamedRange = (&'static str, f64, crate::ParamRange);

/// The first of `ranges` that its value leaves, as a [`ControlError::InvalidParameter`]
/// named `{owner}.{name}`, with the range in interval notation.
pub(crate) fn check_ranges(owner: &str, ranges: &[NamedRange]) -> Result<(), ControlError> {
    match ranges.iter().find(|(_, v, r)| !r.contains(*v)) {
        None => Ok(()),
        Some((name, value, range)) => Err(ControlError::InvalidParameter {
            name: format!("{owner}.{name}"),
            value: value.to_string(),
            allowed: range.to_string(),
        }),
    }
}

/// Checks that `values` has `expected` entries.
pub(crate) fn check_len<T>(what: &str, values: &[T], expected: usize) -> Result<(), ControlError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(ControlError::LengthMismatch {
            what: what.to_owned(),
            expected,
            actual: values.len(),
        })
    }
}

/// A controller's PD gains (kp N m/rad, kd N m s/rad): its own `kp`, `kd` where
/// given, else the world actuator's; both must be finite and ≥ 0 (the error names
/// `{owner}.kp_nm_per_rad` or `{owner}.kd_nms_per_rad`).
pub(crate) fn resolve_gains(
    owner: &str,
    kp_nm_per_rad: Option<f64>,
    kd_nms_per_rad: Option<f64>,
    actuator: &crate::actuator::ActuatorParams,
) -> Result<(f64, f64), ControlError> {
    let kp = kp_nm_per_rad.unwrap_or(actuator.kp_nm_per_rad);
    let kd = kd_nms_per_rad.unwrap_or(actuator.kd_nms_per_rad);
    for (name, v) in [("kp_nm_per_rad", kp), ("kd_nms_per_rad", kd)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(ControlError::InvalidParameter {
                name: format!("{owner}.{name}"),
                value: v.to_string(),
                allowed: ">= 0".into(),
            });
        }
    }
    Ok((kp, kd))
}
