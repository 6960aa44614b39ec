//! Command-line interface: argument definitions and dispatch to the library.
//!
//! Exit codes: 0 success, 1 a run failed, 2 bad input (arguments or files),
//! 141 standard output was closed by its reader (`… | head`): the program
//! stops quietly with the status a shell shows for a process ended by
//! SIGPIPE (128 + 13), as `yes | head` does.
//!
//! Commands print with [`outln!`](crate::outln) / [`out!`](crate::out) and
//! [`errln!`](crate::errln) ([`crate::console`]), never `println!`: those
//! panic when the pipe is closed.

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
    Run(crate::commands::run::RunArgs),
    /// Time the coupled simulation (default: the rig walk) with and without recording.
    Bench(crate::commands::bench::BenchArgs),
    /// Print the off-vertical error forces (the geometric vertical error F_ε,z and the radial error F_ε,r) for a rope force, height and offset.
    Errors(crate::commands::errors::ErrorsArgs),
    /// Validate a scenario and print it fully resolved, as TOML.
    Check(crate::commands::check::CheckArgs),
    /// Write a scenario from an Isaac Lab export (env.yaml or deploy.yaml), a URDF and an ONNX policy.
    Import(crate::commands::import::ImportArgs),
    /// Describe a robot (built-in name or URDF file): mass, CoM, links, joints, warnings.
    Robot(crate::commands::robot::RobotArgs),
    /// Plan the offload calibration (parts, coils, ballast, rope point, sim mass) for a scenario.
    Calibrate(crate::commands::calibrate::CalibrateArgs),
    /// Fit spring force, trend, friction band and guide friction to scale readings (CSV).
    Identify(crate::commands::identify::IdentifyArgs),
    /// The sim-to-real gap of a rig scenario: ideal target gravity against the rig, attributed per imperfection.
    Gap(crate::commands::gap::GapArgs),
    /// Run a design study (axes of scenario fields) in parallel into DIR/results.csv.
    Sweep(crate::commands::sweep::SweepArgs),
    /// Find the best design of an optimisation study (objective, constraints, replicates) with a particle swarm.
    Optimize(crate::commands::optimize::OptimizeArgs),
    /// Combine the output folders of a study's shards.
    Merge(crate::commands::merge::MergeArgs),
    /// Plot a sweep's results.csv as a PNG.
    Plot(crate::commands::plot::PlotArgs),
}

/// Run a parsed command line and return the process exit code.
pub fn run(cli: Cli) -> ExitCode {
    match cli.command {
        Command::Run(args) => crate::commands::run::run(&args),
        Command::Bench(args) => crate::commands::bench::run(&args),
        Command::Errors(args) => crate::commands::errors::run(&args),
        Command::Check(args) => crate::commands::check::run(&args),
        Command::Import(args) => crate::commands::import::run(&args),
        Command::Robot(args) => crate::commands::robot::run(&args),
        Command::Calibrate(args) => crate::commands::calibrate::run(&args),
        Command::Identify(args) => crate::commands::identify::run(&args),
        Command::Gap(args) => crate::commands::gap::run(&args),
        Command::Sweep(args) => crate::commands::sweep::run(&args),
        Command::Optimize(args) => crate::commands::optimize::run(&args),
        Command::Merge(args) => crate::commands::merge::run(&args),
        Command::Plot(args) => crate::commands::plot::run(&args),
    }
}
