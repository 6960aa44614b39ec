//! The seed paper's actuator power model, per joint and summed, with window
//! averages and gait cycles counted from foot touch-downs.
//!
//! Per joint (paper, energy penalty):
//! `P_joint = max(τ·q̇, 0) − min(η_recup·τ·q̇, 0)` (mechanical power drawn; with
//! η_recup = 0 regenerated power is lost, with η_recup = 1 it is fully returned),
//! `P_winding = (τ / (G·k_t))² · R` (copper loss of the motor current).

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use thiserror::Error;

/// Errors from bad power-model parameters.
#[derive(Debug, Error, PartialEq)]
pub enum PowerError {
    /// A parameter was out of range.
    #[error("power parameter {name} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// Name.
        name: &'static str,
        /// Value.
        value: f64,
        /// Allowed range.
        allowed: &'static str,
    },
}

/// Power-model parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PowerParams {
    /// Recuperation efficiency η_recup (-), default 0 (paper: Magnecko cannot recuperate); range [0, 1].
    pub eta_recup: f64,
    /// Gear ratio G (-), default 9 (*estimate*, see `magnecko`); > 0.
    pub gear_ratio: f64,
    /// Motor torque constant k_t (N m/A), default 0.1 (*estimate*); > 0.
    pub torque_constant_nm_per_a: f64,
    /// Winding resistance R (Ω), default 0.15 (*estimate*); ≥ 0.
    pub winding_resistance_ohm: f64,
}

impl Default for PowerParams {
    fn default() -> Self {
        crate::magnecko::power_params()
    }
}

impl PowerParams {
    /// Check every field's range.
    pub fn validate(&self) -> Result<(), PowerError> {
        let check = |name, value: f64, ok: bool, allowed| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(PowerError::OutOfRange {
                    name,
                    value,
                    allowed,
                })
            }
        };
        check(
            "eta_recup",
            self.eta_recup,
            (0.0..=1.0).contains(&self.eta_recup),
            "[0, 1]",
        )?;
        check("gear_ratio", self.gear_ratio, self.gear_ratio > 0.0, "> 0")?;
        check(
            "torque_constant_nm_per_a",
            self.torque_constant_nm_per_a,
            self.torque_constant_nm_per_a > 0.0,
            "> 0",
        )?;
        check(
            "winding_resistance_ohm",
            self.winding_resistance_ohm,
            self.winding_resistance_ohm >= 0.0,
            ">= 0",
        )
    }
}

/// Mechanical joint power (W): `max(τ q̇, 0) − min(η τ q̇, 0)` (paper).
pub fn joint_mechanical_power_w(tau_nm: f64, qdot_radps: f64, eta_recup: f64) -> f64 {
    let p = tau_nm * qdot_radps;
    p.max(0.0) - (eta_recup * p).min(0.0)
}

/// Winding (copper) loss (W): `(τ / (G k_t))² R` (paper).
pub fn winding_loss_w(tau_nm: f64, params: &PowerParams) -> f64 {
    let i_a = tau_nm / (params.gear_ratio * params.torque_constant_nm_per_a);
    i_a * i_a * params.winding_resistance_ohm
}

/// Power of one step, summed over the joints.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PowerSample {
    /// Σ mechanical joint power (W).
    pub mechanical_w: f64,
    /// Σ winding loss (W).
    pub winding_w: f64,
}

impl PowerSample {
    /// Mechanical + winding (W).
    pub fn total_w(&self) -> f64 {
        self.mechanical_w + self.winding_w
    }
}

/// Per-step power summed over joints (torques and velocities in model joint order).
pub fn power_sample(tau_nm: &[f64], qdot_radps: &[f64], params: &PowerParams) -> PowerSample {
    let mut s = PowerSample::default();
    for (t, v) in tau_nm.iter().zip(qdot_radps) {
        s.mechanical_w += joint_mechanical_power_w(*t, *v, params.eta_recup);
        s.winding_w += winding_loss_w(*t, params);
    }
    s
}

/// Accumulates power over time: totals, a sliding-window average and gait cycles
/// (touch-downs of a reference foot: one touch-down = one gait cycle).
#[derive(Debug, Clone)]
pub struct PowerMeter {
    params: PowerParams,
    window_s: f64,
    window: VecDeque<(f64, PowerSample)>,
    window_sum: PowerSample,
    window_time_s: f64,
    /// Energy since the start (J), mechanical and winding.
    pub energy_j: PowerSample,
    /// Time since the start (s).
    pub time_s: f64,
    /// Touch-downs counted per foot.
    pub touchdowns: Vec<usize>,
    last_contact: Vec<bool>,
}

impl PowerMeter {
    /// A meter averaging over `window_s` (s, > 0; the paper uses 15 s) for `num_feet` feet.
    pub fn new(params: PowerParams, window_s: f64, num_feet: usize) -> Result<Self, PowerError> {
        params.validate()?;
        if !(window_s.is_finite() && window_s > 0.0) {
            return Err(PowerError::OutOfRange {
                name: "window_s",
                value: window_s,
                allowed: "> 0",
            });
        }
        Ok(Self {
            params,
            window_s,
            window: VecDeque::new(),
            window_sum: PowerSample::default(),
            window_time_s: 0.0,
            energy_j: PowerSample::default(),
            time_s: 0.0,
            touchdowns: vec![0; num_feet],
            last_contact: vec![true; num_feet],
        })
    }

    /// Record one step of `dt_s` with the joint torques/velocities and foot contact states;
    /// returns this step's power.
    pub fn record(
        &mut self,
        dt_s: f64,
        tau_nm: &[f64],
        qdot_radps: &[f64],
        feet_in_contact: &[bool],
    ) -> PowerSample {
        let s = power_sample(tau_nm, qdot_radps, &self.params);
        self.energy_j.mechanical_w += s.mechanical_w * dt_s;
        self.energy_j.winding_w += s.winding_w * dt_s;
        self.time_s += dt_s;
        self.window.push_back((dt_s, s));
        self.window_sum.mechanical_w += s.mechanical_w * dt_s;
        self.window_sum.winding_w += s.winding_w * dt_s;
        self.window_time_s += dt_s;
        while self.window_time_s > self.window_s + 1e-12 {
            let Some((d, old)) = self.window.pop_front() else {
                break;
            };
            self.window_sum.mechanical_w -= old.mechanical_w * d;
            self.window_sum.winding_w -= old.winding_w * d;
            self.window_time_s -= d;
        }
        for (i, &c) in feet_in_contact
            .iter()
            .enumerate()
            .take(self.touchdowns.len())
        {
            if c && !self.last_contact[i] {
                self.touchdowns[i] += 1;
            }
            self.last_contact[i] = c;
        }
        s
    }

    /// Average power over the last window (W).
    pub fn window_average(&self) -> PowerSample {
        if self.window_time_s <= 0.0 {
            return PowerSample::default();
        }
        PowerSample {
            mechanical_w: self.window_sum.mechanical_w / self.window_time_s,
            winding_w: self.window_sum.winding_w / self.window_time_s,
        }
    }

    /// Average power since the start (W).
    pub fn average(&self) -> PowerSample {
        if self.time_s <= 0.0 {
            return PowerSample::default();
        }
        PowerSample {
            mechanical_w: self.energy_j.mechanical_w / self.time_s,
            winding_w: self.energy_j.winding_w / self.time_s,
        }
    }

    /// Gait cycles: the mean number of touch-downs per foot.
    pub fn gait_cycles(&self) -> f64 {
        if self.touchdowns.is_empty() {
            return 0.0;
        }
        self.touchdowns.iter().sum::<usize>() as f64 / self.touchdowns.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn params(eta: f64) -> PowerParams {
        PowerParams {
            eta_recup: eta,
            gear_ratio: 10.0,
            torque_constant_nm_per_a: 0.1,
            winding_resistance_ohm: 0.5,
        }
    }

    #[test]
    fn hand_computed_values_eta_zero_and_one() {
        // joint 1 drives: τ=2, q̇=3 → +6 W; joint 2 brakes: τ=−4, q̇=1.5 → −6 W.
        let tau = [2.0, -4.0];
        let qd = [3.0, 1.5];
        // winding: (2/1)²·0.5 = 2 W, (4/1)²·0.5 = 8 W
        let s0 = power_sample(&tau, &qd, &params(0.0));
        assert_relative_eq!(s0.mechanical_w, 6.0, epsilon = 1e-12); // braking power lost: counts 0
        assert_relative_eq!(s0.winding_w, 10.0, epsilon = 1e-12);
        let s1 = power_sample(&tau, &qd, &params(1.0));
        assert_relative_eq!(s1.mechanical_w, 12.0, epsilon = 1e-12); // 6 − min(−6, 0) = 6 + 6
        assert_relative_eq!(s1.total_w(), 22.0, epsilon = 1e-12);
    }

    #[test]
    fn window_average_and_gait_cycles() {
        let mut m = PowerMeter::new(params(0.0), 1.0, 1).unwrap();
        // 2 s at 1 W mechanical (τ=1, q̇=1; winding (1/(10·0.1))²·0.5 = 0.5 W), contact toggled each 0.5 s
        for k in 0..200 {
            let c = (k / 50) % 2 == 0;
            m.record(0.01, &[1.0], &[1.0], &[c]);
        }
        assert_relative_eq!(m.window_average().mechanical_w, 1.0, epsilon = 1e-9);
        assert_relative_eq!(m.average().winding_w, 0.5, epsilon = 1e-9);
        assert_eq!(m.touchdowns[0], 1); // touch-down at k=100 (start counts as in contact)
        assert!(PowerMeter::new(params(2.0), 1.0, 1).is_err());
    }
}
