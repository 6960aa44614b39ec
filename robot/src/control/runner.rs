//! The robot-only closed loop: a [`RobotWorld`] driven by a [`Controller`] at the
//! policy rate, with leg gravity compensation and joint PD in the actuator layer.
//!
//! One control step ([`ClosedLoop::step_control`]):
//!
//! 1. build a [`ControlInput`] from the world (base pose and twist, joint state,
//!    foot contacts, the operator's command, the configured gravity);
//! 2. call the controller (the first call is preceded by [`Controller::reset`]);
//! 3. for each of the `decimation` physics steps (decimation = control period / dt):
//!    call the caller's [`StepHook::before_step`] (external forces such as the
//!    rope), set the joint command, step the physics and call
//!    [`StepHook::after_step`] (samples of the step just taken). The joint
//!    torque is
//!
//!    τ = kp_j (q*_j − q_j) − kd_j q̇_j + τ_ff,j + g_leg,j(q),
//!
//!    with g_leg the legs' gravity torques for the *compensation* gravity vector
//!    ([`RunnerParams::compensation_gravity_mps2`]: the target gravity in the ideal
//!    environment, Earth on the rig; paper, MDP), recomputed at every physics step
//!    from the link poses. The controller's per-joint gains (kp_j, kd_j) travel with
//!    the command ([`JointCommand::with_gains`]), so the actuator applies them itself:
//!    the explicit actuator on the state at the start of the physics step, the
//!    implicit one as a stiffer (or softer) joint motor solved on the end-of-step
//!    state;
//! 4. return a [`ControlRecord`] of the state at the end of the control period.
//!
//! A fall (base below a height or tilted past a limit) is reported as
//! [`LoopState::Fallen`] in the record, never a panic; a non-finite or exploding
//! state is a [`RunnerError::Diverged`] carrying the time.

use super::{ControlError, ControlInput, Controller, JointTargets, VelocityPoseCommand};
use crate::actuator::JointCommand;
use crate::articulation::{RobotWorld, WorldError};
use crate::gravity_comp::leg_gravity_torques;
use crate::power::{PowerParams, PowerSample, power_sample};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors of the closed loop.
#[derive(Debug, Error)]
pub enum RunnerError {
    /// The physics world failed (bad command, unstable integration).
    #[error(transparent)]
    World(#[from] WorldError),
    /// The controller failed.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// A runner parameter is out of range.
    #[error("runner parameter {name} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The state went non-finite or past the divergence limits.
    #[error("simulation diverged at t = {t_s} s: {quantity} = {value} (limit {limit})")]
    Diverged {
        /// Simulation time (s).
        t_s: f64,
        /// Which quantity, e.g. `base speed (m/s)`.
        quantity: &'static str,
        /// Its value.
        value: f64,
        /// The limit it crossed.
        limit: f64,
    },
}

/// Parameters of the closed loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunnerParams {
    /// Gravity vector for the leg gravity compensation, world frame (m/s²). Default
    /// (0, 0, −9.81); set it to the target gravity in the ideal environment and to
    /// Earth's on the rig (paper, MDP). Any finite vector.
    pub compensation_gravity_mps2: [f64; 3],
    /// The gravity magnitude the controller is told it runs in (m/s²), positive
    /// (the target gravity; controllers may adapt to it, never to the rig). Default 9.81; (0, 100].
    pub configured_gravity_mps2: f64,
    /// Fall: base height below this fraction of the initial base height (-). Default
    /// 0.4 (*assumption*: for `magnecko` 0.12 m, the body box then nearly touches the
    /// floor). Range (0, 1).
    pub fall_height_fraction: f64,
    /// Fall: base tilt (angle between base z and world z) above this (rad). Default
    /// 1.0 (57°, beyond the 0.5 rad of the pose protocol). Range (0, π].
    pub fall_tilt_rad: f64,
    /// Divergence: base linear speed above this (m/s) is an error. Default 20
    /// (no legged robot of this class moves that fast). > 0.
    pub max_base_speed_mps: f64,
    /// Divergence: base angular speed above this (rad/s) is an error. Default 100. > 0.
    pub max_base_ang_speed_radps: f64,
    /// Power model for the per-step power sample. Default
    /// [`PowerParams::default`]: no recuperation, motors not configured (no
    /// winding loss); the built-in robot's is `magnecko::power_params()`.
    pub power: PowerParams,
}

impl Default for RunnerParams {
    fn default() -> Self {
        Self {
            compensation_gravity_mps2: [0.0, 0.0, -crate::constants::EARTH_GRAVITY_MPS2],
            configured_gravity_mps2: crate::constants::EARTH_GRAVITY_MPS2,
            fall_height_fraction: 0.4,
            fall_tilt_rad: 1.0,
            max_base_speed_mps: 20.0,
            max_base_ang_speed_radps: 100.0,
            power: PowerParams::default(),
        }
    }
}

impl RunnerParams {
    /// Parameters for uniform gravity `g_mps2` (> 0) along −z: compensation and
    /// configured gravity both set to it (the ideal environment).
    pub fn uniform_gravity(g_mps2: f64) -> Self {
        Self {
            compensation_gravity_mps2: [0.0, 0.0, -g_mps2],
            configured_gravity_mps2: g_mps2,
            ..Self::default()
        }
    }

    /// Check every field's range.
    pub fn validate(&self) -> Result<(), RunnerError> {
        let check = |name, value: f64, ok: bool, allowed| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(RunnerError::OutOfRange {
                    name,
                    value,
                    allowed,
                })
            }
        };
        for g in self.compensation_gravity_mps2 {
            check("compensation_gravity_mps2", g, true, "finite")?;
        }
        let g = self.configured_gravity_mps2;
        check(
            "configured_gravity_mps2",
            g,
            g > 0.0 && g <= 100.0,
            "(0, 100]",
        )?;
        let f = self.fall_height_fraction;
        check("fall_height_fraction", f, f > 0.0 && f < 1.0, "(0, 1)")?;
        let a = self.fall_tilt_rad;
        check(
            "fall_tilt_rad",
            a,
            a > 0.0 && a <= std::f64::consts::PI,
            "(0, pi]",
        )?;
        check(
            "max_base_speed_mps",
            self.max_base_speed_mps,
            self.max_base_speed_mps > 0.0,
            "> 0",
        )?;
        check(
            "max_base_ang_speed_radps",
            self.max_base_ang_speed_radps,
            self.max_base_ang_speed_radps > 0.0,
            "> 0",
        )?;
        self.power.validate().map_err(|e| match e {
            crate::power::PowerError::OutOfRange {
                name,
                value,
                allowed,
            } => RunnerError::OutOfRange {
                name,
                value,
                allowed,
            },
        })
    }
}

/// Why the robot is considered fallen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum FallReason {
    /// The base dropped below the height limit (m).
    BaseTooLow {
        /// Base height at the fall (m).
        height_m: f64,
    },
    /// The base tilted past the limit (rad).
    Tilted {
        /// Tilt at the fall (rad).
        tilt_rad: f64,
    },
}

/// Whether the robot is up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum LoopState {
    /// Standing or walking.
    Up,
    /// Fell at `t_s` (stays set once reached).
    Fallen {
        /// Time of the first fall detection (s).
        t_s: f64,
        /// Why.
        reason: FallReason,
    },
}

/// Heading-frame planar velocity and yaw rate of the base.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PlanarVelocity {
    /// Forward velocity in the heading frame (m/s).
    pub vx_mps: f64,
    /// Leftward velocity in the heading frame (m/s).
    pub vy_mps: f64,
    /// Yaw rate about world z (rad/s).
    pub yaw_rate_radps: f64,
}

/// One control step's record (state at the end of the control period).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControlRecord {
    /// Simulation time at the end of the period (s).
    pub t_s: f64,
    /// Base pose.
    pub world_from_base: Isometry3<f64>,
    /// Base linear velocity, world (m/s).
    pub base_lin_vel_world_mps: Vector3<f64>,
    /// Base angular velocity, world (rad/s).
    pub base_ang_vel_world_radps: Vector3<f64>,
    /// The command active during the period.
    pub command: VelocityPoseCommand,
    /// The measured heading-frame velocity at `t_s`.
    pub actual: PlanarVelocity,
    /// Joint positions (rad), model order.
    pub q_rad: Vec<f64>,
    /// Joint velocities (rad/s), model order.
    pub qd_radps: Vec<f64>,
    /// Actuator torques of the last physics step (N m), model order.
    pub tau_nm: Vec<f64>,
    /// Power averaged over the control period's physics steps.
    pub power: PowerSample,
    /// Foot contacts at `t_s`, the model's foot (leaf-link) order.
    pub foot_contacts: Vec<bool>,
    /// Up or fallen.
    pub state: LoopState,
}

/// The heading (yaw) of a base pose: the angle of the base x axis projected on the floor (rad).
pub fn heading_rad(world_from_base: &Isometry3<f64>) -> f64 {
    let x = world_from_base.rotation * Vector3::x();
    x.y.atan2(x.x)
}

/// Tilt of a base pose: the angle between base z and world z (rad).
pub fn tilt_rad(world_from_base: &Isometry3<f64>) -> f64 {
    let z = world_from_base.rotation * Vector3::z();
    z.z.clamp(-1.0, 1.0).acos()
}

/// World velocity expressed in the heading frame (rotated by −heading about z).
pub fn planar_velocity(
    world_from_base: &Isometry3<f64>,
    lin_world_mps: &Vector3<f64>,
    ang_world_radps: &Vector3<f64>,
) -> PlanarVelocity {
    let v = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -heading_rad(world_from_base))
        * lin_world_mps;
    PlanarVelocity {
        vx_mps: v.x,
        vy_mps: v.y,
        yaw_rate_radps: ang_world_radps.z,
    }
}

/// What [`ClosedLoop::step_control`] calls around every physics step: the
/// caller's coupling of the robot to the world outside it (the rig, test
/// forces). An error from either method ends the control step with it.
///
/// A closure `FnMut(&mut RobotWorld, f64) -> Result<(), E>` is a hook that
/// acts before each step only.
pub trait StepHook<E> {
    /// Before the physics step from `t_s`: apply external forces here (they
    /// last one step).
    fn before_step(&mut self, world: &mut RobotWorld, t_s: f64) -> Result<(), E>;

    /// After the physics step, with `world` at its end (contact forces,
    /// joint state of the step just taken). Default: nothing.
    fn after_step(&mut self, world: &RobotWorld) -> Result<(), E> {
        let _ = world;
        Ok(())
    }
}

impl<E, F> StepHook<E> for F
where
    F: FnMut(&mut RobotWorld, f64) -> Result<(), E>,
{
    fn before_step(&mut self, world: &mut RobotWorld, t_s: f64) -> Result<(), E> {
        self(world, t_s)
    }
}

/// The closed loop: world + controller + actuator layer.
pub struct ClosedLoop {
    world: RobotWorld,
    controller: Box<dyn Controller>,
    params: RunnerParams,
    decimation: usize,
    command: VelocityPoseCommand,
    targets: Option<JointTargets>,
    initial_height_m: f64,
    state: LoopState,
    /// Wall-clock time spent in the controller's `step` so far, s (timing only).
    controller_wall_s: f64,
    /// Observation noise added to what the controller reads (none by default).
    noise: Option<crate::randomize::NoiseSource>,
}

impl ClosedLoop {
    /// Build the loop. The control period is the controller's own
    /// ([`Controller::control_period_s`]) if it has one, else the world's actuator
    /// policy period; it must be a whole multiple of the physics step (within 1e-6).
    pub fn new(
        world: RobotWorld,
        controller: Box<dyn Controller>,
        params: RunnerParams,
    ) -> Result<Self, RunnerError> {
        params.validate()?;
        let period = controller
            .control_period_s()
            .unwrap_or_else(|| world.params().actuator.policy_period_s());
        let ratio = period / world.dt_s();
        let decimation = ratio.round();
        if !(decimation >= 1.0 && (ratio - decimation).abs() < 1e-6 * ratio.max(1.0)) {
            return Err(RunnerError::OutOfRange {
                name: "control period / physics dt",
                value: ratio,
                allowed: "a whole number >= 1",
            });
        }
        let initial_height_m = world.world_from_base().translation.z;
        Ok(Self {
            world,
            controller,
            params,
            decimation: decimation as usize,
            command: VelocityPoseCommand::default(),
            targets: None,
            initial_height_m,
            state: LoopState::Up,
            controller_wall_s: 0.0,
            noise: None,
        })
    }

    /// The loop with observation noise on what the controller reads (base
    /// pose and twist, joint state; [`crate::randomize::ObservationNoise`]);
    /// all-zero half-widths add none and draw nothing.
    pub fn with_observation_noise(mut self, noise: crate::randomize::NoiseSource) -> Self {
        self.noise = (!noise.params().is_zero()).then_some(noise);
        self
    }

    /// Physics steps per control step.
    pub fn decimation(&self) -> usize {
        self.decimation
    }

    /// Control period (s).
    pub fn control_period_s(&self) -> f64 {
        self.decimation as f64 * self.world.dt_s()
    }

    /// Wall-clock time spent in the controller's `step` so far, s
    /// (machine-dependent; for profiling).
    pub fn controller_wall_s(&self) -> f64 {
        self.controller_wall_s
    }

    /// The world (read).
    pub fn world(&self) -> &RobotWorld {
        &self.world
    }

    /// The world (write: gravity changes, extra bodies).
    pub fn world_mut(&mut self) -> &mut RobotWorld {
        &mut self.world
    }

    /// The parameters.
    pub fn params(&self) -> &RunnerParams {
        &self.params
    }

    /// The controller's name.
    pub fn controller_name(&self) -> &str {
        self.controller.name()
    }

    /// Set the operator's command, used from the next control step on.
    pub fn set_command(&mut self, command: VelocityPoseCommand) {
        self.command = command;
    }

    /// The current command.
    pub fn command(&self) -> &VelocityPoseCommand {
        &self.command
    }

    /// Up or fallen.
    pub fn state(&self) -> LoopState {
        self.state
    }

    /// The last joint targets the controller returned.
    pub fn last_targets(&self) -> Option<&JointTargets> {
        self.targets.as_ref()
    }

    /// One control step with no external forces.
    pub fn step(&mut self) -> Result<ControlRecord, RunnerError> {
        self.step_control(&mut |_: &mut RobotWorld, _: f64| Ok::<(), RunnerError>(()))
    }

    /// One control step: controller, then `decimation` physics steps, each
    /// preceded by `hook.before_step(world, t_s)` (apply external forces
    /// there; they last one step) and followed by `hook.after_step(world)`.
    pub fn step_control<E, H>(&mut self, hook: &mut H) -> Result<ControlRecord, E>
    where
        E: From<RunnerError>,
        H: StepHook<E> + ?Sized,
    {
        let targets = self.control().map_err(E::from)?;
        let g_comp = Vector3::from(self.params.compensation_gravity_mps2);
        let mut power_sum = PowerSample::zero(&self.params.power);
        for _ in 0..self.decimation {
            let t_now = self.world.time_s();
            hook.before_step(&mut self.world, t_now)?;
            let mut tau_ff =
                leg_gravity_torques(self.world.model(), &self.world.world_from_links(), &g_comp);
            for (ff, target) in tau_ff.iter_mut().zip(&targets.tau_ff_nm) {
                *ff += target;
            }
            let command = JointCommand::new(targets.q_target_rad.clone(), tau_ff).with_gains(
                targets.kp_nm_per_rad.clone(),
                targets.kd_nms_per_rad.clone(),
            );
            self.world
                .set_command(command)
                .map_err(|e| E::from(e.into()))?;
            self.world.step().map_err(|e| E::from(e.into()))?;
            hook.after_step(&self.world)?;
            let s = power_sample(
                self.world.joint_torques(),
                self.world.joint_velocities_radps(),
                &self.params.power,
            );
            power_sum.add(&s);
        }
        let power = power_sum.divided_by(self.decimation as f64);
        self.targets = Some(targets);
        self.record(power).map_err(E::from)
    }

    fn control(&mut self) -> Result<JointTargets, RunnerError> {
        let q = self.world.joint_positions();
        let qd = self.world.joint_velocities();
        let contacts: Vec<bool> = self
            .world
            .foot_contacts()
            .iter()
            .map(|c| c.in_contact)
            .collect();
        let (v, w) = self.world.base_twist();
        let mut obs = crate::randomize::Observed {
            world_from_base: self.world.world_from_base(),
            base_lin_vel_world_mps: v,
            base_ang_vel_world_radps: w,
            q_rad: q,
            qd_radps: qd,
        };
        if let Some(noise) = &mut self.noise {
            noise.apply(&mut obs);
        }
        let command = self.command;
        let input = ControlInput {
            t_s: self.world.time_s(),
            world_from_base: obs.world_from_base,
            base_lin_vel_world_mps: obs.base_lin_vel_world_mps,
            base_ang_vel_world_radps: obs.base_ang_vel_world_radps,
            q_rad: &obs.q_rad,
            qd_radps: &obs.qd_radps,
            foot_contacts: &contacts,
            command: &command,
            configured_gravity_mps2: self.params.configured_gravity_mps2,
        };
        if self.targets.is_none() {
            self.controller.reset(&input)?;
        }
        let start = std::time::Instant::now();
        let t = self.controller.step(&input);
        self.controller_wall_s += start.elapsed().as_secs_f64();
        let t = t?;
        let n = obs.q_rad.len();
        for (what, len) in [
            ("joint targets q_target_rad", t.q_target_rad.len()),
            ("joint targets kp_nm_per_rad", t.kp_nm_per_rad.len()),
            ("joint targets kd_nms_per_rad", t.kd_nms_per_rad.len()),
            ("joint targets tau_ff_nm", t.tau_ff_nm.len()),
        ] {
            if len != n {
                return Err(ControlError::LengthMismatch {
                    what: what.to_owned(),
                    expected: n,
                    actual: len,
                }
                .into());
            }
        }
        for (what, values) in [
            ("q_target_rad", &t.q_target_rad),
            ("kp_nm_per_rad", &t.kp_nm_per_rad),
            ("kd_nms_per_rad", &t.kd_nms_per_rad),
            ("tau_ff_nm", &t.tau_ff_nm),
        ] {
            if let Some(index) = values.iter().position(|x| !x.is_finite()) {
                return Err(ControlError::NonFinite {
                    what,
                    index,
                    t_s: input.t_s,
                }
                .into());
            }
        }
        Ok(t)
    }

    fn record(&mut self, power: PowerSample) -> Result<ControlRecord, RunnerError> {
        let t_s = self.world.time_s();
        let pose = self.world.world_from_base();
        let (v, w) = self.world.base_twist();
        for (quantity, value, limit) in [
            ("base speed (m/s)", v.norm(), self.params.max_base_speed_mps),
            (
                "base angular speed (rad/s)",
                w.norm(),
                self.params.max_base_ang_speed_radps,
            ),
        ] {
            if !(value.is_finite() && value <= limit) {
                return Err(RunnerError::Diverged {
                    t_s,
                    quantity,
                    value,
                    limit,
                });
            }
        }
        if self.state == LoopState::Up {
            let h = pose.translation.z;
            let tilt = tilt_rad(&pose);
            if h < self.params.fall_height_fraction * self.initial_height_m {
                self.state = LoopState::Fallen {
                    t_s,
                    reason: FallReason::BaseTooLow { height_m: h },
                };
            } else if tilt > self.params.fall_tilt_rad {
                self.state = LoopState::Fallen {
                    t_s,
                    reason: FallReason::Tilted { tilt_rad: tilt },
                };
            }
        }
        Ok(ControlRecord {
            t_s,
            world_from_base: pose,
            base_lin_vel_world_mps: v,
            base_ang_vel_world_radps: w,
            command: self.command,
            actual: planar_velocity(&pose, &v, &w),
            q_rad: self.world.joint_positions(),
            qd_radps: self.world.joint_velocities(),
            tau_nm: self.world.joint_torques().to_vec(),
            power,
            foot_contacts: self
                .world
                .foot_contacts()
                .iter()
                .map(|c| c.in_contact)
                .collect(),
            state: self.state,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::hold::{HoldController, HoldParams};
    use crate::{WorldParams, magnecko};

    fn lp_with(params: WorldParams, hold: HoldParams) -> ClosedLoop {
        let world = magnecko::standing_world(params).unwrap();
        let c = HoldController::new(world.model(), &hold, &params.actuator).unwrap();
        let g = -params.gravity_mps2[2];
        ClosedLoop::new(world, Box::new(c), RunnerParams::uniform_gravity(g)).unwrap()
    }

    fn lp(g: f64, hold: HoldParams) -> ClosedLoop {
        lp_with(magnecko::world_params(g), hold)
    }

    /// Largest |q − q_default| after `seconds` (rad).
    fn sag_after(l: &mut ClosedLoop, seconds: f64) -> f64 {
        let mut last = l.step().unwrap();
        while last.t_s < seconds {
            last = l.step().unwrap();
        }
        assert_eq!(last.state, LoopState::Up);
        last.q_rad
            .iter()
            .zip(&magnecko::model().default_q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn controller_gains_reach_the_implicit_actuator() {
        // the implicit actuator solves kp_j, kd_j in the joint motor: a controller's
        // stiffer gains (kp 4×) must make the stance sag less (≈ 1/kp), not only
        // shift a feed-forward torque
        let params = WorldParams {
            actuator: crate::actuator::ActuatorParams {
                model: crate::actuator::ActuatorModel::Implicit,
                ..magnecko::actuator_params()
            },
            ..magnecko::world_params(9.81)
        };
        let stiff = HoldParams {
            kp_nm_per_rad: Some(100.0),
            kd_nms_per_rad: Some(2.0),
            ..HoldParams::default()
        };
        let mut l = lp_with(params, stiff);
        let sag_stiff = sag_after(&mut l, 1.0);
        let n = l.world().model().num_actuated();
        assert_eq!(l.world().command().kp_nm_per_rad, vec![100.0; n]);
        assert_eq!(l.world().command().kd_nms_per_rad, vec![2.0; n]);
        let sag = sag_after(&mut lp_with(params, HoldParams::default()), 1.0);
        assert!(
            sag_stiff < 0.5 * sag,
            "implicit: kp=100 sag {sag_stiff} vs kp=25 sag {sag}"
        );
    }

    #[test]
    fn hook_runs_before_every_physics_step_and_its_force_moves_the_base() {
        let mut l = lp(9.81, HoldParams::default());
        let mut times = Vec::new();
        // an upward force of 3 × the weight on the base lifts the robot off the floor:
        // vertical acceleration ≈ 2 g (closed form), so after 0.1 s v_z ≈ 1.96 m/s
        let weight = magnecko::model().mass_properties().total_mass_kg * 9.81;
        for _ in 0..5 {
            l.step_control(&mut |w: &mut RobotWorld, t: f64| {
                times.push(t);
                let p = w.world_from_base().translation.vector;
                w.apply_external_force(0, p, Vector3::new(0.0, 0.0, 3.0 * weight))
                    .map_err(RunnerError::from)
            })
            .unwrap();
        }
        assert_eq!(times.len(), 5 * l.decimation());
        assert!(
            times
                .windows(2)
                .all(|w| (w[1] - w[0] - 0.002).abs() < 1e-12)
        );
        let (v, _) = l.world().base_twist();
        assert!((v.z - 2.0 * 9.81 * 0.1).abs() < 0.15, "v_z = {}", v.z);
    }

    #[test]
    fn after_step_follows_every_physics_step_with_the_world_at_its_end() {
        struct Times {
            before: Vec<f64>,
            after: Vec<f64>,
        }
        impl StepHook<RunnerError> for Times {
            fn before_step(&mut self, _: &mut RobotWorld, t_s: f64) -> Result<(), RunnerError> {
                assert_eq!(self.before.len(), self.after.len(), "before twice");
                self.before.push(t_s);
                Ok(())
            }
            fn after_step(&mut self, world: &RobotWorld) -> Result<(), RunnerError> {
                self.after.push(world.time_s());
                Ok(())
            }
        }
        let mut l = lp(9.81, HoldParams::default());
        let mut hook = Times {
            before: Vec::new(),
            after: Vec::new(),
        };
        for _ in 0..3 {
            l.step_control(&mut hook).unwrap();
        }
        assert_eq!(hook.after.len(), 3 * l.decimation());
        for (b, a) in hook.before.iter().zip(&hook.after) {
            assert!((a - b - l.world().dt_s()).abs() < 1e-12, "{b} -> {a}");
        }
    }

    #[test]
    fn a_limp_robot_is_reported_fallen_not_panicking() {
        let mut l = lp(
            9.81,
            HoldParams {
                kp_nm_per_rad: Some(0.0),
                kd_nms_per_rad: Some(0.0),
                ..HoldParams::default()
            },
        );
        let mut last = l.step().unwrap();
        for _ in 0..150 {
            last = l.step().unwrap();
        }
        assert!(
            matches!(
                last.state,
                LoopState::Fallen {
                    reason: FallReason::BaseTooLow { .. },
                    ..
                }
            ),
            "{:?}",
            last.state
        );
    }

    #[test]
    fn exploding_velocity_is_a_typed_error_with_the_time() {
        let mut l = lp(9.81, HoldParams::default());
        l.step().unwrap();
        let err = l
            .step_control(&mut |w: &mut RobotWorld, _: f64| {
                let p = w.world_from_base().translation.vector;
                // 3e4 N on 15 kg for the 20 ms control period: ≈ 40 m/s, past the
                // 20 m/s limit (a far larger push, 1e8 N, overflows inside the
                // engine within the period, which reports its own `Unstable` error)
                w.apply_external_force(0, p, Vector3::new(3e4, 0.0, 0.0))
                    .map_err(RunnerError::from)
            })
            .unwrap_err();
        match err {
            RunnerError::Diverged { t_s, quantity, .. } => {
                assert!((t_s - 0.04).abs() < 1e-9, "t = {t_s}");
                assert_eq!(quantity, "base speed (m/s)");
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn heading_frame_velocity_rotates_with_the_heading() {
        let pose = Isometry3::from_parts(
            nalgebra::Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let v = planar_velocity(
            &pose,
            &Vector3::new(0.0, 1.0, 0.0),
            &Vector3::new(0.0, 0.0, 0.3),
        );
        assert!(
            (v.vx_mps - 1.0).abs() < 1e-12 && v.vy_mps.abs() < 1e-12 && v.yaw_rate_radps == 0.3
        );
        assert!(
            RunnerParams {
                fall_tilt_rad: 0.0,
                ..RunnerParams::default()
            }
            .validate()
            .is_err()
        );
    }
}
