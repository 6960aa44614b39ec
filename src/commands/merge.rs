//! `offload-twin merge DIR... [--out DIR]`: combine the output folders of a
//! study's shards into one `results.csv` (one row per run, sorted by run id)
//! and draw the study's plots.
//!
//! Exit codes: 0 merged and complete, 1 merged but runs are missing, 2 bad
//! input (folders of different studies, unreadable files).

use std::path::PathBuf;
use std::process::ExitCode;

use crate::sweep::{self, Manifest};

/// Arguments of `merge`.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// The shards' output folders (each with `sweep.json` and `results.csv`).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Folder for the merged results (default: `merged` beside the first
    /// folder).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Run `merge`.
pub fn run(args: &MergeArgs) -> ExitCode {
    let out = args.out.clone().unwrap_or_else(|| {
        args.dirs[0]
            .parent()
            .map(|p| p.join("merged"))
            .unwrap_or_else(|| PathBuf::from("merged"))
    });
    let result = sweep::merge(&args.dirs, &out).and_then(|report| {
        let manifest = Manifest::read(&out)?;
        let results = sweep::Results::read(&report.results, manifest.params.len())?;
        let title = if manifest.description.is_empty() {
            manifest.study.clone()
        } else {
            manifest.description.clone()
        };
        let files = sweep::plots::draw_all(&results, &manifest.plots, &out, &title)?;
        Ok((report, files))
    });
    match result {
        Ok((report, files)) => {
            crate::errln!(
                "merged {} folders: {} of {} runs ({} failed) into {}",
                report.inputs.len(),
                report.runs,
                report.study_runs,
                report.failed,
                report.results.display()
            );
            for f in files {
                crate::errln!("plot: {}", f.display());
            }
            if report.missing.is_empty() {
                ExitCode::SUCCESS
            } else {
                let shown: Vec<String> = report
                    .missing
                    .iter()
                    .take(20)
                    .map(|i| i.to_string())
                    .collect();
                crate::errln!(
                    "missing {} runs: {}{}",
                    report.missing.len(),
                    shown.join(", "),
                    if report.missing.len() > 20 {
                        ", …"
                    } else {
                        ""
                    }
                );
                ExitCode::from(1)
            }
        }
        Err(error) => {
            crate::errln!("error: {error}");
            ExitCode::from(2)
        }
    }
}
