//! Design studies at scale: a study file names a base scenario and axes of
//! dotted scenario paths; a sweep runs every combination in parallel and
//! appends one row per finished run to `results.csv`.
//!
//! - [`study`]: the study file and the expansion of its axes (lists, ranges,
//!   seeded random samples; grid or zip);
//! - [`runner`]: validation of every run before any starts, sharding
//!   (`--shard K/N`), the parallel runner with its progress bar, resume;
//! - [`results`]: the `results.csv` format, appended and flushed row by row;
//! - [`merge`]: combining the shards' folders;
//! - [`simulate`]: the run function of a real sweep (the coupled simulation
//!   reduced to its figures).
//!
//! The runner takes the run as a function, so the machinery does not depend
//! on the simulation; `sweep` passes [`simulate::simulate`]. Usage:
//! `docs/studies.md`.

pub mod error;
pub mod merge;
pub mod plots;
pub mod results;
pub mod runner;
pub mod simulate;
pub mod study;

pub use error::SweepError;
pub use merge::{MergeReport, merge};
pub use results::{Header, RESULTS_FILE, Results, ResultsWriter, Row};
pub use runner::{
    MANIFEST_FILE, Manifest, PreparedRun, Shard, SweepOptions, SweepReport, prepare, run_sweep,
};
pub use simulate::{default_jobs, simulate};
pub use study::{Axis, Combine, PlotKind, PlotSpec, RunSpec, Study};
