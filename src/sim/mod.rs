//! The coupled rig + robot simulation: one scenario in, a summary, a
//! per-control-step time series and (optionally) a recording out.
//!
//! - [`build`] turns a [`Scenario`] into the simulated robot model, the
//!   robot's world (the engine of `sim.articulation`, by default the reduced
//!   one), the controller, the closed-loop runner and (mode `rig`) the rig;
//! - [`coupled`] is the coupled step: the robot's closed loop
//!   ([`robot::control::runner::ClosedLoop`]) with the coupling object
//!   [`RigCoupling`] called around every physics step (the rig's force
//!   applied at the attachment point before it, the ground load sampled
//!   after it), and blow-up detection;
//! - [`switches`] applies the two rig switches that need the robot
//!   (`spring_shortfall`, `legs_feel_earth_gravity`);
//! - [`metrics`] reduces a run to its [`Summary`];
//! - [`output`] writes `summary.json` and `timeseries.csv`.
//!
//! [`run_scenario`] is the entry point that `run`, `bench`, `gap` and
//! `sweep` share; its [`RunResult`] holds everything the figures
//! ([`crate::figures`]) are computed from. The integration scheme, the effective-gravity definition
//! and the blow-up rules are in `docs/simulation.md`.

pub mod build;
pub mod coupled;
pub mod metrics;
pub mod output;
mod recording;
pub mod sampling;
pub mod switches;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use nalgebra::Point3;
use robot::model::RobotModel;

use thiserror::Error;

use crate::record::RecordError;
use crate::scenario::Scenario;

pub use build::{BuiltSim, build_sim};
pub use coupled::{BlowUpCause, BlowUpLimits, CoupledSim, RigCoupling, RigSample, StepRecord};
pub use metrics::{Summary, WinchSummary};

/// Name of the summary file a run writes into its output folder.
pub const SUMMARY_FILE: &str = "summary.json";
/// Name of the run's timing file (steps per second, real-time factor, wall
/// time and its split): kept apart so that `summary.json` is reproducible.
pub const TIMING_FILE: &str = "timing.json";
/// Name of the time-series file a run writes into its output folder.
pub const TIMESERIES_FILE: &str = "timeseries.csv";
/// Name of the recording a run writes into its output folder.
pub const RECORDING_FILE: &str = "recording.rrd";

/// Errors of a simulation run.
#[derive(Debug, Error)]
pub enum SimError {
    /// The scenario asks for something the robot or the library cannot
    /// provide (an unknown link, a controller not available).
    #[error("scenario field `{field}`: {message}")]
    Build {
        /// Dotted scenario field.
        field: String,
        /// What is wrong, with the value and what is allowed.
        message: String,
    },
    /// The robot model rejected a modification.
    #[error("robot model: {0}")]
    Model(#[from] robot::model::ModelError),
    /// The physics world could not be built.
    #[error("robot world: {0}")]
    World(robot::WorldError),
    /// The controller could not be built or failed.
    #[error("controller: {0}")]
    Control(robot::control::ControlError),
    /// The closed loop could not be built.
    #[error("closed loop: {0}")]
    Runner(robot::control::runner::RunnerError),
    /// The rig could not be built.
    #[error("rig: {0}")]
    Rig(rig::RigError),
    /// The recording failed.
    #[error("recording: {0}")]
    Record(#[from] RecordError),
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The simulation became unstable or left its physical domain. Everything
    /// written up to `t_s` is kept (CSV rows, the recording, a summary with
    /// the cause); `partial` holds the run up to that moment when the run
    /// got that far.
    #[error("simulation stopped at t = {t_s:.4} s: {cause}")]
    BlowUp {
        /// Simulation time of the step where it was detected, s.
        t_s: f64,
        /// What happened.
        cause: BlowUpCause,
        /// The run up to the blow-up (summary and series).
        partial: Option<Box<RunResult>>,
    },
}

impl SimError {
    /// Whether the error is the user's input (exit code 2) rather than a run
    /// that failed (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            SimError::Build { .. } | SimError::Model(_) | SimError::Rig(_)
        ) || matches!(self, SimError::Control(e) if !matches!(e, robot::control::ControlError::NonFinite { .. }))
            || matches!(self, SimError::World(e) if !matches!(e, robot::WorldError::Unstable { .. }))
    }
}

/// Where a run's recording goes.
#[derive(Clone, Default)]
pub enum RecordTarget {
    /// No recording.
    #[default]
    None,
    /// A new file with this run alone under `prefix` (e.g. `DIR/recording.rrd`).
    File {
        /// The `.rrd` file.
        path: PathBuf,
        /// Entity-path prefix of the run, e.g. `"rig"`.
        prefix: String,
    },
    /// An existing stream (e.g. from [`crate::record::open_stream`]) shared
    /// with other runs; this run is logged under `prefix`.
    Stream {
        /// The stream.
        stream: rerun::RecordingStream,
        /// Entity-path prefix of the run, unique within the stream.
        prefix: String,
    },
}

/// How to run a scenario.
#[derive(Clone)]
pub struct RunOptions {
    /// Folder for `summary.json` and `timeseries.csv` (created if missing);
    /// `None` writes nothing.
    pub out_dir: Option<PathBuf>,
    /// The recording.
    pub record: RecordTarget,
    /// Run length, s, instead of the scenario's `sim.duration_s`.
    pub duration_s: Option<f64>,
    /// Blow-up thresholds.
    pub limits: BlowUpLimits,
    /// Keep the per-control-step series in [`RunResult::series`] (default
    /// true; a benchmark turns it off).
    pub keep_series: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            out_dir: None,
            record: RecordTarget::None,
            duration_s: None,
            limits: BlowUpLimits::default(),
            keep_series: true,
        }
    }
}

impl RunOptions {
    /// Write `summary.json`, `timeseries.csv` and `recording.rrd` (prefix
    /// `"run"`) into `dir`.
    pub fn to_dir(dir: &Path, record: bool) -> RunOptions {
        RunOptions {
            out_dir: Some(dir.to_owned()),
            record: if record {
                RecordTarget::File {
                    path: dir.join(RECORDING_FILE),
                    prefix: "run".to_owned(),
                }
            } else {
                RecordTarget::None
            },
            ..RunOptions::default()
        }
    }
}

/// A foot as the figures read it: its link in [`RunResult::model`] and the
/// foot point on it (the centre of the link's first collision shape, the
/// link origin without one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foot {
    /// Link index in [`RunResult::model`].
    pub link: usize,
    /// Foot point in the link frame, m.
    pub point_in_link_m: Point3<f64>,
}

/// The outcome of a run: what its figures ([`crate::figures`]) are computed
/// from, with nothing to rebuild from files.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The summary (also written as `summary.json`).
    pub summary: Summary,
    /// Joint names, model order (the columns of `q_rad`, `qd_radps`, `tau_nm`).
    pub joint_names: Vec<String>,
    /// Foot link names, in the order of `foot_contacts`.
    pub foot_names: Vec<String>,
    /// The robot model as simulated (as the scenario modified it, before
    /// fixed joints are merged): forward kinematics and joint limits.
    pub model: Arc<RobotModel>,
    /// The feet, in the order of `foot_contacts`.
    pub feet: Vec<Foot>,
    /// One record per control step (empty when `keep_series` is off).
    pub series: Vec<StepRecord>,
    /// What building the run did: URDF repairs, the feet found, warnings.
    pub notes: Vec<String>,
    /// One record per sample at `output.sample_rate_hz`, the rows of
    /// `timeseries.csv` (see [`sampling`]; empty when `keep_series` is off).
    pub samples: Vec<StepRecord>,
}

/// Run `scenario` as `opts` says: build it, step it for its duration, write
/// the outputs as it goes. Same scenario and seed give the same numbers
/// (except the timing fields `steps_per_s` and `real_time_factor`).
///
/// A blow-up returns [`SimError::BlowUp`] after the rows so far, the
/// recording and a summary with the cause have been written.
pub fn run_scenario(scenario: &Scenario, opts: &RunOptions) -> Result<RunResult, SimError> {
    let duration_s = opts.duration_s.unwrap_or(scenario.sim.duration_s);
    let max_s = crate::scenario::sim::MAX_DURATION_S;
    if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= max_s) {
        return Err(SimError::Build {
            field: if opts.duration_s.is_some() {
                "--duration-s".into()
            } else {
                "sim.duration_s".into()
            },
            message: format!("value {duration_s} is out of range; allowed range (0, {max_s}] s"),
        });
    }
    let built = build_sim(scenario)?;
    let model = Arc::clone(&built.model);
    let notes = built.notes.clone();
    let mut sim = CoupledSim::new(built, opts.limits)?;
    let joint_names = sim.joint_names();
    let foot_names = sim.foot_names();
    let feet = feet_of(&model, &foot_names)?;

    let every_steps =
        crate::scenario::output::steps_per_sample(scenario.output.sample_rate_hz, sim.dt_s())
            .ok_or_else(|| SimError::Build {
                field: "output.sample_rate_hz".into(),
                message: format!(
                    "{:?} Hz is not the physics rate {} Hz divided by a whole number",
                    scenario.output.sample_rate_hz,
                    1.0 / sim.dt_s()
                ),
            })?;
    // nobody reads the samples of a run without outputs (a benchmark's plain run)
    let sampled = opts.keep_series
        || opts.out_dir.is_some() && scenario.output.timeseries
        || !matches!(opts.record, RecordTarget::None);
    sim.set_sample_every(if sampled { every_steps } else { 0 });
    let mut csv = match &opts.out_dir {
        Some(dir) if scenario.output.timeseries => {
            std::fs::create_dir_all(dir).map_err(|source| SimError::Io {
                path: dir.clone(),
                source,
            })?;
            Some(output::TimeseriesWriter::create(
                &dir.join(TIMESERIES_FILE),
                &joint_names,
                &foot_names,
            )?)
        }
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|source| SimError::Io {
                path: dir.clone(),
                source,
            })?;
            None
        }
        None => None,
    };
    let mut recorder = recording::SimRecorder::open(
        &opts.record,
        &sim,
        duration_s,
        scenario.output.recording_batch_steps as usize,
    )?;

    let control_dt_s = sim.control_period_s();
    let control_steps = ((duration_s / control_dt_s) - 1e-9).ceil().max(1.0) as u64;
    let mut accumulator = metrics::SummaryAccumulator::new(scenario, &sim);
    let mut series = Vec::new();
    let mut samples = Vec::new();
    let start = Instant::now();
    let mut failure = None;
    for _ in 0..control_steps {
        let t_s = sim.time_s();
        let command = scenario.command.at(t_s);
        let stepped = sim.step_control(&command);
        // the samples of this control period, also those before a blow-up
        for sample in sim.drain_samples() {
            if let Some(csv) = csv.as_mut() {
                csv.write(&sample)?;
            }
            if let Some(recorder) = recorder.as_mut() {
                recorder.log_sample(&sample)?;
            }
            if opts.keep_series {
                samples.push(sample);
            }
        }
        if let Some(csv) = csv.as_mut() {
            csv.flush()?;
        }
        match stepped {
            Ok(record) => {
                accumulator.push(&record, &command);
                if let Some(recorder) = recorder.as_mut() {
                    recorder.log_step(&sim, &record)?;
                }
                if opts.keep_series {
                    series.push(record);
                }
            }
            Err(SimError::BlowUp { t_s, cause, .. }) => {
                failure = Some((t_s, cause));
                break;
            }
            Err(other) => {
                if let Some(recorder) = recorder.take() {
                    recorder.finish()?;
                }
                return Err(other);
            }
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let mut summary = accumulator.finish(&sim, wall_s);
    if let Some((t_s, cause)) = &failure {
        summary.blow_up = Some(metrics::BlowUpSummary {
            t_s: *t_s,
            cause: cause.to_string(),
        });
        if let Some(recorder) = recorder.as_mut() {
            recorder.log_blow_up(*t_s, &cause.to_string())?;
        }
    }
    if let Some(recorder) = recorder.take() {
        recorder.finish()?;
    }
    if let Some(csv) = csv.as_mut() {
        csv.flush()?;
    }
    if let Some(dir) = &opts.out_dir {
        output::write_summary(&dir.join(SUMMARY_FILE), &summary)?;
        output::write_timing(&dir.join(TIMING_FILE), &summary)?;
    }
    let result = RunResult {
        summary,
        joint_names,
        foot_names,
        model,
        feet,
        series,
        notes,
        samples,
    };
    match failure {
        None => Ok(result),
        Some((t_s, cause)) => Err(SimError::BlowUp {
            t_s,
            cause,
            partial: Some(Box::new(result)),
        }),
    }
}

/// The feet named `foot_names` (links of the simulated world) in `model`.
fn feet_of(model: &RobotModel, foot_names: &[String]) -> Result<Vec<Foot>, SimError> {
    foot_names
        .iter()
        .map(|name| {
            let link = model.link_index(name).ok_or_else(|| SimError::Build {
                field: "robot".into(),
                message: format!("foot link `{name}` is not a link of the robot model"),
            })?;
            let point_in_link_m = model.links[link]
                .collisions
                .first()
                .map(|c| Point3::from(c.link_from_shape.translation.vector))
                .unwrap_or_else(Point3::origin);
            Ok(Foot {
                link,
                point_in_link_m,
            })
        })
        .collect()
}

impl From<crate::scenario::model::ModelBuildError> for SimError {
    fn from(e: crate::scenario::model::ModelBuildError) -> Self {
        SimError::Build {
            field: e.field,
            message: e.message,
        }
    }
}
