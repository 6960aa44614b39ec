//! Rope routing inside the extrusion and the PTFE exit guide: capstan friction.
//!
//! Law (Euler–Eytelwein capstan equation, see [`capstan_ratio`]):
//! `T_high = T_low · e^(μ φ)`, with φ the total wrap angle: the bends inside
//! the extrusion plus the rope's deflection from the vertical at the exit.
//! The high side is the side that pulls the rope through: the robot side when
//! the rope pays out, the spring side when it reels in.

use crate::error::{RigError, check_positive, check_range};
use serde::{Deserialize, Serialize};

/// Parameters of the routing path and the PTFE guide.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuideParams {
    /// Friction coefficient of Dyneema on PTFE and on the routing bends.
    /// Default 0.1 (*estimate*: PTFE 0.04–0.1, PTFE on Dyneema not published,
    /// 0.05–0.15 in rig-facts). Range 0 to 1. Switch: `switches.guide_friction`.
    pub friction_coefficient: f64,
    /// Wrap angle of each bend of the rope inside the extrusion, rad.
    /// Default one 90° bend, `[π/2]` (*estimate*: the wrap angle is not public;
    /// the rope turns from the extrusion down through the exit). Each in 0 to 2π;
    /// at most 16 bends.
    pub bend_wrap_angles_rad: Vec<f64>,
    /// Rope path length from the spring's zero-extension point to the guide
    /// exit, m. Default 2.0 m (*estimate*: longer than the maximum extension so
    /// the springs stay enclosed). Range (0, 50].
    pub route_length_m: f64,
    /// Speed scale of the smooth direction switch `tanh(v / v_s)` of the
    /// capstan friction, m/s. Default 0.005 m/s (*assumption*). Range (0, 1].
    pub direction_smoothing_mps: f64,
}

impl Default for GuideParams {
    fn default() -> Self {
        Self {
            friction_coefficient: 0.1,
            bend_wrap_angles_rad: vec![std::f64::consts::FRAC_PI_2],
            route_length_m: 2.0,
            direction_smoothing_mps: 0.005,
        }
    }
}

impl GuideParams {
    /// Sum of the bends' wrap angles inside the extrusion, rad.
    pub fn bend_wrap_total_rad(&self) -> f64 {
        self.bend_wrap_angles_rad.iter().sum()
    }

    /// Check every field's range.
    pub fn validate(&self) -> Result<(), RigError> {
        check_range(
            "guide.friction_coefficient",
            self.friction_coefficient,
            0.0,
            1.0,
        )?;
        crate::error::check_len(
            "guide.bend_wrap_angles_rad",
            self.bend_wrap_angles_rad.len(),
            16,
        )?;
        for (i, wrap_rad) in self.bend_wrap_angles_rad.iter().enumerate() {
            check_range(
                &format!("guide.bend_wrap_angles_rad[{i}]"),
                *wrap_rad,
                0.0,
                std::f64::consts::TAU,
            )?;
        }
        check_positive("guide.route_length_m", self.route_length_m, 50.0)?;
        check_positive(
            "guide.direction_smoothing_mps",
            self.direction_smoothing_mps,
            1.0,
        )?;
        Ok(())
    }
}

/// Capstan tension ratio `T_high / T_low = e^(μ φ)` (Euler–Eytelwein; rig-facts:
/// μ = 0.1 over a 90° bend gives 17 %). Independent of the bend radius.
pub fn capstan_ratio(friction_coefficient: f64, wrap_rad: f64) -> f64 {
    (friction_coefficient * wrap_rad).exp()
}

/// Total wrap angle of the rope in the guide, rad: the bends inside the
/// extrusion plus the rope's deflection from the vertical at the exit.
pub fn total_wrap_rad(bend_wrap_total_rad: f64, exit_deflection_rad: f64) -> f64 {
    bend_wrap_total_rad + exit_deflection_rad.abs()
}

/// Robot-side tension from spring-side tension across the guide, N:
///
/// `T_robot = T_spring · e^(μ φ · tanh(v / v_s))`, with `v` the rate at which
/// rope pays out towards the robot (m/s). Paying out (`v > 0`) the robot pulls
/// the rope through, so the robot side is the high side (`T_robot = T_spring
/// e^(μφ)`); reeling in the spring side is high (`T_robot = T_spring e^(−μφ)`).
/// The `tanh` makes the switch smooth at rest (*assumption*); the guide's power
/// `(T_robot − T_spring) · v ≥ 0` is always dissipated.
pub fn robot_side_tension_n(
    spring_side_tension_n: f64,
    friction_coefficient: f64,
    wrap_rad: f64,
    payout_mps: f64,
    smoothing_mps: f64,
) -> f64 {
    let direction = (payout_mps / smoothing_mps).tanh();
    spring_side_tension_n * (friction_coefficient * wrap_rad * direction).exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn capstan_ratio_both_directions() {
        let ratio = capstan_ratio(0.1, FRAC_PI_2);
        assert_relative_eq!(ratio, 1.17, epsilon = 0.005); // rig-facts: 17 %
        let t_spring_n = 100.0;
        let paying_out = robot_side_tension_n(t_spring_n, 0.1, FRAC_PI_2, 0.5, 0.005);
        let reeling_in = robot_side_tension_n(t_spring_n, 0.1, FRAC_PI_2, -0.5, 0.005);
        assert_relative_eq!(paying_out / t_spring_n, ratio, epsilon = 1e-9);
        assert_relative_eq!(t_spring_n / reeling_in, ratio, epsilon = 1e-9);
        // At rest no friction acts; without friction no ratio.
        assert_eq!(
            robot_side_tension_n(t_spring_n, 0.1, FRAC_PI_2, 0.0, 0.005),
            t_spring_n
        );
        assert_eq!(
            robot_side_tension_n(t_spring_n, 0.0, FRAC_PI_2, 0.5, 0.005),
            t_spring_n
        );
        // rig-facts: 4.5° of exit deflection alone gives under 1 %.
        let deflection_rad = (0.15f64 / 1.9).atan();
        assert!(capstan_ratio(0.1, total_wrap_rad(0.0, deflection_rad)) < 1.01);
    }

    #[test]
    fn guide_only_dissipates() {
        for v_mps in [-1.0, -1e-3, 0.0, 1e-3, 1.0] {
            let t_robot = robot_side_tension_n(117.2, 0.15, 2.0, v_mps, 0.005);
            assert!((t_robot - 117.2) * v_mps >= 0.0);
        }
    }
}
