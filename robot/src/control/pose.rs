//! The built-in base-pose controller (`pose`): base height, pitch and yaw rate.
//!
//! It is the walking controller ([`super::walk`]) with the planar velocity
//! command forced to zero and the desired base height h* and pitch θ* taken from
//! the command ([`super::VelocityPoseCommand::base_height_m`], `pitch_rad`,
//! positive nose down): the stance feet are held where they are and the joint
//! targets put the base at (h*, θ*, roll 0) above them, with the weight fed
//! forward. A non-zero yaw rate makes it step in place with the trot, the
//! touch-down points rotating with the commanded heading; with a zero yaw rate it
//! stands on four feet.
//!
//! [`paper_protocol_command`] is the seed paper's evaluation protocol (Results):
//! start at 0.32 m with a flat pitch, then pitch 0.5 rad, then yaw at 0.5 rad/s,
//! 15 s in total (the split into three 5 s segments and the flat pitch while
//! yawing are this project's reading of it).

use super::walk::{PoseTarget, WalkController, WalkParams};
use super::{
    ControlError, ControlInput, Controller, JointTargets, NamedRange, VelocityPoseCommand,
    check_ranges,
};
use crate::ParamRange;
use crate::actuator::ActuatorParams;
use crate::model::RobotModel;
use serde::{Deserialize, Serialize};

/// Parameters of the base-pose controller (the scenario's `[controller.pose]`);
/// the walk core it runs takes [`WalkParams`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoseParams {
    /// Rate limit of the pitch target (rad/s): a step in the command becomes a ramp.
    /// Default 1 (*tuned*: 0.5 rad reached in 0.5 s without tipping at 1.62 m/s²). (0, 10].
    pub pitch_rate_limit_radps: f64,
    /// Rate limit of the height target (m/s). Default 0.1. (0, 10].
    pub height_rate_limit_mps: f64,
}

impl Default for PoseParams {
    fn default() -> Self {
        Self {
            pitch_rate_limit_radps: 1.0,
            height_rate_limit_mps: 0.1,
        }
    }
}

impl PoseParams {
    /// Every field with its allowed interval and unit.
    pub fn ranges(&self) -> Vec<NamedRange> {
        vec![
            (
                "pitch_rate_limit_radps",
                self.pitch_rate_limit_radps,
                ParamRange::open_closed(0.0, 10.0, "rad/s"),
            ),
            (
                "height_rate_limit_mps",
                self.height_rate_limit_mps,
                ParamRange::open_closed(0.0, 10.0, "m/s"),
            ),
        ]
    }

    /// Check every field's range.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_ranges("pose", &self.ranges())
    }
}

/// The base-pose controller.
#[derive(Debug, Clone)]
pub struct PoseController {
    walk: WalkController,
    params: PoseParams,
    /// Rate-limited targets (height m, pitch rad) and the last time (s).
    target: Option<(f64, f64, f64)>,
}

impl PoseController {
    /// A pose controller for `model` (a quadruped the walking controller accepts),
    /// with `walk` for its walk core.
    pub fn new(
        model: &RobotModel,
        walk: WalkParams,
        params: PoseParams,
        actuator: &ActuatorParams,
    ) -> Result<Self, ControlError> {
        params.validate()?;
        let mut walk = WalkController::new(model, walk, actuator)?;
        walk.set_name("pose");
        Ok(Self {
            walk,
            params,
            target: None,
        })
    }
}

impl Controller for PoseController {
    fn name(&self) -> &str {
        self.walk.name()
    }

    fn reset(&mut self, input: &ControlInput) -> Result<(), ControlError> {
        self.target = None;
        self.walk.reset(input)
    }

    fn step(&mut self, input: &ControlInput) -> Result<JointTargets, ControlError> {
        let command = VelocityPoseCommand {
            vx_mps: 0.0,
            vy_mps: 0.0,
            ..*input.command
        };
        let inner = ControlInput {
            command: &command,
            ..*input
        };
        let h_cmd = input
            .command
            .base_height_m
            .unwrap_or(self.walk.default_height_m());
        let p_cmd = input.command.pitch_rad.unwrap_or(0.0);
        let (h, p) = match self.target {
            None => {
                // start from the measured pose
                let (_, pitch, _) = input.world_from_base.rotation.euler_angles();
                (input.world_from_base.translation.z, pitch)
            }
            Some((h0, p0, t0)) => {
                let dt = (input.t_s - t0).max(0.0);
                let step =
                    |x: f64, target: f64, rate: f64| x + (target - x).clamp(-rate * dt, rate * dt);
                (
                    step(h0, h_cmd, self.params.height_rate_limit_mps),
                    step(p0, p_cmd, self.params.pitch_rate_limit_radps),
                )
            }
        };
        self.target = Some((h, p, input.t_s));
        let pose = PoseTarget {
            base_height_m: Some(h),
            pitch_rad: Some(p),
        };
        self.walk.step_with_pose(&inner, pose)
    }
}

/// Duration of each protocol segment (s).
pub const PROTOCOL_SEGMENT_S: f64 = 5.0;
/// Base height of the protocol (m). Source: paper.
pub const PROTOCOL_HEIGHT_M: f64 = 0.32;
/// Pitch of the second segment (rad). Source: paper.
pub const PROTOCOL_PITCH_RAD: f64 = 0.5;
/// Yaw rate of the third segment (rad/s). Source: paper.
pub const PROTOCOL_YAW_RATE_RADPS: f64 = 0.5;

/// The paper's base-pose protocol at time `t_s`: height 0.32 m throughout;
/// [0, 5) s flat pitch; [5, 10) s pitch 0.5 rad; [10, 15] s flat pitch and yaw rate 0.5 rad/s.
pub fn paper_protocol_command(t_s: f64) -> VelocityPoseCommand {
    let segment = (t_s / PROTOCOL_SEGMENT_S).floor();
    VelocityPoseCommand {
        base_height_m: Some(PROTOCOL_HEIGHT_M),
        pitch_rad: Some(if segment == 1.0 {
            PROTOCOL_PITCH_RAD
        } else {
            0.0
        }),
        yaw_rate_radps: if segment >= 2.0 {
            PROTOCOL_YAW_RATE_RADPS
        } else {
            0.0
        },
        ..VelocityPoseCommand::default()
    }
}
