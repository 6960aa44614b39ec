//! `offload-twin optimize STUDY.toml [--jobs N] [--resume] [--out DIR] [--set PATH=VALUE]...`:
//! find the best design of an optimisation study (see `docs/studies.md`).
//!
//! Every run's row goes to `DIR/results.csv` as it finishes; the best
//! design, its figures with intervals, the constraints (which bind), the
//! convergence plot and the `[rig]` fragment go beside it.
//!
//! Exit codes: 0 a design meeting every constraint was found, 1 none was
//! (the least infeasible is reported), 2 bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::optimize::{self, OptimizeOptions, OptimizeStudy, report};
use crate::scenario::OverrideArgs;
use crate::sweep::study::cell_text;
use crate::sweep::{default_jobs, simulate};

/// Arguments of `optimize`.
#[derive(Debug, Clone, clap::Args)]
pub struct OptimizeArgs {
    /// The optimisation study file (with an `[optimize]` section).
    pub study: PathBuf,
    /// Runs at the same time (default: the number of CPU cores).
    #[arg(long, short = 'j', value_name = "N")]
    pub jobs: Option<usize>,
    /// Continue the optimisation in DIR: the runs `results.csv` has are not
    /// run again.
    #[arg(long)]
    pub resume: bool,
    /// Refused: a particle swarm's generation needs the costs of the one
    /// before, so an optimisation runs on one machine (use --jobs).
    #[arg(long, value_name = "K/N", hide = true)]
    pub shard: Option<String>,
    /// Output folder (default `runs/optimize/<study>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overrides applied to every run, after the study's variables.
    #[command(flatten)]
    pub overrides: OverrideArgs,
}

/// Run `optimize`.
pub fn run(args: &OptimizeArgs) -> ExitCode {
    if let Some(shard) = &args.shard {
        crate::errln!(
            "error: --shard {shard}: an optimisation cannot be sharded: each particle-swarm \
             generation is proposed from the costs of the one before, so no shard could run \
             ahead of the others; run it on one machine with --jobs N (docs/studies.md)"
        );
        return ExitCode::from(2);
    }
    let study = match OptimizeStudy::load(&args.study) {
        Ok(s) => s,
        Err(e) => {
            crate::errln!(
                "error: {}",
                crate::console::error_text(&anyhow::Error::new(e))
            );
            return ExitCode::from(2);
        }
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join("optimize").join(&study.name));
    let opts = OptimizeOptions {
        jobs: args.jobs.unwrap_or_else(default_jobs).max(1),
        resume: args.resume,
        overrides: args.overrides.set.clone(),
    };
    let run = |s: &crate::scenario::Scenario| {
        simulate(&crate::sweep::PreparedRun {
            spec: crate::sweep::RunSpec {
                run_id: 0,
                values: Vec::new(),
            },
            scenario: s.clone(),
        })
    };
    let outcome = optimize::optimize(&study, &out, &opts, &run)
        .and_then(|r| report::write_all(&study, &r, &out).map(|files| (r, files)));
    let (r, files) = match outcome {
        Ok(x) => x,
        Err(e) => {
            crate::errln!(
                "error: {}",
                crate::console::error_text(&anyhow::Error::new(e))
            );
            return ExitCode::from(2);
        }
    };
    crate::outln!(
        "{} candidates ({} runs now, {} taken from results.csv or an equal candidate, {} \
         failed) in {:.1} s",
        r.candidates.len(),
        r.ran,
        r.reused,
        r.failed,
        r.wall_s
    );
    if let Some(best) = r.best_candidate() {
        crate::outln!(
            "{} design (generation {}):",
            if r.feasible {
                "best"
            } else {
                "NO FEASIBLE DESIGN; least infeasible"
            },
            best.generation
        );
        for (path, value) in r.variables.iter().zip(&best.values) {
            crate::outln!("  {path:<40} {}", cell_text(value));
        }
        crate::outln!("  objective {} = {}", r.objective, best.objective);
        if let Some(d) = &r.best_objective_gap {
            crate::outln!(
                "  gap rig − ideal of {}: mean {:.4} [{:.4}, {:.4}] (95 %, paired, n = {})",
                study.objective.name(),
                d.mean,
                d.mean - d.ci95_half,
                d.mean + d.ci95_half,
                d.n
            );
        }
    }
    let shown: Vec<&str> = std::iter::once(study.objective.name())
        .chain(study.constraints.iter().map(|c| c.figure.name()))
        .collect();
    for (name, s) in r
        .best_figures
        .iter()
        .filter(|(n, _)| shown.contains(&n.as_str()))
    {
        crate::outln!(
            "  {name:<40} mean {:.4} ± {:.4} (95 %, n = {})",
            s.mean,
            s.ci95_half,
            s.n
        );
    }
    for c in &r.constraints {
        let bound = match (c.min, c.max) {
            (Some(lo), Some(hi)) => format!("in [{lo:.4}, {hi:.4}]"),
            (Some(lo), None) => format!("≥ {lo:.4}"),
            (None, Some(hi)) => format!("≤ {hi:.4}"),
            (None, None) => String::new(),
        };
        crate::outln!(
            "  constraint {} = {:.4} {bound}: {}{}",
            c.quantity,
            c.value,
            if c.holds { "holds" } else { "FAILS" },
            if c.binds { ", binds" } else { "" }
        );
    }
    for i in &r.ideal {
        crate::outln!(
            "  ideal {}: mean {:.4} ± {:.4} (n = {}), noise floor {:.4}",
            i.figure,
            i.stats.mean,
            i.stats.ci95_half,
            i.stats.n,
            i.noise_floor
        );
    }
    for f in files {
        crate::outln!("wrote {}", f.display());
    }
    if r.feasible {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
