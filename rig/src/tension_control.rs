//! The active offload's tension controller: a sampled PI loop on the
//! load cell's reading with rope-speed damping and the rope end's
//! acceleration fed forward, running at `loop_rate_hz`, its command reaching
//! the motor's current loop `delay_s` later.
//!
//! # The law ([`command_n`])
//!
//! At each sample k (period `T_s = 1 / loop_rate_hz`), with the set point
//! `T*`, the filtered load-cell reading `y`, the error `e = T* − y`, the
//! payout rate `ẋ` (drum encoder) and the rope end's rate `ρ̇` and
//! acceleration `ρ̈` (the attachment's motion along the rope, measured on the
//! robot side, as ARGOS tracks its subject; with `rope_feedforward = false`
//! both are taken as 0):
//!
//! `F_cmd = T* + K_p e + K_i Σ e T_s + b (ẋ − ρ̇) − m_eff ρ̈`.
//!
//! The damping `b` acts on the rope's stretch rate (ẋ − ρ̇), so that a robot
//! walking at a steady rope speed is not braked; `−m_eff ρ̈` is the pull
//! that lets the drum follow the rope end's acceleration at constant
//! tension. The integral stops while the motor saturates (anti-windup).
//!
//! # The closed-loop step response ([`LinearLoop`])
//!
//! Take the attachment fixed (`ρ̇ = ρ̈ = 0`), the guide frictionless, the
//! load cell exact (no noise, offset or filter), no delay, no current-loop
//! lag, no saturation, and the loop sampled fast against its dynamics. With
//! the rope's stretch `u = ℓ − L0` (stiffness `k = EA / L0`, damping `c`,
//! tension `T = k u + c u̇`) and the payout `x` (`u̇ = −ẋ`), the winch
//! `m_eff ẍ = T − F_m` and `F_m = F_cmd` give, with `z = ∫ e dt`:
//!
//! `m ü + ((1 + K_p) c + b) u̇ + (1 + K_p) k u = (1 + K_p) T* + K_i z`,
//! `ż = T* − k u − c u̇`.
//!
//! Linear in the state `s = (u, u̇, z)`: `ṡ = A s + B T*` with
//!
//! ```text
//! A = [ 0                 1                        0       ]
//!     [ −(1 + K_p) k / m  −((1 + K_p) c + b) / m   K_i / m ]
//!     [ −k                −c                       0       ]
//! B = [ 0, (1 + K_p) / m, 1 ]ᵀ
//! ```
//!
//! From equilibrium at `T0` (`u = T0 / k`, `z = 0`), a step of the set
//! point by `ΔT` gives `s(t) = s0 + A⁻¹ (e^(A t) − I) B ΔT` and
//! `T(t) = T0 + (k, c, 0) · (s(t) − s0)`, the closed form that
//! [`LinearLoop::tension_n`] evaluates (`e^(A t)` by nalgebra's matrix
//! exponential); the tension settles at `T0 + ΔT`.
//!
//! With `K_i = 0` and `c = 0` the loop is the classic second-order system
//! `ω_n² = (1 + K_p) k / m`, `2 ζ ω_n = b / m`: overshoot
//! `M_p = e^(−π ζ / √(1 − ζ²))`, 0–100 % rise time
//! `t_r = (π − arccos ζ) / (ω_n √(1 − ζ²))` ([`second_order_overshoot`],
//! [`second_order_rise_time_s`]); the rope's damping adds a zero and the
//! integral a slow pole, which the matrix form holds exactly.
//!
//! Defaults are *estimates* (no ARGOS gains are published): with the default
//! winch (m_eff ≈ 0.65 kg) on the paper's rig (k ≈ 19 kN/m) they give
//! `ω_n` ≈ 240 rad/s and ζ ≈ 0.6, a loop well inside 1 kHz sampling.

use std::collections::VecDeque;

use crate::error::{RigError, check_positive, check_range};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Parameters of the tension controller (`[rig.tension_control]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TensionControlParams {
    /// The tension set point at the load cell, N. Absent (default): the
    /// coupled simulation sets it to the offload that the target gravity
    /// requires for the robot as rigged (its share on the rope), computed
    /// from the built model; `rig::Rig::new` rejects an active rig without
    /// one. Range (0, 1e4].
    pub set_point_n: Option<f64>,
    /// Proportional gain on the tension error, –. Default 1.0 (*estimate*:
    /// halves the inertia the robot feels through a stiff rope). Range
    /// [0, 100].
    pub kp: f64,
    /// Integral gain on the tension error, 1/s. Default 20 /s (*estimate*:
    /// removes a steady error such as the guide's friction within ~0.1 s).
    /// Range [0, 1e4].
    pub ki_per_s: f64,
    /// Damping on the rope's stretch rate ẋ − ρ̇ (ẋ alone without the rope
    /// feed-forward), N·s/m. Default 90 N·s/m (*estimate*: ζ ≈ 0.6 with the
    /// default winch on the paper's rope). Range [0, 1e5].
    pub damping_ns_per_m: f64,
    /// Whether the controller measures the rope end's motion (rate and
    /// acceleration along the rope at the attachment) and feeds it forward.
    /// Default `true` (ARGOS tracks its subject). A design choice, not an
    /// imperfection.
    pub rope_feedforward: bool,
    /// Sample rate of the loop, Hz. Default 1000 Hz (*estimate*: a typical
    /// servo force loop). Range [10, 1e5].
    pub loop_rate_hz: f64,
    /// Delay from the sample to the motor's torque command, s. Default
    /// 1 ms (*estimate*: one fieldbus cycle). Range [0, 0.1]. Switch:
    /// `switches.control_delay`.
    pub delay_s: f64,
}

impl Default for TensionControlParams {
    fn default() -> Self {
        Self {
            set_point_n: None,
            kp: 1.0,
            ki_per_s: 20.0,
            damping_ns_per_m: 90.0,
            rope_feedforward: true,
            loop_rate_hz: 1000.0,
            delay_s: 1.0e-3,
        }
    }
}

impl TensionControlParams {
    /// Check every field's range.
    pub fn validate(&self) -> Result<(), RigError> {
        if let Some(t) = self.set_point_n {
            check_positive("tension_control.set_point_n", t, 1.0e4)?;
        }
        check_range("tension_control.kp", self.kp, 0.0, 100.0)?;
        check_range("tension_control.ki_per_s", self.ki_per_s, 0.0, 1.0e4)?;
        check_range(
            "tension_control.damping_ns_per_m",
            self.damping_ns_per_m,
            0.0,
            1.0e5,
        )?;
        check_range(
            "tension_control.loop_rate_hz",
            self.loop_rate_hz,
            10.0,
            1.0e5,
        )?;
        check_range("tension_control.delay_s", self.delay_s, 0.0, 0.1)?;
        Ok(())
    }

    /// The sample period, s.
    pub fn period_s(&self) -> f64 {
        1.0 / self.loop_rate_hz
    }
}

/// What the controller reads at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Filtered load-cell reading, N.
    pub tension_n: f64,
    /// Drum payout rate ẋ, m/s.
    pub payout_rate_mps: f64,
    /// Rope end's rate ρ̇ along the rope, m/s (0 without feed-forward).
    pub rope_end_rate_mps: f64,
    /// Rope end's acceleration ρ̈ along the rope, m/s² (0 without
    /// feed-forward).
    pub rope_end_accel_mps2: f64,
}

/// The controller's force law at one sample, N:
/// `F_cmd = T* + K_p e + I + b (ẋ − ρ̇) − m_eff ρ̈` with `e = T* − y` and the
/// integral term `I` (N) already summed.
pub fn command_n(
    params: &TensionControlParams,
    set_point_n: f64,
    integral_n: f64,
    mass_kg: f64,
    m: &Measurement,
) -> f64 {
    let error_n = set_point_n - m.tension_n;
    set_point_n
        + params.kp * error_n
        + integral_n
        + params.damping_ns_per_m * (m.payout_rate_mps - m.rope_end_rate_mps)
        - mass_kg * m.rope_end_accel_mps2
}

/// The controller's state: the integral, the commands on their way to the
/// motor, and the sample clock.
#[derive(Debug, Clone)]
pub struct TensionController {
    params: TensionControlParams,
    set_point_n: f64,
    delay_s: f64,
    mass_kg: f64,
    integral_n: f64,
    /// Time since the start, s.
    time_s: f64,
    /// Time of the next sample, s.
    next_sample_s: f64,
    /// Commands issued, with the time they reach the motor.
    in_flight: VecDeque<(f64, f64)>,
    /// The command the motor's current loop follows now, N.
    command_n: f64,
}

impl TensionController {
    /// A controller holding `set_point_n`, the winch's effective mass
    /// `mass_kg` for the feed-forward, the delay on when `delay_on`; the
    /// motor starts commanded to the set point (the rig starts at rest).
    pub fn new(
        params: &TensionControlParams,
        set_point_n: f64,
        mass_kg: f64,
        delay_on: bool,
    ) -> Self {
        TensionController {
            delay_s: if delay_on { params.delay_s } else { 0.0 },
            params: params.clone(),
            set_point_n,
            mass_kg,
            integral_n: 0.0,
            time_s: 0.0,
            next_sample_s: 0.0,
            in_flight: VecDeque::new(),
            command_n: set_point_n,
        }
    }

    /// The sample rate, Hz.
    pub fn loop_rate_hz(&self) -> f64 {
        self.params.loop_rate_hz
    }

    /// The set point, N.
    pub fn set_point_n(&self) -> f64 {
        self.set_point_n
    }

    /// Change the set point (a step input), N.
    pub fn set_set_point_n(&mut self, set_point_n: f64) {
        self.set_point_n = set_point_n;
    }

    /// The command the motor follows now, N.
    pub fn command_n(&self) -> f64 {
        self.command_n
    }

    /// Whether a sample falls in `[t, t + h)` from now.
    pub fn sample_due(&self, h_s: f64) -> bool {
        self.next_sample_s < self.time_s + 0.5 * h_s
    }

    /// Take a sample now: `read` gives the measurement (called once); the
    /// new command leaves for the motor after the delay. `saturated`: the
    /// motor is limited now (the integral holds).
    pub fn sample(&mut self, m: &Measurement, saturated: bool) {
        let period_s = self.params.period_s();
        if !saturated {
            self.integral_n += self.params.ki_per_s * (self.set_point_n - m.tension_n) * period_s;
        }
        let f = command_n(
            &self.params,
            self.set_point_n,
            self.integral_n,
            self.mass_kg,
            m,
        );
        self.in_flight.push_back((self.time_s + self.delay_s, f));
        self.next_sample_s += period_s;
    }

    /// Advance the clock by `h_s` after the commands due by now reached the
    /// motor; returns the command the current loop follows over the step.
    pub fn advance(&mut self, h_s: f64) -> f64 {
        while let Some(&(t, f)) = self.in_flight.front() {
            if t <= self.time_s + 1e-12 {
                self.command_n = f;
                self.in_flight.pop_front();
            } else {
                break;
            }
        }
        self.time_s += h_s;
        self.command_n
    }
}

/// The linearised closed loop of a fixed attachment (module docs): winch,
/// rope and PI controller with damping, in continuous time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearLoop {
    /// Winch's effective mass m_eff, kg.
    pub mass_kg: f64,
    /// Rope stiffness k = EA / L0, N/m.
    pub stiffness_n_per_m: f64,
    /// Rope damping c, N·s/m.
    pub rope_damping_ns_per_m: f64,
    /// K_p, –.
    pub kp: f64,
    /// K_i, 1/s.
    pub ki_per_s: f64,
    /// Damping b, N·s/m.
    pub damping_ns_per_m: f64,
}

impl LinearLoop {
    /// The state matrix A and input vector B of `ṡ = A s + B T*`.
    pub fn matrices(&self) -> (Matrix3<f64>, Vector3<f64>) {
        let (m, k, c) = (
            self.mass_kg,
            self.stiffness_n_per_m,
            self.rope_damping_ns_per_m,
        );
        let g = 1.0 + self.kp;
        let a = Matrix3::new(
            0.0,
            1.0,
            0.0,
            -g * k / m,
            -(g * c + self.damping_ns_per_m) / m,
            self.ki_per_s / m,
            -k,
            -c,
            0.0,
        );
        (a, Vector3::new(0.0, g / m, 1.0))
    }

    /// Tension change `T(t) − T0` at time `t_s` after a set-point step of
    /// `step_n` from equilibrium, N: `(k, c, 0) · A⁻¹ (e^(A t) − I) B ΔT`.
    /// `None` when A is singular (k = 0 or K_i = 0 with c = 0 and k = 0).
    pub fn tension_change_n(&self, t_s: f64, step_n: f64) -> Option<f64> {
        let (a, b) = self.matrices();
        let a_inv = if self.ki_per_s > 0.0 {
            a.try_inverse()?
        } else {
            // K_i = 0: z does not feed back; solve the 2×2 block and let z run.
            let a2 = a.fixed_view::<2, 2>(0, 0).into_owned();
            let a2_inv = a2.try_inverse()?;
            let e2 = (a2 * t_s).exp();
            let s = a2_inv * (e2 - nalgebra::Matrix2::identity()) * b.fixed_rows::<2>(0) * step_n;
            return Some(self.stiffness_n_per_m * s[0] + self.rope_damping_ns_per_m * s[1]);
        };
        let s = a_inv * ((a * t_s).exp() - Matrix3::identity()) * b * step_n;
        Some(self.stiffness_n_per_m * s[0] + self.rope_damping_ns_per_m * s[1])
    }

    /// Natural frequency ω_n = √((1 + K_p) k / m), rad/s.
    pub fn natural_frequency_radps(&self) -> f64 {
        ((1.0 + self.kp) * self.stiffness_n_per_m / self.mass_kg).sqrt()
    }

    /// Damping ratio ζ = ((1 + K_p) c + b) / (2 m ω_n), –.
    pub fn damping_ratio(&self) -> f64 {
        ((1.0 + self.kp) * self.rope_damping_ns_per_m + self.damping_ns_per_m)
            / (2.0 * self.mass_kg * self.natural_frequency_radps())
    }
}

/// Overshoot of the second-order step response, fraction of the step:
/// `M_p = e^(−π ζ / √(1 − ζ²))` (0 for ζ ≥ 1).
pub fn second_order_overshoot(zeta: f64) -> f64 {
    if zeta >= 1.0 {
        0.0
    } else {
        (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
    }
}

/// 0–100 % rise time of the underdamped second-order step response, s:
/// `t_r = (π − arccos ζ) / (ω_n √(1 − ζ²))`.
pub fn second_order_rise_time_s(omega_n_radps: f64, zeta: f64) -> f64 {
    (std::f64::consts::PI - zeta.acos()) / (omega_n_radps * (1.0 - zeta * zeta).sqrt())
}

/// Rise time (first crossing of 10 % to first crossing of 90 % of the step,
/// linearly interpolated) and overshoot (largest excess over the step, as a
/// fraction of it) of a sampled step response `(t, T − T0)` to a step of
/// `step_n`. `None` when the response never reaches 90 %.
pub fn step_metrics(samples: &[(f64, f64)], step_n: f64) -> Option<(f64, f64)> {
    let crossing = |level: f64| {
        samples.windows(2).find_map(|w| {
            let (t0, y0) = w[0];
            let (t1, y1) = w[1];
            (y0 / step_n < level && y1 / step_n >= level)
                .then(|| t0 + (t1 - t0) * (level - y0 / step_n) / ((y1 - y0) / step_n))
        })
    };
    let t10 = crossing(0.1)?;
    let t90 = crossing(0.9)?;
    let peak = samples
        .iter()
        .map(|&(_, y)| y / step_n)
        .fold(f64::NEG_INFINITY, f64::max);
    Some((t90 - t10, (peak - 1.0).max(0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_matrix_form_reduces_to_the_classic_second_order() {
        // K_i = 0, c = 0: ω_n, ζ, overshoot and the 0–100 % rise time.
        let lp = LinearLoop {
            mass_kg: 2.0,
            stiffness_n_per_m: 20_000.0,
            rope_damping_ns_per_m: 0.0,
            kp: 1.0,
            ki_per_s: 0.0,
            damping_ns_per_m: 80.0,
        };
        let (wn, zeta) = (lp.natural_frequency_radps(), lp.damping_ratio());
        assert_relative_eq!(wn, 141.421_356_237, epsilon = 1e-6);
        assert_relative_eq!(zeta, 80.0 / (4.0 * wn), epsilon = 1e-12);
        let tr = second_order_rise_time_s(wn, zeta);
        assert_relative_eq!(lp.tension_change_n(tr, 1.0).unwrap(), 1.0, epsilon = 1e-9);
        let samples: Vec<(f64, f64)> = (0..20_000)
            .map(|i| {
                let t = i as f64 * 1e-5;
                (t, lp.tension_change_n(t, 1.0).unwrap())
            })
            .collect();
        let (_, overshoot) = step_metrics(&samples, 1.0).unwrap();
        assert_relative_eq!(overshoot, second_order_overshoot(zeta), epsilon = 1e-6);
        // with an integral the tension still settles at the step
        let pi = LinearLoop {
            ki_per_s: 20.0,
            rope_damping_ns_per_m: 50.0,
            ..lp
        };
        assert_relative_eq!(pi.tension_change_n(5.0, 3.0).unwrap(), 3.0, epsilon = 1e-6);
    }

    #[test]
    fn the_command_reaches_the_motor_after_the_delay() {
        let p = TensionControlParams::default();
        p.validate().expect("defaults valid");
        let mut c = TensionController::new(&p, 100.0, 1.0, true);
        let m = Measurement {
            tension_n: 90.0,
            payout_rate_mps: 0.0,
            rope_end_rate_mps: 0.0,
            rope_end_accel_mps2: 0.0,
        };
        let h = 1e-4;
        let mut commands = Vec::new();
        for _ in 0..30 {
            if c.sample_due(h) {
                c.sample(&m, false);
            }
            commands.push(c.advance(h));
        }
        // the first sample's command (100 + 1·10 + 20·10·1e-3 = 110.2 N)
        // reaches the motor 1 ms = 10 sub-steps later
        assert!(commands[..10].iter().all(|&f| f == 100.0), "{commands:?}");
        assert_relative_eq!(commands[10], 110.2, epsilon = 1e-9);
    }
}
