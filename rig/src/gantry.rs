//! Wheeled gantry: a planar cart that carries the springs and the guide exit.
//!
//! The cart moves in the world's x-y plane. Its follow mode decides what
//! moves it: nothing (`fixed`), the rope's horizontal pull against rolling
//! resistance with true stiction (`passive`), a person pushing it
//! (`operator`), or a motor drive that tracks the rope angle as NASA's ARGOS
//! does (`motorized`). Travel limits are walls; reaching one is reported.
//!
//! A person does not push smoothly: in `operator` mode an Ornstein–Uhlenbeck
//! velocity perturbation ([`ou_step`]) is added to the commanded velocity on
//! each axis, drawn from the run's seed ([`GantryState::at_rest`]), so the
//! same seed gives the same push and another seed another one.

use crate::error::{RigError, check_positive, check_range};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// What moves the gantry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FollowMode {
    /// The gantry never moves.
    Fixed,
    /// Dragged by the rope's horizontal force against rolling resistance.
    #[default]
    Passive,
    /// Pushed by a person who reacts to the rope's offset with a delay.
    Operator,
    /// Driven by motors that track the rope angle (ARGOS-like).
    Motorized,
}

/// Parameters of a person pushing the gantry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OperatorParams {
    /// Reaction delay between seeing the offset and acting on it, s.
    /// Default 0.3 s (*estimate*: human visuomotor delay). Range 0 to 2.
    pub reaction_delay_s: f64,
    /// Gain from seen horizontal offset (attachment minus exit) to commanded
    /// speed, 1/s. Default 2.0 /s (*estimate*). Range 0 to 50.
    pub position_gain_per_s: f64,
    /// Gain from the robot's seen horizontal velocity to commanded speed
    /// (feed-forward), dimensionless. Default 0.8 (*estimate*). Range 0 to 2.
    pub velocity_gain: f64,
    /// Largest speed the person pushes the gantry at, m/s. Default 1.5 m/s
    /// (*estimate*: brisk walk). Range (0, 10].
    pub speed_max_mps: f64,
    /// Largest acceleration the person gives the gantry, m/s². Default 2.0
    /// (*estimate*). Range (0, 50].
    pub accel_max_mps2: f64,
    /// Stationary standard deviation of the push noise, per axis, m/s: an
    /// Ornstein–Uhlenbeck perturbation of the commanded velocity. Default
    /// 0.05 m/s (*estimate*, not published: a few percent of a 0.4 m/s walk,
    /// the unsteadiness of a person walking a cart). Range 0 to 1 (0: no
    /// noise). Switch: `switches.operator_noise`.
    pub noise_std_mps: f64,
    /// Correlation time θ of the push noise, s: its autocorrelation at lag τ
    /// is `e^(−τ/θ)`. Default 0.5 s (*estimate*, not published: about one
    /// stride of a person). Range (0, 10].
    pub noise_correlation_s: f64,
}

impl Default for OperatorParams {
    fn default() -> Self {
        Self {
            reaction_delay_s: 0.3,
            position_gain_per_s: 2.0,
            velocity_gain: 0.8,
            speed_max_mps: 1.5,
            accel_max_mps2: 2.0,
            noise_std_mps: 0.05,
            noise_correlation_s: 0.5,
        }
    }
}

/// Parameters of a motorized, rope-angle-tracking gantry (ARGOS-like).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorizedParams {
    /// Closed-loop bandwidth of the rope-angle tracking, Hz. Default 2 Hz
    /// (*estimate*). Range (0, 50].
    pub bandwidth_hz: f64,
    /// Delay of the rope-angle sensor and drive, s. Default 0.01 s
    /// (*estimate*). Range 0 to 1.
    pub sensor_delay_s: f64,
    /// Speed limit of the drive, m/s. Default 3.3 m/s (NASA ARGOS, rig-facts).
    /// Range (0, 20].
    pub speed_max_mps: f64,
    /// Acceleration limit of the drive, m/s². Default 5.0 (*estimate*).
    /// Range (0, 100].
    pub accel_max_mps2: f64,
}

impl Default for MotorizedParams {
    fn default() -> Self {
        Self {
            bandwidth_hz: 2.0,
            sensor_delay_s: 0.01,
            speed_max_mps: 3.3,
            accel_max_mps2: 5.0,
        }
    }
}

/// Parameters of the wheeled gantry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GantryParams {
    /// Follow mode: `"fixed"`, `"passive"`, `"operator"` or `"motorized"`.
    /// Default `"passive"` (*assumption*: the paper does not say how the
    /// gantry was moved).
    pub mode: FollowMode,
    /// Moving mass of the gantry with springs and extrusion, kg. Default 40 kg
    /// (*estimate*). Range (0, 2000].
    pub mass_kg: f64,
    /// Rolling-resistance coefficient of the wheels (force / weight).
    /// Default 0.015 (*estimate*: casters on a hard floor, 0.01–0.02),
    /// i.e. 5.9 N at 40 kg. Also the breakaway (stiction) threshold.
    /// Range 0 to 0.5.
    pub rolling_resistance_coefficient: f64,
    /// Gravity used for the wheels' load, m/s². Default 9.81 (the rig stands
    /// on Earth; paper). Range (0, 30].
    pub gravity_mps2: f64,
    /// Travel limits along world x relative to the start position, m,
    /// `[min, max]`. Default `[-1.0, 5.0]` (*estimate*). min ≤ 0 ≤ max.
    pub travel_x_m: [f64; 2],
    /// Travel limits along world y relative to the start position, m,
    /// `[min, max]`. Default `[-1.5, 1.5]` (*estimate*). min ≤ 0 ≤ max.
    pub travel_y_m: [f64; 2],
    /// Horizontal position of the guide exit relative to the rope's tie point
    /// at t = 0, world x and y, m. Default `[0.0, 0.0]` (the exit straight
    /// above the tie point: the robot starts hanging still). Another value
    /// starts the rope off the vertical, so that the robot is released into a
    /// swing. Each in [−2, 2]. No effect with `switches.gantry_lag` off or
    /// `offload = "ideal"` (the exit is then kept above the tie point).
    pub initial_offset_m: [f64; 2],
    /// The operator, used in `operator` mode.
    pub operator: OperatorParams,
    /// The drive, used in `motorized` mode.
    pub motorized: MotorizedParams,
}

impl Default for GantryParams {
    fn default() -> Self {
        Self {
            mode: FollowMode::Passive,
            mass_kg: 40.0,
            rolling_resistance_coefficient: 0.015,
            gravity_mps2: 9.81,
            travel_x_m: [-1.0, 5.0],
            travel_y_m: [-1.5, 1.5],
            initial_offset_m: [0.0, 0.0],
            operator: OperatorParams::default(),
            motorized: MotorizedParams::default(),
        }
    }
}

impl GantryParams {
    /// Rolling resistance (and breakaway) force, N: `c_rr · m · g`.
    pub fn rolling_resistance_n(&self) -> f64 {
        self.rolling_resistance_coefficient * self.mass_kg * self.gravity_mps2
    }

    /// Check every field's range.
    pub fn validate(&self) -> Result<(), RigError> {
        check_positive("gantry.mass_kg", self.mass_kg, 2000.0)?;
        check_range(
            "gantry.rolling_resistance_coefficient",
            self.rolling_resistance_coefficient,
            0.0,
            0.5,
        )?;
        check_positive("gantry.gravity_mps2", self.gravity_mps2, 30.0)?;
        check_range("gantry.travel_x_m[0]", self.travel_x_m[0], -1.0e3, 0.0)?;
        check_range("gantry.travel_x_m[1]", self.travel_x_m[1], 0.0, 1.0e3)?;
        check_range("gantry.travel_y_m[0]", self.travel_y_m[0], -1.0e3, 0.0)?;
        check_range("gantry.travel_y_m[1]", self.travel_y_m[1], 0.0, 1.0e3)?;
        check_range(
            "gantry.initial_offset_m[0]",
            self.initial_offset_m[0],
            -2.0,
            2.0,
        )?;
        check_range(
            "gantry.initial_offset_m[1]",
            self.initial_offset_m[1],
            -2.0,
            2.0,
        )?;
        let op = &self.operator;
        check_range(
            "gantry.operator.reaction_delay_s",
            op.reaction_delay_s,
            0.0,
            2.0,
        )?;
        check_range(
            "gantry.operator.position_gain_per_s",
            op.position_gain_per_s,
            0.0,
            50.0,
        )?;
        check_range("gantry.operator.velocity_gain", op.velocity_gain, 0.0, 2.0)?;
        check_positive("gantry.operator.speed_max_mps", op.speed_max_mps, 10.0)?;
        check_positive("gantry.operator.accel_max_mps2", op.accel_max_mps2, 50.0)?;
        check_range("gantry.operator.noise_std_mps", op.noise_std_mps, 0.0, 1.0)?;
        check_positive(
            "gantry.operator.noise_correlation_s",
            op.noise_correlation_s,
            10.0,
        )?;
        let mo = &self.motorized;
        check_positive("gantry.motorized.bandwidth_hz", mo.bandwidth_hz, 50.0)?;
        check_range(
            "gantry.motorized.sensor_delay_s",
            mo.sensor_delay_s,
            0.0,
            1.0,
        )?;
        check_positive("gantry.motorized.speed_max_mps", mo.speed_max_mps, 20.0)?;
        check_positive("gantry.motorized.accel_max_mps2", mo.accel_max_mps2, 100.0)?;
        Ok(())
    }
}

use nalgebra::Vector2;
use std::collections::VecDeque;

/// One end of a travel limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TravelLimit {
    /// Lower x limit.
    XMin,
    /// Upper x limit.
    XMax,
    /// Lower y limit.
    YMin,
    /// Upper y limit.
    YMax,
}

/// A sample of what the operator or the angle sensor sees.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Observation {
    time_s: f64,
    offset_m: Vector2<f64>,
    robot_vel_mps: Vector2<f64>,
}

/// Stream of the run's seeded generator that the operator's push noise draws
/// from (ChaCha8 stream id), so that other random sources seeded from the same
/// `sim.seed` draw independent numbers.
pub const OPERATOR_NOISE_STREAM: u64 = 1;

/// State of the gantry.
#[derive(Debug, Clone, PartialEq)]
pub struct GantryState {
    /// Position of the gantry (guide exit) in the world x-y plane, m.
    pub position_m: Vector2<f64>,
    /// Velocity in the world x-y plane, m/s.
    pub velocity_mps: Vector2<f64>,
    /// Start position, m (the travel limits are relative to it).
    pub start_m: Vector2<f64>,
    /// Time since the start, s (for the operator's and sensor's delays).
    pub time_s: f64,
    /// Limits engaged at the end of the last step (x min, x max, y min, y max).
    pub at_limit: [bool; 4],
    /// The operator's push-noise velocity added to the commanded velocity,
    /// m/s, world x-y (0 at the start: the person starts standing still).
    pub operator_noise_mps: Vector2<f64>,
    history: VecDeque<Observation>,
    /// Generator of the push noise: ChaCha8 seeded with `seed_from_u64(seed)`,
    /// stream [`OPERATOR_NOISE_STREAM`].
    rng: ChaCha8Rng,
}

impl GantryState {
    /// A gantry at rest at `position_m`, its random draws seeded by `seed`
    /// (the scenario's `sim.seed`): the same seed gives bit-identical runs.
    pub fn at_rest(position_m: Vector2<f64>, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(OPERATOR_NOISE_STREAM);
        Self {
            position_m,
            velocity_mps: Vector2::zeros(),
            start_m: position_m,
            time_s: 0.0,
            at_limit: [false; 4],
            operator_noise_mps: Vector2::zeros(),
            history: VecDeque::new(),
            rng,
        }
    }

    /// Advance the push noise by `dt_s` with [`ou_step`] on each axis and
    /// return it, m/s. With `noise_std_mps = 0` it draws nothing and stays 0.
    fn advance_operator_noise(&mut self, op: &OperatorParams, dt_s: f64) -> Vector2<f64> {
        if op.noise_std_mps > 0.0 {
            for axis in 0..2 {
                let n: f64 = self.rng.sample(StandardNormal);
                self.operator_noise_mps[axis] = ou_step(
                    self.operator_noise_mps[axis],
                    dt_s,
                    op.noise_correlation_s,
                    op.noise_std_mps,
                    n,
                );
            }
        }
        self.operator_noise_mps
    }
}

/// One exact step of an Ornstein–Uhlenbeck process `dx = −x/θ dt + σ √(2/θ) dW`
/// of stationary standard deviation `σ` and correlation time `θ`:
///
/// `x ← x e^(−dt/θ) + σ √(1 − e^(−2 dt/θ)) n`, `n ~ N(0, 1)`.
///
/// Exact for any `dt` (Gillespie 1996, Phys. Rev. E 54, 2084), so the
/// stationary standard deviation `σ` and the autocorrelation `e^(−τ/θ)` do
/// not depend on the step.
pub fn ou_step(x: f64, dt_s: f64, correlation_s: f64, std: f64, n: f64) -> f64 {
    let decay = (-dt_s / correlation_s).exp();
    x * decay + std * (1.0 - decay * decay).sqrt() * n
}

/// Acceleration of a passive cart under a horizontal force with rolling
/// resistance and true stiction (Karnopp-style), m/s², or `None` when it
/// stays at rest:
///
/// at rest: stays while `|F| ≤ F_rr`, else `a = (F − F_rr F/|F|) / M`;
/// moving: `a = (F − F_rr v/|v|) / M`. `F_rr = c_rr M g` (*estimate*).
pub fn passive_acceleration_mps2(
    force_n: &Vector2<f64>,
    velocity_mps: &Vector2<f64>,
    mass_kg: f64,
    rolling_resistance_n: f64,
) -> Option<Vector2<f64>> {
    let speed_mps = velocity_mps.norm();
    if speed_mps == 0.0 {
        let force_mag_n = force_n.norm();
        if force_mag_n <= rolling_resistance_n {
            return None;
        }
        Some(force_n * ((force_mag_n - rolling_resistance_n) / (force_mag_n * mass_kg)))
    } else {
        Some((force_n - velocity_mps * (rolling_resistance_n / speed_mps)) / mass_kg)
    }
}

/// Commanded acceleration that moves velocity `v` towards `v_desired`
/// within one step `dt`, limited in magnitude to `accel_max`, m/s².
fn limited_acceleration(
    velocity_mps: &Vector2<f64>,
    desired_mps: &Vector2<f64>,
    dt_s: f64,
    accel_max_mps2: f64,
) -> Vector2<f64> {
    let a = (desired_mps - velocity_mps) / dt_s;
    let a_norm = a.norm();
    if a_norm > accel_max_mps2 {
        a * (accel_max_mps2 / a_norm)
    } else {
        a
    }
}

fn limit_speed(v: Vector2<f64>, speed_max_mps: f64) -> Vector2<f64> {
    let speed = v.norm();
    if speed > speed_max_mps {
        v * (speed_max_mps / speed)
    } else {
        v
    }
}

/// Advance the gantry by `dt_s`.
///
/// - `force_on_gantry_n`: horizontal force of the rope on the gantry, N (drives
///   the `passive` mode).
/// - `offset_m`: horizontal offset of the attachment from the guide exit, m
///   (what the operator sees; `h tan θ` for the angle sensor).
/// - `robot_vel_mps`: horizontal velocity of the attachment, m/s.
///
/// Returns the travel limits newly reached in this step (onset only).
pub fn step_gantry(
    params: &GantryParams,
    state: &mut GantryState,
    dt_s: f64,
    force_on_gantry_n: &Vector2<f64>,
    offset_m: &Vector2<f64>,
    robot_vel_mps: &Vector2<f64>,
) -> Vec<TravelLimit> {
    state.time_s += dt_s;
    let delay_s = match params.mode {
        FollowMode::Operator => params.operator.reaction_delay_s,
        FollowMode::Motorized => params.motorized.sensor_delay_s,
        FollowMode::Fixed | FollowMode::Passive => 0.0,
    };
    state.history.push_back(Observation {
        time_s: state.time_s,
        offset_m: *offset_m,
        robot_vel_mps: *robot_vel_mps,
    });
    // Keep the newest sample not younger than the delay, and everything after.
    while state.history.len() > 1 && state.history[1].time_s <= state.time_s - delay_s {
        state.history.pop_front();
    }
    let seen = state.history[0];
    // Before the delay has elapsed since the start, nothing has been seen yet.
    let seen = if seen.time_s <= state.time_s - delay_s + 1e-12 {
        seen
    } else {
        Observation {
            time_s: state.time_s,
            offset_m: Vector2::zeros(),
            robot_vel_mps: Vector2::zeros(),
        }
    };

    match params.mode {
        FollowMode::Fixed => {
            state.velocity_mps = Vector2::zeros();
        }
        FollowMode::Passive => {
            match passive_acceleration_mps2(
                force_on_gantry_n,
                &state.velocity_mps,
                params.mass_kg,
                params.rolling_resistance_n(),
            ) {
                None => state.velocity_mps = Vector2::zeros(),
                Some(a) => {
                    let v_new = state.velocity_mps + a * dt_s;
                    // Rolling resistance stops the cart; it never reverses it.
                    state.velocity_mps = if state.velocity_mps.norm() > 0.0
                        && v_new.dot(&state.velocity_mps) <= 0.0
                    {
                        Vector2::zeros()
                    } else {
                        v_new
                    };
                }
            }
        }
        FollowMode::Operator => {
            let op = &params.operator;
            let noise_mps = state.advance_operator_noise(op, dt_s);
            let desired = limit_speed(
                seen.offset_m * op.position_gain_per_s
                    + seen.robot_vel_mps * op.velocity_gain
                    + noise_mps,
                op.speed_max_mps,
            );
            let a = limited_acceleration(&state.velocity_mps, &desired, dt_s, op.accel_max_mps2);
            state.velocity_mps = limit_speed(state.velocity_mps + a * dt_s, op.speed_max_mps);
        }
        FollowMode::Motorized => {
            let mo = &params.motorized;
            // Offset reconstructed from the rope angle, r = h tan θ: a
            // first-order tracking loop of bandwidth ω_c = 2π f_c.
            let omega_c = std::f64::consts::TAU * mo.bandwidth_hz;
            let desired = limit_speed(seen.offset_m * omega_c, mo.speed_max_mps);
            let a = limited_acceleration(&state.velocity_mps, &desired, dt_s, mo.accel_max_mps2);
            state.velocity_mps = limit_speed(state.velocity_mps + a * dt_s, mo.speed_max_mps);
        }
    }
    state.position_m += state.velocity_mps * dt_s;
    apply_travel_limits(params, state)
}

/// Stop the gantry at its travel limits (they are walls) and report new contacts.
fn apply_travel_limits(params: &GantryParams, state: &mut GantryState) -> Vec<TravelLimit> {
    let bounds = [
        (0, params.travel_x_m, TravelLimit::XMin, TravelLimit::XMax),
        (1, params.travel_y_m, TravelLimit::YMin, TravelLimit::YMax),
    ];
    let mut reached = Vec::new();
    for (axis, [lo, hi], lo_name, hi_name) in bounds {
        let lo_m = state.start_m[axis] + lo;
        let hi_m = state.start_m[axis] + hi;
        let mut at = [false, false];
        if state.position_m[axis] <= lo_m {
            state.position_m[axis] = lo_m;
            state.velocity_mps[axis] = state.velocity_mps[axis].max(0.0);
            at[0] = true;
        } else if state.position_m[axis] >= hi_m {
            state.position_m[axis] = hi_m;
            state.velocity_mps[axis] = state.velocity_mps[axis].min(0.0);
            at[1] = true;
        }
        for (side, name) in [(0, lo_name), (1, hi_name)] {
            let index = 2 * axis + side;
            if at[side] && !state.at_limit[index] {
                reached.push(name);
            }
            state.at_limit[index] = at[side];
        }
    }
    reached
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_passive(force_n: f64, seconds: f64) -> GantryState {
        let params = GantryParams::default();
        let mut state = GantryState::at_rest(Vector2::zeros(), 0);
        let dt_s = 1e-3;
        for _ in 0..(seconds / dt_s) as usize {
            step_gantry(
                &params,
                &mut state,
                dt_s,
                &Vector2::new(force_n, 0.0),
                &Vector2::zeros(),
                &Vector2::zeros(),
            );
        }
        state
    }

    #[test]
    fn passive_stays_put_below_rolling_resistance_and_moves_above() {
        let f_rr = GantryParams::default().rolling_resistance_n();
        assert!((f_rr - 5.886).abs() < 1e-9);
        let below = run_passive(0.95 * f_rr, 2.0);
        assert_eq!(below.position_m, Vector2::zeros(), "crept below breakaway");
        let above = run_passive(1.5 * f_rr, 2.0);
        // a = 0.5 F_rr / M; x = a t²/2.
        let expected_m = 0.5 * f_rr / 40.0 * 0.5 * 4.0;
        assert!(
            (above.position_m.x - expected_m).abs() < 0.01 * expected_m,
            "{} vs {expected_m}",
            above.position_m.x
        );
    }

    #[test]
    fn passive_coasts_to_a_stop_without_reversing() {
        let params = GantryParams::default();
        let mut state = GantryState::at_rest(Vector2::zeros(), 0);
        state.velocity_mps = Vector2::new(0.2, 0.0);
        for _ in 0..5000 {
            step_gantry(
                &params,
                &mut state,
                1e-3,
                &Vector2::zeros(),
                &Vector2::zeros(),
                &Vector2::zeros(),
            );
        }
        assert_eq!(state.velocity_mps, Vector2::zeros());
        // Stopping distance v²/(2 a), a = F_rr/M.
        let a = params.rolling_resistance_n() / params.mass_kg;
        assert!((state.position_m.x - 0.04 / (2.0 * a)).abs() < 2e-3);
    }

    #[test]
    fn travel_limit_is_reported_once() {
        let params = GantryParams {
            mode: FollowMode::Motorized,
            ..GantryParams::default()
        };
        let mut state = GantryState::at_rest(Vector2::zeros(), 0);
        let mut events = Vec::new();
        for _ in 0..3000 {
            events.extend(step_gantry(
                &params,
                &mut state,
                1e-3,
                &Vector2::zeros(),
                &Vector2::new(0.0, 0.5),
                &Vector2::zeros(),
            ));
        }
        assert_eq!(events, vec![TravelLimit::YMax]);
        assert_eq!(state.position_m.y, 1.5);
    }

    #[test]
    fn operator_reacts_after_delay_and_respects_limits() {
        // The noiseless operator: the push noise would move it before the delay.
        let mut params = GantryParams {
            mode: FollowMode::Operator,
            ..GantryParams::default()
        };
        params.operator.noise_std_mps = 0.0;
        let mut state = GantryState::at_rest(Vector2::zeros(), 0);
        let offset = Vector2::new(5.0, 0.0);
        for i in 0..2000 {
            step_gantry(
                &params,
                &mut state,
                1e-3,
                &Vector2::zeros(),
                &offset,
                &Vector2::zeros(),
            );
            let t_s = f64::from(i + 1) * 1e-3;
            if t_s < 0.299 {
                assert_eq!(
                    state.velocity_mps,
                    Vector2::zeros(),
                    "moved before the delay at {t_s}"
                );
            }
            assert!(state.velocity_mps.norm() <= 1.5 + 1e-12);
        }
        // Accelerates at 2 m/s² up to 1.5 m/s after the delay.
        assert!((state.velocity_mps.x - 1.5).abs() < 1e-9);
    }

    /// The operator's push noise, sampled every `dt_s` for `n` samples after
    /// a burn-in of 20 correlation times (the noise starts at 0), with the
    /// robot standing still under the gantry.
    fn push_noise(dt_s: f64, n: usize, seed: u64) -> Vec<f64> {
        let params = GantryParams {
            mode: FollowMode::Operator,
            ..GantryParams::default()
        };
        let burn_in = (20.0 * params.operator.noise_correlation_s / dt_s).ceil() as usize;
        let mut state = GantryState::at_rest(Vector2::zeros(), seed);
        let mut xs = Vec::with_capacity(n);
        for i in 0..burn_in + n {
            step_gantry(
                &params,
                &mut state,
                dt_s,
                &Vector2::zeros(),
                &Vector2::zeros(),
                &Vector2::zeros(),
            );
            if i >= burn_in {
                xs.push(state.operator_noise_mps.x);
            }
        }
        xs
    }

    /// The exact discretisation gives the closed forms of the continuous
    /// process at any step: stationary std σ and autocorrelation e^(−τ/θ).
    ///
    /// Tolerances are 4 standard errors of the estimators for an AR(1)
    /// sequence with φ = e^(−dt/θ) (Bartlett): Var(s²)/σ⁴ ≈ (2/N)(1 + φ²)/(1 − φ²)
    /// (so Var(s/σ) ≈ Var(s²)/(4σ⁴)), and Var(ρ̂_k) ≈ (1/N)[(1 + φ²)(1 − φ^(2k))
    /// /(1 − φ²) − 2k φ^(2k)]. With N = 2·10⁵ that is about 4.5 % on σ and 0.05
    /// on ρ at dt = 10 ms. The Euler–Maruyama step would give σ/√(1 − dt/2θ),
    /// 12 % too large at dt = 0.2 s, and fail.
    #[test]
    fn push_noise_matches_the_ou_closed_forms_at_any_step() {
        let op = OperatorParams::default();
        let (sigma, theta) = (op.noise_std_mps, op.noise_correlation_s);
        let lag_s = 0.4;
        let n = 200_000;
        for dt_s in [0.01, 0.2] {
            let xs = push_noise(dt_s, n, 7);
            let nf = n as f64;
            let mean = xs.iter().sum::<f64>() / nf;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / nf;
            let phi = (-dt_s / theta).exp();
            let (phi2, nu) = (phi * phi, (1.0 + phi * phi) / (1.0 - phi * phi));
            let se_std = (2.0 / nf * nu).sqrt() / 2.0;
            let rel = var.sqrt() / sigma - 1.0;
            assert!(
                rel.abs() < 4.0 * se_std,
                "dt {dt_s} s: std {} m/s vs σ = {sigma} m/s ({rel:+.4}, se {se_std:.4})",
                var.sqrt()
            );
            let k = (lag_s / dt_s).round() as usize;
            assert!((k as f64 * dt_s - lag_s).abs() < 1e-9);
            let cov = xs
                .iter()
                .zip(&xs[k..])
                .map(|(a, b)| (a - mean) * (b - mean))
                .sum::<f64>()
                / (n - k) as f64;
            let rho = cov / var;
            let phi2k = phi2.powi(k as i32);
            let se_rho = ((nu * (1.0 - phi2k) - 2.0 * k as f64 * phi2k) / nf).sqrt();
            let expected = (-lag_s / theta).exp();
            assert!(
                (rho - expected).abs() < 4.0 * se_rho,
                "dt {dt_s} s: ρ({lag_s} s) = {rho} vs e^(−τ/θ) = {expected} (se {se_rho:.4})"
            );
            // The mean is zero within 4 standard errors: σ √(ν'/N),
            // ν' = (1 + φ)/(1 − φ) for the mean of an AR(1).
            let se_mean = sigma * ((1.0 + phi) / (1.0 - phi) / nf).sqrt();
            assert!(mean.abs() < 4.0 * se_mean, "dt {dt_s} s: mean {mean}");
        }
    }

    #[test]
    fn push_noise_is_a_function_of_the_seed() {
        let a = push_noise(1e-3, 2000, 3);
        assert_eq!(a, push_noise(1e-3, 2000, 3), "same seed, other draws");
        let b = push_noise(1e-3, 2000, 4);
        assert_ne!(a, b, "another seed, the same draws");
        assert!(a.iter().zip(&b).filter(|(x, y)| x != y).count() > 1990);
    }

    #[test]
    fn zero_push_noise_draws_nothing_and_ignores_the_seed() {
        let mut params = GantryParams {
            mode: FollowMode::Operator,
            ..GantryParams::default()
        };
        params.operator.noise_std_mps = 0.0;
        let run = |seed: u64| {
            let mut state = GantryState::at_rest(Vector2::zeros(), seed);
            for i in 0..3000 {
                let t_s = f64::from(i) * 1e-3;
                step_gantry(
                    &params,
                    &mut state,
                    1e-3,
                    &Vector2::zeros(),
                    &Vector2::new(0.1 * t_s, 0.0),
                    &Vector2::new(0.1, 0.0),
                );
            }
            state
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a.operator_noise_mps, Vector2::zeros());
        assert_eq!(
            (a.position_m, a.velocity_mps),
            (b.position_m, b.velocity_mps)
        );
        assert!(a.position_m.x > 0.0, "the operator follows");
    }

    #[test]
    fn push_noise_parameters_are_validated() {
        let mut params = GantryParams::default();
        params.operator.noise_std_mps = -0.1;
        let message = params.validate().expect_err("negative std").to_string();
        assert!(
            message.contains("gantry.operator.noise_std_mps"),
            "{message}"
        );
        let mut params = GantryParams::default();
        params.operator.noise_correlation_s = 0.0;
        let message = params.validate().expect_err("zero θ").to_string();
        assert!(
            message.contains("gantry.operator.noise_correlation_s"),
            "{message}"
        );
    }
}
