//! `offload-twin gap FILE [--out DIR] [--jobs N] [--duration-s S] [--no-ablations] [--no-record] [--set PATH=VALUE]...`:
//! the sim-to-real gap of a rig scenario (see `docs/gap.md`).
//!
//! Writes `DIR/gap.json`, `DIR/gap.md`, overlay plots `DIR/*.png` and both
//! runs' recordings in `DIR/gap.rrd` (entities `ideal/…` and `rig/…`).
//!
//! Exit codes: 0 written, 1 the ideal or rig run failed, 2 bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::gap::{self, GapError, GapOptions};
use crate::scenario::{OverrideArgs, Scenario};

/// Arguments of `gap`.
#[derive(Debug, Clone, clap::Args)]
pub struct GapArgs {
    /// A rig scenario file, or the name of a built-in one
    /// (e.g. `magnecko-moon-rig-walk`).
    pub file: PathBuf,
    /// Output folder (default `runs/gap/<scenario>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Runs at the same time (default: the number of CPU cores).
    #[arg(long, short = 'j', value_name = "N")]
    pub jobs: Option<usize>,
    /// Run length in seconds instead of the scenario's `sim.duration_s`.
    #[arg(long = "duration-s", value_name = "S")]
    pub duration_s: Option<f64>,
    /// Only the ideal and the rig run, no attribution.
    #[arg(long = "no-ablations")]
    pub no_ablations: bool,
    /// Do not write `gap.rrd`.
    #[arg(long = "no-record")]
    pub no_record: bool,
    /// Field overrides (applied to the rig scenario, before the ideal one is
    /// derived from it).
    #[command(flatten)]
    pub overrides: OverrideArgs,
}

/// Run `gap`.
pub fn run(args: &GapArgs) -> ExitCode {
    match execute(args) {
        Ok((dir, text)) => {
            crate::outln!("{text}");
            crate::errln!("written to {}", dir.display());
            ExitCode::SUCCESS
        }
        Err(error) => {
            crate::errln!("error: {}", crate::console::error_text(&error));
            let code = match error.downcast_ref::<GapError>() {
                Some(GapError::Run { .. }) | Some(GapError::Output { .. }) => 1,
                _ => 2,
            };
            ExitCode::from(code)
        }
    }
}

/// Run the study and write its outputs; the folder and the interpretation.
pub fn execute(args: &GapArgs) -> anyhow::Result<(PathBuf, String)> {
    let scenario = Scenario::open(Some(&args.file), &args.overrides.set)?;
    let envs = gap::environments(&scenario)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| gap::default_out_dir(&scenario));
    let opts = GapOptions {
        out_dir: out.clone(),
        jobs: args.jobs.unwrap_or_else(crate::sweep::default_jobs).max(1),
        record: !args.no_record,
        duration_s: args.duration_s,
        skip_ablations: args.no_ablations,
    };
    let result = gap::run_gap(&envs, &opts)?;
    gap::report::write_all(&result, &out)?;
    let text = gap::report::interpretation(&result)
        .into_iter()
        .map(|l| format!("- {l}"))
        .collect::<Vec<_>>()
        .join("\n");
    Ok((out, text))
}
