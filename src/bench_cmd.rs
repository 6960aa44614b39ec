//! `offload-twin bench [FILE] [--json] [--duration-s S] [--set PATH=VALUE]...`:
//! how fast the coupled simulation runs, without and with recording.
//!
//! The scenario (default: the built-in rig walk at its own `sim.dt_s`) runs
//! twice in this process on one thread: once writing nothing, once recording
//! into a temporary `.rrd` file (no CSV in either, so that the recording's
//! cost is measured alone). Each reports physics steps per wall-clock second
//! and the real-time factor (simulated / wall time) of its stepping loop; the
//! recording overhead is 1 − rtf_recorded / rtf_plain. A run that blows up is
//! timed up to the blow-up and says so. A benchmark, not a test: nothing here
//! asserts a speed.

use std::path::PathBuf;
use std::process::ExitCode;

use serde::Serialize;

use crate::scenario::{OverrideArgs, Scenario};
use crate::sim::{self, RecordTarget, RunOptions, SimError, Summary};

/// Arguments of `bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// The scenario file or built-in name; default the rig walk.
    pub file: Option<PathBuf>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Simulated seconds per run instead of the scenario's `sim.duration_s`.
    #[arg(long = "duration-s", value_name = "S")]
    pub duration_s: Option<f64>,
    /// Field overrides.
    #[command(flatten)]
    pub overrides: OverrideArgs,
}

/// One timed run.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRun {
    /// Physics steps per wall-clock second.
    pub steps_per_s: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall-clock time of the stepping loop, s.
    pub wall_s: f64,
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
    /// Without recording.
    pub plain: BenchRun,
    /// With recording to a file.
    pub recorded: BenchRun,
    /// 1 − rtf_recorded / rtf_plain.
    pub recording_overhead: f64,
}

fn timed(scenario: &Scenario, opts: &RunOptions) -> Result<(Summary, BenchRun), SimError> {
    let summary = match sim::run_scenario(scenario, opts) {
        Ok(result) => result.summary,
        Err(SimError::BlowUp {
            partial: Some(partial),
            ..
        }) => partial.summary,
        Err(e) => return Err(e),
    };
    let run = BenchRun {
        steps_per_s: summary.steps_per_s,
        real_time_factor: summary.real_time_factor,
        simulated_s: summary.duration_s,
        wall_s: summary.wall_time_s,
        blow_up: summary
            .blow_up
            .as_ref()
            .map(|b| format!("t = {:.4} s: {}", b.t_s, b.cause)),
    };
    Ok((summary, run))
}

/// Run the benchmark.
pub fn bench(args: &BenchArgs) -> anyhow::Result<BenchResult> {
    let scenario = Scenario::open(args.file.as_deref(), &args.overrides.set)?;
    let base = RunOptions {
        duration_s: args.duration_s,
        keep_series: false,
        ..RunOptions::default()
    };
    let (summary, plain) = timed(&scenario, &base)?;
    let dir = std::env::temp_dir().join(format!("offload-twin-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join(sim::RECORDING_FILE);
    let recorded_opts = RunOptions {
        record: RecordTarget::File {
            path: path.clone(),
            prefix: "bench".into(),
        },
        ..base
    };
    let recorded = timed(&scenario, &recorded_opts);
    let _ = std::fs::remove_dir_all(&dir);
    let (_, recorded) = recorded?;
    Ok(BenchResult {
        scenario: scenario.name.clone(),
        controller: summary.controller,
        dt_s: scenario.sim.dt_s,
        recording_overhead: 1.0 - recorded.real_time_factor / plain.real_time_factor,
        plain,
        recorded,
    })
}

/// Run `bench`.
pub fn run(args: &BenchArgs) -> ExitCode {
    match bench(args) {
        Ok(r) => {
            if args.json {
                match serde_json::to_string_pretty(&r) {
                    Ok(text) => println!("{text}"),
                    Err(e) => {
                        eprintln!("error: {e}");
                        return ExitCode::from(1);
                    }
                }
            } else {
                println!(
                    "bench: {} ({}), dt = {} s, one thread",
                    r.scenario, r.controller, r.dt_s
                );
                for (name, run) in [("plain", &r.plain), ("recorded", &r.recorded)] {
                    println!(
                        "  {name:<9} {:>9.0} steps/s  {:>7.1}x real time  ({:.2} s simulated in {:.3} s){}",
                        run.steps_per_s,
                        run.real_time_factor,
                        run.simulated_s,
                        run.wall_s,
                        run.blow_up
                            .as_ref()
                            .map(|b| format!("  [stopped at {b}]"))
                            .unwrap_or_default()
                    );
                }
                println!("  recording overhead {:.1} %", 100.0 * r.recording_overhead);
            }
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::from(2)
        }
    }
}
