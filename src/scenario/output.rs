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
    /// Write one CSV row every this many control steps. Default 1 (every
    /// control step); allowed range [1, 10000].
    pub csv_every_n_control_steps: u64,
}

impl Default for OutputParams {
    fn default() -> Self {
        OutputParams {
            dir: PathBuf::new(),
            record: true,
            timeseries: true,
            csv_every_n_control_steps: 1,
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

    pub(crate) fn check(&self, c: &mut Checker) {
        c.closed_int(
            "output.csv_every_n_control_steps",
            self.csv_every_n_control_steps,
            1,
            10_000,
            "",
        );
    }
}
