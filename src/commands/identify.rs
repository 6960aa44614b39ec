//! `offload-twin identify MEASUREMENTS.csv [--json]`: fit the spring pack and
//! guide to scale readings (see [`crate::calibrate::identify`] for the model
//! and the CSV columns) and print a `[rig]` section to paste into a scenario.
//!
//! Exit codes: 0 fitted, 1 the solver failed, 2 bad input (file, columns,
//! values, too few rows).

use std::path::PathBuf;
use std::process::ExitCode;

use crate::calibrate::identify::{self, Identification, IdentifyOptions};

/// Arguments of `identify`.
#[derive(Debug, Clone, clap::Args)]
pub struct IdentifyArgs {
    /// CSV with columns height_m, direction (up/down), reading_n, and
    /// optionally weight_n, deflection_rad, wrap_angle_rad.
    pub measurements: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// The robot's weight on the scale without the rope, N, for files
    /// without a `weight_n` column (Magnecko: 15.65 kg × 9.81 = 153.5 N).
    #[arg(long, value_name = "N")]
    pub robot_weight_n: Option<f64>,
    /// Wrap of the routing bends, rad, added to each row's |deflection_rad|
    /// when the file has no `wrap_angle_rad` column. Default π/2 (the rig's
    /// `guide.bend_wrap_angles_rad` default).
    #[arg(long, value_name = "RAD", default_value_t = std::f64::consts::FRAC_PI_2)]
    pub bend_wrap_rad: f64,
    /// Height at which the spring is at `rig.spring.start_extension_m`, m;
    /// the fitted `total_force_n` is the force there. Default: the mean height.
    #[arg(long, value_name = "M")]
    pub reference_height_m: Option<f64>,
}

/// Read the file and fit. Errors are bad input.
pub fn fit(args: &IdentifyArgs) -> anyhow::Result<Identification> {
    let text = std::fs::read_to_string(&args.measurements)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.measurements.display()))?;
    if let Some(w) = args.robot_weight_n {
        anyhow::ensure!(
            w.is_finite() && w > 0.0 && w <= identify::MAX_ABS_FORCE_N,
            "--robot-weight-n = {w} is out of range; allowed range (0, {}] N",
            identify::MAX_ABS_FORCE_N
        );
    }
    anyhow::ensure!(
        args.bend_wrap_rad.is_finite()
            && (0.0..=std::f64::consts::TAU).contains(&args.bend_wrap_rad),
        "--bend-wrap-rad = {} is out of range; allowed range [0, {:.6}] rad (2π)",
        args.bend_wrap_rad,
        std::f64::consts::TAU
    );
    if let Some(h) = args.reference_height_m {
        identify::check_reference_height(h)?;
    }
    let path = args.measurements.display().to_string();
    let readings = identify::parse_csv(&text, args.robot_weight_n, args.bend_wrap_rad)
        .map_err(|e| anyhow::anyhow!("{path}: {e}"))?;
    let opts = IdentifyOptions {
        reference_height_m: args.reference_height_m,
    };
    identify::identify(&readings, opts).map_err(|e| anyhow::Error::new(e).context(path))
}

/// The identification as text, ending with the `[rig]` fragment.
pub fn text(id: &Identification) -> String {
    let mut s = String::from("parameter           value        ±1σ\n");
    for p in &id.parameters {
        match (p.value, p.std_error) {
            (Some(v), se) => s.push_str(&format!(
                "{:<18} {:>10.4} {:>10}{}\n",
                p.name,
                v,
                se.map_or("-".into(), |e| format!("{e:.4}")),
                if p.at_bound { "  (at bound)" } else { "" }
            )),
            (None, _) => s.push_str(&format!("{:<18} {:>10}\n", p.name, "not identified")),
        }
    }
    s.push_str(&format!(
        "direction-dependent half-band at the rope (b + μφ̄F₀): {:.3} N at φ̄ = {:.3} rad\n\
         residuals: rms {:.4} N, max {:.4} N over {} readings; solver {} after {} steps\n",
        id.combined_half_band_n,
        id.mean_wrap_angle_rad,
        id.rms_residual_n,
        id.max_abs_residual_n,
        id.residuals_n.len(),
        id.status,
        id.iterations
    ));
    for c in &id.confounded {
        s.push_str(&format!(
            "confounded: {} (normalised singular value {:.2e}): {}\n",
            c.parameters.join(" ~ "),
            c.singular_value,
            c.resolution
        ));
    }
    s.push('\n');
    s.push_str(&identify::rig_section(id));
    s
}

/// Run `identify`.
pub fn run(args: &IdentifyArgs) -> ExitCode {
    let id = match fit(args) {
        Ok(id) => id,
        Err(e) => {
            crate::errln!("error: {}", crate::console::error_text(&e));
            // A fit that did not converge is a failure, not bad input.
            let failed = matches!(
                e.downcast_ref::<identify::IdentifyError>(),
                Some(identify::IdentifyError::NotConverged(_))
            );
            return ExitCode::from(if failed { 1 } else { 2 });
        }
    };
    let out = if args.json {
        let mut v = match serde_json::to_value(&id) {
            Ok(v) => v,
            Err(e) => {
                crate::errln!("error: {e}");
                return ExitCode::from(1);
            }
        };
        v["rig_section"] = serde_json::Value::String(identify::rig_section(&id));
        format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
    } else {
        text(&id)
    };
    crate::out!("{}", out);
    if id.status.is_solved() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
