//! `offload-twin import isaaclab EXPORT --urdf ROBOT.urdf --policy policy.onnx --out scenario.toml`:
//! turn an Isaac Lab export (its `params/env.yaml`, or a unitree_rl_lab
//! `params/deploy.yaml`) and the robot's URDF into a commented scenario that
//! runs as it is (docs/policies.md walks through one).
//!
//! Exit code 0 when the scenario was written, 2 (bad input) when a file cannot
//! be read, does not fit the others, or the output exists (without `--force`).

use std::path::PathBuf;
use std::process::ExitCode;

use crate::import::{ImportOptions, import_isaaclab};

/// Arguments of `import`.
#[derive(Debug, Clone, clap::Args)]
pub struct ImportArgs {
    /// What to import.
    #[command(subcommand)]
    pub source: ImportSource,
}

/// The export formats `import` reads.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum ImportSource {
    /// An Isaac Lab policy: env.yaml or deploy.yaml, with the URDF and the ONNX file.
    Isaaclab(IsaacLabArgs),
}

/// Arguments of `import isaaclab`.
#[derive(Debug, Clone, clap::Args)]
pub struct IsaacLabArgs {
    /// The export: Isaac Lab's `params/env.yaml` or unitree_rl_lab's `params/deploy.yaml`.
    pub export: PathBuf,
    /// The robot's URDF.
    #[arg(long)]
    pub urdf: PathBuf,
    /// The exported policy (`exported/policy.onnx`).
    #[arg(long)]
    pub policy: PathBuf,
    /// The scenario file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Forward velocity the written schedule commands, m/s.
    #[arg(long, default_value_t = 0.5)]
    pub vx_mps: f64,
    /// Length of the written run, s.
    #[arg(long, default_value_t = 20.0)]
    pub duration_s: f64,
    /// The policy's joint order, comma-separated, when it is not Isaac Lab's
    /// breadth-first articulation order.
    #[arg(long, value_delimiter = ',')]
    pub policy_joints: Option<Vec<String>>,
    /// Overwrite the output file.
    #[arg(long)]
    pub force: bool,
}

/// Run `import`.
pub fn run(args: &ImportArgs) -> ExitCode {
    match &args.source {
        ImportSource::Isaaclab(a) => match isaaclab(a) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                crate::errln!("error: {}", crate::console::error_text(&e));
                ExitCode::from(2)
            }
        },
    }
}

fn isaaclab(args: &IsaacLabArgs) -> anyhow::Result<()> {
    if !(args.vx_mps.is_finite() && (-3.0..=3.0).contains(&args.vx_mps)) {
        anyhow::bail!(
            "--vx-mps {}: out of range; allowed [-3, 3] m/s (the command schedule's range)",
            args.vx_mps
        );
    }
    if !(args.duration_s > 0.0 && args.duration_s <= 600.0) {
        anyhow::bail!(
            "--duration-s {}: out of range; allowed (0, 600] s",
            args.duration_s
        );
    }
    if args.out.exists() && !args.force {
        anyhow::bail!(
            "{} exists; pass --force to overwrite it",
            args.out.display()
        );
    }
    let options = ImportOptions {
        export: args.export.clone(),
        urdf: args.urdf.clone(),
        policy: args.policy.clone(),
        out: args.out.clone(),
        vx_mps: args.vx_mps,
        policy_joints: args.policy_joints.clone(),
        duration_s: args.duration_s,
    };
    let imported = import_isaaclab(&options)?;
    if let Some(dir) = args.out.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    }
    std::fs::write(&args.out, &imported.toml)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", args.out.display()))?;
    for note in &imported.notes {
        crate::errln!("note: {note}");
    }
    crate::outln!(
        "wrote {}; run it with `offload-twin run {}`",
        args.out.display(),
        args.out.display()
    );
    Ok(())
}
