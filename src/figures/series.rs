//! The figures computed from a run's per-control-step series: pose, gait,
//! feet and rope (their entries in [`super::FIGURES`] call these):
//!
//! - **base height, pitch, roll**: mean and standard deviation over the
//!   control steps of the base origin's height and its roll/pitch angles;
//! - **gait frequency**: touchdowns (a foot's contact going from off to on)
//!   per second over whole cycles, averaged over the feet, Hz;
//! - **duty factor**: fraction of the control steps a foot is in contact,
//!   averaged over the feet;
//! - **foot slip**: mean horizontal speed of a foot over control steps where
//!   it is in contact at both ends, m/s (foot point: the centre of the foot
//!   link's first collision shape, [`crate::sim::Foot`], by forward
//!   kinematics from q and the base pose);
//! - **stance width**: mean over the control steps of the lateral spread
//!   (largest minus smallest y, base heading frame) of the foot points, m;
//! - **rope figures** (mode `rig`): mean and 95th percentile of the radial
//!   offset r, mean F_ε,r and the geometric |F_ε,z|, the range of the offload force, the RMS of
//!   the offload's departure from the required offload (the vertical force
//!   error), and the offload hysteresis: mean offload while the attachment
//!   moves down minus mean offload while it moves up (faster than
//!   [`HYSTERESIS_SPEED_MPS`]), N.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use robot::model::RobotModel;

use crate::sim::{Foot, RigSample, StepRecord};

/// Vertical attachment speed above which a control step counts as moving up
/// or down for the hysteresis figure, m/s (*assumption*: well above the
/// noise of a standing robot, well below the bobbing of a walk).
pub const HYSTERESIS_SPEED_MPS: f64 = 0.01;

/// The foot points of `feet` in the world frame at every control step, by
/// forward kinematics of `model` from the step's joint positions and base
/// pose (`None` where the joint positions do not fit the model).
pub fn foot_points(
    model: &RobotModel,
    feet: &[Foot],
    series: &[StepRecord],
) -> Vec<Option<Vec<Point3<f64>>>> {
    series
        .iter()
        .map(|record| {
            let base_from_link = model.link_poses(&record.q_rad).ok()?;
            let world_from_base = world_from_base(record);
            Some(
                feet.iter()
                    .map(|foot| world_from_base * base_from_link[foot.link] * foot.point_in_link_m)
                    .collect(),
            )
        })
        .collect()
}

/// The base pose of a step record.
pub fn world_from_base(record: &StepRecord) -> Isometry3<f64> {
    let [w, x, y, z] = record.base_quat_wxyz;
    let rotation = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
    let [px, py, pz] = record.base_position_m;
    Isometry3::from_parts(Translation3::new(px, py, pz), rotation)
}

/// Mean and population standard deviation; NaN for no samples.
pub fn mean_std(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (mut n, mut sum, mut sum2) = (0usize, 0.0, 0.0);
    for v in values {
        n += 1;
        sum += v;
        sum2 += v * v;
    }
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = sum / n as f64;
    (mean, (sum2 / n as f64 - mean * mean).max(0.0).sqrt())
}

/// The `p`-quantile (0..=1) by linear interpolation; NaN for no samples.
pub fn quantile(mut values: Vec<f64>, p: f64) -> f64 {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let pos = p.clamp(0.0, 1.0) * (values.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    values[lo] + (values[hi] - values[lo]) * (pos - lo as f64)
}

/// Gait figures from the contact flags alone: (gait frequency, duty factor).
///
/// The frequency is, per foot, (touchdowns − 1) over the time from its first
/// to its last touchdown (whole cycles only, so a short window is not
/// biased), averaged over the feet with at least two touchdowns; 0 when no
/// foot has two. `step_dt_s` is the time between samples. NaN without feet
/// or steps.
pub fn gait_figures(contacts: &[Vec<bool>], step_dt_s: f64) -> (f64, f64) {
    let feet = contacts.first().map_or(0, Vec::len);
    if feet == 0 || contacts.len() < 2 || step_dt_s <= 0.0 {
        return (f64::NAN, f64::NAN);
    }
    let mut in_contact = 0usize;
    let mut touchdowns: Vec<Vec<usize>> = vec![Vec::new(); feet];
    for (i, step) in contacts.iter().enumerate() {
        in_contact += step.iter().filter(|c| **c).count();
        if i > 0 {
            for (f, (now, before)) in step.iter().zip(&contacts[i - 1]).enumerate() {
                if *now && !*before {
                    touchdowns[f].push(i);
                }
            }
        }
    }
    let rates: Vec<f64> = touchdowns
        .iter()
        .filter(|t| t.len() >= 2)
        .map(|t| (t.len() - 1) as f64 / ((t[t.len() - 1] - t[0]) as f64 * step_dt_s))
        .collect();
    let frequency = if rates.is_empty() {
        0.0
    } else {
        rates.iter().sum::<f64>() / rates.len() as f64
    };
    (
        frequency,
        in_contact as f64 / (feet * contacts.len()) as f64,
    )
}

/// Mean horizontal foot speed in contact and mean lateral foot spread.
pub fn foot_figures(series: &[StepRecord], feet: &[Option<Vec<Point3<f64>>>]) -> (f64, f64) {
    let mut slip = Vec::new();
    let mut width = Vec::new();
    for i in 0..series.len() {
        let Some(now) = &feet[i] else { continue };
        // Lateral spread in the heading frame.
        let yaw = series[i].base_rpy_rad[2];
        let (s, c) = yaw.sin_cos();
        let base = Vector3::from(series[i].base_position_m);
        let ys: Vec<f64> = now
            .iter()
            .map(|p| {
                let d = p.coords - base;
                -s * d.x + c * d.y
            })
            .collect();
        if let (Some(lo), Some(hi)) = (
            ys.iter().copied().reduce(f64::min),
            ys.iter().copied().reduce(f64::max),
        ) {
            width.push(hi - lo);
        }
        if i == 0 {
            continue;
        }
        let Some(before) = &feet[i - 1] else { continue };
        let dt = series[i].t_s - series[i - 1].t_s;
        if dt <= 0.0 {
            continue;
        }
        for (f, (p, q)) in now.iter().zip(before).enumerate() {
            let both = series[i].foot_contacts.get(f).copied().unwrap_or(false)
                && series[i - 1].foot_contacts.get(f).copied().unwrap_or(false);
            if both {
                slip.push(((p.x - q.x).powi(2) + (p.y - q.y).powi(2)).sqrt() / dt);
            }
        }
    }
    (mean_std(slip).0, mean_std(width).0)
}

/// Mean offload while the attachment moves down minus while it moves up, N.
pub fn offload_hysteresis_n(series: &[StepRecord]) -> f64 {
    let mut down = Vec::new();
    let mut up = Vec::new();
    for pair in series.windows(2) {
        let (Some(a), Some(b)) = (&pair[0].rig, &pair[1].rig) else {
            continue;
        };
        let dt = pair[1].t_s - pair[0].t_s;
        if dt <= 0.0 {
            continue;
        }
        let vz = (b.attachment_world_m.z - a.attachment_world_m.z) / dt;
        if vz < -HYSTERESIS_SPEED_MPS {
            down.push(b.offload_n());
        } else if vz > HYSTERESIS_SPEED_MPS {
            up.push(b.offload_n());
        }
    }
    mean_std(down).0 - mean_std(up).0
}

/// Largest minus smallest offload over the rig samples, N.
pub fn offload_range_n(rig: &[&RigSample]) -> f64 {
    let (lo, hi) = rig
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(s.offload_n()), hi.max(s.offload_n()))
        });
    hi - lo
}

/// RMS of the offload's departure from `required_n` over the rig samples, N.
pub fn offload_error_rms_n(rig: &[&RigSample], required_n: f64) -> f64 {
    let (mse, _) = mean_std(rig.iter().map(|s| (s.offload_n() - required_n).powi(2)));
    mse.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_std_and_quantile_match_hand_computation() {
        let (m, s) = mean_std([1.0, 2.0, 3.0, 4.0]);
        assert!((m - 2.5).abs() < 1e-12);
        assert!((s - 1.25f64.sqrt()).abs() < 1e-12);
        assert!(mean_std([]).0.is_nan());
        assert_eq!(quantile(vec![3.0, 1.0, 2.0], 0.5), 2.0);
        assert!((quantile((0..=100).map(f64::from).collect(), 0.95) - 95.0).abs() < 1e-12);
    }

    #[test]
    fn a_trot_pattern_gives_its_frequency_and_duty_factor() {
        // Two feet, 400 steps of 0.01 s: each foot 0.6 s on, 0.4 s off, in
        // anti-phase: a 1 Hz gait with duty factor 0.6.
        let dt = 0.01;
        let steps: Vec<Vec<bool>> = (0..400)
            .map(|i| {
                let t = i as f64 * dt;
                let phase = |offset: f64| ((t + offset) % 1.0) < 0.6;
                vec![phase(0.0), phase(0.5)]
            })
            .collect();
        let (freq, duty) = gait_figures(&steps, dt);
        assert!((freq - 1.0).abs() < 1e-9, "freq {freq}");
        // A foot that never lifts has no gait frequency.
        assert_eq!(gait_figures(&vec![vec![true]; 10], dt).0, 0.0);
        assert!((duty - 0.6).abs() < 0.01, "duty {duty}");
    }
}
