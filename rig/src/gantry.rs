//! Wheeled gantry: a planar cart that carries the springs and the guide exit.
//!
//! The cart moves in the world's x-y plane. Its follow mode decides what
//! moves it: nothing (`fixed`), the rope's horizontal pull against rolling
//! resistance with true stiction (`passive`), a person pushing it
//! (`operator`), or a motor drive that tracks the rope angle as NASA's ARGOS
//! does (`motorized`). Travel limits are walls; reaching one is reported.

use crate::error::{RigError, check_positive, check_range};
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
}

impl Default for OperatorParams {
    fn default() -> Self {
        Self {
            reaction_delay_s: 0.3,
            position_gain_per_s: 2.0,
            velocity_gain: 0.8,
            speed_max_mps: 1.5,
            accel_max_mps2: 2.0,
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
    history: VecDeque<Observation>,
}

impl GantryState {
    /// A gantry at rest at `position_m`.
    pub fn at_rest(position_m: Vector2<f64>) -> Self {
        Self {
            position_m,
            velocity_mps: Vector2::zeros(),
            start_m: position_m,
            time_s: 0.0,
            at_limit: [false; 4],
            history: VecDeque::new(),
        }
    }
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
            let desired = limit_speed(
                seen.offset_m * op.position_gain_per_s + seen.robot_vel_mps * op.velocity_gain,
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
        let mut state = GantryState::at_rest(Vector2::zeros());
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
        let mut state = GantryState::at_rest(Vector2::zeros());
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
        let mut state = GantryState::at_rest(Vector2::zeros());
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
        let params = GantryParams {
            mode: FollowMode::Operator,
            ..GantryParams::default()
        };
        let mut state = GantryState::at_rest(Vector2::zeros());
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
}
