//! Counterweight offload: a mass on a rope over a pulley (design alternative).
//!
//! Law (see [`counterweight_pull_n`]): the counterweight pulls the rope with
//! `F = m g + F_friction(v)`, and its mass plus the pulley's inertia,
//! `m_eff = m + I / r²`, adds to the vertical inertia that the robot feels
//! (rig-facts: a counterweight adds its full mass; the paper: about 13 kg).

use crate::error::{RigError, check_positive, check_range};
use serde::{Deserialize, Serialize};

/// Parameters of the counterweight architecture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CounterweightParams {
    /// Counterweight mass, kg. Default 13.0 kg (paper: "about 13 kg required
    /// for a simple counterweight"). Range (0, 500].
    pub mass_kg: f64,
    /// Gravity acting on the counterweight, m/s². Default 9.81 (Earth).
    /// Range (0, 30].
    pub gravity_mps2: f64,
    /// Moment of inertia of the pulley about its axle, kg·m². Default
    /// 2.0e-3 kg·m² (*estimate*: 0.1 m aluminium pulley). Range 0 to 10.
    pub pulley_inertia_kgm2: f64,
    /// Radius of the pulley where the rope runs, m. Default 0.05 m
    /// (*estimate*). Range (0, 2].
    pub pulley_radius_m: f64,
    /// Half-width of the pulley bearing's friction band, N at the rope.
    /// Default 0.5 N (*estimate*). Range 0 to 100.
    pub friction_n: f64,
    /// Speed scale of the smooth friction law `tanh(v / v_s)`, m/s.
    /// Default 0.005 m/s (*assumption*). Range (0, 1].
    pub friction_smoothing_mps: f64,
    /// How far the counterweight can rise (rope paid out towards the robot)
    /// from its start height before it hits the top, m. Default 1.0 m
    /// (*estimate*). Range (0, 20].
    pub rise_max_m: f64,
    /// How far it can fall from its start height before it lands, m.
    /// Default 1.0 m (*estimate*). Range (0, 20].
    pub fall_max_m: f64,
}

impl Default for CounterweightParams {
    fn default() -> Self {
        Self {
            mass_kg: 13.0,
            gravity_mps2: 9.81,
            pulley_inertia_kgm2: 2.0e-3,
            pulley_radius_m: 0.05,
            friction_n: 0.5,
            friction_smoothing_mps: 0.005,
            rise_max_m: 1.0,
            fall_max_m: 1.0,
        }
    }
}

impl CounterweightParams {
    /// Effective mass along the rope, kg: `m + I / r²`.
    pub fn effective_mass_kg(&self) -> f64 {
        self.mass_kg + self.pulley_inertia_kgm2 / (self.pulley_radius_m * self.pulley_radius_m)
    }

    /// Static pull of the counterweight on the rope, N: `m g`.
    pub fn weight_n(&self) -> f64 {
        self.mass_kg * self.gravity_mps2
    }

    /// Check every field's range.
    pub fn validate(&self) -> Result<(), RigError> {
        check_positive("counterweight.mass_kg", self.mass_kg, 500.0)?;
        check_positive("counterweight.gravity_mps2", self.gravity_mps2, 30.0)?;
        check_range(
            "counterweight.pulley_inertia_kgm2",
            self.pulley_inertia_kgm2,
            0.0,
            10.0,
        )?;
        check_positive("counterweight.pulley_radius_m", self.pulley_radius_m, 2.0)?;
        check_range("counterweight.friction_n", self.friction_n, 0.0, 100.0)?;
        check_positive(
            "counterweight.friction_smoothing_mps",
            self.friction_smoothing_mps,
            1.0,
        )?;
        check_positive("counterweight.rise_max_m", self.rise_max_m, 20.0)?;
        check_positive("counterweight.fall_max_m", self.fall_max_m, 20.0)?;
        Ok(())
    }
}

/// Pull of the counterweight on the rope at payout rate `v` (rope moving
/// towards the robot lifts the counterweight), N, excluding inertia:
/// `F = m g + F_band tanh(v / v_s)`. Inertia `m_eff ẍ` is added by the
/// integrator with [`CounterweightParams::effective_mass_kg`].
pub fn counterweight_pull_n(weight_n: f64, friction_n: f64, smoothing_mps: f64, v_mps: f64) -> f64 {
    weight_n + friction_n * (v_mps / smoothing_mps).tanh()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn inertia_adds_full_mass_plus_pulley() {
        let p = CounterweightParams::default();
        assert_relative_eq!(p.effective_mass_kg(), 13.0 + 0.8, epsilon = 1e-12);
        assert_relative_eq!(p.weight_n(), 127.53, epsilon = 1e-9);
        assert!(
            counterweight_pull_n(100.0, 0.5, 0.005, 1.0)
                > counterweight_pull_n(100.0, 0.5, 0.005, -1.0)
        );
    }
}
