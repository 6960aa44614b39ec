//! The seed paper's actuator power model, per joint and summed, with window
//! averages and gait cycles counted from foot touch-downs.
//!
//! Per joint (paper, energy penalty):
//! `P_joint = max(τ·q̇, 0) − min(η_recup·τ·q̇, 0)` (mechanical power drawn; with
//! η_recup = 0 regenerated power is lost, with η_recup = 1 it is fully returned),
//! `P_winding = (τ / (G·k_t))² · R` (copper loss of the motor current), computed
//! only when the robot's motors are configured ([`MotorParams`]); without them the
//! winding loss is reported as not configured (`None`), never computed from
//! another robot's motors.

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

/// The motor behind each joint's gearbox, for the winding (copper) loss. No
/// default: these are a robot's own values (the built-in robot's are
/// `magnecko::power_params()`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorParams {
    /// Gear ratio G (-); > 0.
    pub gear_ratio: f64,
    /// Motor torque constant k_t (N m/A, motor side); > 0.
    pub torque_constant_nm_per_a: f64,
    /// Winding resistance R (Ω); ≥ 0.
    pub winding_resistance_ohm: f64,
}

/// Power-model parameters.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PowerParams {
    /// Recuperation efficiency η_recup (-), default 0 (no recuperation assumed;
    /// the paper's Magnecko cannot recuperate); range [0, 1].
    pub eta_recup: f64,
    /// The joints' motors. `None` (the default): not configured, so the winding
    /// loss is reported as not configured rather than computed from another
    /// robot's motors.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor: Option<MotorParams>,
    /// One motor per joint, in the model's joint order, for a robot whose
    /// joints have different motors (a profile's groups declaring different
    /// `motor`s). When not empty it replaces `motor`; its length must be the
    /// joint count. Default empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub joint_motors: Vec<MotorParams>,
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
        for motor in self.motor.iter().chain(&self.joint_motors) {
            check(
                "motor.gear_ratio",
                motor.gear_ratio,
                motor.gear_ratio > 0.0,
                "> 0",
            )?;
            check(
                "motor.torque_constant_nm_per_a",
                motor.torque_constant_nm_per_a,
                motor.torque_constant_nm_per_a > 0.0,
                "> 0",
            )?;
            check(
                "motor.winding_resistance_ohm",
                motor.winding_resistance_ohm,
                motor.winding_resistance_ohm >= 0.0,
                ">= 0",
            )?;
        }
        Ok(())
    }

    /// Whether the winding loss can be computed: a motor for every joint
    /// (`motor`, or `joint_motors`).
    pub fn is_configured(&self) -> bool {
        self.motor.is_some() || !self.joint_motors.is_empty()
    }

    /// Joint `k`'s motor: its entry of `joint_motors`, else `motor`.
    pub fn motor_of(&self, k: usize) -> Option<&MotorParams> {
        if self.joint_motors.is_empty() {
            self.motor.as_ref()
        } else {
            self.joint_motors.get(k)
        }
    }
}

/// Mechanical joint power (W): `max(τ q̇, 0) − min(η τ q̇, 0)` (paper).
pub fn joint_mechanical_power_w(tau_nm: f64, qdot_radps: f64, eta_recup: f64) -> f64 {
    let p = tau_nm * qdot_radps;
    p.max(0.0) - (eta_recup * p).min(0.0)
}

/// Winding (copper) loss (W): `(τ / (G k_t))² R` (paper).
pub fn winding_loss_w(tau_nm: f64, motor: &MotorParams) -> f64 {
    let i_a = tau_nm / (motor.gear_ratio * motor.torque_constant_nm_per_a);
    i_a * i_a * motor.winding_resistance_ohm
}

/// Power of one step (or the mean over some steps), summed over the joints.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PowerSample {
    /// Σ mechanical joint power (W).
    pub mechanical_w: f64,
    /// Σ winding loss (W); `None` when no motor is configured.
    pub winding_w: Option<f64>,
}

impl PowerSample {
    /// No power yet: zero mechanical power, and zero winding loss when `motor`
    /// is configured (else none).
    pub fn zero(params: &PowerParams) -> Self {
        Self {
            mechanical_w: 0.0,
            winding_w: params.is_configured().then_some(0.0),
        }
    }

    /// Mechanical + winding (W); `None` when the winding loss is not configured.
    pub fn total_w(&self) -> Option<f64> {
        self.winding_w.map(|w| self.mechanical_w + w)
    }

    /// Add `other` term by term (a winding loss stays not configured if either
    /// is).
    pub fn add(&mut self, other: &PowerSample) {
        self.mechanical_w += other.mechanical_w;
        self.winding_w = self.winding_w.zip(other.winding_w).map(|(a, b)| a + b);
    }

    /// `other` times `dt_s` added term by term (energy from power).
    pub fn add_scaled(&mut self, other: &PowerSample, dt_s: f64) {
        self.mechanical_w += other.mechanical_w * dt_s;
        self.winding_w = self
            .winding_w
            .zip(other.winding_w)
            .map(|(a, b)| a + b * dt_s);
    }

    /// Each term divided by `d`.
    pub fn divided_by(&self, d: f64) -> PowerSample {
        PowerSample {
            mechanical_w: self.mechanical_w / d,
            winding_w: self.winding_w.map(|w| w / d),
        }
    }
}

/// Per-step power summed over joints (torques and velocities in model joint
/// order); the winding loss only when a motor is configured, each joint's
/// with its own motor ([`PowerParams::motor_of`]; a joint beyond
/// `joint_motors` leaves the winding loss not configured).
pub fn power_sample(tau_nm: &[f64], qdot_radps: &[f64], params: &PowerParams) -> PowerSample {
    let mut mechanical_w = 0.0;
    for (t, v) in tau_nm.iter().zip(qdot_radps) {
        mechanical_w += joint_mechanical_power_w(*t, *v, params.eta_recup);
    }
    let winding_w = if params.is_configured() {
        tau_nm
            .iter()
            .enumerate()
            .map(|(k, t)| params.motor_of(k).map(|m| winding_loss_w(*t, m)))
            .sum::<Option<f64>>()
    } else {
        None
    };
    PowerSample {
        mechanical_w,
        winding_w,
    }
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
    /// Energy since the start (J), mechanical and winding (`None`: not
    /// configured).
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
        let zero = PowerSample::zero(&params);
        Ok(Self {
            params,
            window_s,
            window: VecDeque::new(),
            window_sum: zero,
            window_time_s: 0.0,
            energy_j: zero,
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
        self.energy_j.add_scaled(&s, dt_s);
        self.time_s += dt_s;
        self.window.push_back((dt_s, s));
        self.window_sum.add_scaled(&s, dt_s);
        self.window_time_s += dt_s;
        while self.window_time_s > self.window_s + 1e-12 {
            let Some((d, old)) = self.window.pop_front() else {
                break;
            };
            self.window_sum.add_scaled(&old, -d);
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
            return PowerSample::zero(&self.params);
        }
        self.window_sum.divided_by(self.window_time_s)
    }

    /// Average power since the start (W).
    pub fn average(&self) -> PowerSample {
        if self.time_s <= 0.0 {
            return PowerSample::zero(&self.params);
        }
        self.energy_j.divided_by(self.time_s)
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
            motor: Some(MotorParams {
                gear_ratio: 10.0,
                torque_constant_nm_per_a: 0.1,
                winding_resistance_ohm: 0.5,
            }),
            joint_motors: Vec::new(),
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
        assert_relative_eq!(s0.winding_w.unwrap(), 10.0, epsilon = 1e-12);
        let s1 = power_sample(&tau, &qd, &params(1.0));
        assert_relative_eq!(s1.mechanical_w, 12.0, epsilon = 1e-12); // 6 − min(−6, 0) = 6 + 6
        assert_relative_eq!(s1.total_w().unwrap(), 22.0, epsilon = 1e-12);
    }

    #[test]
    fn each_joint_can_have_its_own_motor() {
        let a = MotorParams {
            gear_ratio: 10.0,
            torque_constant_nm_per_a: 0.1,
            winding_resistance_ohm: 0.5,
        };
        let b = MotorParams {
            gear_ratio: 5.0,
            torque_constant_nm_per_a: 0.2,
            winding_resistance_ohm: 2.0,
        };
        let p = PowerParams {
            joint_motors: vec![a, b],
            ..PowerParams::default()
        };
        assert!(p.is_configured() && p.validate().is_ok());
        // (2 / (10·0.1))²·0.5 = 2 W and (4 / (5·0.2))²·2 = 32 W
        let s = power_sample(&[2.0, -4.0], &[3.0, 1.5], &p);
        assert_relative_eq!(s.winding_w.unwrap(), 34.0, epsilon = 1e-12);
        // a joint without a motor of its own: not configured, not a smaller sum
        let s = power_sample(&[2.0, -4.0, 1.0], &[0.0; 3], &p);
        assert_eq!(s.winding_w, None);
        let bad = PowerParams {
            joint_motors: vec![MotorParams {
                gear_ratio: 0.0,
                ..a
            }],
            ..PowerParams::default()
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn without_motors_the_winding_loss_is_not_configured() {
        let p = PowerParams::default();
        assert_eq!(p.motor, None);
        let s = power_sample(&[2.0, -4.0], &[3.0, 1.5], &p);
        assert_relative_eq!(s.mechanical_w, 6.0, epsilon = 1e-12);
        assert_eq!(s.winding_w, None);
        assert_eq!(s.total_w(), None);
        let mut m = PowerMeter::new(p, 1.0, 1).unwrap();
        m.record(0.01, &[1.0], &[1.0], &[true]);
        assert_eq!(m.average().winding_w, None);
        assert_relative_eq!(m.average().mechanical_w, 1.0, epsilon = 1e-12);
        assert_eq!(
            serde_json::to_string(&s).unwrap(),
            r#"{"mechanical_w":6.0,"winding_w":null}"#
        );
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
        assert_relative_eq!(m.average().winding_w.unwrap(), 0.5, epsilon = 1e-9);
        assert_eq!(m.touchdowns[0], 1); // touch-down at k=100 (start counts as in contact)
        assert!(PowerMeter::new(params(2.0), 1.0, 1).is_err());
    }
}
