//! A run reduced to its summary (`summary.json`).
//!
//! Definitions (also in `docs/simulation.md`):
//!
//! - powers: means over the control steps of the runner's per-period means of
//!   the paper's r_Joint and r_Winding (sum of joints), W;
//! - velocity error: per control step, |v_cmd − v| of the planar (x, y)
//!   velocity in the heading frame; its mean and standard deviation, m/s;
//! - forward velocity: mean over the control steps of the second half of the
//!   run of the base's velocity along its heading, m/s (the steady walk,
//!   after the start);
//! - pose errors (the base-pose task): means over the control steps of
//!   |z_base − h_cmd|, |pitch − pitch_cmd| and |yaw rate − yaw rate_cmd|;
//!   only for the `pose` controller or a schedule that commands a height
//!   or pitch (absent from `summary.json` otherwise);
//! - rig figures (`max_radial_offset_m`, `max_radial_error_n` = F_ε,r,
//!   `max_geometric_vertical_error_n` = the paper's |F_ε,z| = |tension −
//!   vertical force|, `max_abs_offload_error_n` = |required offload − vertical
//!   force|, offload = vertical rope force on the robot): over every physics
//!   step; 0 without rig;
//! - `winch` (active offload only): the motor's electrical energy drawn
//!   (regeneration not fed back) and its mean power over the run, the
//!   number of saturation onsets, the time at the limit and the first
//!   onset;
//! - `effective_gravity_mps2` = mean over the physics steps of the vertical
//!   load of the floor on the feet, divided by the rigged mass;
//! - settled figures (`settled_*`, the walk criterion of docs/controllers.md):
//!   over the control steps after [`SETTLE_S`] only, the mean of |e_k| and the
//!   vector spread √(mean |e_k − ē|²) of the planar velocity error
//!   e_k = v_k − v_cmd, and the mean power; `null` when the run is no longer
//!   than [`SETTLE_S`].

use serde::Serialize;

use super::coupled::{CoupledSim, StepRecord};
use crate::scenario::{BaseCommand, Scenario};

/// Settling time excluded from the `settled_*` figures, s: the walk criterion's
/// (robot/tests/walk_gravity_levels.rs, docs/controllers.md): the command is
/// reached within 0.3 s and the base height target within 2 s at the walk's default
/// rate limits.
pub const SETTLE_S: f64 = 2.0;

/// Why and when a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BlowUpSummary {
    /// Simulation time, s.
    pub t_s: f64,
    /// The cause, in words.
    pub cause: String,
}

/// The summary of a run. Timing fields (`steps_per_s`, `real_time_factor`,
/// `wall_time_s`, `wall_time_split_s`) depend on the machine; every other
/// field is a pure function of the scenario and its seed. The timing fields
/// are left out of `summary.json` (which is byte-identical between identical
/// runs) and written to `timing.json` instead ([`Summary::timing`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Environment mode, `"ideal"` or `"rig"`.
    pub mode: String,
    /// Controller name.
    pub controller: String,
    /// Seed.
    pub seed: u64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Physics steps taken.
    pub physics_steps: u64,
    /// Control steps taken.
    pub control_steps: u64,
    /// Whether the robot fell.
    pub fell: bool,
    /// When it fell, s.
    pub fall_time_s: Option<f64>,
    /// Mean total power r_Joint + r_Winding, W; `null` when the winding loss is
    /// not configured.
    pub mean_power_w: Option<f64>,
    /// Mean joint (mechanical) power r_Joint, W.
    pub mean_joint_power_w: f64,
    /// Mean winding loss r_Winding, W; `null` when the robot's motors are not
    /// configured (docs/robot-models.md: a URDF robot has none unless given).
    pub mean_winding_power_w: Option<f64>,
    /// Mean planar velocity error, m/s.
    pub velocity_error_mean_mps: f64,
    /// Standard deviation of the planar velocity error, m/s.
    pub velocity_error_std_mps: f64,
    /// Mean forward (heading-frame) velocity over the second half of the run, m/s.
    pub forward_velocity_mean_mps: f64,
    /// Mean |planar velocity error| after [`SETTLE_S`], m/s (walk criterion: < 0.05).
    pub settled_velocity_error_mean_mps: Option<f64>,
    /// Spread √(mean |e − ē|²) of the planar velocity error vector after
    /// [`SETTLE_S`], m/s (walk criterion: < 0.05).
    pub settled_velocity_error_std_mps: Option<f64>,
    /// Mean total power r_Joint + r_Winding after [`SETTLE_S`], W; `None`
    /// before then or when the winding loss is not configured.
    pub settled_mean_power_w: Option<f64>,
    /// Mean |base height − commanded base height| over the run, m (the
    /// base-pose task's height tracking); only with a pose command.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base_height_error_mean_m: Option<f64>,
    /// Mean |base pitch − commanded pitch| over the run, rad; only with a pose command.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pitch_error_mean_rad: Option<f64>,
    /// Mean |yaw rate − commanded yaw rate| over the run, rad/s.
    pub yaw_rate_error_mean_radps: f64,
    /// Largest horizontal distance attachment – guide exit, m.
    pub max_radial_offset_m: f64,
    /// Largest horizontal rope force on the robot F_r, N.
    pub max_radial_error_n: f64,
    /// Largest |F_ε,z|, the paper's geometric vertical error (tension −
    /// vertical force: the lift lost to the rope's tilt), N.
    pub max_geometric_vertical_error_n: f64,
    /// Largest |offload error| (required offload − vertical force: the tilt,
    /// the springs' force error, friction and the rope's dynamics), N.
    pub max_abs_offload_error_n: f64,
    /// Mean vertical rope force on the robot, N.
    pub mean_offload_n: f64,
    /// Smallest vertical rope force, N.
    pub min_offload_n: f64,
    /// Largest vertical rope force, N.
    pub max_offload_n: f64,
    /// Required offload m·(g_E − g_target), N (0 without rig).
    pub required_offload_n: f64,
    /// Mean vertical ground load / rigged mass, m/s².
    pub effective_gravity_mps2: f64,
    /// The gravity the run stands for, m/s².
    pub target_gravity_mps2: f64,
    /// Total mass of the robot as simulated, kg.
    pub rigged_mass_kg: f64,
    /// The active offload's winch (`rig.offload = "active"` only; absent
    /// from `summary.json` otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub winch: Option<WinchSummary>,
    /// The joints whose speed exceeded their velocity limit (the URDF's
    /// `<limit velocity>` or an actuator group's `velocity_limit_radps`) at
    /// a control step, in joint order; absent from `summary.json` when none
    /// did. The twin reports velocity limits; it does not enforce them.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub joint_speed_over_limit: Vec<JointSpeedExcess>,
    /// Physics steps per wall-clock second (timing).
    #[serde(skip)]
    pub steps_per_s: f64,
    /// Simulated seconds per wall-clock second (timing).
    #[serde(skip)]
    pub real_time_factor: f64,
    /// Wall-clock time of the stepping loop, s (timing).
    #[serde(skip)]
    pub wall_time_s: f64,
    /// Where the stepping loop's wall-clock time went, s (timing).
    #[serde(skip)]
    pub wall_time_split_s: WallTimeSplit,
    /// Set when the run stopped early.
    pub blow_up: Option<BlowUpSummary>,
}

/// What the active offload's winch did over a run (`summary.json`'s
/// `winch`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WinchSummary {
    /// The tension controller's set point, N.
    pub set_point_n: f64,
    /// Electrical energy the motor drew (regeneration not fed back), J.
    pub energy_drawn_j: f64,
    /// Mean electrical power drawn, W (`energy_drawn_j` / duration).
    pub mean_electrical_power_w: f64,
    /// How often the motor reached its torque or speed limit (onsets; each
    /// one is a `motor_saturation` event of the rig).
    pub saturations: u64,
    /// Time spent at the limit, s.
    pub saturated_s: f64,
    /// When it first saturated, s; `null` when it never did.
    pub first_saturation_s: Option<f64>,
}

/// A joint that ran faster than its velocity limit (`summary.json`'s
/// `joint_speed_over_limit`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointSpeedExcess {
    /// The joint.
    pub joint: String,
    /// Its velocity limit, rad/s (m/s for a prismatic joint).
    pub limit_radps: f64,
    /// The largest |q̇| at a control step, rad/s.
    pub max_speed_radps: f64,
    /// Control steps with |q̇| above the limit, times the control period, s.
    pub time_over_s: f64,
}

/// The machine-dependent part of a run's summary: `timing.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Physics steps per wall-clock second.
    pub steps_per_s: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// Wall-clock time of the stepping loop, s.
    pub wall_time_s: f64,
    /// Where the stepping loop's wall-clock time went, s.
    pub wall_time_split_s: WallTimeSplit,
}

impl Summary {
    /// The timing fields, as written to `timing.json`.
    pub fn timing(&self) -> Timing {
        Timing {
            steps_per_s: self.steps_per_s,
            real_time_factor: self.real_time_factor,
            wall_time_s: self.wall_time_s,
            wall_time_split_s: self.wall_time_split_s,
        }
    }

    /// The summary without its machine-dependent timing fields (zeroed), for
    /// determinism checks.
    pub fn without_timing(&self) -> Summary {
        Summary {
            steps_per_s: 0.0,
            real_time_factor: 0.0,
            wall_time_s: 0.0,
            wall_time_split_s: WallTimeSplit::default(),
            ..self.clone()
        }
    }
}

/// Where the wall-clock time of a run's stepping loop went, s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct WallTimeSplit {
    /// Inside the robot engine's step (`Engine::step`; `reduced`: dynamics and
    /// the contact solve; rapier's: applying the drive forces, collision
    /// detection and the constraint solver).
    pub physics_s: f64,
    /// Inside `Rig::step` (springs, rope, guide, gantry).
    pub rig_s: f64,
    /// Inside the controller's `step` (gait or pose controller, ONNX policy).
    pub controller_s: f64,
    /// Everything else: actuators and gravity compensation, state accessors,
    /// metrics, the time series and the recording.
    pub other_s: f64,
}

/// Sums over the control steps after [`SETTLE_S`].
#[derive(Debug, Clone, Copy, Default)]
struct SettledSums {
    steps: u64,
    error_x_sum: f64,
    error_y_sum: f64,
    error_norm_sum: f64,
    error_sq_sum: f64,
    /// `None` when the winding loss is not configured (no motor data): the
    /// paper's power is then not known either.
    power_sum_w: Option<f64>,
}

impl SettledSums {
    fn n(&self) -> Option<f64> {
        (self.steps > 0).then_some(self.steps as f64)
    }

    fn mean_error_mps(&self) -> Option<f64> {
        self.n().map(|n| self.error_norm_sum / n)
    }

    /// √(mean |e|² − |ē|²) = √(mean |e − ē|²).
    fn error_spread_mps(&self) -> Option<f64> {
        self.n().map(|n| {
            let (mx, my) = (self.error_x_sum / n, self.error_y_sum / n);
            (self.error_sq_sum / n - mx * mx - my * my).max(0.0).sqrt()
        })
    }

    fn mean_power_w(&self) -> Option<f64> {
        self.n().zip(self.power_sum_w).map(|(n, p)| p / n)
    }
}

/// Accumulates the per-control-step figures of a run.
#[derive(Debug, Clone)]
pub struct SummaryAccumulator {
    scenario: String,
    mode: String,
    controller: String,
    seed: u64,
    steps: u64,
    joint_power_sum_w: f64,
    winding_power_sum_w: Option<f64>,
    velocity_error_sum: f64,
    velocity_error_sq_sum: f64,
    settled: SettledSums,
    height_error_sum_m: f64,
    pitch_error_sum_rad: f64,
    yaw_rate_error_sum_radps: f64,
    fall_time_s: Option<f64>,
    last_t_s: f64,
    pose_applies: bool,
    /// (t, forward velocity) per control step.
    forward_velocity: Vec<(f64, f64)>,
    /// Per actuated joint: name, velocity limit (finite and positive, else
    /// not checked), the largest |q̇| seen and the time above the limit.
    speed_limits: Vec<(String, f64, f64, f64)>,
}

impl SummaryAccumulator {
    /// An empty accumulator for a run of `scenario`.
    pub fn new(scenario: &Scenario, sim: &CoupledSim) -> SummaryAccumulator {
        SummaryAccumulator {
            scenario: scenario.name.clone(),
            mode: if scenario.environment.has_rig() {
                "rig"
            } else {
                "ideal"
            }
            .to_owned(),
            controller: sim.closed_loop().controller_name().to_owned(),
            seed: scenario.sim.seed,
            steps: 0,
            joint_power_sum_w: 0.0,
            // not configured (no motor data): no winding loss from the start
            winding_power_sum_w: sim
                .closed_loop()
                .params()
                .power
                .is_configured()
                .then_some(0.0),
            velocity_error_sum: 0.0,
            velocity_error_sq_sum: 0.0,
            settled: SettledSums {
                power_sum_w: sim
                    .closed_loop()
                    .params()
                    .power
                    .is_configured()
                    .then_some(0.0),
                ..SettledSums::default()
            },
            height_error_sum_m: 0.0,
            pitch_error_sum_rad: 0.0,
            yaw_rate_error_sum_radps: 0.0,
            fall_time_s: None,
            last_t_s: 0.0,
            pose_applies: scenario.controller.kind == crate::scenario::ControllerKind::Pose
                || scenario.command.has_pose_command(),
            forward_velocity: Vec::new(),
            speed_limits: sim
                .world()
                .model()
                .actuated_joints()
                .map(|j| (j.name.clone(), j.limits.velocity, 0.0, 0.0))
                .collect(),
        }
    }

    /// Add one control step, taken under `command`.
    pub fn push(&mut self, record: &StepRecord, command: &BaseCommand) {
        self.height_error_sum_m += (record.base_position_m[2] - command.base_height_m).abs();
        self.pitch_error_sum_rad += (record.base_rpy_rad[1] - command.pitch_rad).abs();
        self.yaw_rate_error_sum_radps += (record.actual[2] - record.command[2]).abs();
        self.steps += 1;
        self.joint_power_sum_w += record.joint_power_w;
        self.winding_power_sum_w = self
            .winding_power_sum_w
            .zip(record.winding_power_w)
            .map(|(sum, w)| sum + w);
        let e = (record.command[0] - record.actual[0]).hypot(record.command[1] - record.actual[1]);
        self.velocity_error_sum += e;
        self.velocity_error_sq_sum += e * e;
        if record.t_s > SETTLE_S + 1e-9 {
            let st = &mut self.settled;
            st.steps += 1;
            st.error_x_sum += record.actual[0] - record.command[0];
            st.error_y_sum += record.actual[1] - record.command[1];
            st.error_norm_sum += e;
            st.error_sq_sum += e * e;
            st.power_sum_w = st
                .power_sum_w
                .zip(record.winding_power_w)
                .map(|(sum, w)| sum + record.joint_power_w + w);
        }
        if record.fallen && self.fall_time_s.is_none() {
            self.fall_time_s = Some(record.t_s);
        }
        let dt_s = record.t_s - self.last_t_s;
        for ((_, limit, max, over_s), qd) in self.speed_limits.iter_mut().zip(&record.qd_radps) {
            let speed = qd.abs();
            *max = max.max(speed);
            if limit.is_finite() && *limit > 0.0 && speed > *limit {
                *over_s += dt_s;
            }
        }
        self.last_t_s = record.t_s;
        self.forward_velocity.push((record.t_s, record.actual[0]));
    }

    /// The summary, with the physics-step statistics of `sim` and the wall
    /// time of the stepping loop.
    pub fn finish(&self, sim: &CoupledSim, wall_s: f64) -> Summary {
        let n = self.steps.max(1) as f64;
        let mean_error = self.velocity_error_sum / n;
        let var = (self.velocity_error_sq_sum / n - mean_error * mean_error).max(0.0);
        let stats = sim.stats();
        let (mean_offload, min_offload, max_offload) = if stats.rig_samples > 0 {
            (
                stats.offload_sum_n / stats.rig_samples as f64,
                stats.offload_min_n,
                stats.offload_max_n,
            )
        } else {
            (0.0, 0.0, 0.0)
        };
        let ground_mean_n = if stats.ground_samples > 0 {
            stats.ground_load_sum_n / stats.ground_samples as f64
        } else {
            0.0
        };
        let duration_s = self.last_t_s;
        let wall_s = wall_s.max(1e-9);
        Summary {
            scenario: self.scenario.clone(),
            mode: self.mode.clone(),
            controller: self.controller.clone(),
            seed: self.seed,
            duration_s,
            physics_steps: stats.steps,
            control_steps: self.steps,
            fell: self.fall_time_s.is_some(),
            fall_time_s: self.fall_time_s,
            mean_power_w: self
                .winding_power_sum_w
                .map(|w| (self.joint_power_sum_w + w) / n),
            mean_joint_power_w: self.joint_power_sum_w / n,
            mean_winding_power_w: self.winding_power_sum_w.map(|w| w / n),
            velocity_error_mean_mps: mean_error,
            velocity_error_std_mps: var.sqrt(),
            forward_velocity_mean_mps: {
                let half = 0.5 * self.last_t_s;
                let late: Vec<f64> = self
                    .forward_velocity
                    .iter()
                    .filter(|(t, _)| *t > half)
                    .map(|(_, v)| *v)
                    .collect();
                if late.is_empty() {
                    0.0
                } else {
                    late.iter().sum::<f64>() / late.len() as f64
                }
            },
            settled_velocity_error_mean_mps: self.settled.mean_error_mps(),
            settled_velocity_error_std_mps: self.settled.error_spread_mps(),
            settled_mean_power_w: self.settled.mean_power_w(),
            base_height_error_mean_m: self.pose_applies.then(|| self.height_error_sum_m / n),
            pitch_error_mean_rad: self.pose_applies.then(|| self.pitch_error_sum_rad / n),
            yaw_rate_error_mean_radps: self.yaw_rate_error_sum_radps / n,
            max_radial_offset_m: stats.max_radial_offset_m,
            max_radial_error_n: stats.max_radial_error_n,
            max_geometric_vertical_error_n: stats.max_geometric_vertical_error_n,
            max_abs_offload_error_n: stats.max_abs_offload_error_n,
            mean_offload_n: mean_offload,
            min_offload_n: min_offload,
            max_offload_n: max_offload,
            required_offload_n: sim.required_offload_n(),
            effective_gravity_mps2: ground_mean_n / sim.rigged_mass_kg(),
            target_gravity_mps2: sim.target_gravity_mps2(),
            rigged_mass_kg: sim.rigged_mass_kg(),
            winch: stats.winch.map(|w| WinchSummary {
                set_point_n: w.set_point_n,
                energy_drawn_j: w.energy_drawn_j,
                mean_electrical_power_w: if duration_s > 0.0 {
                    w.energy_drawn_j / duration_s
                } else {
                    0.0
                },
                saturations: w.saturations,
                saturated_s: w.saturated_s,
                first_saturation_s: stats.winch_first_saturation_s,
            }),
            joint_speed_over_limit: self
                .speed_limits
                .iter()
                .filter(|(_, limit, max, _)| limit.is_finite() && *limit > 0.0 && max > limit)
                .map(|(joint, limit, max, over_s)| JointSpeedExcess {
                    joint: joint.clone(),
                    limit_radps: *limit,
                    max_speed_radps: *max,
                    time_over_s: *over_s,
                })
                .collect(),
            steps_per_s: stats.steps as f64 / wall_s,
            real_time_factor: duration_s / wall_s,
            wall_time_s: wall_s,
            wall_time_split_s: {
                let physics_s = sim.world().physics_wall_s();
                let rig_s = stats.rig_wall_s;
                let controller_s = sim.closed_loop().controller_wall_s();
                WallTimeSplit {
                    physics_s,
                    rig_s,
                    controller_s,
                    other_s: (wall_s - physics_s - rig_s - controller_s).max(0.0),
                }
            },
            blow_up: None,
        }
    }
}
