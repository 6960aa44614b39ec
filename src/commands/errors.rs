//! `offload-twin errors`: the paper's off-vertical error forces for a given
//! rope force, mount height and radial offset.
//!
//! `F_ε,z = F (1 − h/√(r² + h²))`, `F_ε,r = F r/√(r² + h²)` (paper; see
//! `rig::off_vertical`). Bad values exit with code 2.

use clap::Args;
use std::process::ExitCode;

/// Arguments of `offload-twin errors`.
#[derive(Debug, Clone, Args)]
pub struct ErrorsArgs {
    /// Rope (offload) force F, N; finite, ≥ 0. The paper's rig measured 117.2 N.
    #[arg(long = "force-n", allow_negative_numbers = true)]
    pub force_n: f64,
    /// Height h of the guide exit above the attachment, m; finite, > 0. Paper: 1.9 m.
    #[arg(long = "height-m", allow_negative_numbers = true)]
    pub height_m: f64,
    /// Radial (horizontal) offset r of the attachment from below the exit, m; finite, ≥ 0.
    #[arg(long = "radius-m", allow_negative_numbers = true)]
    pub radius_m: f64,
    /// Print one JSON object with `geometric_vertical_error_n` and `radial_error_n`.
    #[arg(long)]
    pub json: bool,
}

/// The two error forces, N.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ErrorForces {
    /// The paper's geometric vertical error F_ε,z (the lift lost to the tilt), N.
    pub geometric_vertical_error_n: f64,
    /// Horizontal disturbance F_ε,r, N.
    pub radial_error_n: f64,
}

/// Check the arguments and compute the error forces; the error message names
/// the option, its value and the allowed range.
pub fn compute(args: &ErrorsArgs) -> Result<ErrorForces, String> {
    // Upper bounds far beyond any rig, low enough that F·r/ℓ cannot overflow.
    let checks = [
        ("--force-n", args.force_n, false, 1e9, "[0, 1e9] N"),
        ("--height-m", args.height_m, true, 1e6, "(0, 1e6] m"),
        ("--radius-m", args.radius_m, false, 1e6, "[0, 1e6] m"),
    ];
    for (name, value, strictly_positive, max, allowed) in checks {
        let ok = value.is_finite()
            && value <= max
            && if strictly_positive {
                value > 0.0
            } else {
                value >= 0.0
            };
        if !ok {
            return Err(format!(
                "{name} = {value} is out of range; allowed range {allowed}"
            ));
        }
    }
    Ok(ErrorForces {
        geometric_vertical_error_n: rig::off_vertical::vertical_error_n(
            args.force_n,
            args.height_m,
            args.radius_m,
        ),
        radial_error_n: rig::off_vertical::radial_error_n(
            args.force_n,
            args.height_m,
            args.radius_m,
        ),
    })
}

/// Run `offload-twin errors`: print the forces, or an error and exit code 2.
pub fn run(args: &ErrorsArgs) -> ExitCode {
    let forces = match compute(args) {
        Ok(forces) => forces,
        Err(message) => {
            crate::errln!("error: {message}");
            return ExitCode::from(2);
        }
    };
    if args.json {
        match serde_json::to_string(&forces) {
            Ok(text) => crate::outln!("{text}"),
            Err(error) => {
                crate::errln!("error: could not write JSON: {error}");
                return ExitCode::from(1);
            }
        }
    } else {
        crate::outln!(
            "off-vertical error forces for F = {} N, h = {} m, r = {} m:",
            args.force_n,
            args.height_m,
            args.radius_m
        );
        crate::outln!(
            "  geometric vertical error F_ε,z = {:.4} N",
            forces.geometric_vertical_error_n
        );
        crate::outln!(
            "  radial error             F_ε,r = {:.4} N",
            forces.radial_error_n
        );
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(force_n: f64, height_m: f64, radius_m: f64) -> ErrorsArgs {
        ErrorsArgs {
            force_n,
            height_m,
            radius_m,
            json: true,
        }
    }

    #[test]
    fn paper_case_and_bad_values() {
        let forces = compute(&args(117.2, 1.9, 0.15)).expect("valid");
        assert!((forces.radial_error_n - 9.2239).abs() < 1e-3);
        assert!(forces.geometric_vertical_error_n < 0.37);
        for bad in [
            args(-1.0, 1.9, 0.1),
            args(f64::NAN, 1.9, 0.1),
            args(117.2, 0.0, 0.1),
            args(117.2, 1.9, -0.1),
            args(117.2, f64::INFINITY, 0.1),
        ] {
            let message = compute(&bad).expect_err("invalid");
            assert!(message.contains("allowed"), "{message}");
        }
    }
}
