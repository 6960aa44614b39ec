//! `offload-twin gap FILE [--seeds N] [--out DIR] [--jobs N] [--duration-s S] [--no-ablations] [--no-record] [--no-progress] [--set PATH=VALUE]...`:
//! the sim-to-real gap of a rig scenario over N seeds (see `docs/gap.md`).
//!
//! Writes `DIR/gap.json`, `DIR/gap.md`, overlay plots `DIR/*.png`, the
//! tornado chart `DIR/tornado.png`, `DIR/timing.json` (wall time, runs,
//! threads) and the first seed's two runs in `DIR/gap.rrd` (entities
//! `ideal/…` and `rig/…`). Prints each figure's means with their intervals,
//! which ablations are resolved, the interpretation, and the wall time.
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
    /// Seeds per environment: ideal, rig and every ablation each run with
    /// `sim.seed`, `sim.seed` + 1, … (at least 1; 2 or more for intervals).
    #[arg(long, value_name = "N", default_value_t = gap::DEFAULT_SEEDS)]
    pub seeds: usize,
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
    /// Draw no progress bar.
    #[arg(long = "no-progress")]
    pub no_progress: bool,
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
        seeds: args.seeds,
        progress: !args.no_progress && std::io::IsTerminal::is_terminal(&std::io::stderr()),
    };
    let result = gap::run_gap(&envs, &opts)?;
    gap::report::write_all(&result, &out)?;
    let timing = serde_json::json!({
        "wall_s": result.wall_s,
        "run_count": result.run_count,
        "seeds": result.seeds.len(),
        "jobs": result.jobs,
        "duration_s": args.duration_s.unwrap_or(scenario.sim.duration_s),
        "profile": if cfg!(debug_assertions) { "dev" } else { "release" },
    });
    let timing_path = out.join("timing.json");
    std::fs::write(&timing_path, format!("{timing:#}\n"))
        .map_err(|e| anyhow::anyhow!("{}: {e}", timing_path.display()))?;
    let mut text = format!(
        "{} seeds ({}), intervals: {}\n\nfigures (mean [95 % interval]):\n",
        result.seeds.len(),
        result
            .seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        gap::stats::METHOD
    );
    for l in gap::report::figure_lines(&result) {
        text.push_str(&format!("- {l}\n"));
    }
    if !result.ablations.is_empty() {
        text.push_str("\nablations:\n");
        for l in gap::report::ablation_lines(&result) {
            text.push_str(&format!("- {l}\n"));
        }
    }
    text.push_str("\ninterpretation:\n");
    for l in gap::report::interpretation(&result) {
        text.push_str(&format!("- {l}\n"));
    }
    text.push_str(&format!(
        "\ntiming: {} runs in {:.2} s wall on {} threads ({} profile)",
        result.run_count,
        result.wall_s,
        result.jobs,
        if cfg!(debug_assertions) {
            "dev"
        } else {
            "release"
        }
    ));
    Ok((out, text))
}
