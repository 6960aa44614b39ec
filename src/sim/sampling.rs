//! Sampling the coupled state at `output.sample_rate_hz`, faster than the
//! control rate where asked, for `timeseries.csv` and the recording's plots.
//!
//! The rope tension has content up to the Nyquist limit of a 50 Hz series
//! (docs/recording.md, "Sample rate"), so a row per control step aliases it.
//! A [`Sampler`] is called before every physics step, with the state at the
//! start of that step: the robot after the previous step and the rig advanced
//! to the same instant (the coupled step's pre-physics hook). Every
//! `every_steps`-th call it keeps one sample, so that sample `n` is the state
//! at t = n · every_steps · dt, starting with the initial state at t = 0. Each
//! sample is a [`StepRecord`] whose fields are instantaneous:
//!
//! - pose, velocities, joint state, foot contacts and the rig: at t;
//! - joint torques, power, ground load and the feet's floor forces: of the
//!   physics step that ended at t (zero at t = 0, before any step);
//! - command: the command in force at t; `fallen`: as of the last control step.

use robot::RobotWorld;
use robot::control::runner::planar_velocity;
use robot::power::{PowerParams, power_sample};

use super::coupled::{RigSample, StepRecord};

/// Keeps every `every_steps`-th pre-physics state.
#[derive(Debug, Clone)]
pub struct Sampler {
    every_steps: u64,
    calls: u64,
    power: PowerParams,
    command: [f64; 3],
    fallen: bool,
    samples: Vec<StepRecord>,
}

impl Sampler {
    /// A sampler keeping one state every `every_steps` physics steps, with
    /// the power model of the run; 0 keeps none.
    pub fn new(every_steps: u64, power: PowerParams) -> Sampler {
        Sampler {
            every_steps,
            calls: 0,
            power,
            command: [0.0; 3],
            fallen: false,
            samples: Vec::new(),
        }
    }

    /// Physics steps per sample (0: none kept).
    pub fn every_steps(&self) -> u64 {
        self.every_steps
    }

    /// The command the following samples carry: (vx, vy) m/s, yaw rate rad/s.
    pub fn set_command(&mut self, command: [f64; 3]) {
        self.command = command;
    }

    /// Whether the robot had fallen at the last control step.
    pub fn set_fallen(&mut self, fallen: bool) {
        self.fallen = fallen;
    }

    /// Called before every physics step with the state at `t_s`; keeps it when
    /// a sample is due.
    pub fn observe(
        &mut self,
        world: &RobotWorld,
        t_s: f64,
        rig: Option<&RigSample>,
        ground_load_n: f64,
    ) {
        let due = self.every_steps > 0 && self.calls.is_multiple_of(self.every_steps);
        self.calls += 1;
        if !due {
            return;
        }
        let pose = world.world_from_base();
        let (v, w) = world.base_twist();
        let q = pose.rotation;
        let (roll, pitch, yaw) = q.euler_angles();
        let actual = planar_velocity(&pose, &v, &w);
        let stepped = t_s > 0.0;
        let power = if stepped {
            power_sample(
                world.joint_torques(),
                world.joint_velocities_radps(),
                &self.power,
            )
        } else {
            // zero winding loss where a motor is configured, none where not
            robot::power::PowerSample::zero(&self.power)
        };
        let tau_nm = if stepped {
            world.joint_torques().to_vec()
        } else {
            vec![0.0; world.joint_torques().len()]
        };
        self.samples.push(StepRecord {
            t_s,
            base_position_m: pose.translation.vector.into(),
            base_quat_wxyz: [q.w, q.i, q.j, q.k],
            base_rpy_rad: [roll, pitch, yaw],
            base_lin_vel_world_mps: v.into(),
            base_ang_vel_world_radps: w.into(),
            command: self.command,
            actual: [actual.vx_mps, actual.vy_mps, actual.yaw_rate_radps],
            q_rad: world.joint_positions(),
            qd_radps: world.joint_velocities(),
            tau_nm,
            joint_power_w: power.mechanical_w,
            winding_power_w: power.winding_w,
            rig: rig.cloned(),
            foot_contacts: world.foot_contacts().iter().map(|c| c.in_contact).collect(),
            foot_forces_world_n: world
                .foot_contacts()
                .iter()
                .map(|c| if stepped { c.force_world_n } else { [0.0; 3] })
                .collect(),
            ground_load_n: if stepped { ground_load_n } else { 0.0 },
            fallen: self.fallen,
        });
    }

    /// The samples kept since the last call, oldest first; the buffer is
    /// emptied (its allocation kept).
    pub fn drain(&mut self) -> std::vec::Drain<'_, StepRecord> {
        self.samples.drain(..)
    }
}
