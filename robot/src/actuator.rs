//! Joint actuators: PD position control with feed-forward, effort limits, joint
//! friction and armature, in two models (as Isaac Lab has):
//!
//! - [`ActuatorModel::Explicit`]: τ = clamp(kp(q* − q) − kd·q̇ + τ_ff, ±τ_max) is
//!   evaluated on the state at the start of the step and applied as a joint torque
//!   for the whole step. Reported torque: exactly the applied torque.
//! - [`ActuatorModel::Implicit`]: the same law solved inside the engine's step on
//!   the end-of-step state, as a spring-damper with target q* + τ_ff/kp,
//!   stiffness kp, damping kd, bounded by τ_max ([`implicit_target_and_force`]);
//!   stable at larger steps. The reduced engine solves it with the dynamics and
//!   reports it exactly; rapier solves it as a force-based joint motor. Reported
//!   torque on rapier: impulse joints: −λ·n/dt from the motor impulse λ of the
//!   last of the n substeps (the torque the joint received then; standing: 0.15 %
//!   of the largest torque); multibody (no motor impulse written back): the same
//!   law evaluated on the end-of-step state (standing: 0.1 %). See docs.
//!
//! In both, joint friction τ_f = −(τ_c·sat(q̇/ω_c) + b·q̇) is applied explicitly
//! (ω_c the Coulomb smoothing velocity) and armature is added to the joint inertia.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors from bad actuator parameters or commands.
#[derive(Debug, Error, PartialEq)]
pub enum ActuatorError {
    /// A parameter was out of range.
    #[error("actuator parameter {name} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// Name.
        name: &'static str,
        /// Value.
        value: f64,
        /// Allowed range.
        allowed: &'static str,
    },
    /// A command vector had the wrong length.
    #[error("{name} has {got} entries, the robot has {expected} actuated joints")]
    Length {
        /// Which vector.
        name: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
}

/// How a joint target becomes a torque. Serde names `explicit` (the default) and
/// `implicit`; the scenario's `controller.actuator` is this enum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorModel {
    /// The PD torque τ = kp (q* − q) − kd q̇ + τ_ff is computed from the state at
    /// the start of the step and applied as a torque for the whole step, as a
    /// motor driver does. The default: the torque reported is exactly the torque
    /// applied.
    #[default]
    Explicit,
    /// The PD law is part of the physics step (solved on the end-of-step state:
    /// the reduced engine's implicit spring-damper, rapier's joint motor), so it
    /// stays stable at high gains. With rapier's impulse joints the stance does
    /// not come fully to rest (docs/robot-models.md).
    Implicit,
}

/// Actuator parameters, the same for every actuated joint (effort limits come
/// from the model's joint limits). The default belongs to no robot: ideal joints
/// (no armature, no friction) without PD gains (kp = kd = 0: the command's
/// per-joint gains, or a scenario's `[controller]` gains, set them), the paper's
/// policy rate and action scale. A robot supplies its own values, as the
/// built-in one does with `magnecko::actuator_params()`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorParams {
    /// Explicit or implicit (default explicit: its reported torque is exact and it
    /// passes the standing-torque fidelity test; implicit is for larger steps).
    pub model: ActuatorModel,
    /// PD stiffness kp (N m/rad), default 0 (no gain); ≥ 0.
    pub kp_nm_per_rad: f64,
    /// PD damping kd (N m s/rad), default 0 (no gain); ≥ 0.
    pub kd_nms_per_rad: f64,
    /// Armature, reflected rotor inertia (kg m²), default 0 (none); ≥ 0.
    pub armature_kgm2: f64,
    /// Coulomb joint friction τ_c (N m), default 0 (none); ≥ 0.
    pub coulomb_friction_nm: f64,
    /// Viscous joint friction b (N m s/rad), default 0 (none); ≥ 0.
    pub viscous_friction_nms_per_rad: f64,
    /// Velocity at which Coulomb friction saturates (rad/s), default 0.1
    /// (keeps the explicit friction stable at dt = 2 ms); > 0.
    pub coulomb_smoothing_radps: f64,
    /// Policy (action) rate (Hz), default 50 (paper); > 0.
    pub policy_rate_hz: f64,
    /// Action scale σ_a in q* = σ_a·a + q_def (rad), default 0.3 (paper); > 0.
    pub action_scale: f64,
}

impl Default for ActuatorParams {
    fn default() -> Self {
        Self {
            model: ActuatorModel::Explicit,
            kp_nm_per_rad: 0.0,
            kd_nms_per_rad: 0.0,
            armature_kgm2: 0.0,
            coulomb_friction_nm: 0.0,
            viscous_friction_nms_per_rad: 0.0,
            coulomb_smoothing_radps: 0.1,
            policy_rate_hz: 50.0,
            action_scale: 0.3,
        }
    }
}

impl ActuatorParams {
    /// Check every field's range.
    pub fn validate(&self) -> Result<(), ActuatorError> {
        let nonneg = [
            ("kp_nm_per_rad", self.kp_nm_per_rad),
            ("kd_nms_per_rad", self.kd_nms_per_rad),
            ("armature_kgm2", self.armature_kgm2),
            ("coulomb_friction_nm", self.coulomb_friction_nm),
            (
                "viscous_friction_nms_per_rad",
                self.viscous_friction_nms_per_rad,
            ),
        ];
        for (name, value) in nonneg {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ActuatorError::OutOfRange {
                    name,
                    value,
                    allowed: "finite and >= 0",
                });
            }
        }
        let pos = [
            ("coulomb_smoothing_radps", self.coulomb_smoothing_radps),
            ("policy_rate_hz", self.policy_rate_hz),
            ("action_scale", self.action_scale),
        ];
        for (name, value) in pos {
            if !(value.is_finite() && value > 0.0) {
                return Err(ActuatorError::OutOfRange {
                    name,
                    value,
                    allowed: "finite and > 0",
                });
            }
        }
        Ok(())
    }

    /// Policy period (s).
    pub fn policy_period_s(&self) -> f64 {
        1.0 / self.policy_rate_hz
    }

    /// Joint targets from a policy action: q* = σ_a·a + q_def.
    pub fn action_to_target(
        &self,
        action: &[f64],
        q_default_rad: &[f64],
    ) -> Result<Vec<f64>, ActuatorError> {
        if action.len() != q_default_rad.len() {
            return Err(ActuatorError::Length {
                name: "action",
                expected: q_default_rad.len(),
                got: action.len(),
            });
        }
        Ok(action
            .iter()
            .zip(q_default_rad)
            .map(|(a, q0)| self.action_scale * a + q0)
            .collect())
    }
}

/// The implicit actuator's split of a command into a spring target and a plain
/// force: with kp > 0 the feed-forward folds into the target, kp(q* + τ_ff/kp − q)
/// = kp(q* − q) + τ_ff, and no force is left; with kp = 0 the target is q* and
/// τ_ff stays a force. Returns (target (rad or m), remaining force (N m or N)).
pub fn implicit_target_and_force(kp: f64, q_target: f64, tau_ff: f64) -> (f64, f64) {
    if kp > 0.0 {
        (q_target + tau_ff / kp, 0.0)
    } else {
        (q_target, tau_ff)
    }
}

/// PD law with feed-forward and effort clamp:
/// τ = clamp(kp(q* − q) − kd·q̇ + τ_ff, −τ_max, τ_max).
pub fn pd_torque_nm(
    kp: f64,
    kd: f64,
    q_target_rad: f64,
    q_rad: f64,
    qdot_radps: f64,
    tau_ff_nm: f64,
    effort_nm: f64,
) -> f64 {
    (kp * (q_target_rad - q_rad) - kd * qdot_radps + tau_ff_nm).clamp(-effort_nm, effort_nm)
}

/// Joint friction torque: τ_f = −(τ_c·clamp(q̇/ω_c, −1, 1) + b·q̇), a smoothed Coulomb
/// plus viscous law.
pub fn friction_torque_nm(
    qdot_radps: f64,
    coulomb_nm: f64,
    viscous_nms_per_rad: f64,
    smoothing_radps: f64,
) -> f64 {
    -(coulomb_nm * (qdot_radps / smoothing_radps).clamp(-1.0, 1.0)
        + viscous_nms_per_rad * qdot_radps)
}

/// The commanded joint targets, one entry per actuated joint.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointCommand {
    /// Position targets q* (rad).
    pub q_target_rad: Vec<f64>,
    /// Feed-forward torques τ_ff (N m), e.g. leg gravity compensation.
    pub tau_ff_nm: Vec<f64>,
    /// Per-joint PD stiffness kp (N m/rad), finite and ≥ 0; empty (default) = the
    /// global `ActuatorParams::kp_nm_per_rad` for every joint.
    #[serde(default)]
    pub kp_nm_per_rad: Vec<f64>,
    /// Per-joint PD damping kd (N m s/rad), finite and ≥ 0; empty (default) = the
    /// global `ActuatorParams::kd_nms_per_rad` for every joint.
    #[serde(default)]
    pub kd_nms_per_rad: Vec<f64>,
}

impl JointCommand {
    /// Targets and feed-forward with the global gains.
    pub fn new(q_target_rad: Vec<f64>, tau_ff_nm: Vec<f64>) -> Self {
        Self {
            q_target_rad,
            tau_ff_nm,
            ..Self::default()
        }
    }

    /// The same command with per-joint gains (each vector empty or one per joint).
    pub fn with_gains(mut self, kp_nm_per_rad: Vec<f64>, kd_nms_per_rad: Vec<f64>) -> Self {
        self.kp_nm_per_rad = kp_nm_per_rad;
        self.kd_nms_per_rad = kd_nms_per_rad;
        self
    }

    /// (kp, kd) of joint `k`: the per-joint value where given, else the global one.
    pub fn gains(&self, k: usize, params: &ActuatorParams) -> (f64, f64) {
        (
            self.kp_nm_per_rad
                .get(k)
                .copied()
                .unwrap_or(params.kp_nm_per_rad),
            self.kd_nms_per_rad
                .get(k)
                .copied()
                .unwrap_or(params.kd_nms_per_rad),
        )
    }

    /// Check lengths (`q_target_rad`, `tau_ff_nm`: `n`; gains: 0 or `n`) and that
    /// the gains are finite and ≥ 0.
    pub fn validate(&self, n: usize) -> Result<(), ActuatorError> {
        for (name, len, optional) in [
            ("q_target_rad", self.q_target_rad.len(), false),
            ("tau_ff_nm", self.tau_ff_nm.len(), false),
            ("kp_nm_per_rad", self.kp_nm_per_rad.len(), true),
            ("kd_nms_per_rad", self.kd_nms_per_rad.len(), true),
        ] {
            if len != n && !(optional && len == 0) {
                return Err(ActuatorError::Length {
                    name,
                    expected: n,
                    got: len,
                });
            }
        }
        for (name, gains) in [
            ("kp_nm_per_rad", &self.kp_nm_per_rad),
            ("kd_nms_per_rad", &self.kd_nms_per_rad),
        ] {
            if let Some(&value) = gains.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(ActuatorError::OutOfRange {
                    name,
                    value,
                    allowed: "finite and >= 0",
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pd_law_clamps_and_friction_opposes_motion() {
        assert_eq!(
            pd_torque_nm(10.0, 1.0, 0.5, 0.0, 1.0, 2.0, 100.0),
            10.0 * 0.5 - 1.0 + 2.0
        );
        assert_eq!(pd_torque_nm(10.0, 1.0, 5.0, 0.0, 0.0, 0.0, 3.0), 3.0);
        assert_eq!(pd_torque_nm(10.0, 1.0, -5.0, 0.0, 0.0, 0.0, 3.0), -3.0);
        assert!(friction_torque_nm(2.0, 0.1, 0.02, 0.1) < 0.0);
        assert_eq!(friction_torque_nm(2.0, 0.1, 0.02, 0.1), -(0.1 + 0.04));
        assert_eq!(friction_torque_nm(0.0, 0.1, 0.02, 0.1), 0.0);
        let p = ActuatorParams {
            kp_nm_per_rad: 25.0,
            kd_nms_per_rad: 0.6,
            ..ActuatorParams::default()
        };
        assert_eq!(p.action_to_target(&[1.0], &[0.2]).unwrap(), vec![0.5]);
        let c = JointCommand::new(vec![0.0; 2], vec![0.0; 2]);
        assert_eq!(c.gains(1, &p), (p.kp_nm_per_rad, p.kd_nms_per_rad));
        let c = c.with_gains(vec![3.0, 4.0], vec![0.1, 0.2]);
        assert_eq!(c.gains(1, &p), (4.0, 0.2));
        assert!(c.validate(2).is_ok());
        assert!(c.validate(3).is_err());
        let bad = c.clone().with_gains(vec![3.0, -4.0], vec![]);
        assert!(matches!(
            bad.validate(2),
            Err(ActuatorError::OutOfRange { value, .. }) if value == -4.0
        ));
        let old: JointCommand =
            serde_json::from_str(r#"{"q_target_rad":[0.0],"tau_ff_nm":[0.0]}"#).unwrap();
        assert!(old.kp_nm_per_rad.is_empty() && old.validate(1).is_ok());
        assert!(
            ActuatorParams {
                kp_nm_per_rad: -1.0,
                ..p
            }
            .validate()
            .is_err()
        );
    }
}
