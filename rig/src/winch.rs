//! The active offload's winch: a drum on a geared servo motor that reels the
//! rope in and pays it out (`rig.offload = "active"`, like NASA's ARGOS, whose
//! "inertia of the overhead system is eliminated by an active motor and
//! control system", Dungan, Cunningham & Poncia, *Generating a Reduced
//! Gravity Environment on Earth*, 18th IAA Humans in Space Symposium, 2011).
//!
//! The winch has one coordinate, the payout `x` (rope paid out towards the
//! robot, m; `ẋ > 0` paying out), shared with the rig's tensioner slot
//! (`rig::system`): `m_eff ẍ = T − F_m`, with the rope tension `T` at the drum
//! and the motor's pull on the rope `F_m = τ_m G / r` ([`effective_mass_kg`],
//! [`available_force_n`], [`current_loop_step_n`], [`electrical_power_w`]).
//!
//! Every default is an *estimate* for a winch sized to a 10–20 kg legged
//! robot at lunar gravity (a peak pull about 1.5× the ~130 N offload, a rope
//! speed above the walk's): ARGOS itself is sized to people (300 lb at
//! 10 ft/s, 750 lb at 4 ft/s, NASA's figures quoted by Protothema, 2017) and
//! publishes no drum or motor data.

use crate::error::{RigError, check_positive, check_range};
use serde::{Deserialize, Serialize};

/// Parameters of the winch: drum, gearbox and motor (`[rig.winch]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WinchParams {
    /// Radius of the drum where the rope winds, m. Default 0.03 m
    /// (*estimate*: a Ø 60 mm drum, over 20 rope diameters for a 2 mm rope).
    /// Range (0, 1].
    pub drum_radius_m: f64,
    /// Moment of inertia of the drum about its axle, kg·m². Default
    /// 1.5e-4 kg·m² (*estimate*: a 0.3 kg aluminium drum of radius 0.03 m).
    /// Range (0, 10].
    pub drum_inertia_kgm2: f64,
    /// Gear ratio motor : drum, –. Default 6 (*estimate*: one planetary
    /// stage). Range [1, 200].
    pub gear_ratio: f64,
    /// Moment of inertia of the motor's rotor, kg·m². Default 1.2e-5 kg·m²
    /// (*estimate*: a 100–200 W brushless servo motor). Range [0, 1].
    pub rotor_inertia_kgm2: f64,
    /// Peak motor torque (the drive's current limit), N·m. Default 1.0 N·m
    /// (*estimate*: a peak pull of 1.0 · 6 / 0.03 = 200 N). Range (0, 1000].
    /// Switch: `switches.motor_saturation`.
    pub peak_torque_nm: f64,
    /// No-load speed of the motor at the supply voltage, rad/s: the motoring
    /// torque falls linearly to zero there. Default 500 rad/s (*estimate*:
    /// 4800 rpm; a rope speed of 500 / 6 · 0.03 = 2.5 m/s, the order of
    /// ARGOS's 3 m/s at light load). Range (0, 1e4]. Switch:
    /// `switches.motor_saturation`.
    pub no_load_speed_radps: f64,
    /// Torque constant of the motor, N·m/A. Default 0.07 N·m/A
    /// (*estimate*). Range (0, 10].
    pub torque_constant_nm_per_a: f64,
    /// Winding resistance of the motor (phase to phase), Ω. Default 0.3 Ω
    /// (*estimate*). Range [0, 100].
    pub winding_resistance_ohm: f64,
    /// Bandwidth of the drive's current (torque) loop, Hz: the motor's torque
    /// follows the command as a first-order lag of this corner frequency.
    /// Default 1000 Hz (*estimate*: servo drives close the current loop at
    /// 1–3 kHz). Range (0, 1e5]. Switch: `switches.current_loop_lag`.
    pub current_loop_bandwidth_hz: f64,
}

impl Default for WinchParams {
    fn default() -> Self {
        Self {
            drum_radius_m: 0.03,
            drum_inertia_kgm2: 1.5e-4,
            gear_ratio: 6.0,
            rotor_inertia_kgm2: 1.2e-5,
            peak_torque_nm: 1.0,
            no_load_speed_radps: 500.0,
            torque_constant_nm_per_a: 0.07,
            winding_resistance_ohm: 0.3,
            current_loop_bandwidth_hz: 1000.0,
        }
    }
}

impl WinchParams {
    /// Check every field's range.
    pub fn validate(&self) -> Result<(), RigError> {
        check_positive("winch.drum_radius_m", self.drum_radius_m, 1.0)?;
        check_positive("winch.drum_inertia_kgm2", self.drum_inertia_kgm2, 10.0)?;
        check_range("winch.gear_ratio", self.gear_ratio, 1.0, 200.0)?;
        check_range(
            "winch.rotor_inertia_kgm2",
            self.rotor_inertia_kgm2,
            0.0,
            1.0,
        )?;
        check_positive("winch.peak_torque_nm", self.peak_torque_nm, 1000.0)?;
        check_positive("winch.no_load_speed_radps", self.no_load_speed_radps, 1.0e4)?;
        check_positive(
            "winch.torque_constant_nm_per_a",
            self.torque_constant_nm_per_a,
            10.0,
        )?;
        check_range(
            "winch.winding_resistance_ohm",
            self.winding_resistance_ohm,
            0.0,
            100.0,
        )?;
        check_positive(
            "winch.current_loop_bandwidth_hz",
            self.current_loop_bandwidth_hz,
            1.0e5,
        )?;
        Ok(())
    }

    /// Effective mass of the winch along the rope, kg ([`effective_mass_kg`]).
    pub fn effective_mass_kg(&self) -> f64 {
        effective_mass_kg(
            self.drum_inertia_kgm2,
            self.rotor_inertia_kgm2,
            self.gear_ratio,
            self.drum_radius_m,
        )
    }

    /// Peak pull of the motor on the rope, N: `τ_peak G / r`.
    pub fn peak_force_n(&self) -> f64 {
        self.peak_torque_nm * self.gear_ratio / self.drum_radius_m
    }

    /// Rope speed at the motor's no-load speed, m/s: `ω₀ r / G`.
    pub fn no_load_rope_speed_mps(&self) -> f64 {
        self.no_load_speed_radps * self.drum_radius_m / self.gear_ratio
    }
}

/// Effective mass of a geared drum along its rope, kg:
/// `m_eff = (J_drum + G² J_rotor) / r²` (the rotor turns G times faster than
/// the drum, so its inertia counts G² times; the rope moves `r` per radian of
/// the drum).
pub fn effective_mass_kg(
    drum_inertia_kgm2: f64,
    rotor_inertia_kgm2: f64,
    gear_ratio: f64,
    drum_radius_m: f64,
) -> f64 {
    (drum_inertia_kgm2 + gear_ratio * gear_ratio * rotor_inertia_kgm2)
        / (drum_radius_m * drum_radius_m)
}

/// The pull the motor can put on the rope, N, for a commanded pull
/// `command_n` at payout rate `v_mps` (positive: paying out), with the peak
/// pull `F_peak = τ_peak G / r` and the no-load rope speed `v₀ = ω₀ r / G`:
/// a voltage-limited DC motor's torque–speed line in the motoring quadrant
/// (pull and reel-in together, `F v < 0`): `|F| ≤ F_peak (1 − |v| / v₀)`,
/// clamped at 0; the full `F_peak` when braking (`F v ≥ 0`, the drive's
/// current limit only). Returns the pull and whether it was limited.
pub fn available_force_n(command_n: f64, v_mps: f64, peak_n: f64, no_load_mps: f64) -> (f64, bool) {
    let limit_n = if command_n * v_mps < 0.0 {
        peak_n * (1.0 - v_mps.abs() / no_load_mps).max(0.0)
    } else {
        peak_n
    };
    if command_n.abs() > limit_n {
        (limit_n.copysign(command_n), true)
    } else {
        (command_n, false)
    }
}

/// One step of length `h_s` of the current loop: the pull follows the
/// command as a first-order lag of corner frequency `f_c`, solved exactly
/// over the step for a command held constant:
/// `F₁ = F₀ + (1 − e^(−2π f_c h)) (F_cmd − F₀)`.
pub fn current_loop_step_n(force_n: f64, command_n: f64, bandwidth_hz: f64, h_s: f64) -> f64 {
    let alpha = 1.0 - (-std::f64::consts::TAU * bandwidth_hz * h_s).exp();
    force_n + alpha * (command_n - force_n)
}

/// Electrical power the motor draws, W, pulling `force_n` on the rope at
/// payout rate `v_mps`: the mechanical power it puts into the rope,
/// `−F v` (positive when it reels in against the tension), plus the copper
/// loss `R I²` with `I = τ / k_t = F r / (G k_t)`. Negative when it
/// regenerates.
pub fn electrical_power_w(force_n: f64, v_mps: f64, params: &WinchParams) -> f64 {
    let current_a =
        force_n * params.drum_radius_m / (params.gear_ratio * params.torque_constant_nm_per_a);
    -force_n * v_mps + params.winding_resistance_ohm * current_a * current_a
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn effective_mass_peak_force_and_speed() {
        let p = WinchParams::default();
        p.validate().expect("defaults valid");
        assert_relative_eq!(
            p.effective_mass_kg(),
            (1.5e-4 + 36.0 * 1.2e-5) / 9.0e-4,
            epsilon = 1e-12
        );
        assert_relative_eq!(p.peak_force_n(), 200.0, epsilon = 1e-9);
        assert_relative_eq!(p.no_load_rope_speed_mps(), 2.5, epsilon = 1e-12);
    }

    #[test]
    fn the_torque_speed_line_limits_motoring_only() {
        // braking (pulling while paying out): the current limit alone
        assert_eq!(available_force_n(150.0, 2.0, 200.0, 2.5), (150.0, false));
        assert_eq!(available_force_n(250.0, 2.0, 200.0, 2.5), (200.0, true));
        // motoring (pulling while reeling in): the line F_peak (1 − |v|/v0)
        let (f, limited) = available_force_n(150.0, -1.25, 200.0, 2.5);
        assert!(limited);
        assert_relative_eq!(f, 100.0, epsilon = 1e-12);
        assert_eq!(available_force_n(150.0, -3.0, 200.0, 2.5), (0.0, true));
        assert_eq!(available_force_n(-250.0, -1.0, 200.0, 2.5), (-200.0, true));
    }

    #[test]
    fn current_loop_is_the_exact_first_order_lag() {
        let tau_s = 1.0 / (std::f64::consts::TAU * 100.0);
        let mut f = 0.0;
        for _ in 0..10 {
            f = current_loop_step_n(f, 1.0, 100.0, tau_s / 10.0);
        }
        assert_relative_eq!(f, 1.0 - (-1.0f64).exp(), epsilon = 1e-12);
    }

    #[test]
    fn power_is_mechanical_plus_copper() {
        let p = WinchParams::default();
        // holding still: copper loss only, I = F r / (G k_t)
        let i = 120.0 * 0.03 / (6.0 * 0.07);
        assert_relative_eq!(
            electrical_power_w(120.0, 0.0, &p),
            0.3 * i * i,
            epsilon = 1e-9
        );
        // reeling in at 0.1 m/s: 12 W more; paying out: 12 W less
        assert_relative_eq!(
            electrical_power_w(120.0, -0.1, &p) - electrical_power_w(120.0, 0.1, &p),
            24.0,
            epsilon = 1e-9
        );
    }
}
