//! The active offload's load cell: an inline force sensor in the rope
//! (ARGOS "uses an inline load cell", NASA, 2013), at the winch (default:
//! the loop holds the tension before the guide, whose friction stays outside
//! it as in the passive rig) or at the attachment (the loop holds the tension
//! the robot feels, the guide's friction inside it: the steady friction is
//! removed, but the friction's flip at each reversal of the rope acts as a
//! relay in the loop, and the integral hunts around it; `rig::tension_control`
//! and docs/rig-models.md).
//!
//! Measurement (see [`measure_n`] and [`low_pass_step_n`]): per controller
//! sample `y_raw = T + b + σ n`, `n ~ N(0, 1)`, then a first-order low-pass
//! filter `y ← y + (1 − e^(−2π f_c T_s)) (y_raw − y)` at the sample period
//! `T_s`.

use crate::error::{RigError, check_positive, check_range};
use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Stream of the run's seeded generator that the load cell's noise draws from
/// (ChaCha8 stream id; the operator's push noise is stream 1).
pub const LOAD_CELL_NOISE_STREAM: u64 = 2;

/// Where the load cell sits in the rope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LoadCellPosition {
    /// At the winch, before the guide: the loop holds the winch-side tension.
    #[default]
    Winch,
    /// Inline at the robot's attachment, after the guide: the loop holds the
    /// robot-side tension.
    Attachment,
}

/// Parameters of the load cell (`[rig.load_cell]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadCellParams {
    /// Where the load cell sits: `"winch"` (default, before the guide) or
    /// `"attachment"` (inline at the robot, after the guide; ARGOS's place,
    /// but ARGOS has no PTFE guide). A design choice, not an imperfection.
    pub position: LoadCellPosition,
    /// Standard deviation of the white noise per sample, N. Default 0.2 N
    /// (*estimate*: 0.05 % of a 500 N cell's span, amplified, per 1 kHz
    /// sample). Range [0, 100]. Switch: `switches.load_cell_noise`.
    pub noise_std_n: f64,
    /// Constant offset of the reading (zero drift, a tare error), N.
    /// Default 0.5 N (*estimate*: 0.1 % of a 500 N span). Range [−100, 100].
    /// Switch: `switches.load_cell_offset`.
    pub offset_n: f64,
    /// Corner frequency of the first-order low-pass filter, Hz. Default
    /// 200 Hz (*estimate*: an anti-noise filter well above the tension loop's
    /// bandwidth). Range (0, 1e5]. Switch: `switches.load_cell_filter`.
    pub filter_cutoff_hz: f64,
}

impl Default for LoadCellParams {
    fn default() -> Self {
        Self {
            position: LoadCellPosition::Winch,
            noise_std_n: 0.2,
            offset_n: 0.5,
            filter_cutoff_hz: 200.0,
        }
    }
}

impl LoadCellParams {
    /// Check every field's range.
    pub fn validate(&self) -> Result<(), RigError> {
        check_range("load_cell.noise_std_n", self.noise_std_n, 0.0, 100.0)?;
        check_range("load_cell.offset_n", self.offset_n, -100.0, 100.0)?;
        check_positive("load_cell.filter_cutoff_hz", self.filter_cutoff_hz, 1.0e5)?;
        Ok(())
    }
}

/// The raw reading of a load cell under tension `tension_n`, N:
/// `T + offset + noise` (`noise` one draw of σ N(0, 1)).
pub fn measure_n(tension_n: f64, offset_n: f64, noise_n: f64) -> f64 {
    tension_n + offset_n + noise_n
}

/// One sample of a first-order low-pass filter of corner `cutoff_hz` at the
/// sample period `period_s` (the exact discretisation of `ẏ = 2π f_c (u − y)`
/// for `u` held over the period): `y + (1 − e^(−2π f_c T_s)) (u − y)`.
pub fn low_pass_step_n(filtered_n: f64, raw_n: f64, cutoff_hz: f64, period_s: f64) -> f64 {
    let alpha = 1.0 - (-std::f64::consts::TAU * cutoff_hz * period_s).exp();
    filtered_n + alpha * (raw_n - filtered_n)
}

/// The load cell as the rig uses it: its parameters with the switches
/// applied, and its state.
#[derive(Debug, Clone)]
pub struct LoadCell {
    noise_std_n: f64,
    offset_n: f64,
    /// `None`: no filter.
    cutoff_hz: Option<f64>,
    /// The filter's output, N (`None` before the first sample).
    filtered_n: Option<f64>,
    rng: ChaCha8Rng,
}

impl LoadCell {
    /// A load cell with each imperfection present when its switch is on;
    /// the noise drawn from `seed` (the scenario's `sim.seed`), stream
    /// [`LOAD_CELL_NOISE_STREAM`].
    pub fn new(
        params: &LoadCellParams,
        noise_on: bool,
        offset_on: bool,
        filter_on: bool,
        seed: u64,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(LOAD_CELL_NOISE_STREAM);
        LoadCell {
            noise_std_n: if noise_on { params.noise_std_n } else { 0.0 },
            offset_n: if offset_on { params.offset_n } else { 0.0 },
            cutoff_hz: filter_on.then_some(params.filter_cutoff_hz),
            filtered_n: None,
            rng,
        }
    }

    /// One sample of the tension `tension_n` at the sample period `period_s`:
    /// the filtered reading, N. The filter starts at the first reading.
    pub fn sample(&mut self, tension_n: f64, period_s: f64) -> f64 {
        let noise_n = if self.noise_std_n > 0.0 {
            let n: f64 = self.rng.sample(StandardNormal);
            self.noise_std_n * n
        } else {
            0.0
        };
        let raw_n = measure_n(tension_n, self.offset_n, noise_n);
        let y = match (self.cutoff_hz, self.filtered_n) {
            (Some(fc), Some(y)) => low_pass_step_n(y, raw_n, fc, period_s),
            _ => raw_n,
        };
        self.filtered_n = Some(y);
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn offset_noise_and_filter_each_behind_its_switch() {
        let p = LoadCellParams::default();
        p.validate().expect("defaults valid");
        let mut exact = LoadCell::new(&p, false, false, false, 1);
        assert_eq!(exact.sample(100.0, 1e-3), 100.0);
        assert_eq!(exact.sample(50.0, 1e-3), 50.0);
        let mut offset = LoadCell::new(&p, false, true, false, 1);
        assert_eq!(offset.sample(100.0, 1e-3), 100.5);
        // the noise: zero mean, σ per sample, the same for the same seed
        let draws = |seed| {
            let mut c = LoadCell::new(&p, true, false, false, seed);
            (0..20_000)
                .map(|_| c.sample(0.0, 1e-3))
                .collect::<Vec<f64>>()
        };
        let a = draws(3);
        assert_eq!(a, draws(3));
        assert_ne!(a, draws(4));
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        let std = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        assert!(mean.abs() < 4.0 * 0.2 / (a.len() as f64).sqrt(), "{mean}");
        assert!((std - 0.2).abs() < 0.01, "{std}");
        // the filter: a step reaches 1 − 1/e after one time constant
        let mut filtered = LoadCell::new(&p, false, false, true, 1);
        filtered.sample(0.0, 1e-3);
        let tau_s = 1.0 / (std::f64::consts::TAU * 200.0);
        let mut y = 0.0;
        for _ in 0..10 {
            y = filtered.sample(1.0, tau_s / 10.0);
        }
        assert_relative_eq!(y, 1.0 - (-1.0f64).exp(), epsilon = 1e-12);
    }
}
