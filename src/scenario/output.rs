//! `[output]`: where a run writes its files and which ones.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::validate::Checker;

/// `[output]`: the run's output folder and files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputParams {
    /// Output folder, relative to the current folder (not to the scenario
    /// file). Default `runs/<scenario name>`. `run --out DIR` replaces it.
    pub dir: PathBuf,
    /// Write the rerun recording `recording.rrd`. Default true;
    /// `run --no-record` turns it off.
    pub record: bool,
    /// Write `timeseries.csv`. Default true.
    pub timeseries: bool,
    /// Rate of the rows of `timeseries.csv` and of the recording's plots, Hz.
    /// Range (0, 1 / `sim.dt_s`], and 1 / (rate · `sim.dt_s`) a whole
    /// number (a sample every that many physics steps). Default: the physics
    /// rate divided by the largest whole number that keeps it at or above
    /// [`MIN_DEFAULT_SAMPLE_RATE_HZ`] (250 Hz at the default 2 ms step), so
    /// that the rope tension's content is resolved (docs/recording.md, "Sample
    /// rate").
    pub sample_rate_hz: Option<f64>,
    /// Control steps the recorder buffers before it hands them to rerun's
    /// encoder threads, count (`record::RecorderParams::flush_every_steps`).
    /// Default 1000 (20 s at a 50 Hz control rate, so a 15 s run is sent
    /// once, at the end): rerun's cost per chunk dominates smaller batches
    /// (measured in release: 24.5 % recording overhead at 100 against 16–18 %
    /// at 1000, docs/recording.md, "Performance"); smaller batches hold less
    /// memory in a long run. Range [1, 100000].
    pub recording_batch_steps: u32,
}

/// Default of `output.recording_batch_steps`.
pub const DEFAULT_RECORDING_BATCH_STEPS: u32 = 1000;

/// The default sample rate is the lowest rate that divides the physics rate
/// and is at least this, Hz: four samples per period of the fastest content of
/// the rope tension that docs/recording.md reports (50 Hz), so 200 Hz.
pub const MIN_DEFAULT_SAMPLE_RATE_HZ: f64 = 200.0;

/// Physics steps per sample for `sample_rate_hz` (None: the default) at the
/// physics step `dt_s`; None when the rate is out of range or not a whole
/// number of steps.
pub fn steps_per_sample(sample_rate_hz: Option<f64>, dt_s: f64) -> Option<u64> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return None;
    }
    match sample_rate_hz {
        None => Some(
            ((1.0 / (MIN_DEFAULT_SAMPLE_RATE_HZ * dt_s)) + 1e-9)
                .floor()
                .max(1.0) as u64,
        ),
        Some(rate_hz) => {
            if !(rate_hz.is_finite() && rate_hz > 0.0) {
                return None;
            }
            let steps = 1.0 / (rate_hz * dt_s);
            let whole = steps.round();
            (whole >= 1.0 && (steps - whole).abs() <= 1e-6 * whole).then_some(whole as u64)
        }
    }
}

impl Default for OutputParams {
    fn default() -> Self {
        OutputParams {
            dir: PathBuf::new(),
            record: true,
            timeseries: true,
            sample_rate_hz: None,
            recording_batch_steps: DEFAULT_RECORDING_BATCH_STEPS,
        }
    }
}

impl OutputParams {
    /// Fill in the default folder `runs/<name>` when none is given.
    pub(crate) fn resolve(&mut self, scenario_name: &str) {
        if self.dir.as_os_str().is_empty() {
            self.dir = PathBuf::from("runs").join(scenario_name);
        }
    }

    pub(crate) fn check(&self, c: &mut Checker, dt_s: f64) {
        c.closed_int(
            "output.recording_batch_steps",
            u64::from(self.recording_batch_steps),
            1,
            100_000,
            "",
        );
        let Some(rate_hz) = self.sample_rate_hz else {
            return;
        };
        let physics_rate_hz = 1.0 / dt_s;
        c.open_closed("output.sample_rate_hz", rate_hz, 0.0, physics_rate_hz, "Hz");
        // Only meaningful once both the rate and the step are in range; an
        // out-of-range step is reported by `[sim]` alone.
        let dt_valid = robot::WorldParams::DT_S.contains(dt_s);
        if rate_hz > 0.0
            && rate_hz <= physics_rate_hz * (1.0 + 1e-9)
            && dt_valid
            && steps_per_sample(Some(rate_hz), dt_s).is_none()
        {
            c.push(
                "output.sample_rate_hz",
                format!(
                    "value {rate_hz} Hz is not a whole number of physics steps of sim.dt_s = \
                     {dt_s} s (1 / (rate · dt) = {}); choose the physics rate {physics_rate_hz} Hz \
                     divided by a whole number",
                    1.0 / (rate_hz * dt_s)
                ),
            );
        }
    }
}
