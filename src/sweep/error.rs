//! Errors of studies and sweeps.

use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong reading a study, preparing its runs or writing results.
/// A run that fails is not an error of the sweep: it is recorded in its row.
#[derive(Debug, Error)]
pub enum SweepError {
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
    /// Some runs of the study are invalid scenarios; no run was started.
    #[error("{invalid} of {total} runs are invalid, so none was started:\n{}", .errors.join("\n"))]
    InvalidRuns {
        /// Number of invalid runs.
        invalid: usize,
        /// Number of runs checked.
        total: usize,
        /// One message per invalid run, naming the run and its parameters.
        errors: Vec<String>,
    },
    /// `--shard K/N` is malformed.
    #[error("--shard `{arg}`: {message}")]
    Shard {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
    /// A results file does not fit this sweep (other columns), or is
    /// malformed.
    #[error("{path}: {message}")]
    Results {
        /// The results file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A sweep folder was made by another study, other overrides, another
    /// shard, other axes or another version: its runs cannot be mixed with
    /// these.
    #[error("{path}: {message}")]
    Mismatch {
        /// The folder's `sweep.json` or `results.csv`.
        path: PathBuf,
        /// The difference, naming both sides.
        message: String,
    },
    /// A CSV record could not be written or read.
    #[error("{path}: {source}")]
    Csv {
        /// The results file.
        path: PathBuf,
        /// The cause.
        source: csv::Error,
    },
    /// A plot could not be drawn.
    #[error("plot {path}: {message}")]
    Plot {
        /// The PNG file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}
