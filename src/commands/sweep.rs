//! `offload-twin sweep STUDY.toml [--jobs N] [--shard K/N] [--resume] [--out DIR] [--set PATH=VALUE]...`:
//! run a design study (see `docs/studies.md`).
//!
//! Every run is validated before any starts; runs go in parallel with a
//! progress bar; each finished run's row is appended to `DIR/results.csv`;
//! a failed run is recorded with its error and the sweep goes on. When the
//! whole study is done (no `--shard`), the study's plots are drawn.
//!
//! Exit codes: 0 every run of this shard finished, 1 some failed (their rows
//! say why), 2 bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::scenario::OverrideArgs;
use crate::sweep::{self, Shard, Study, SweepOptions, default_jobs, simulate};

/// Arguments of `sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// The study file.
    pub study: PathBuf,
    /// Runs at the same time (default: the number of CPU cores).
    #[arg(long, short = 'j', value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only shard K of N (0 ≤ K < N): runs whose index modulo N is K.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Continue the sweep in DIR: skip the runs `results.csv` already has.
    #[arg(long)]
    pub resume: bool,
    /// With --resume, run the failed runs again.
    #[arg(long = "retry-failed")]
    pub retry_failed: bool,
    /// Output folder (default `runs/sweeps/<study>`, with `/shard-K-of-N`
    /// for a shard).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Overrides applied to every run, after the study's axes.
    #[command(flatten)]
    pub overrides: OverrideArgs,
}

/// Run `sweep`.
pub fn run(args: &SweepArgs) -> ExitCode {
    match execute(args) {
        Ok(report) => {
            crate::errln!(
                "{} of {} runs in this shard done now ({} skipped, {} failed) in {:.1} s; \
                 results: {}",
                report.ran,
                report.shard_runs,
                report.skipped,
                report.failed,
                report.wall_s,
                report.results.display()
            );
            if report.failed > 0 {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(error) => {
            crate::errln!("error: {}", crate::console::error_text(&error));
            ExitCode::from(2)
        }
    }
}

/// Prepare, run and plot; the report of the runs.
pub fn execute(args: &SweepArgs) -> anyhow::Result<sweep::SweepReport> {
    let study = Study::load(&args.study)?;
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::default(),
    };
    let out = args.out.clone().unwrap_or_else(|| {
        let dir = PathBuf::from("runs").join("sweeps").join(&study.name);
        if shard.is_whole() {
            dir
        } else {
            dir.join(format!("shard-{}-of-{}", shard.index, shard.count))
        }
    });
    let runs = sweep::prepare(&study, shard, &args.overrides.set)?;
    let opts = SweepOptions {
        jobs: args.jobs.unwrap_or_else(default_jobs).max(1),
        shard,
        resume: args.resume,
        retry_failed: args.retry_failed,
        progress: !args.quiet,
        overrides: args.overrides.set.clone(),
    };
    let report = sweep::run_sweep(&study, runs, &out, &opts, simulate)?;
    if shard.is_whole() && !study.plots.is_empty() {
        let results = sweep::Results::read(&report.results, study.axis_paths().len())?;
        let title = if study.description.is_empty() {
            study.name.clone()
        } else {
            study.description.clone()
        };
        for file in sweep::plots::draw_all(&results, &study.plots, &out, &title)? {
            crate::errln!("plot: {}", file.display());
        }
    }
    Ok(report)
}
