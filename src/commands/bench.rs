//! `offload-twin bench [FILE] [--json] [--duration-s S] [--repeat N] [--set PATH=VALUE]...`:
//! how fast the coupled simulation runs, without and with recording; the
//! method is [`crate::bench`]'s. A benchmark, not a test: nothing here
//! asserts a speed.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::bench::{self, BenchResult};
use crate::scenario::{OverrideArgs, Scenario};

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
    /// Timed runs of each kind (plain, recorded), after one warm-up run; 1..=50.
    #[arg(long, value_name = "N", default_value_t = 3,
          value_parser = clap::value_parser!(u32).range(1..=50))]
    pub repeat: u32,
    /// Field overrides.
    #[command(flatten)]
    pub overrides: OverrideArgs,
}

/// Run the benchmark the arguments describe.
pub fn execute(args: &BenchArgs) -> anyhow::Result<BenchResult> {
    let scenario = Scenario::open(args.file.as_deref(), &args.overrides.set)?;
    Ok(bench::bench(&scenario, args.duration_s, args.repeat)?)
}

/// Run `bench`.
pub fn run(args: &BenchArgs) -> ExitCode {
    match execute(args) {
        Ok(r) => {
            if args.json {
                match serde_json::to_string_pretty(&r) {
                    Ok(text) => crate::outln!("{text}"),
                    Err(e) => {
                        crate::errln!("error: {e}");
                        return ExitCode::from(1);
                    }
                }
            } else {
                let engine = if r.articulation == "reduced" {
                    "reduced engine".to_owned()
                } else {
                    format!("rapier {}, {} substeps", r.articulation, r.solver_substeps)
                };
                crate::outln!(
                    "bench: {} ({}), dt = {} s, {engine}, one thread; median of {} runs after a warm-up",
                    r.scenario,
                    r.controller,
                    r.dt_s,
                    r.repeat
                );
                for (name, s) in [("plain", &r.plain), ("recorded", &r.recorded)] {
                    crate::outln!(
                        "  {name:<9} {:>9.0} steps/s  {:>7.1}x real time  (range {:.1}–{:.1}x; loop alone {:.1}x; {:.2} s simulated per run){}",
                        s.steps_per_s,
                        s.real_time_factor,
                        s.real_time_factor_range[0],
                        s.real_time_factor_range[1],
                        s.loop_real_time_factor,
                        s.simulated_s,
                        s.blow_up
                            .as_ref()
                            .map(|b| format!("  [stopped at {b}]"))
                            .unwrap_or_default()
                    );
                }
                crate::outln!("  recording overhead {:.1} %", 100.0 * r.recording_overhead);
                for (name, s) in [("plain", &r.plain), ("recorded", &r.recorded)] {
                    let f = &s.time_fractions;
                    crate::outln!(
                        "  time in ({name}): robot physics {:.0} %, rig {:.0} %, controller {:.0} %, other {:.0} %",
                        100.0 * f.physics_s,
                        100.0 * f.rig_s,
                        100.0 * f.controller_s,
                        100.0 * f.other_s
                    );
                }
            }
            ExitCode::SUCCESS
        }
        Err(error) => {
            crate::errln!("error: {}", crate::console::error_text(&error));
            ExitCode::from(2)
        }
    }
}
