//! `offload-twin check FILE [--set PATH=VALUE]...`: validate a scenario, build
//! everything `run` builds before the first step (robot, URDF repairs, ONNX
//! policy and its widths, joint names and per-joint lists, feet, attachment,
//! rig), and print the scenario fully resolved, every default written out, as
//! TOML; what building noted (repairs, the feet found) goes to standard error.
//!
//! Exit code 0 when the scenario is valid, 2 (bad input) with the errors on
//! standard error when it is not.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::scenario::{OverrideArgs, Scenario};

/// Arguments of `check`.
#[derive(Debug, Clone, clap::Args)]
pub struct CheckArgs {
    /// The scenario file, or the name of a built-in scenario
    /// (e.g. `magnecko-moon-rig-walk`).
    pub file: PathBuf,
    /// Field overrides.
    #[command(flatten)]
    pub overrides: OverrideArgs,
}

/// The text `check` prints for a valid scenario: a comment naming the
/// source, then the resolved scenario as TOML.
pub fn resolved_text(args: &CheckArgs) -> anyhow::Result<String> {
    let scenario = Scenario::open(Some(&args.file), &args.overrides.set)?;
    // Everything `run` does before the first step: load the URDF (and repair
    // it), open the ONNX policy and check its widths against the declared
    // observation, check joint names and list lengths, resolve the feet and
    // the attachment link. A scenario that passes here fails `run` only for
    // what happens while stepping.
    let built = crate::sim::build::build_sim(&scenario)?;
    for note in &built.notes {
        crate::errln!("note: {note}");
    }
    let mut text = format!(
        "# Scenario `{}` from {}, resolved: every default filled in.\n",
        scenario.name,
        args.file.display()
    );
    for set in &args.overrides.set {
        text.push_str(&format!("# with --set {set}\n"));
    }
    text.push('\n');
    text.push_str(&scenario.to_toml_string()?);
    Ok(text)
}

/// Run `check`: print the resolved scenario, or the errors and exit 2.
pub fn run(args: &CheckArgs) -> ExitCode {
    match resolved_text(args) {
        Ok(text) => {
            // A closed pipe (`check … | head`) ends quietly with status 141.
            crate::out!("{}", text);
            ExitCode::SUCCESS
        }
        Err(error) => {
            crate::errln!("error: {}", crate::console::error_text(&error));
            ExitCode::from(2)
        }
    }
}
