//! The observation builder: declared terms, in order, each with a clip, a
//! scale and a history length, concatenated into the flat vector a policy
//! reads, following Isaac Lab's `ObservationManager`.
//!
//! Per term and per control step (Isaac Lab's order): compute the raw value,
//! clip it to `[min, max]`, multiply by the scale, then push it into the
//! term's history. A term with history length n contributes its last n
//! values, **oldest first**, flattened (`[x(t−n+1), …, x(t−1), x(t)]`, each
//! x of the term's per-step size). At the first step after a reset the
//! history is filled with n copies of the first value (Isaac Lab's
//! `CircularBuffer` back-fill). Terms are concatenated in declaration order.
//!
//! Frames: base velocities are expressed in the base frame, `v_b = R_wbᵀ v_w`
//! with `R_wb` the rotation of `world_from_base`; the projected gravity is
//! the unit gravity direction in the base frame, `g_b = R_wbᵀ (0, 0, −1)`,
//! i.e. `(0, 0, −1)` for a level base. The IMU is taken to sit at the base,
//! aligned with it, and to read the base angular velocity in the base frame.

use std::collections::VecDeque;

use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};

use super::{ControlError, ControlInput};

/// Unit gravity direction in the world frame (world z is up).
pub const GRAVITY_DIR_WORLD: Vector3<f64> = Vector3::new(0.0, 0.0, -1.0);

/// Expresses a world-frame vector in the base frame: `v_b = R_wbᵀ v_w`.
pub fn world_vector_in_base(
    world_from_base: &Isometry3<f64>,
    v_world: &Vector3<f64>,
) -> Vector3<f64> {
    world_from_base.rotation.inverse_transform_vector(v_world)
}

/// The gravity unit vector in the base frame, `g_b = R_wbᵀ (0, 0, −1)`
/// (Isaac Lab's `projected_gravity_b`). For a base pitched by θ about its y
/// axis, `g_b = (sin θ, 0, −cos θ)`; rolled by φ about x, `(0, −sin φ, −cos φ)`.
pub fn projected_gravity(world_from_base: &Isometry3<f64>) -> Vector3<f64> {
    world_vector_in_base(world_from_base, &GRAVITY_DIR_WORLD)
}

/// One kind of observation term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObsTerm {
    /// Commanded (vx, vy, yaw rate), m/s, m/s, rad/s. 3 values. (Isaac
    /// Lab: `velocity_commands`.)
    #[serde(alias = "velocity_commands")]
    VelocityCommand,
    /// Commanded (base height, pitch, yaw rate), m, rad, rad/s, for
    /// base-pose policies. 3 values; the height and pitch must be given.
    PoseCommand,
    /// Base linear velocity in the base frame, m/s. 3 values.
    BaseLinVel,
    /// Base angular velocity in the base frame, rad/s. 3 values.
    BaseAngVel,
    /// IMU angular velocity (base frame), rad/s, 3 values per step; needs a
    /// history length n ≥ 1 and gives 3n values, oldest first.
    ImuAngVelHistory,
    /// Gravity unit vector in the base frame. 3 values.
    ProjectedGravity,
    /// Joint positions relative to the default positions, q − q_def, rad,
    /// in policy joint order. One value per joint.
    JointPosRel,
    /// Joint velocities, rad/s, in policy joint order (Isaac Lab:
    /// `joint_vel_rel`, relative to a zero default velocity). One per joint.
    #[serde(alias = "joint_vel_rel")]
    JointVel,
    /// Absolute joint positions q, rad, in policy joint order. One per joint.
    JointPosAbs,
    /// The previous raw policy output (after action clipping, before
    /// scaling), in policy joint order; zeros after a reset. One per joint.
    LastAction,
}

impl ObsTerm {
    /// The term's name as written in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            ObsTerm::VelocityCommand => "velocity_command",
            ObsTerm::PoseCommand => "pose_command",
            ObsTerm::BaseLinVel => "base_lin_vel",
            ObsTerm::BaseAngVel => "base_ang_vel",
            ObsTerm::ImuAngVelHistory => "imu_ang_vel_history",
            ObsTerm::ProjectedGravity => "projected_gravity",
            ObsTerm::JointPosRel => "joint_pos_rel",
            ObsTerm::JointVel => "joint_vel",
            ObsTerm::JointPosAbs => "joint_pos_abs",
            ObsTerm::LastAction => "last_action",
        }
    }

    /// Values per step for a policy driving `joint_count` joints.
    pub fn step_dim(self, joint_count: usize) -> usize {
        match self {
            ObsTerm::VelocityCommand
            | ObsTerm::PoseCommand
            | ObsTerm::BaseLinVel
            | ObsTerm::BaseAngVel
            | ObsTerm::ImuAngVelHistory
            | ObsTerm::ProjectedGravity => 3,
            ObsTerm::JointPosRel
            | ObsTerm::JointVel
            | ObsTerm::JointPosAbs
            | ObsTerm::LastAction => joint_count,
        }
    }
}

/// A term's scale: one factor for all its values or one per value (per
/// step, i.e. the same factors for every history entry).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Scale {
    /// The same factor for every value.
    Scalar(f64),
    /// One factor per value of one step.
    PerElement(Vec<f64>),
}

impl Default for Scale {
    fn default() -> Self {
        Scale::Scalar(1.0)
    }
}

/// One declared observation term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObsTermSpec {
    /// Which quantity.
    pub term: ObsTerm,
    /// Multiplier applied after clipping, dimensionless. Default 1; every
    /// factor must be finite.
    #[serde(default)]
    pub scale: Scale,
    /// Clip bounds `[min, max]` applied before scaling, in the term's unit;
    /// `None` (default) for no clipping; requires min ≤ max.
    #[serde(default)]
    pub clip: Option<[f64; 2]>,
    /// Number of past steps the term contributes, oldest first; 0 (default)
    /// and 1 both mean the current value only. `imu_ang_vel_history` needs
    /// at least 1. At most 1000.
    #[serde(default)]
    pub history_length: usize,
}

impl ObsTermSpec {
    /// A term with scale 1, no clip and no history.
    pub fn new(term: ObsTerm) -> Self {
        Self {
            term,
            scale: Scale::default(),
            clip: None,
            history_length: 0,
        }
    }

    /// The same term with a history of `n` steps.
    pub fn with_history(mut self, n: usize) -> Self {
        self.history_length = n;
        self
    }

    /// The same term with a scalar scale.
    pub fn with_scale(mut self, scale: f64) -> Self {
        self.scale = Scale::Scalar(scale);
        self
    }

    /// The same term clipped to `[min, max]`.
    pub fn with_clip(mut self, min: f64, max: f64) -> Self {
        self.clip = Some([min, max]);
        self
    }
}

/// Observation layouts that can be named instead of listing terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObservationPreset {
    /// The paper's 66-dim actor observation (eq. actor obs, 12 joints):
    /// velocity_command 3, imu_ang_vel_history 8 × 3 = 24 (oldest first),
    /// projected_gravity 3, joint_pos_abs 12, joint_vel 12, last_action 12.
    #[serde(rename = "paper_actor_66")]
    PaperActor66,
    /// Isaac Lab's flat velocity-task policy observation (48 dims for 12
    /// joints): base_lin_vel 3, base_ang_vel 3, projected_gravity 3,
    /// velocity_command 3, joint_pos_rel 12, joint_vel 12, last_action 12.
    IsaacLabFlatVelocity,
}

impl ObservationPreset {
    /// The preset's terms, in order (all with scale 1, no clip).
    pub fn terms(self) -> Vec<ObsTermSpec> {
        use ObsTerm::*;
        match self {
            ObservationPreset::PaperActor66 => vec![
                ObsTermSpec::new(VelocityCommand),
                ObsTermSpec::new(ImuAngVelHistory).with_history(8),
                ObsTermSpec::new(ProjectedGravity),
                ObsTermSpec::new(JointPosAbs),
                ObsTermSpec::new(JointVel),
                ObsTermSpec::new(LastAction),
            ],
            ObservationPreset::IsaacLabFlatVelocity => vec![
                ObsTermSpec::new(BaseLinVel),
                ObsTermSpec::new(BaseAngVel),
                ObsTermSpec::new(ProjectedGravity),
                ObsTermSpec::new(VelocityCommand),
                ObsTermSpec::new(JointPosRel),
                ObsTermSpec::new(JointVel),
                ObsTermSpec::new(LastAction),
            ],
        }
    }
}

/// The raw quantities of one control step that observation terms read,
/// with joint arrays already in policy joint order.
#[derive(Debug, Clone)]
pub struct ObservationFrame<'a> {
    /// The operator's command.
    pub command: &'a super::VelocityPoseCommand,
    /// Base linear velocity in the base frame, m/s.
    pub base_lin_vel_base_mps: Vector3<f64>,
    /// Base angular velocity in the base frame, rad/s.
    pub base_ang_vel_base_radps: Vector3<f64>,
    /// Gravity unit vector in the base frame.
    pub projected_gravity_base: Vector3<f64>,
    /// Joint positions, rad, policy order.
    pub q_rad: &'a [f64],
    /// Joint velocities, rad/s, policy order.
    pub qd_radps: &'a [f64],
    /// Default joint positions, rad, policy order.
    pub q_default_rad: &'a [f64],
    /// Previous raw action, policy order.
    pub last_action: &'a [f64],
}

impl<'a> ObservationFrame<'a> {
    /// Builds the frame from a control input whose joint arrays have already
    /// been reordered into policy order (`q_rad`, `qd_radps`).
    pub fn from_input(
        input: &ControlInput<'a>,
        q_rad: &'a [f64],
        qd_radps: &'a [f64],
        q_default_rad: &'a [f64],
        last_action: &'a [f64],
    ) -> Self {
        Self {
            command: input.command,
            base_lin_vel_base_mps: world_vector_in_base(
                &input.world_from_base,
                &input.base_lin_vel_world_mps,
            ),
            base_ang_vel_base_radps: world_vector_in_base(
                &input.world_from_base,
                &input.base_ang_vel_world_radps,
            ),
            projected_gravity_base: projected_gravity(&input.world_from_base),
            q_rad,
            qd_radps,
            q_default_rad,
            last_action,
        }
    }

    /// The raw (unclipped, unscaled) value of `term` at this step.
    fn raw(&self, term: ObsTerm) -> Result<Vec<f64>, ControlError> {
        let v3 = |v: &Vector3<f64>| vec![v.x, v.y, v.z];
        Ok(match term {
            ObsTerm::VelocityCommand => vec![
                self.command.vx_mps,
                self.command.vy_mps,
                self.command.yaw_rate_radps,
            ],
            ObsTerm::PoseCommand => vec![
                self.command
                    .base_height_m
                    .ok_or(ControlError::MissingCommand {
                        field: "base_height_m",
                        term: "pose_command",
                    })?,
                self.command.pitch_rad.ok_or(ControlError::MissingCommand {
                    field: "pitch_rad",
                    term: "pose_command",
                })?,
                self.command.yaw_rate_radps,
            ],
            ObsTerm::BaseLinVel => v3(&self.base_lin_vel_base_mps),
            ObsTerm::BaseAngVel | ObsTerm::ImuAngVelHistory => v3(&self.base_ang_vel_base_radps),
            ObsTerm::ProjectedGravity => v3(&self.projected_gravity_base),
            ObsTerm::JointPosRel => self
                .q_rad
                .iter()
                .zip(self.q_default_rad)
                .map(|(q, q0)| q - q0)
                .collect(),
            ObsTerm::JointVel => self.qd_radps.to_vec(),
            ObsTerm::JointPosAbs => self.q_rad.to_vec(),
            ObsTerm::LastAction => self.last_action.to_vec(),
        })
    }
}

/// How the terms' histories are laid out in the flat observation vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HistoryLayout {
    /// Term by term, each term's history oldest first:
    /// `[a(t−n+1) … a(t), b(t−n+1) … b(t)]` (Isaac Lab's `ObservationManager`
    /// with per-term histories, `flatten_history_dim`; unitree_rl_lab's
    /// deploy code). The default.
    #[default]
    TermMajor,
    /// Step by step, oldest first, every term within a step:
    /// `[a(t−n+1) b(t−n+1) … a(t) b(t)]` (a stacked frame of the whole
    /// observation, as frame-stacking wrappers build it). Every term must then
    /// have the same history length.
    TimeMajor,
}

/// A validated term with its history buffer.
#[derive(Debug, Clone)]
struct TermBuffer {
    spec: ObsTermSpec,
    step_dim: usize,
    history_length: usize,
    scale: Vec<f64>,
    /// Processed (clipped, scaled) values, oldest at the front.
    history: VecDeque<Vec<f64>>,
}

impl TermBuffer {
    fn push(&mut self, value: Vec<f64>) {
        if self.history.is_empty() {
            // Isaac Lab's back-fill: the first value after a reset fills every slot.
            self.history
                .extend(std::iter::repeat_n(value, self.history_length));
        } else {
            if self.history.len() == self.history_length {
                self.history.pop_front();
            }
            self.history.push_back(value);
        }
    }
}

/// Builds the flat observation vector from declared terms, keeping each
/// term's history between steps.
#[derive(Debug, Clone)]
pub struct ObservationBuilder {
    terms: Vec<TermBuffer>,
    joint_count: usize,
    dim: usize,
    layout: HistoryLayout,
}

/// Longest history a term may declare, steps.
pub const MAX_HISTORY_LENGTH: usize = 1000;

impl ObservationBuilder {
    /// Validates `specs` for a policy driving `joint_count` joints, histories
    /// term by term ([`HistoryLayout::TermMajor`]).
    pub fn new(specs: &[ObsTermSpec], joint_count: usize) -> Result<Self, ControlError> {
        Self::with_layout(specs, joint_count, HistoryLayout::TermMajor)
    }

    /// Validates `specs` for a policy driving `joint_count` joints, with the
    /// histories laid out as `layout` says.
    pub fn with_layout(
        specs: &[ObsTermSpec],
        joint_count: usize,
        layout: HistoryLayout,
    ) -> Result<Self, ControlError> {
        if specs.is_empty() {
            return Err(ControlError::InvalidParameter {
                name: "observation_terms".to_owned(),
                value: "[]".to_owned(),
                allowed: "at least one term".to_owned(),
            });
        }
        let mut terms = Vec::with_capacity(specs.len());
        let mut dim = 0;
        for (k, spec) in specs.iter().enumerate() {
            let field = |f: &str| format!("observation_terms[{k}] ({}).{f}", spec.term.name());
            let step_dim = spec.term.step_dim(joint_count);
            if spec.term == ObsTerm::ImuAngVelHistory && spec.history_length == 0 {
                return Err(ControlError::InvalidParameter {
                    name: field("history_length"),
                    value: "0".to_owned(),
                    allowed: format!("1 ..= {MAX_HISTORY_LENGTH} (the number of IMU samples)"),
                });
            }
            if spec.history_length > MAX_HISTORY_LENGTH {
                return Err(ControlError::InvalidParameter {
                    name: field("history_length"),
                    value: spec.history_length.to_string(),
                    allowed: format!("0 ..= {MAX_HISTORY_LENGTH}"),
                });
            }
            let scale = match &spec.scale {
                Scale::Scalar(s) => vec![*s; step_dim],
                Scale::PerElement(s) => {
                    super::check_len(&field("scale"), s, step_dim)?;
                    s.clone()
                }
            };
            if let Some(i) = scale.iter().position(|s| !s.is_finite()) {
                return Err(ControlError::InvalidParameter {
                    name: field("scale"),
                    value: scale[i].to_string(),
                    allowed: "finite numbers".to_owned(),
                });
            }
            if let Some([lo, hi]) = spec.clip
                && (lo.is_nan() || hi.is_nan() || lo > hi)
            {
                return Err(ControlError::InvalidParameter {
                    name: field("clip"),
                    value: format!("[{lo}, {hi}]"),
                    allowed: "[min, max] with min <= max".to_owned(),
                });
            }
            let history_length = spec.history_length.max(1);
            dim += step_dim * history_length;
            terms.push(TermBuffer {
                spec: spec.clone(),
                step_dim,
                history_length,
                scale,
                history: VecDeque::with_capacity(history_length),
            });
        }
        if layout == HistoryLayout::TimeMajor
            && let Some(k) = terms
                .iter()
                .position(|t| t.history_length != terms[0].history_length)
        {
            return Err(ControlError::InvalidParameter {
                name: format!(
                    "observation_terms[{k}] ({}).history_length",
                    terms[k].spec.term.name()
                ),
                value: terms[k].history_length.to_string(),
                allowed: format!(
                    "{} (history_layout = \"time_major\" stacks whole steps: every term needs the \
                     history length of observation_terms[0]; 0 and 1 count as 1)",
                    terms[0].history_length
                ),
            });
        }
        Ok(Self {
            terms,
            joint_count,
            dim,
            layout,
        })
    }

    /// The history layout.
    pub fn layout(&self) -> HistoryLayout {
        self.layout
    }

    /// Length of the flat observation vector.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of joints the layout was built for.
    pub fn joint_count(&self) -> usize {
        self.joint_count
    }

    /// The layout, term by term, e.g. `velocity_command 3 + imu_ang_vel_history 8×3 = 27`.
    pub fn layout_description(&self) -> String {
        let parts: Vec<String> = self
            .terms
            .iter()
            .map(|t| {
                if t.history_length > 1 {
                    format!("{} {}×{}", t.spec.term.name(), t.history_length, t.step_dim)
                } else {
                    format!("{} {}", t.spec.term.name(), t.step_dim)
                }
            })
            .collect();
        format!("{} = {}", parts.join(" + "), self.dim)
    }

    /// Offset and length of each term in the flat vector, in order, for the
    /// term-major layout (in the time-major one a term with a history is not
    /// one contiguous range).
    pub fn term_ranges(&self) -> Vec<(ObsTerm, std::ops::Range<usize>)> {
        let mut start = 0;
        self.terms
            .iter()
            .map(|t| {
                let len = t.step_dim * t.history_length;
                let range = start..start + len;
                start += len;
                (t.spec.term, range)
            })
            .collect()
    }

    /// Empties every history; the next [`Self::compute`] back-fills them.
    pub fn reset(&mut self) {
        for t in &mut self.terms {
            t.history.clear();
        }
    }

    /// Pushes this step's values into the histories and writes the flat
    /// observation into `out` (cleared first).
    pub fn compute(
        &mut self,
        frame: &ObservationFrame,
        out: &mut Vec<f64>,
    ) -> Result<(), ControlError> {
        for (name, arr) in [
            ("joint positions", frame.q_rad),
            ("joint velocities", frame.qd_radps),
            ("default joint positions", frame.q_default_rad),
            ("last action", frame.last_action),
        ] {
            super::check_len(name, arr, self.joint_count)?;
        }
        // Compute every term before touching any history, so that an error
        // leaves the builder unchanged.
        let values = self
            .terms
            .iter()
            .map(|t| {
                let raw = frame.raw(t.spec.term)?;
                Ok(raw
                    .iter()
                    .zip(&t.scale)
                    .map(|(&x, &s)| match t.spec.clip {
                        Some([lo, hi]) => x.clamp(lo, hi) * s,
                        None => x * s,
                    })
                    .collect::<Vec<f64>>())
            })
            .collect::<Result<Vec<_>, ControlError>>()?;
        out.clear();
        out.reserve(self.dim);
        for (t, v) in self.terms.iter_mut().zip(values) {
            t.push(v);
        }
        match self.layout {
            HistoryLayout::TermMajor => {
                for t in &self.terms {
                    for step in &t.history {
                        out.extend_from_slice(step);
                    }
                }
            }
            HistoryLayout::TimeMajor => {
                // every term has the same history length (checked in `with_layout`)
                let n = self.terms.first().map_or(0, |t| t.history_length);
                for k in 0..n {
                    for t in &self.terms {
                        out.extend_from_slice(&t.history[k]);
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::VelocityPoseCommand;
    use approx::assert_relative_eq;
    use nalgebra::{Translation3, UnitQuaternion};

    fn pose(roll: f64, pitch: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(1.0, -2.0, 0.4),
            UnitQuaternion::from_euler_angles(roll, pitch, yaw),
        )
    }

    #[test]
    fn projected_gravity_of_level_base_points_down() {
        let g = projected_gravity(&pose(0.0, 0.0, 1.3));
        assert_relative_eq!(g, Vector3::new(0.0, 0.0, -1.0), epsilon = 1e-12);
    }

    #[test]
    fn projected_gravity_when_pitched_matches_closed_form() {
        for theta in [-0.7_f64, 0.2, 0.5, 1.2] {
            // Yaw must not matter for the gravity direction in the base frame.
            for yaw in [0.0, 2.0] {
                let g = projected_gravity(&pose(0.0, theta, yaw));
                assert_relative_eq!(
                    g,
                    Vector3::new(theta.sin(), 0.0, -theta.cos()),
                    epsilon = 1e-12
                );
            }
        }
    }

    #[test]
    fn projected_gravity_when_rolled_matches_closed_form() {
        for phi in [-0.4_f64, 0.3, 1.0] {
            let g = projected_gravity(&pose(phi, 0.0, 0.0));
            assert_relative_eq!(
                g,
                Vector3::new(0.0, -phi.sin(), -phi.cos()),
                epsilon = 1e-12
            );
            assert_relative_eq!(g.norm(), 1.0, epsilon = 1e-12);
        }
    }

    #[test]
    fn body_frame_velocity_of_yawed_base() {
        // Base yawed +90°: its x axis points along world +y.
        let p = pose(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let v = world_vector_in_base(&p, &Vector3::new(1.0, 0.0, 0.0));
        assert_relative_eq!(v, Vector3::new(0.0, -1.0, 0.0), epsilon = 1e-12);
        let v = world_vector_in_base(&p, &Vector3::new(0.0, 2.0, 0.5));
        assert_relative_eq!(v, Vector3::new(2.0, 0.0, 0.5), epsilon = 1e-12);
    }

    #[test]
    fn body_frame_velocity_of_pitched_base() {
        // Pitched by θ, a world-horizontal velocity v has base components
        // (v cos θ, 0, v sin θ); the translation of the pose plays no part.
        let theta = 0.5_f64;
        let v = world_vector_in_base(&pose(0.0, theta, 0.0), &Vector3::new(0.4, 0.0, 0.0));
        assert_relative_eq!(
            v,
            Vector3::new(0.4 * theta.cos(), 0.0, 0.4 * theta.sin()),
            epsilon = 1e-12
        );
    }

    fn frame_with<'a>(
        cmd: &'a VelocityPoseCommand,
        ang_vel_base: Vector3<f64>,
        q: &'a [f64],
        q0: &'a [f64],
    ) -> ObservationFrame<'a> {
        ObservationFrame {
            command: cmd,
            base_lin_vel_base_mps: Vector3::new(0.1, 0.2, 0.3),
            base_ang_vel_base_radps: ang_vel_base,
            projected_gravity_base: Vector3::new(0.0, 0.0, -1.0),
            q_rad: q,
            qd_radps: q,
            q_default_rad: q0,
            last_action: q0,
        }
    }

    #[test]
    fn imu_history_is_oldest_first_after_k_pushes() {
        let n = 4;
        let mut b = ObservationBuilder::new(
            &[ObsTermSpec::new(ObsTerm::ImuAngVelHistory).with_history(n)],
            2,
        )
        .unwrap();
        assert_eq!(b.dim(), 3 * n);
        let cmd = VelocityPoseCommand::default();
        let q = [0.0; 2];
        let w = |k: usize| Vector3::new(k as f64, 10.0 + k as f64, 100.0 + k as f64);
        let mut out = Vec::new();
        // First step after reset: every slot holds the first sample.
        b.compute(&frame_with(&cmd, w(1), &q, &q), &mut out)
            .unwrap();
        assert_eq!(out, [1.0, 11.0, 101.0].repeat(n));
        // After k = 2, 3: back-filled copies of sample 1, then 2, 3.
        b.compute(&frame_with(&cmd, w(2), &q, &q), &mut out)
            .unwrap();
        b.compute(&frame_with(&cmd, w(3), &q, &q), &mut out)
            .unwrap();
        let expect: Vec<f64> = [1, 1, 2, 3]
            .iter()
            .flat_map(|&k| [k as f64, 10.0 + k as f64, 100.0 + k as f64])
            .collect();
        assert_eq!(out, expect);
        // After k = 6 pushes the window holds samples 3..=6, oldest first.
        for k in 4..=6 {
            b.compute(&frame_with(&cmd, w(k), &q, &q), &mut out)
                .unwrap();
        }
        let expect: Vec<f64> = (3..=6)
            .flat_map(|k| [k as f64, 10.0 + k as f64, 100.0 + k as f64])
            .collect();
        assert_eq!(out, expect);
        // A reset back-fills again from the next sample.
        b.reset();
        b.compute(&frame_with(&cmd, w(9), &q, &q), &mut out)
            .unwrap();
        assert_eq!(out, [9.0, 19.0, 109.0].repeat(n));
    }

    #[test]
    fn time_major_stacks_whole_steps_oldest_first() {
        // two terms with a 3-step history: the IMU rate (3 values a step)
        // and the joint positions (2 values a step)
        let specs = [
            ObsTermSpec::new(ObsTerm::ImuAngVelHistory).with_history(3),
            ObsTermSpec::new(ObsTerm::JointPosAbs).with_history(3),
        ];
        let mut term_major = ObservationBuilder::new(&specs, 2).unwrap();
        let mut time_major =
            ObservationBuilder::with_layout(&specs, 2, HistoryLayout::TimeMajor).unwrap();
        assert_eq!(time_major.dim(), term_major.dim());
        let cmd = VelocityPoseCommand::default();
        let w = |k: usize| Vector3::new(k as f64, 10.0 + k as f64, 100.0 + k as f64);
        let q = |k: usize| [1000.0 + k as f64, 2000.0 + k as f64];
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for k in 1..=4 {
            let qk = q(k);
            term_major
                .compute(&frame_with(&cmd, w(k), &qk, &qk), &mut a)
                .unwrap();
            time_major
                .compute(&frame_with(&cmd, w(k), &qk, &qk), &mut b)
                .unwrap();
        }
        // after 4 steps the window holds steps 2, 3, 4
        let imu = |k: usize| [k as f64, 10.0 + k as f64, 100.0 + k as f64];
        let term: Vec<f64> = (2..=4).flat_map(imu).chain((2..=4).flat_map(q)).collect();
        let time: Vec<f64> = (2..=4)
            .flat_map(|k| imu(k).into_iter().chain(q(k)))
            .collect();
        assert_eq!(a, term);
        assert_eq!(b, time);
        // unequal history lengths cannot be stacked step by step
        let err = ObservationBuilder::with_layout(
            &[
                ObsTermSpec::new(ObsTerm::ImuAngVelHistory).with_history(3),
                ObsTermSpec::new(ObsTerm::JointPosAbs),
            ],
            2,
            HistoryLayout::TimeMajor,
        )
        .unwrap_err();
        assert!(err.to_string().contains("observation_terms[1]"), "{err}");
    }

    #[test]
    fn clip_precedes_scale_and_scale_may_be_per_element() {
        let specs = [
            ObsTermSpec::new(ObsTerm::BaseLinVel)
                .with_clip(-0.15, 0.25)
                .with_scale(2.0),
            ObsTermSpec {
                term: ObsTerm::JointPosRel,
                scale: Scale::PerElement(vec![10.0, -1.0]),
                clip: None,
                history_length: 0,
            },
        ];
        let mut b = ObservationBuilder::new(&specs, 2).unwrap();
        let cmd = VelocityPoseCommand::default();
        let q = [0.5, 0.25];
        let q0 = [0.25, 0.5];
        let mut out = Vec::new();
        b.compute(&frame_with(&cmd, Vector3::zeros(), &q, &q0), &mut out)
            .unwrap();
        // lin vel (0.1, 0.2, 0.3) clipped to [-0.15, 0.25] then doubled.
        assert_relative_eq!(out[0], 0.2, epsilon = 1e-12);
        assert_relative_eq!(out[1], 0.4, epsilon = 1e-12);
        assert_relative_eq!(out[2], 0.5, epsilon = 1e-12);
        // q - q0 = (0.25, -0.25) times (10, -1).
        assert_relative_eq!(out[3], 2.5, epsilon = 1e-12);
        assert_relative_eq!(out[4], 0.25, epsilon = 1e-12);
    }

    #[test]
    fn presets_have_the_documented_dimensions_and_order() {
        let paper = ObservationBuilder::new(&ObservationPreset::PaperActor66.terms(), 12).unwrap();
        assert_eq!(paper.dim(), 66);
        let ranges: Vec<_> = paper
            .term_ranges()
            .into_iter()
            .map(|(_, r)| (r.start, r.end))
            .collect();
        assert_eq!(
            ranges,
            [(0, 3), (3, 27), (27, 30), (30, 42), (42, 54), (54, 66)]
        );
        let flat =
            ObservationBuilder::new(&ObservationPreset::IsaacLabFlatVelocity.terms(), 12).unwrap();
        assert_eq!(flat.dim(), 48);
        let names: Vec<_> = flat
            .term_ranges()
            .into_iter()
            .map(|(t, _)| t.name())
            .collect();
        assert_eq!(
            names,
            [
                "base_lin_vel",
                "base_ang_vel",
                "projected_gravity",
                "velocity_command",
                "joint_pos_rel",
                "joint_vel",
                "last_action"
            ]
        );
    }

    #[test]
    fn bad_declarations_name_the_field() {
        let err = ObservationBuilder::new(&[ObsTermSpec::new(ObsTerm::ImuAngVelHistory)], 12)
            .unwrap_err();
        assert!(err.to_string().contains("history_length"), "{err}");
        let err = ObservationBuilder::new(
            &[ObsTermSpec::new(ObsTerm::BaseLinVel).with_clip(1.0, -1.0)],
            12,
        )
        .unwrap_err();
        assert!(err.to_string().contains("clip"), "{err}");
        let spec = ObsTermSpec {
            term: ObsTerm::ProjectedGravity,
            scale: Scale::PerElement(vec![1.0; 2]),
            clip: None,
            history_length: 0,
        };
        let err = ObservationBuilder::new(&[spec], 12).unwrap_err();
        assert!(err.to_string().contains("scale"), "{err}");
    }

    #[test]
    fn pose_command_needs_height_and_pitch() {
        let mut b = ObservationBuilder::new(&[ObsTermSpec::new(ObsTerm::PoseCommand)], 1).unwrap();
        let q = [0.0];
        let mut out = Vec::new();
        let cmd = VelocityPoseCommand::default();
        let err = b
            .compute(&frame_with(&cmd, Vector3::zeros(), &q, &q), &mut out)
            .unwrap_err();
        assert!(err.to_string().contains("base_height_m"), "{err}");
        let cmd = VelocityPoseCommand {
            base_height_m: Some(0.32),
            pitch_rad: Some(0.5),
            yaw_rate_radps: 0.5,
            ..Default::default()
        };
        b.compute(&frame_with(&cmd, Vector3::zeros(), &q, &q), &mut out)
            .unwrap();
        assert_eq!(out, [0.32, 0.5, 0.5]);
    }
}
