//! One module per subcommand: each parses its arguments (clap), calls the
//! library and turns the outcome into text, files and an exit code (0 success,
//! 1 a run failed, 2 bad input). [`crate::cli`] dispatches to them.

pub mod bench;
pub mod calibrate;
pub mod check;
pub mod errors;
pub mod gap;
pub mod identify;
pub mod import;
pub mod merge;
pub mod optimize;
pub mod plot;
pub mod robot;
pub mod run;
pub mod sweep;
