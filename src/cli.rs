//! Command-line interface: argument definitions and dispatch to the library.
//!
//! Exit codes: 0 success, 1 a run failed, 2 bad input (arguments or files).

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Digital twin of a gravity-offload test rig for legged robots.
#[derive(Debug, Parser)]
#[command(name = "offload-twin", version, about)]
pub struct Cli {
    /// The subcommand to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario (default: the lunar rig walk): summary table, summary.json, timeseries.csv, recording.rrd.
    Run(crate::run_cmd::RunArgs),
    /// Time the coupled simulation (default: the rig walk) with and without recording.
    Bench(crate::bench_cmd::BenchArgs),
    /// Print the off-vertical error forces F_z and F_r for a rope force, height and offset.
    Errors(crate::errors_cmd::ErrorsArgs),
    /// Validate a scenario and print it fully resolved, as TOML.
    Check(crate::check_cmd::CheckArgs),
    /// Describe a robot (built-in name or URDF file): mass, CoM, links, joints, warnings.
    Robot(crate::robot_cmd::RobotArgs),
    /// Plan the offload calibration (parts, coils, ballast, rope point, sim mass) for a scenario.
    Calibrate(crate::calibrate_cmd::CalibrateArgs),
    /// Fit spring force, trend, friction band and guide friction to scale readings (CSV).
    Identify(crate::identify_cmd::IdentifyArgs),
    /// The sim-to-real gap of a rig scenario: ideal target gravity against the rig, attributed per imperfection.
    Gap(crate::gap_cmd::GapArgs),
    /// Run a design study (axes of scenario fields) in parallel into DIR/results.csv.
    Sweep(crate::sweep_cmd::SweepArgs),
    /// Combine the output folders of a study's shards.
    Merge(crate::merge_cmd::MergeArgs),
    /// Plot a sweep's results.csv as a PNG.
    Plot(crate::plot_cmd::PlotArgs),
}

/// Run a parsed command line and return the process exit code.
pub fn run(cli: Cli) -> ExitCode {
    match cli.command {
        Command::Run(args) => crate::run_cmd::run(&args),
        Command::Bench(args) => crate::bench_cmd::run(&args),
        Command::Errors(args) => crate::errors_cmd::run(&args),
        Command::Check(args) => crate::check_cmd::run(&args),
        Command::Robot(args) => crate::robot_cmd::run(&args),
        Command::Calibrate(args) => crate::calibrate_cmd::run(&args),
        Command::Identify(args) => crate::identify_cmd::run(&args),
        Command::Gap(args) => crate::gap_cmd::run(&args),
        Command::Sweep(args) => crate::sweep_cmd::run(&args),
        Command::Merge(args) => crate::merge_cmd::run(&args),
        Command::Plot(args) => crate::plot_cmd::run(&args),
    }
}
