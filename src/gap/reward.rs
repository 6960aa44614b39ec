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

use super::metrics::{FootKinematics, MetricSpec};
use crate::scenario::{EARTH_GRAVITY_MPS2, Scenario};
use crate::sim::RunResult;
use crate::sweep::Metrics;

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

const fn r(name: &'static str, doc: &'static str, better: Option<bool>) -> MetricSpec {
    MetricSpec {
        name,
        doc,
        higher_is_better: better,
    }
}

/// The reward figures, in report order (all summed over the run, weights
/// included, so higher is better for every one).
pub const REWARD_METRICS: &[MetricSpec] = &[
    r("reward_joint_limits", "joint limits, −2.0", Some(true)),
    r("reward_torque", "|τ|², −α_g²·1e-4", Some(true)),
    r("reward_joint_accel", "|q̈|², −8e-7", Some(true)),
    r("reward_power_joint", "r_Joint, −3e-3·α_g", Some(true)),
    r("reward_power_winding", "r_Winding, −3e-3·α_g²", Some(true)),
    r("reward_lin_tracking", "exp(−|e_v|²/0.25), 1.0", Some(true)),
    r("reward_yaw_tracking", "exp(−e_ψ̇²/0.25), 0.5", Some(true)),
    r(
        "reward_foot_impact",
        "|v_F|² at touchdown, −0.6",
        Some(true),
    ),
    r("reward_height_tracking", "exp(−e_h²/0.1²), 1.0", Some(true)),
    r("reward_pitch_tracking", "exp(−e_θ²/0.15²), 1.0", Some(true)),
    r(
        "reward_pose_yaw_tracking",
        "exp(−e_ψ̇²/0.15²), 2.0",
        Some(true),
    ),
    r("reward_xy_velocity", "|v_x²+v_y²|, −0.6", Some(true)),
    r(
        "reward_total_power",
        "power-optimized set, the run's task",
        Some(true),
    ),
    r(
        "reward_total_baseline",
        "baseline set, the run's task",
        Some(true),
    ),
];

/// The gravity scaling factor α_g = g_E / g (paper), g the target gravity.
pub fn gravity_factor(target_gravity_mps2: f64) -> f64 {
    EARTH_GRAVITY_MPS2 / target_gravity_mps2
}

/// Weighted reward sums of a run (see the module docs). Empty without a
/// series.
pub fn reward_sums(scenario: &Scenario, result: &RunResult) -> Metrics {
    let mut out = Metrics::new();
    let series = &result.series;
    if series.len() < 2 {
        return out;
    }
    let alpha = gravity_factor(scenario.environment.target_gravity_mps2());
    let dt = scenario.control_dt_s();
    let limits: Vec<(f64, f64)> = crate::sim::build::robot_model(scenario)
        .map(|(model, _)| {
            model
                .actuated_joints()
                .map(|j| {
                    (
                        j.limits.lower.unwrap_or(f64::NEG_INFINITY),
                        j.limits.upper.unwrap_or(f64::INFINITY),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let kin = FootKinematics::new(scenario, &result.foot_names).ok();
    let feet: Vec<Option<Vec<Point3<f64>>>> = series
        .iter()
        .map(|rec| kin.as_ref().and_then(|k| k.feet_world_m(rec)))
        .collect();

    let mut sums = [0.0f64; 12];
    for (i, rec) in series.iter().enumerate() {
        let mut terms = [0.0f64; 12];
        terms[0] = JOINT_LIMIT_WEIGHT
            * rec
                .q_rad
                .iter()
                .zip(&limits)
                .map(|(q, (lo, hi))| (q - hi).max(0.0) - (q - lo).min(0.0))
                .sum::<f64>();
        terms[1] =
            TORQUE_WEIGHT_EARTH * alpha * alpha * rec.tau_nm.iter().map(|t| t * t).sum::<f64>();
        if i > 0 {
            let prev = &series[i - 1];
            let h = rec.t_s - prev.t_s;
            if h > 0.0 {
                terms[2] = JOINT_ACCEL_WEIGHT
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
                            terms[7] += FOOT_IMPACT_WEIGHT * ((p - q) / h).norm_squared();
                        }
                    }
                }
            }
        }
        terms[3] = POWER_WEIGHT_EARTH * alpha * rec.joint_power_w;
        terms[4] = POWER_WEIGHT_EARTH * alpha * alpha * rec.winding_power_w;
        let e_vx = rec.command[0] - rec.actual[0];
        let e_vy = rec.command[1] - rec.actual[1];
        let e_yaw = rec.command[2] - rec.actual[2];
        terms[5] = LIN_TRACK_WEIGHT * (-(e_vx * e_vx + e_vy * e_vy) / 0.25).exp();
        terms[6] = YAW_TRACK_WEIGHT * (-(e_yaw * e_yaw) / 0.25).exp();
        let cmd = scenario.command.at(rec.t_s);
        let e_h = cmd.base_height_m - rec.base_position_m[2];
        let e_pitch = cmd.pitch_rad - rec.base_rpy_rad[1];
        terms[8] = HEIGHT_TRACK_WEIGHT * (-(e_h * e_h) / 0.01).exp();
        terms[9] = PITCH_TRACK_WEIGHT * (-(e_pitch * e_pitch) / 0.0225).exp();
        terms[10] = POSE_YAW_TRACK_WEIGHT * (-(e_yaw * e_yaw) / 0.0225).exp();
        terms[11] = XY_VEL_WEIGHT * (rec.actual[0].powi(2) + rec.actual[1].powi(2));
        for (s, t) in sums.iter_mut().zip(terms) {
            *s += t * dt;
        }
    }
    for (spec, sum) in REWARD_METRICS.iter().zip(sums) {
        out.insert(spec.name.to_owned(), sum);
    }
    let pose_task = scenario
        .command
        .schedule
        .iter()
        .all(|e| e.vx_mps.unwrap_or(0.0) == 0.0 && e.vy_mps.unwrap_or(0.0) == 0.0);
    let task: f64 = if pose_task {
        sums[8] + sums[9] + sums[10] + sums[11]
    } else {
        sums[5] + sums[6] + sums[7]
    };
    let shared = sums[0];
    out.insert(
        "reward_total_power".to_owned(),
        shared + sums[3] + sums[4] + task,
    );
    out.insert(
        "reward_total_baseline".to_owned(),
        shared + sums[1] + sums[2] + task,
    );
    out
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
    fn report_order_names_every_summed_term() {
        // Twelve terms then the two totals: the sum loop relies on it.
        assert_eq!(REWARD_METRICS.len(), 14);
        assert_eq!(REWARD_METRICS[12].name, "reward_total_power");
    }
}
