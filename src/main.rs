//! The `offload-twin` binary: parse arguments, run, report errors once.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = offload_twin::cli::Cli::parse();
    offload_twin::cli::run(cli)
}
