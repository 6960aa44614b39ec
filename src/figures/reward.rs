//! The seed paper's reward terms (its table "Rewards used to train the
//! locomotion and base pose controllers"), evaluated on a run and summed, as
//! sim-to-sim comparisons report reward.
//!
//! Each term is `w · term · Δt` per control step (Δt the control period,
//! Isaac Lab's convention), summed over the run. The weights are the paper's,
//! with the gravity scaling of its eq. (rescaling law): α_g = g_E / g with g
//! the run's *target* gravity (the policy's training gravity, the same for
//! the ideal and the rig run), α_g on r_Joint, α_g² on the torque² term and
//! on r_Winding.
//!
//! | term | equation (paper) | weight (paper) |
//! | --- | --- | --- |
//! | joint limits | Σ max(q − q_max, 0) − min(q − q_min, 0) | −2.0 |
//! | torque | \|τ\|² | −α_g² · 10⁻⁴ |
//! | joint acceleration | \|q̈\|² (finite difference of q̇ over Δt) | −8 · 10⁻⁷ |
//! | power, joint | r_Joint = max(τ·q̇, 0) (η_recup = 0) | −3 · 10⁻³ · α_g |
//! | power, winding | r_Winding = (τ / (G k_t))² R | −3 · 10⁻³ · α_g² |
//! | linear tracking | exp(−(e_vx² + e_vy²) / 0.25) | 1.0 |
//! | yaw tracking | exp(−e_ψ̇² / 0.25) | 0.5 |
//! | foot impact velocity | \|v_F\|² at touchdown | −0.6 |
//! | height tracking | exp(−e_h² / 0.1²) | 1.0 |
//! | pitch tracking | exp(−e_θ² / 0.15²) | 1.0 |
//! | yaw-rate tracking (pose) | exp(−e_ψ̇² / 0.15²) | 2.0 |
//! | xy velocity (pose) | \|v_x² + v_y²\| | −0.6 |
//!
//! Not computed, because the run's series does not hold what they need:
//! "undesired contacts" (n_c, contacts of bodies other than the feet, weight
//! −2.0) and "action rate" (\|a_t − a_{t−1}\|², weight −0.08; the policy's
//! actions are not recorded). `docs/gap.md` lists them.
//!
//! The totals: `reward_total_power` is the paper's power-optimized set (shared
//! regularizations + power + the task's rewards), `reward_total_baseline` the
//! baseline set (shared + torque + joint acceleration + the task's rewards);
//! the task is base pose when the command schedule never asks for planar
//! motion, else locomotion.

use nalgebra::Point3;

use crate::scenario::{EARTH_GRAVITY_MPS2, Scenario};
use crate::sim::RunResult;

/// The paper's power reward weight at Earth gravity, w_E (paper, Sec.
/// power-optimized regularization: −3·10⁻³).
pub const POWER_WEIGHT_EARTH: f64 = -3e-3;
/// Torque² weight at Earth gravity (paper, rewards table: −α_g²·10⁻⁴).
pub const TORQUE_WEIGHT_EARTH: f64 = -1e-4;
/// Joint-limit weight (paper, rewards table).
pub const JOINT_LIMIT_WEIGHT: f64 = -2.0;
/// Joint-acceleration weight (paper, rewards table).
pub const JOINT_ACCEL_WEIGHT: f64 = -8e-7;
/// Linear tracking weight (paper, rewards table).
pub const LIN_TRACK_WEIGHT: f64 = 1.0;
/// Yaw tracking weight, locomotion (paper, rewards table).
pub const YAW_TRACK_WEIGHT: f64 = 0.5;
/// Foot impact velocity weight (paper, rewards table).
pub const FOOT_IMPACT_WEIGHT: f64 = -0.6;
/// Height tracking weight (paper, rewards table).
pub const HEIGHT_TRACK_WEIGHT: f64 = 1.0;
/// Pitch tracking weight (paper, rewards table).
pub const PITCH_TRACK_WEIGHT: f64 = 1.0;
/// Yaw-rate tracking weight, base pose (paper, rewards table).
pub const POSE_YAW_TRACK_WEIGHT: f64 = 2.0;
/// XY velocity weight, base pose (paper, rewards table).
pub const XY_VEL_WEIGHT: f64 = -0.6;

/// The twelve weighted terms, in the order of the paper's table (and of
/// their figures).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RewardTerm {
    /// Joint limits.
    JointLimits,
    /// |τ|².
    Torque,
    /// |q̈|².
    JointAccel,
    /// r_Joint.
    PowerJoint,
    /// r_Winding.
    PowerWinding,
    /// Linear velocity tracking (locomotion).
    LinTracking,
    /// Yaw-rate tracking (locomotion).
    YawTracking,
    /// Foot impact velocity at touchdown.
    FootImpact,
    /// Height tracking (base pose).
    HeightTracking,
    /// Pitch tracking (base pose).
    PitchTracking,
    /// Yaw-rate tracking (base pose).
    PoseYawTracking,
    /// XY velocity (base pose).
    XyVelocity,
}

/// Number of reward terms.
pub const TERM_COUNT: usize = 12;

/// The weighted sums Σ w·term·Δt of a run, and which task its command
/// schedule is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardSums {
    sums: [f64; TERM_COUNT],
    pose_task: bool,
}

impl RewardSums {
    /// One term's weighted sum.
    pub fn term(&self, term: RewardTerm) -> f64 {
        self.sums[term as usize]
    }

    /// The task's rewards: base pose when the command schedule never asks
    /// for planar motion, else locomotion.
    fn task(&self) -> f64 {
        use RewardTerm::*;
        let s = |t: RewardTerm| self.sums[t as usize];
        if self.pose_task {
            s(HeightTracking) + s(PitchTracking) + s(PoseYawTracking) + s(XyVelocity)
        } else {
            s(LinTracking) + s(YawTracking) + s(FootImpact)
        }
    }

    /// The paper's power-optimized set: shared regularizations + power + the
    /// task's rewards.
    pub fn total_power(&self) -> f64 {
        use RewardTerm::*;
        let s = |t: RewardTerm| self.sums[t as usize];
        s(JointLimits) + s(PowerJoint) + s(PowerWinding) + self.task()
    }

    /// The baseline set: shared + torque + joint acceleration + the task's
    /// rewards.
    pub fn total_baseline(&self) -> f64 {
        use RewardTerm::*;
        let s = |t: RewardTerm| self.sums[t as usize];
        s(JointLimits) + s(Torque) + s(JointAccel) + self.task()
    }
}

/// The gravity scaling factor α_g = g_E / g (paper), g the target gravity.
pub fn gravity_factor(target_gravity_mps2: f64) -> f64 {
    EARTH_GRAVITY_MPS2 / target_gravity_mps2
}

/// Weighted reward sums of a run of `scenario` (see the module docs), with
/// the foot points of every control step (`feet`, from
/// [`super::series::foot_points`]). `None` with fewer than two control steps.
pub fn reward_sums(
    scenario: &Scenario,
    result: &RunResult,
    feet: &[Option<Vec<Point3<f64>>>],
) -> Option<RewardSums> {
    let series = &result.series;
    if series.len() < 2 {
        return None;
    }
    let alpha = gravity_factor(scenario.environment.target_gravity_mps2());
    let dt = scenario.control_dt_s();
    let limits: Vec<(f64, f64)> = result
        .model
        .actuated_joints()
        .map(|j| {
            (
                j.limits.lower.unwrap_or(f64::NEG_INFINITY),
                j.limits.upper.unwrap_or(f64::INFINITY),
            )
        })
        .collect();

    let mut sums = [0.0f64; TERM_COUNT];
    for (i, rec) in series.iter().enumerate() {
        let mut terms = [0.0f64; TERM_COUNT];
        terms[RewardTerm::JointLimits as usize] = JOINT_LIMIT_WEIGHT
            * rec
                .q_rad
                .iter()
                .zip(&limits)
                .map(|(q, (lo, hi))| (q - hi).max(0.0) - (q - lo).min(0.0))
                .sum::<f64>();
        terms[RewardTerm::Torque as usize] =
            TORQUE_WEIGHT_EARTH * alpha * alpha * rec.tau_nm.iter().map(|t| t * t).sum::<f64>();
        if i > 0 {
            let prev = &series[i - 1];
            let h = rec.t_s - prev.t_s;
            if h > 0.0 {
                terms[RewardTerm::JointAccel as usize] = JOINT_ACCEL_WEIGHT
                    * rec
                        .qd_radps
                        .iter()
                        .zip(&prev.qd_radps)
                        .map(|(a, b)| ((a - b) / h).powi(2))
                        .sum::<f64>();
                // Foot impact: speed of a foot over the step it touches down.
                if let (Some(now), Some(before)) = (&feet[i], &feet[i - 1]) {
                    for (f, (p, q)) in now.iter().zip(before).enumerate() {
                        let touchdown = rec.foot_contacts.get(f).copied().unwrap_or(false)
                            && !prev.foot_contacts.get(f).copied().unwrap_or(true);
                        if touchdown {
                            terms[RewardTerm::FootImpact as usize] +=
                                FOOT_IMPACT_WEIGHT * ((p - q) / h).norm_squared();
                        }
                    }
                }
            }
        }
        terms[RewardTerm::PowerJoint as usize] = POWER_WEIGHT_EARTH * alpha * rec.joint_power_w;
        // not configured (no motor data): the term, and the totals that
        // include it, are not computable
        terms[RewardTerm::PowerWinding as usize] =
            POWER_WEIGHT_EARTH * alpha * alpha * rec.winding_power_w.unwrap_or(f64::NAN);
        let e_vx = rec.command[0] - rec.actual[0];
        let e_vy = rec.command[1] - rec.actual[1];
        let e_yaw = rec.command[2] - rec.actual[2];
        terms[RewardTerm::LinTracking as usize] =
            LIN_TRACK_WEIGHT * (-(e_vx * e_vx + e_vy * e_vy) / 0.25).exp();
        terms[RewardTerm::YawTracking as usize] =
            YAW_TRACK_WEIGHT * (-(e_yaw * e_yaw) / 0.25).exp();
        let cmd = scenario.command.at(rec.t_s);
        let e_h = cmd.base_height_m - rec.base_position_m[2];
        let e_pitch = cmd.pitch_rad - rec.base_rpy_rad[1];
        terms[RewardTerm::HeightTracking as usize] =
            HEIGHT_TRACK_WEIGHT * (-(e_h * e_h) / 0.01).exp();
        terms[RewardTerm::PitchTracking as usize] =
            PITCH_TRACK_WEIGHT * (-(e_pitch * e_pitch) / 0.0225).exp();
        terms[RewardTerm::PoseYawTracking as usize] =
            POSE_YAW_TRACK_WEIGHT * (-(e_yaw * e_yaw) / 0.0225).exp();
        terms[RewardTerm::XyVelocity as usize] =
            XY_VEL_WEIGHT * (rec.actual[0].powi(2) + rec.actual[1].powi(2));
        for (s, t) in sums.iter_mut().zip(terms) {
            *s += t * dt;
        }
    }
    let pose_task = scenario
        .command
        .schedule
        .iter()
        .all(|e| e.vx_mps.unwrap_or(0.0) == 0.0 && e.vy_mps.unwrap_or(0.0) == 0.0);
    Some(RewardSums { sums, pose_task })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_factor_is_earth_over_target() {
        assert_eq!(gravity_factor(EARTH_GRAVITY_MPS2), 1.0);
        assert!((gravity_factor(1.62) - 6.0556).abs() < 1e-3);
    }

    #[test]
    fn the_terms_are_the_figures_in_order() {
        // Twelve terms in the order of their figures, then the two totals.
        use crate::figures::{FIGURES, Source};
        let rewards: Vec<&str> = FIGURES
            .iter()
            .filter(|s| s.source == Source::Reward)
            .map(|s| s.name)
            .collect();
        assert_eq!(rewards.len(), TERM_COUNT + 2);
        assert_eq!(
            rewards[RewardTerm::PowerJoint as usize],
            "reward_power_joint"
        );
        assert_eq!(
            rewards[RewardTerm::XyVelocity as usize],
            "reward_xy_velocity"
        );
        assert_eq!(rewards[TERM_COUNT], "reward_total_power");
    }
}
