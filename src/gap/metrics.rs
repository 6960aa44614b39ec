//! Every figure `gap` and `sweep` report for one run, by name, from the
//! run's [`Summary`] and its per-control-step series.
//!
//! The summary's own figures (power, velocity tracking, offload, the paper's
//! error forces) are taken as they are. The gait and pose figures are
//! computed here from the series:
//!
//! - **base height, pitch, roll**: mean and standard deviation over the
//!   control steps of the base origin's height and its roll/pitch angles;
//! - **gait frequency**: touchdowns (a foot's contact going from off to on)
//!   per second over whole cycles, averaged over the feet, Hz;
//! - **duty factor**: fraction of the control steps a foot is in contact,
//!   averaged over the feet;
//! - **foot slip**: mean horizontal speed of a foot over control steps where
//!   it is in contact at both ends, m/s (foot point: the centre of the foot
//!   link's first collision shape, by forward kinematics from q and the base
//!   pose);
//! - **stance width**: mean over the control steps of the lateral spread
//!   (largest minus smallest y, base heading frame) of the foot points, m;
//! - **rope figures** (mode `rig`): mean and 95th percentile of the radial
//!   offset r, mean F_r and |F_z|, the range of the offload force, the RMS of
//!   the offload's departure from the required offload (the vertical force
//!   error), and the offload hysteresis: mean offload while the attachment
//!   moves down minus mean offload while it moves up (faster than
//!   [`HYSTERESIS_SPEED_MPS`]), N;
//! - the paper's **reward terms**, see [`super::reward`].

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::scenario::Scenario;
use crate::sim::{RunResult, StepRecord, Summary};
use crate::sweep::Metrics;

/// Vertical attachment speed above which a control step counts as moving up
/// or down for the hysteresis figure, m/s (*assumption*: well above the
/// noise of a standing robot, well below the bobbing of a walk).
pub const HYSTERESIS_SPEED_MPS: f64 = 0.01;

/// A reported figure: its name (with unit suffix), and what it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricSpec {
    /// Column / key name, unit in the name.
    pub name: &'static str,
    /// One line saying what it is.
    pub doc: &'static str,
    /// Whether a larger value is better (for the interpretation text):
    /// `Some(true)` better, `Some(false)` worse, `None` neither.
    pub higher_is_better: Option<bool>,
}

const fn m(name: &'static str, doc: &'static str, better: Option<bool>) -> MetricSpec {
    MetricSpec {
        name,
        doc,
        higher_is_better: better,
    }
}

/// The figures from the run's summary, in report order.
pub const SUMMARY_METRICS: &[MetricSpec] = &[
    m(
        "mean_power_w",
        "mean power r_Joint + r_Winding (paper's model)",
        Some(false),
    ),
    m(
        "mean_joint_power_w",
        "mean joint power r_Joint",
        Some(false),
    ),
    m(
        "mean_winding_power_w",
        "mean winding loss r_Winding",
        Some(false),
    ),
    m(
        "velocity_error_mean_mps",
        "planar velocity tracking error, mean",
        Some(false),
    ),
    m(
        "velocity_error_std_mps",
        "planar velocity tracking error, std",
        Some(false),
    ),
    m(
        "max_radial_offset_m",
        "largest radial offset r",
        Some(false),
    ),
    m(
        "max_radial_error_n",
        "largest horizontal rope force F_r",
        Some(false),
    ),
    m(
        "max_vertical_error_n",
        "largest |F_z| (tension minus vertical force)",
        Some(false),
    ),
    m("mean_offload_n", "mean offload force", None),
    m("min_offload_n", "smallest offload force", None),
    m("max_offload_n", "largest offload force", None),
    m(
        "required_offload_n",
        "offload that gives the target gravity",
        None,
    ),
    m(
        "effective_gravity_mps2",
        "mean ground load / rigged mass",
        None,
    ),
    m("target_gravity_mps2", "gravity the run stands for", None),
    m("rigged_mass_kg", "simulated robot mass", None),
    m("fell", "1 when the robot fell", Some(false)),
    m("duration_s", "simulated time", None),
];

/// The figures computed from the series, in report order.
pub const SERIES_METRICS: &[MetricSpec] = &[
    m("base_height_mean_m", "base height, mean", None),
    m("base_height_std_m", "base height, std", Some(false)),
    m("base_pitch_mean_rad", "base pitch, mean", None),
    m("base_pitch_std_rad", "base pitch, std", Some(false)),
    m("base_roll_mean_rad", "base roll, mean", None),
    m("base_roll_std_rad", "base roll, std", Some(false)),
    m("gait_frequency_hz", "touchdowns per second per foot", None),
    m("duty_factor", "fraction of time a foot is in contact", None),
    m(
        "foot_slip_mps",
        "mean horizontal foot speed in contact",
        Some(false),
    ),
    m("stance_width_m", "lateral spread of the feet", None),
    m("radial_offset_mean_m", "radial offset r, mean", Some(false)),
    m(
        "radial_offset_p95_m",
        "radial offset r, 95th percentile",
        Some(false),
    ),
    m(
        "radial_error_mean_n",
        "horizontal rope force F_r, mean",
        Some(false),
    ),
    m("vertical_error_mean_n", "|F_z|, mean", Some(false)),
    m(
        "offload_range_n",
        "largest minus smallest offload",
        Some(false),
    ),
    m(
        "offload_error_rms_n",
        "RMS of offload minus required offload",
        Some(false),
    ),
    m(
        "offload_hysteresis_n",
        "offload moving down minus moving up",
        Some(false),
    ),
];

/// Every metric name, in report order: summary, series, then reward terms.
pub fn metric_names() -> Vec<String> {
    all_specs().iter().map(|s| s.name.to_owned()).collect()
}

/// Every metric, in report order.
pub fn all_specs() -> Vec<MetricSpec> {
    SUMMARY_METRICS
        .iter()
        .chain(SERIES_METRICS)
        .chain(super::reward::REWARD_METRICS)
        .copied()
        .collect()
}

/// The spec of a metric by name.
pub fn spec(name: &str) -> Option<MetricSpec> {
    all_specs().into_iter().find(|s| s.name == name)
}

/// The summary's numeric fields by name (booleans as 0/1; absent or
/// non-numeric fields are left out).
pub fn summary_metrics(summary: &Summary) -> Metrics {
    let mut out = Metrics::new();
    let Ok(serde_json::Value::Object(map)) = serde_json::to_value(summary) else {
        return out;
    };
    for spec in SUMMARY_METRICS {
        match map.get(spec.name) {
            Some(serde_json::Value::Number(n)) => {
                if let Some(x) = n.as_f64() {
                    out.insert(spec.name.to_owned(), x);
                }
            }
            Some(serde_json::Value::Bool(b)) => {
                out.insert(spec.name.to_owned(), if *b { 1.0 } else { 0.0 });
            }
            _ => {}
        }
    }
    out
}

/// Forward kinematics of the foot points, for slip and stance width.
pub struct FootKinematics {
    model: robot::model::RobotModel,
    /// Per foot: link index and the foot point in the link frame.
    feet: Vec<(usize, Point3<f64>)>,
}

impl FootKinematics {
    /// The feet named `foot_names` of the scenario's robot model.
    pub fn new(scenario: &Scenario, foot_names: &[String]) -> Result<FootKinematics, String> {
        let (model, _) = crate::sim::build::robot_model(scenario).map_err(|e| e.to_string())?;
        let mut feet = Vec::with_capacity(foot_names.len());
        for name in foot_names {
            let index = model
                .link_index(name)
                .ok_or_else(|| format!("foot link `{name}` is not in the robot model"))?;
            let point = model.links[index]
                .collisions
                .first()
                .map(|c| Point3::from(c.link_from_shape.translation.vector))
                .unwrap_or_else(Point3::origin);
            feet.push((index, point));
        }
        Ok(FootKinematics { model, feet })
    }

    /// Foot points in the world frame at one control step.
    pub fn feet_world_m(&self, record: &StepRecord) -> Option<Vec<Point3<f64>>> {
        let base_from_link = self.model.link_poses(&record.q_rad).ok()?;
        let world_from_base = world_from_base(record);
        Some(
            self.feet
                .iter()
                .map(|(link, point)| world_from_base * base_from_link[*link] * point)
                .collect(),
        )
    }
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

/// Every metric of a run: the summary's, the series', and the reward terms.
/// A figure that the run cannot give (rope figures in mode `ideal`, foot
/// figures without a series) is NaN.
pub fn run_metrics(scenario: &Scenario, result: &RunResult) -> Metrics {
    let mut out = summary_metrics(&result.summary);
    for spec in SERIES_METRICS {
        out.insert(spec.name.to_owned(), f64::NAN);
    }
    let series = &result.series;
    let set = |out: &mut Metrics, name: &str, value: f64| {
        out.insert(name.to_owned(), value);
    };
    if !series.is_empty() {
        let (h, hs) = mean_std(series.iter().map(|r| r.base_position_m[2]));
        let (p, ps) = mean_std(series.iter().map(|r| r.base_rpy_rad[1]));
        let (ro, ros) = mean_std(series.iter().map(|r| r.base_rpy_rad[0]));
        for (name, v) in [
            ("base_height_mean_m", h),
            ("base_height_std_m", hs),
            ("base_pitch_mean_rad", p),
            ("base_pitch_std_rad", ps),
            ("base_roll_mean_rad", ro),
            ("base_roll_std_rad", ros),
        ] {
            set(&mut out, name, v);
        }
        let step_dt_s = scenario.control_dt_s();
        let contacts: Vec<Vec<bool>> = series.iter().map(|r| r.foot_contacts.clone()).collect();
        let (freq, duty) = gait_figures(&contacts, step_dt_s);
        set(&mut out, "gait_frequency_hz", freq);
        set(&mut out, "duty_factor", duty);

        if let Ok(kin) = FootKinematics::new(scenario, &result.foot_names) {
            let feet: Vec<Option<Vec<Point3<f64>>>> =
                series.iter().map(|r| kin.feet_world_m(r)).collect();
            let (slip, width) = foot_figures(series, &feet);
            set(&mut out, "foot_slip_mps", slip);
            set(&mut out, "stance_width_m", width);
        }

        let rig: Vec<_> = series.iter().filter_map(|r| r.rig.as_ref()).collect();
        if !rig.is_empty() {
            let r: Vec<f64> = rig.iter().map(|s| s.output.radial_offset_m).collect();
            set(
                &mut out,
                "radial_offset_mean_m",
                mean_std(r.iter().copied()).0,
            );
            set(&mut out, "radial_offset_p95_m", quantile(r, 0.95));
            set(
                &mut out,
                "radial_error_mean_n",
                mean_std(rig.iter().map(|s| s.output.radial_error_n.abs())).0,
            );
            set(
                &mut out,
                "vertical_error_mean_n",
                mean_std(rig.iter().map(|s| s.output.vertical_error_n.abs())).0,
            );
            let (lo, hi) = rig
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
                    (lo.min(s.offload_n()), hi.max(s.offload_n()))
                });
            set(&mut out, "offload_range_n", hi - lo);
            let required = result.summary.required_offload_n;
            let (mse, _) = mean_std(rig.iter().map(|s| (s.offload_n() - required).powi(2)));
            set(&mut out, "offload_error_rms_n", mse.sqrt());
            set(
                &mut out,
                "offload_hysteresis_n",
                offload_hysteresis_n(series),
            );
        }
    }
    out.extend(super::reward::reward_sums(scenario, result));
    out
}

/// Mean horizontal foot speed in contact and mean lateral foot spread.
fn foot_figures(series: &[StepRecord], feet: &[Option<Vec<Point3<f64>>>]) -> (f64, f64) {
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

/// `b − a` for every metric both have; NaN where either is NaN.
pub fn difference(a: &Metrics, b: &Metrics) -> Metrics {
    let mut out = BTreeMap::new();
    for (k, va) in a {
        if let Some(vb) = b.get(k) {
            out.insert(k.clone(), vb - va);
        }
    }
    out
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
