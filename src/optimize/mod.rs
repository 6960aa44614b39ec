//! Design optimisation: `offload-twin optimize STUDY` finds the rig design
//! (the study's variables within their bounds or choices) that minimises or
//! maximises one figure, under bounds on other figures, with replicates over
//! seeds.
//!
//! - [`study`]: the study file (variables, `[optimize]`: objective, goal,
//!   statistic, seeds, swarm size, constraints) and its checks;
//! - [`run`]: argmin's particle swarm driving batches of runs on one pool,
//!   `results.csv` row by row, resume by deterministic replay, constraints
//!   in the cost;
//! - [`report`]: `best.json`, `candidates.csv`, `convergence.png` and the
//!   `[rig]` fragment of the best design;
//! - [`stats`]: replicate means and 95 % t-intervals.
//!
//! Usage and the choice of optimiser: `docs/studies.md`.

pub mod report;
pub mod run;
pub mod stats;
pub mod study;

use std::path::PathBuf;

use thiserror::Error;

pub use run::{OptimizeOptions, OptimizeReport, optimize};
pub use study::OptimizeStudy;

/// What can go wrong in an optimisation. A run that fails is not one: it is
/// a failed row and makes its candidate infeasible.
#[derive(Debug, Error)]
pub enum OptimizeError {
    /// A file or folder could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The study file is malformed.
    #[error("study {origin}: {message}")]
    Study {
        /// The study file.
        origin: String,
        /// What is wrong, naming the field and the value.
        message: String,
    },
    /// The results file or the folder's provenance (shared with `sweep`).
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    /// An ideal reference run failed, so no gap can be measured.
    #[error("an ideal reference run failed: {0}")]
    Ideal(String),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// Something that should not happen (a poisoned lock, the swarm's own
    /// error).
    #[error("internal error: {0}")]
    Internal(String),
}
