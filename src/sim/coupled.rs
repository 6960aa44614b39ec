//! The coupled step: the robot's closed loop with the rig's force applied at
//! the attachment point before every physics step.
//!
//! The coupling is an object, [`RigCoupling`], that the closed loop calls
//! around every physics step through the runner's
//! [`StepHook`](robot::control::runner::StepHook). One physics step from t to
//! t + dt (see `docs/simulation.md`):
//!
//! 1. `before_step`: read the attachment point p(t), its velocity v(t) and
//!    its inverse effective mass W = J H⁻¹ Jᵀ from the robot's engine;
//! 2. advance the rig over [t, t + dt] from that state
//!    ([`rig::Rig::step_with`]: the robot's end of the rope, a point of
//!    inverse mass ûᵀ W û along the rope, is integrated with the tensioner,
//!    the rope and the guide in the rig's backward-Euler sub-steps), which
//!    gives the step's mean rope force F on the robot, along the rope's
//!    direction at p(t), and −F on the gantry;
//! 3. apply F at p(t) on the attachment link (and, with
//!    `legs_feel_earth_gravity` off, the ideal lifts on the leg links);
//! 4. the runner sets the joint command (PD + leg gravity compensation) and
//!    the robot's engine (`sim.articulation`; default the reduced one)
//!    advances the robot to t + dt;
//! 5. `after_step`: sample the vertical ground load of that step.
//!
//! The rope, the coils and the guide friction are implicit against the
//! robot's inertia along the rope; the rest of the robot's dynamics enter as
//! the last step's acceleration. docs/simulation.md gives the stability and
//! energy argument and the measured energy error.
//! Blow-ups (non-finite state, an exploding velocity, an end stop hit, the rope
//! slack for longer than [`BlowUpLimits::max_slack_s`]) stop the step with
//! [`SimError::BlowUp`] naming the time and the cause.

use nalgebra::{Point3, Vector3};
use rig::RigOutput;
use robot::RobotWorld;
use robot::control::runner::{ClosedLoop, LoopState, RunnerError, StepHook};
use robot::control::{ControlError, VelocityPoseCommand};
use serde::Serialize;
use std::fmt;

use super::SimError;
use super::build::{BuiltSim, RigLink};
use super::sampling::Sampler;
use super::switches::LinkLift;
use crate::scenario::BaseCommand;

/// Thresholds of the blow-up detection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BlowUpLimits {
    /// Longest the rope may stay slack before the run stops, s. Default 0.2 s
    /// (*assumption*: ten control periods; a walking robot never unloads
    /// the rope, a slack rope means the robot was thrown upward).
    pub max_slack_s: f64,
    /// Whether reaching a spring end stop stops the run. Default true (the
    /// paper's rig has the springs enclosed; hitting a stop is a failure of
    /// the experiment, and its 1e5 N/m contact is outside the model's
    /// validity).
    pub stop_at_end_stop: bool,
}

impl Default for BlowUpLimits {
    fn default() -> Self {
        BlowUpLimits {
            max_slack_s: 0.2,
            stop_at_end_stop: true,
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum BlowUpCause {
    /// A state became NaN or infinite.
    NonFinite {
        /// Which state, with values.
        detail: String,
    },
    /// A velocity passed its divergence limit.
    ExplodingVelocity {
        /// Which quantity.
        quantity: String,
        /// Its value.
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// The spring pack reached an end stop.
    EndStop {
        /// Which end and where.
        detail: String,
    },
    /// The rope stayed slack too long.
    RopeSlack {
        /// How long it had been slack, s.
        slack_s: f64,
        /// The limit, s.
        limit_s: f64,
    },
    /// The rig refused the robot's state (e.g. the attachment rose above the
    /// guide exit).
    RigInput {
        /// The rig's message.
        detail: String,
    },
}

impl fmt::Display for BlowUpCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BlowUpCause::NonFinite { detail } => write!(f, "non-finite state: {detail}"),
            BlowUpCause::ExplodingVelocity {
                quantity,
                value,
                limit,
            } => write!(
                f,
                "exploding velocity: {quantity} = {value:.4} exceeds the limit {limit}"
            ),
            BlowUpCause::EndStop { detail } => write!(f, "spring end stop hit: {detail}"),
            BlowUpCause::RopeSlack { slack_s, limit_s } => write!(
                f,
                "rope slack for {slack_s:.3} s, longer than the limit {limit_s} s"
            ),
            BlowUpCause::RigInput { detail } => write!(f, "rig left its domain: {detail}"),
        }
    }
}

impl From<RunnerError> for SimError {
    fn from(error: RunnerError) -> Self {
        match error {
            RunnerError::Diverged {
                t_s,
                quantity,
                value,
                limit,
            } => {
                let cause = if value.is_finite() {
                    BlowUpCause::ExplodingVelocity {
                        quantity: quantity.to_owned(),
                        value,
                        limit,
                    }
                } else {
                    BlowUpCause::NonFinite {
                        detail: format!("{quantity} = {value}"),
                    }
                };
                SimError::BlowUp {
                    t_s,
                    cause,
                    partial: None,
                }
            }
            RunnerError::World(robot::WorldError::Unstable { time_s, link, .. }) => {
                SimError::BlowUp {
                    t_s: time_s,
                    cause: BlowUpCause::NonFinite {
                        detail: format!("state of robot link `{link}`"),
                    },
                    partial: None,
                }
            }
            RunnerError::Control(ControlError::NonFinite { what, index, t_s }) => {
                SimError::BlowUp {
                    t_s,
                    cause: BlowUpCause::NonFinite {
                        detail: format!("controller output {what}[{index}]"),
                    },
                    partial: None,
                }
            }
            RunnerError::Control(e) => SimError::Control(e),
            other => SimError::Runner(other),
        }
    }
}

/// The rig's state after a physics step: what [`rig::Rig::step`] reported,
/// kept as it is, with the attachment point it was given.
#[derive(Debug, Clone, PartialEq)]
pub struct RigSample {
    /// The rig's output of the step (forces, tensions, spring, rope angle,
    /// radial offset, the paper's error forces, gantry, slack, events).
    pub output: RigOutput,
    /// Attachment point the rig was advanced to, world frame, m.
    pub attachment_world_m: Vector3<f64>,
    /// The offload error: required offload − vertical force, N (positive:
    /// the rope lifts less than required). Holds the tilt, the springs' force
    /// error, friction and the rope's dynamics.
    pub offload_error_n: f64,
}

impl RigSample {
    /// Vertical force of the rope on the robot (the offload), N.
    pub fn offload_n(&self) -> f64 {
        self.output.force_on_robot_world_n.z
    }

    /// The paper's geometric vertical error F_ε,z = tension − vertical force,
    /// N: the lift lost to the rope's tilt alone (`RigOutput::vertical_error_n`).
    pub fn geometric_vertical_error_n(&self) -> f64 {
        self.output.vertical_error_n
    }
}

/// One control step of a run (state at the end of the control period).
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Simulation time, s.
    pub t_s: f64,
    /// Base origin, world, m.
    pub base_position_m: [f64; 3],
    /// Base orientation quaternion (w, x, y, z).
    pub base_quat_wxyz: [f64; 4],
    /// Base roll, pitch, yaw (intrinsic z-y-x), rad.
    pub base_rpy_rad: [f64; 3],
    /// Base linear velocity, world, m/s.
    pub base_lin_vel_world_mps: [f64; 3],
    /// Base angular velocity, world, rad/s.
    pub base_ang_vel_world_radps: [f64; 3],
    /// Commanded (vx, vy) in the heading frame, m/s, and yaw rate, rad/s.
    pub command: [f64; 3],
    /// Measured (vx, vy) in the heading frame, m/s, and yaw rate, rad/s.
    pub actual: [f64; 3],
    /// Joint positions, rad, model order.
    pub q_rad: Vec<f64>,
    /// Joint velocities, rad/s.
    pub qd_radps: Vec<f64>,
    /// Joint torques of the last physics step, N·m.
    pub tau_nm: Vec<f64>,
    /// Joint (mechanical) power r_Joint over the control period, W.
    pub joint_power_w: f64,
    /// Winding loss r_Winding over the control period, W; `None` when the
    /// robot's motors are not configured (a URDF robot without motor data).
    pub winding_power_w: Option<f64>,
    /// Rig state after the last physics step (mode `rig` only).
    pub rig: Option<RigSample>,
    /// Foot contacts, foot order.
    pub foot_contacts: Vec<bool>,
    /// Force of the floor on each foot after the control period's last
    /// physics step, world frame (normal and friction), N; foot order.
    pub foot_forces_world_n: Vec<[f64; 3]>,
    /// Vertical load on the ground over the control period (sum of the foot
    /// contact forces' vertical components after each of its physics steps,
    /// averaged), N.
    pub ground_load_n: f64,
    /// Whether the robot has fallen.
    pub fallen: bool,
}

impl StepRecord {
    /// Total power r_Joint + r_Winding, W; `None` when the winding loss is not
    /// configured.
    pub fn power_w(&self) -> Option<f64> {
        self.winding_power_w.map(|w| self.joint_power_w + w)
    }
}

/// Per-physics-step statistics the summary needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsStats {
    /// Physics steps taken.
    pub steps: u64,
    /// Sum of the ground load samples, N.
    pub ground_load_sum_n: f64,
    /// Number of ground load samples.
    pub ground_samples: u64,
    /// Sum of the offload samples, N.
    pub offload_sum_n: f64,
    /// Smallest offload, N.
    pub offload_min_n: f64,
    /// Largest offload, N.
    pub offload_max_n: f64,
    /// Number of rig samples.
    pub rig_samples: u64,
    /// Largest radial offset, m.
    pub max_radial_offset_m: f64,
    /// Largest F_r, N.
    pub max_radial_error_n: f64,
    /// Largest |F_ε,z| (the paper's geometric vertical error), N.
    pub max_geometric_vertical_error_n: f64,
    /// Largest |offload error| (required offload − vertical force), N.
    pub max_abs_offload_error_n: f64,
    /// The active offload's winch after the last physics step (its
    /// totals: energy drawn, saturations); `None` for another offload.
    pub winch: Option<rig::system::WinchOutput>,
    /// When the winch's motor first saturated, s.
    pub winch_first_saturation_s: Option<f64>,
    /// Wall-clock time spent in `Rig::step`, s (timing only).
    pub rig_wall_s: f64,
}

impl Default for PhysicsStats {
    fn default() -> Self {
        PhysicsStats {
            steps: 0,
            ground_load_sum_n: 0.0,
            ground_samples: 0,
            offload_sum_n: 0.0,
            offload_min_n: f64::INFINITY,
            offload_max_n: f64::NEG_INFINITY,
            rig_samples: 0,
            max_radial_offset_m: 0.0,
            max_radial_error_n: 0.0,
            max_geometric_vertical_error_n: 0.0,
            max_abs_offload_error_n: 0.0,
            winch: None,
            winch_first_saturation_s: None,
            rig_wall_s: 0.0,
        }
    }
}

/// Vertical load of the floor on the feet in the last physics step, N.
fn ground_load_n(world: &RobotWorld) -> f64 {
    world
        .foot_contacts()
        .iter()
        .map(|c| c.force_world_n[2])
        .sum()
}

/// The rig–robot coupling: the hook the closed loop calls around every
/// physics step ([`StepHook`]). Before a step it advances the rig to the
/// robot's attachment state and applies the rope force and the ideal leg
/// lifts, checking for blow-ups; after the step it samples the ground load.
/// It keeps the per-physics-step statistics and the last rig sample.
pub struct RigCoupling {
    rig: Option<RigLink>,
    link_lifts: Vec<LinkLift>,
    limits: BlowUpLimits,
    slack_s: f64,
    last_rig: Option<RigSample>,
    stats: PhysicsStats,
    required_offload_n: f64,
    /// Vertical ground load of the last physics step, N (0 before the first).
    last_ground_load_n: f64,
    sampler: Sampler,
}

impl RigCoupling {
    /// The coupling of `rig` (none in mode `ideal`) and the ideal `link_lifts`
    /// under the blow-up `limits`; `required_offload_n` is what the rope
    /// should lift (for the offload error); `sampler` keeps the samples.
    pub fn new(
        rig: Option<RigLink>,
        link_lifts: Vec<LinkLift>,
        limits: BlowUpLimits,
        required_offload_n: f64,
        sampler: Sampler,
    ) -> Self {
        RigCoupling {
            rig,
            link_lifts,
            limits,
            slack_s: 0.0,
            last_rig: None,
            stats: PhysicsStats::default(),
            required_offload_n,
            last_ground_load_n: 0.0,
            sampler,
        }
    }

    /// The rig and its attachment (mode `rig`).
    pub fn rig(&self) -> Option<&RigLink> {
        self.rig.as_ref()
    }

    /// The rig's state after the last physics step.
    pub fn last_rig(&self) -> Option<&RigSample> {
        self.last_rig.as_ref()
    }

    /// Per-physics-step statistics so far.
    pub fn stats(&self) -> &PhysicsStats {
        &self.stats
    }

    fn blow_up(t_s: f64, cause: BlowUpCause) -> SimError {
        SimError::BlowUp {
            t_s,
            cause,
            partial: None,
        }
    }

    /// Advance the rig over one physics step to the attachment state of
    /// `world`, apply the rope force and record the sample.
    fn step_rig(
        &mut self,
        world: &mut RobotWorld,
        t_s: f64,
        poses: &[nalgebra::Isometry3<f64>],
    ) -> Result<(), SimError> {
        let Some(link) = self.rig.as_mut() else {
            return Ok(());
        };
        let dt_s = world.dt_s();
        let stats = &mut self.stats;
        let limits = &self.limits;
        let p = (poses[link.attachment_link] * Point3::from(link.attachment_in_link_m)).coords;
        let attachment = rig::Attachment {
            position_world_m: p,
            velocity_world_mps: world.point_velocity(link.attachment_link, &p),
            inverse_mass_per_kg: world.point_inverse_mass_per_kg(link.attachment_link, &p)?,
        };
        let start = std::time::Instant::now();
        let out = link.rig.step_with(dt_s, &attachment);
        stats.rig_wall_s += start.elapsed().as_secs_f64();
        let out = out.map_err(|e| match e {
            rig::RigError::Diverged { detail } => Self::blow_up(
                t_s,
                BlowUpCause::NonFinite {
                    detail: format!("rig: {detail}"),
                },
            ),
            other => Self::blow_up(
                t_s,
                BlowUpCause::RigInput {
                    detail: other.to_string(),
                },
            ),
        })?;
        if limits.stop_at_end_stop
            && let Some(event) = out
                .events
                .iter()
                .find(|e| matches!(e, rig::RigEvent::EndStop { .. }))
        {
            return Err(Self::blow_up(
                t_s,
                BlowUpCause::EndStop {
                    detail: event.to_string(),
                },
            ));
        }
        if out.rope_slack {
            self.slack_s += dt_s;
            if self.slack_s > limits.max_slack_s {
                return Err(Self::blow_up(
                    t_s,
                    BlowUpCause::RopeSlack {
                        slack_s: self.slack_s,
                        limit_s: limits.max_slack_s,
                    },
                ));
            }
        } else {
            self.slack_s = 0.0;
        }
        let f = out.force_on_robot_world_n;
        if !f.iter().all(|x| x.is_finite()) {
            return Err(Self::blow_up(
                t_s,
                BlowUpCause::NonFinite {
                    detail: format!("rope force ({}, {}, {}) N", f.x, f.y, f.z),
                },
            ));
        }
        world.apply_external_force(link.attachment_link, p, f)?;
        stats.rig_samples += 1;
        stats.offload_sum_n += f.z;
        stats.offload_min_n = stats.offload_min_n.min(f.z);
        stats.offload_max_n = stats.offload_max_n.max(f.z);
        stats.max_radial_offset_m = stats.max_radial_offset_m.max(out.radial_offset_m);
        stats.max_radial_error_n = stats.max_radial_error_n.max(out.radial_error_n);
        stats.max_geometric_vertical_error_n = stats
            .max_geometric_vertical_error_n
            .max(out.vertical_error_n.abs());
        let offload_error_n = self.required_offload_n - f.z;
        stats.max_abs_offload_error_n = stats.max_abs_offload_error_n.max(offload_error_n.abs());
        if out.winch.is_some() {
            stats.winch = out.winch;
            if stats.winch_first_saturation_s.is_none()
                && out
                    .events
                    .iter()
                    .any(|e| matches!(e, rig::RigEvent::MotorSaturation { .. }))
            {
                stats.winch_first_saturation_s = Some(t_s);
            }
        }
        self.last_rig = Some(RigSample {
            output: out,
            attachment_world_m: p,
            offload_error_n,
        });
        Ok(())
    }
}

impl StepHook<SimError> for RigCoupling {
    /// Advance the rig to the robot's attachment state, apply the rope force
    /// and the ideal leg lifts, and check for blow-ups.
    fn before_step(&mut self, world: &mut RobotWorld, t_s: f64) -> Result<(), SimError> {
        self.stats.steps += 1;
        let poses = if self.rig.is_some() || !self.link_lifts.is_empty() {
            world.world_from_links()
        } else {
            Vec::new()
        };
        self.step_rig(world, t_s, &poses)?;
        for lift in &self.link_lifts {
            let c = (poses[lift.link] * Point3::from(lift.com_in_link_m)).coords;
            world.apply_external_force(lift.link, c, Vector3::new(0.0, 0.0, lift.force_n))?;
        }
        // the state at t: the robot after the last step, the rig advanced to t
        self.sampler
            .observe(world, t_s, self.last_rig.as_ref(), self.last_ground_load_n);
        Ok(())
    }

    /// Sample the ground load of the step just taken.
    fn after_step(&mut self, world: &RobotWorld) -> Result<(), SimError> {
        let load_n = ground_load_n(world);
        self.last_ground_load_n = load_n;
        self.stats.ground_load_sum_n += load_n;
        self.stats.ground_samples += 1;
        Ok(())
    }
}

/// The coupled robot + rig simulation, one control step at a time.
pub struct CoupledSim {
    closed_loop: ClosedLoop,
    coupling: RigCoupling,
    rigged_mass_kg: f64,
    world_gravity_mps2: f64,
    target_gravity_mps2: f64,
    required_offload_n: f64,
}

impl CoupledSim {
    /// A coupled simulation from a built scenario.
    pub fn new(built: BuiltSim, limits: BlowUpLimits) -> Result<CoupledSim, SimError> {
        if !(limits.max_slack_s.is_finite() && limits.max_slack_s >= 0.0) {
            return Err(SimError::Build {
                field: "limits.max_slack_s".into(),
                message: format!("{} s is not a time >= 0", limits.max_slack_s),
            });
        }
        let sampler = Sampler::new(
            built.closed_loop.decimation() as u64,
            built.closed_loop.params().power.clone(),
        );
        Ok(CoupledSim {
            closed_loop: built.closed_loop,
            coupling: RigCoupling::new(
                built.rig,
                built.link_lifts,
                limits,
                built.required_offload_n,
                sampler,
            ),
            rigged_mass_kg: built.rigged_mass_kg,
            world_gravity_mps2: built.world_gravity_mps2,
            target_gravity_mps2: built.target_gravity_mps2,
            required_offload_n: built.required_offload_n,
        })
    }

    /// The robot's world.
    pub fn world(&self) -> &RobotWorld {
        self.closed_loop.world()
    }

    /// The closed loop.
    pub fn closed_loop(&self) -> &ClosedLoop {
        &self.closed_loop
    }

    /// The rig coupling (mode `rig`).
    pub fn rig(&self) -> Option<&RigLink> {
        self.coupling.rig()
    }

    /// Replace the rig (tests: a gantry placed off-centre).
    pub fn rig_mut(&mut self) -> Option<&mut RigLink> {
        self.coupling.rig.as_mut()
    }

    /// Simulation time, s.
    pub fn time_s(&self) -> f64 {
        self.world().time_s()
    }

    /// Control period, s.
    pub fn control_period_s(&self) -> f64 {
        self.closed_loop.control_period_s()
    }

    /// Physics step, s.
    pub fn dt_s(&self) -> f64 {
        self.world().dt_s()
    }

    /// Total mass of the robot as rigged, kg.
    pub fn rigged_mass_kg(&self) -> f64 {
        self.rigged_mass_kg
    }

    /// Gravity on every link, m/s².
    pub fn world_gravity_mps2(&self) -> f64 {
        self.world_gravity_mps2
    }

    /// Gravity the run stands for, m/s².
    pub fn target_gravity_mps2(&self) -> f64 {
        self.target_gravity_mps2
    }

    /// Required offload m·(g_E − g_target), N (0 without rig).
    pub fn required_offload_n(&self) -> f64 {
        self.required_offload_n
    }

    /// Per-physics-step statistics so far.
    pub fn stats(&self) -> &PhysicsStats {
        self.coupling.stats()
    }

    /// Keep one sample every `every_steps` physics steps (default: one per
    /// control step; 0: none), see [`Sampler`]; call before the first step.
    pub fn set_sample_every(&mut self, every_steps: u64) {
        self.coupling.sampler = Sampler::new(every_steps, self.closed_loop.params().power.clone());
    }

    /// The samples taken since the last call, oldest first.
    pub fn drain_samples(&mut self) -> std::vec::Drain<'_, StepRecord> {
        self.coupling.sampler.drain()
    }

    /// The rig's state after the last physics step.
    pub fn last_rig(&self) -> Option<&RigSample> {
        self.coupling.last_rig()
    }

    /// Joint names, model order.
    pub fn joint_names(&self) -> Vec<String> {
        self.world()
            .model()
            .actuated_joints()
            .map(|j| j.name.clone())
            .collect()
    }

    /// Foot link names, in the order of the foot contacts.
    pub fn foot_names(&self) -> Vec<String> {
        let model = self.world().model();
        self.world()
            .foot_contacts()
            .iter()
            .map(|c| model.links[c.link].name.clone())
            .collect()
    }

    /// One control step under `command`.
    pub fn step_control(&mut self, command: &BaseCommand) -> Result<StepRecord, SimError> {
        self.closed_loop.set_command(VelocityPoseCommand {
            vx_mps: command.vx_mps,
            vy_mps: command.vy_mps,
            yaw_rate_radps: command.yaw_rate_radps,
            base_height_m: Some(command.base_height_m),
            pitch_rad: Some(command.pitch_rad),
        });
        self.coupling
            .sampler
            .set_command([command.vx_mps, command.vy_mps, command.yaw_rate_radps]);
        let stats = self.coupling.stats();
        let ground_before = (stats.ground_load_sum_n, stats.ground_samples);
        let record = self.closed_loop.step_control(&mut self.coupling)?;
        let stats = self.coupling.stats();
        let samples = stats.ground_samples - ground_before.1;
        let ground_load_n = if samples > 0 {
            (stats.ground_load_sum_n - ground_before.0) / samples as f64
        } else {
            0.0
        };
        let pose = record.world_from_base;
        let q = pose.rotation;
        let (roll, pitch, yaw) = q.euler_angles();
        let fallen = matches!(record.state, LoopState::Fallen { .. });
        self.coupling.sampler.set_fallen(fallen);
        Ok(StepRecord {
            t_s: record.t_s,
            base_position_m: pose.translation.vector.into(),
            base_quat_wxyz: [q.w, q.i, q.j, q.k],
            base_rpy_rad: [roll, pitch, yaw],
            base_lin_vel_world_mps: record.base_lin_vel_world_mps.into(),
            base_ang_vel_world_radps: record.base_ang_vel_world_radps.into(),
            command: [
                record.command.vx_mps,
                record.command.vy_mps,
                record.command.yaw_rate_radps,
            ],
            actual: [
                record.actual.vx_mps,
                record.actual.vy_mps,
                record.actual.yaw_rate_radps,
            ],
            q_rad: record.q_rad,
            qd_radps: record.qd_radps,
            tau_nm: record.tau_nm,
            joint_power_w: record.power.mechanical_w,
            winding_power_w: record.power.winding_w,
            rig: self.coupling.last_rig.clone(),
            foot_contacts: record.foot_contacts,
            foot_forces_world_n: self
                .world()
                .foot_contacts()
                .iter()
                .map(|c| c.force_world_n)
                .collect(),
            ground_load_n,
            fallen,
        })
    }
}

impl From<robot::WorldError> for SimError {
    fn from(error: robot::WorldError) -> Self {
        SimError::World(error)
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;
    use crate::sim::{RunOptions, run_scenario};

    #[test]
    fn each_control_step_samples_the_ground_load_of_its_own_physics_steps() {
        // The coupling samples the load after every physics step, so every
        // control step holds exactly its own `decimation` samples and the
        // summary's mean is the mean of the control steps' means: nothing is
        // lagged into the next step, nothing is left for the caller to add.
        let scenario = Scenario::builtin("magnecko-moon-rig-walk").expect("builtin");
        let opts = RunOptions {
            duration_s: Some(0.4),
            ..RunOptions::default()
        };
        let result = run_scenario(&scenario, &opts).expect("runs");
        let s = &result.summary;
        assert_eq!(s.physics_steps, 10 * s.control_steps);
        let mean_n =
            result.series.iter().map(|r| r.ground_load_n).sum::<f64>() / result.series.len() as f64;
        let summary_n = s.effective_gravity_mps2 * s.rigged_mass_kg;
        assert!(
            (mean_n - summary_n).abs() < 1e-9 * summary_n.abs(),
            "per-step mean {mean_n} N, summary {summary_n} N"
        );
    }
}
