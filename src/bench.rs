//! Timing the coupled simulation, with and without recording (the library
//! behind `offload-twin bench`).
//!
//! The scenario runs in this process on one thread, without output and
//! recording into a temporary `.rrd` file (no CSV in either, so that the
//! recording's cost is measured alone). One untimed warm-up run comes first
//! (page faults, caches, the allocator's first growth), then `repeat` timed
//! pairs, plain and recorded alternating so that a slow patch of a noisy
//! machine hits both. Each kind reports the median of its repeats, with the
//! fastest and slowest: physics steps per wall-clock second and the real-time
//! factor (simulated / wall time), end to end: building the simulation,
//! stepping, and writing and closing the recording, which is where a short
//! run's recording is encoded and written (the recorder sends its buffers
//! every 1000 control steps, 20 s, and at the end). The stepping loop's own
//! figure (`summary.json`'s) is kept beside it. The recording overhead is
//! 1 − rtf_recorded / rtf_plain of the end-to-end medians. rerun encodes and
//! writes on its own threads, so on a machine with a free core part of the
//! recording's cost overlaps the loop. A run that blows up is timed up to the
//! blow-up and says so. A benchmark, not a test: nothing here asserts a speed.

use std::path::PathBuf;

use serde::Serialize;
use thiserror::Error;

use crate::scenario::Scenario;
use crate::sim::metrics::WallTimeSplit;
use crate::sim::{self, RecordTarget, RunOptions, SimError, Summary};

/// Errors of a benchmark.
#[derive(Debug, Error)]
pub enum BenchError {
    /// `repeat` must be at least 1.
    #[error("repeat = {repeat} is out of range: at least 1 timed run of each kind")]
    Repeat {
        /// The value given.
        repeat: u32,
    },
    /// A run failed (a blow-up is timed up to the blow-up, not an error).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The temporary folder for the recording could not be made.
    #[error("cannot create {path}: {source}")]
    Io {
        /// The folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// The repeats of one kind of run.
#[derive(Debug, Clone, Serialize)]
pub struct BenchStats {
    /// Physics steps per wall-clock second, end to end (building the simulation,
    /// stepping, writing and closing the recording), median of the repeats.
    pub steps_per_s: f64,
    /// Simulated seconds per wall-clock second, end to end, median of the repeats.
    pub real_time_factor: f64,
    /// Slowest and fastest end-to-end real-time factor of the repeats.
    pub real_time_factor_range: [f64; 2],
    /// Simulated seconds per wall-clock second of the stepping loop alone (the
    /// run's `summary.json` figure: no set-up, no closing of the recording), median.
    pub loop_real_time_factor: f64,
    /// Simulated time per run, s.
    pub simulated_s: f64,
    /// Share of the repeats' total wall-clock time spent in the robot's engine, the rig,
    /// the controller and everything else (sums to 1).
    pub time_fractions: WallTimeSplit,
    /// Every repeat, in the order run.
    pub runs: Vec<BenchRun>,
    /// Set when the runs stopped early.
    pub blow_up: Option<String>,
}

impl BenchStats {
    /// The medians, range and time split of `runs`.
    pub fn from_runs(runs: Vec<BenchRun>) -> BenchStats {
        let median = |f: fn(&BenchRun) -> f64| {
            let mut v: Vec<f64> = runs.iter().map(f).collect();
            v.sort_by(f64::total_cmp);
            let n = v.len();
            if n % 2 == 1 {
                v[n / 2]
            } else {
                0.5 * (v[n / 2 - 1] + v[n / 2])
            }
        };
        let rtf: Vec<f64> = runs.iter().map(|r| r.real_time_factor).collect();
        let mut sum = WallTimeSplit::default();
        for r in &runs {
            sum.physics_s += r.wall_time_split_s.physics_s;
            sum.rig_s += r.wall_time_split_s.rig_s;
            sum.controller_s += r.wall_time_split_s.controller_s;
            sum.other_s += r.wall_time_split_s.other_s;
        }
        let total = sum.physics_s + sum.rig_s + sum.controller_s + sum.other_s;
        let share = |x: f64| if total > 0.0 { x / total } else { 0.0 };
        BenchStats {
            time_fractions: WallTimeSplit {
                physics_s: share(sum.physics_s),
                rig_s: share(sum.rig_s),
                controller_s: share(sum.controller_s),
                other_s: share(sum.other_s),
            },
            steps_per_s: median(|r| r.steps_per_s),
            real_time_factor: median(|r| r.real_time_factor),
            loop_real_time_factor: median(|r| r.loop_real_time_factor),
            real_time_factor_range: [
                rtf.iter().copied().fold(f64::INFINITY, f64::min),
                rtf.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ],
            simulated_s: runs.first().map_or(0.0, |r| r.simulated_s),
            blow_up: runs.iter().find_map(|r| r.blow_up.clone()),
            runs,
        }
    }
}

/// One timed run.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRun {
    /// Physics steps per wall-clock second, end to end.
    pub steps_per_s: f64,
    /// Simulated seconds per wall-clock second, end to end.
    pub real_time_factor: f64,
    /// Simulated seconds per wall-clock second of the stepping loop alone.
    pub loop_real_time_factor: f64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall-clock time of the whole run, s: building the simulation, stepping,
    /// and writing and closing the recording.
    pub wall_s: f64,
    /// Wall-clock time of the stepping loop, s.
    pub loop_wall_s: f64,
    /// Where that time went, s.
    pub wall_time_split_s: WallTimeSplit,
    /// Set when the run stopped early.
    pub blow_up: Option<String>,
}

/// The benchmark's result.
#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    /// Scenario name.
    pub scenario: String,
    /// Controller.
    pub controller: String,
    /// Physics step, s.
    pub dt_s: f64,
    /// The robot's engine: `reduced`, `impulse` or `multibody` (`sim.articulation`).
    pub articulation: String,
    /// rapier substeps per physics step (rapier's engines only; ignored by
    /// `reduced`).
    pub solver_substeps: usize,
    /// Timed runs of each kind.
    pub repeat: u32,
    /// Without recording.
    pub plain: BenchStats,
    /// With recording to a file.
    pub recorded: BenchStats,
    /// 1 − rtf_recorded / rtf_plain, of the medians.
    pub recording_overhead: f64,
}

fn timed(scenario: &Scenario, opts: &RunOptions) -> Result<(Summary, BenchRun), SimError> {
    let start = std::time::Instant::now();
    let outcome = sim::run_scenario(scenario, opts);
    let wall_s = start.elapsed().as_secs_f64();
    let summary = match outcome {
        Ok(result) => result.summary,
        Err(SimError::BlowUp {
            partial: Some(partial),
            ..
        }) => partial.summary,
        Err(e) => return Err(e),
    };
    let per_s = |x: f64| if wall_s > 0.0 { x / wall_s } else { 0.0 };
    let run = BenchRun {
        steps_per_s: per_s(summary.physics_steps as f64),
        real_time_factor: per_s(summary.duration_s),
        loop_real_time_factor: summary.real_time_factor,
        simulated_s: summary.duration_s,
        wall_s,
        loop_wall_s: summary.wall_time_s,
        wall_time_split_s: summary.wall_time_split_s,
        blow_up: summary
            .blow_up
            .as_ref()
            .map(|b| format!("t = {:.4} s: {}", b.t_s, b.cause)),
    };
    Ok((summary, run))
}

/// Run the benchmark of `scenario`: one untimed warm-up, then `repeat`
/// timed pairs (plain, recorded), each `duration_s` simulated seconds
/// (default the scenario's `sim.duration_s`).
pub fn bench(
    scenario: &Scenario,
    duration_s: Option<f64>,
    repeat: u32,
) -> Result<BenchResult, BenchError> {
    if repeat == 0 {
        return Err(BenchError::Repeat { repeat });
    }
    let base = RunOptions {
        duration_s,
        keep_series: false,
        ..RunOptions::default()
    };
    // warm-up: untimed, at most 2 simulated seconds
    let warm_up = RunOptions {
        duration_s: Some(duration_s.unwrap_or(scenario.sim.duration_s).min(WARM_UP_S)),
        ..base.clone()
    };
    let (summary, _) = timed(scenario, &warm_up)?;
    let dir = std::env::temp_dir().join(format!("offload-twin-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|source| BenchError::Io {
        path: dir.clone(),
        source,
    })?;
    let path = dir.join(sim::RECORDING_FILE);
    let recorded_opts = RunOptions {
        record: RecordTarget::File {
            path: path.clone(),
            prefix: "bench".into(),
        },
        ..base.clone()
    };
    let mut plain = Vec::new();
    let mut recorded = Vec::new();
    let mut outcome = Ok(());
    for _ in 0..repeat {
        match timed(scenario, &base) {
            Ok((_, run)) => plain.push(run),
            Err(e) => {
                outcome = Err(e);
                break;
            }
        }
        match timed(scenario, &recorded_opts) {
            Ok((_, run)) => recorded.push(run),
            Err(e) => {
                outcome = Err(e);
                break;
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    outcome?;
    let plain = BenchStats::from_runs(plain);
    let recorded = BenchStats::from_runs(recorded);
    Ok(BenchResult {
        scenario: scenario.name.clone(),
        controller: summary.controller,
        dt_s: scenario.sim.dt_s,
        articulation: scenario.sim.articulation.name().to_owned(),
        solver_substeps: scenario.sim.solver_substeps,
        repeat,
        recording_overhead: 1.0 - recorded.real_time_factor / plain.real_time_factor,
        plain,
        recorded,
    })
}

/// The scenario-file spelling of an articulation.
/// Simulated seconds of the untimed warm-up run (at most the run's own length).
const WARM_UP_S: f64 = 2.0;
