//! What a run's seed varies on the robot side, as a real test varies it from
//! one trial to the next: the initial state (joint offsets, base yaw and base
//! position, each uniform within a stated half-width) and the observation
//! noise (Isaac Lab-style additive uniform noise, one half-width per term).
//!
//! Every half-width defaults to 0 (nothing varies): the generic code borrows
//! no robot's or training set-up's numbers; a scenario states its own. Both
//! draw from ChaCha8 seeded with `seed_from_u64(seed)`, each on its own stream
//! ([`INITIAL_STATE_STREAM`], [`OBSERVATION_NOISE_STREAM`]; the rig's operator
//! push noise is stream 1, `rig::gantry::OPERATOR_NOISE_STREAM`), so that
//! turning one source on or off leaves the draws of the others as they were.
//!
//! Isaac Lab's velocity-tracking environment (`LocomotionVelocityRoughEnvCfg`,
//! `ObservationsCfg.PolicyCfg`) adds `Unoise(−n, n)` to each observation term
//! before clipping and scaling: base linear velocity n = 0.1 m/s, base angular
//! velocity 0.2 rad/s, projected gravity 0.05, joint positions 0.01 rad, joint
//! velocities 1.5 rad/s. Those are the values a scenario that reproduces that
//! training set-up would state; they are not defaults here.

use nalgebra::{Isometry3, UnitQuaternion, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::range::ParamRange;

/// A field's name, value and allowed range (the same shape as
/// `control::NamedRange`, kept here so that `control` may use this module).
pub type NamedRange = (&'static str, f64, ParamRange);

/// ChaCha8 stream of the initial-state perturbation.
pub const INITIAL_STATE_STREAM: u64 = 2;
/// ChaCha8 stream of the observation noise.
pub const OBSERVATION_NOISE_STREAM: u64 = 3;

/// Allowed half-width of a joint offset: [0, 0.5] rad.
pub const JOINT_OFFSET_RAD: ParamRange = ParamRange::closed(0.0, 0.5, "rad");
/// Allowed half-width of the base yaw: [0, π] rad.
pub const BASE_YAW_RAD: ParamRange = ParamRange::closed(0.0, std::f64::consts::PI, "rad");
/// Allowed half-width of the base position in x and y: [0, 1] m.
pub const BASE_POSITION_M: ParamRange = ParamRange::closed(0.0, 1.0, "m");

/// The initial-state perturbation a seed draws: each quantity uniform in
/// [−half-width, +half-width], independently.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialPerturbation {
    /// Half-width of the offset added to every actuated joint's initial
    /// position, rad (the result clamped to the joint's limits). Default 0;
    /// range [0, 0.5] rad.
    pub joint_offset_rad: f64,
    /// Half-width of the base's initial yaw about world z, rad. Default 0;
    /// range [0, π] rad.
    pub base_yaw_rad: f64,
    /// Half-width of the base's initial position offset in world x and in
    /// world y (each drawn on its own), m. Default 0; range [0, 1] m.
    pub base_position_m: f64,
}

/// One draw of an [`InitialPerturbation`].
#[derive(Debug, Clone, PartialEq)]
pub struct InitialOffsets {
    /// Offset per joint position coordinate (the model's `default_q` order), rad.
    pub joint_offsets_rad: Vec<f64>,
    /// Base yaw, rad.
    pub base_yaw_rad: f64,
    /// Base position offset in world x-y, m.
    pub base_xy_m: Vector2<f64>,
}

/// Uniform draw in [−h, h]; 0 without a draw when h is 0.
fn uniform(rng: &mut ChaCha8Rng, half_width: f64) -> f64 {
    if half_width > 0.0 {
        rng.random_range(-half_width..=half_width)
    } else {
        0.0
    }
}

impl InitialPerturbation {
    /// The half-widths with their allowed ranges.
    pub fn ranges(&self) -> Vec<NamedRange> {
        vec![
            ("joint_offset_rad", self.joint_offset_rad, JOINT_OFFSET_RAD),
            ("base_yaw_rad", self.base_yaw_rad, BASE_YAW_RAD),
            ("base_position_m", self.base_position_m, BASE_POSITION_M),
        ]
    }

    /// Whether every half-width is 0 (the seed varies nothing here).
    pub fn is_zero(&self) -> bool {
        self.ranges().iter().all(|(_, v, _)| *v == 0.0)
    }

    /// The offsets of `seed` for `joint_count` joint coordinates. The base
    /// draws come first (yaw, x, y), then one per joint, so that the base's
    /// draws do not depend on the robot's joint count.
    pub fn draw(&self, seed: u64, joint_count: usize) -> InitialOffsets {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(INITIAL_STATE_STREAM);
        let base_yaw_rad = uniform(&mut rng, self.base_yaw_rad);
        let x = uniform(&mut rng, self.base_position_m);
        let y = uniform(&mut rng, self.base_position_m);
        let joint_offsets_rad = (0..joint_count)
            .map(|_| uniform(&mut rng, self.joint_offset_rad))
            .collect();
        InitialOffsets {
            joint_offsets_rad,
            base_yaw_rad,
            base_xy_m: Vector2::new(x, y),
        }
    }
}

impl InitialOffsets {
    /// `start` moved by the base offset and turned by the yaw about world z.
    pub fn apply_to_base(&self, start: &Isometry3<f64>) -> Isometry3<f64> {
        let mut pose = *start;
        pose.translation.x += self.base_xy_m.x;
        pose.translation.y += self.base_xy_m.y;
        pose.rotation =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.base_yaw_rad) * pose.rotation;
        pose
    }
}

/// Allowed half-width of each observation-noise term: [0, 10] in the term's
/// unit (far above any training set-up's; a typo such as 150 for 1.5 fails).
const NOISE_RANGE_MPS: ParamRange = ParamRange::closed(0.0, 10.0, "m/s");
const NOISE_RANGE_RADPS: ParamRange = ParamRange::closed(0.0, 10.0, "rad/s");
const NOISE_RANGE_RAD: ParamRange = ParamRange::closed(0.0, 1.0, "rad");
const NOISE_RANGE_UNIT: ParamRange = ParamRange::closed(0.0, 1.0, "");

/// Observation noise, Isaac Lab-style: `Unoise(−n, n)` added to every
/// component of a term at every control step, one half-width n per term
/// (0 = that term is noise-free). Applied to what every controller reads
/// ([`crate::control::ControlInput`]), so a policy and a built-in controller
/// see the same noise. Velocities are noised in the base frame, as a policy
/// observes them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObservationNoise {
    /// Base linear velocity, per base-frame component, m/s. Default 0; range
    /// [0, 10] m/s.
    pub base_lin_vel_mps: f64,
    /// Base angular velocity, per base-frame component, rad/s. Default 0;
    /// range [0, 10] rad/s.
    pub base_ang_vel_radps: f64,
    /// Projected gravity, per component of the unit vector (dimensionless).
    /// Applied as a base tilt: the base orientation is turned by the small
    /// rotation (n_x, n_y, 0) rad in the base frame, which moves the projected
    /// gravity by the same amount to first order. Default 0; range [0, 1].
    pub projected_gravity: f64,
    /// Joint positions, per joint, rad. Default 0; range [0, 1] rad.
    pub joint_pos_rad: f64,
    /// Joint velocities, per joint, rad/s. Default 0; range [0, 10] rad/s.
    pub joint_vel_radps: f64,
}

impl ObservationNoise {
    /// The half-widths with their allowed ranges.
    pub fn ranges(&self) -> Vec<NamedRange> {
        vec![
            ("base_lin_vel_mps", self.base_lin_vel_mps, NOISE_RANGE_MPS),
            (
                "base_ang_vel_radps",
                self.base_ang_vel_radps,
                NOISE_RANGE_RADPS,
            ),
            (
                "projected_gravity",
                self.projected_gravity,
                NOISE_RANGE_UNIT,
            ),
            ("joint_pos_rad", self.joint_pos_rad, NOISE_RANGE_RAD),
            ("joint_vel_radps", self.joint_vel_radps, NOISE_RANGE_RADPS),
        ]
    }

    /// Whether every term is noise-free.
    pub fn is_zero(&self) -> bool {
        self.ranges().iter().all(|(_, v, _)| *v == 0.0)
    }
}

/// The observation noise of one run: the half-widths and the seeded
/// generator.
#[derive(Debug, Clone)]
pub struct NoiseSource {
    params: ObservationNoise,
    rng: ChaCha8Rng,
}

/// A robot state as a controller observes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    /// Base pose in the world.
    pub world_from_base: Isometry3<f64>,
    /// Base linear velocity, world coordinates, m/s.
    pub base_lin_vel_world_mps: Vector3<f64>,
    /// Base angular velocity, world coordinates, rad/s.
    pub base_ang_vel_world_radps: Vector3<f64>,
    /// Joint positions, rad.
    pub q_rad: Vec<f64>,
    /// Joint velocities, rad/s.
    pub qd_radps: Vec<f64>,
}

impl NoiseSource {
    /// The noise of `params`, drawn from `seed` (stream
    /// [`OBSERVATION_NOISE_STREAM`]).
    pub fn new(params: ObservationNoise, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(OBSERVATION_NOISE_STREAM);
        Self { params, rng }
    }

    /// The half-widths.
    pub fn params(&self) -> &ObservationNoise {
        &self.params
    }

    fn vector(&mut self, half_width: f64) -> Vector3<f64> {
        Vector3::new(
            uniform(&mut self.rng, half_width),
            uniform(&mut self.rng, half_width),
            uniform(&mut self.rng, half_width),
        )
    }

    /// Add one control step's noise to `obs` (the terms in the order of
    /// [`ObservationNoise`]'s fields; a noise-free term draws nothing).
    pub fn apply(&mut self, obs: &mut Observed) {
        let p = self.params;
        let rotation = obs.world_from_base.rotation;
        let dv = self.vector(p.base_lin_vel_mps);
        obs.base_lin_vel_world_mps += rotation * dv;
        let dw = self.vector(p.base_ang_vel_radps);
        obs.base_ang_vel_world_radps += rotation * dw;
        if p.projected_gravity > 0.0 {
            let tilt = Vector3::new(
                uniform(&mut self.rng, p.projected_gravity),
                uniform(&mut self.rng, p.projected_gravity),
                0.0,
            );
            obs.world_from_base.rotation = rotation * UnitQuaternion::from_scaled_axis(tilt);
        }
        for q in &mut obs.q_rad {
            *q += uniform(&mut self.rng, p.joint_pos_rad);
        }
        for qd in &mut obs.qd_radps {
            *qd += uniform(&mut self.rng, p.joint_vel_radps);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_perturbation_draws_zeros_for_every_seed() {
        let p = InitialPerturbation::default();
        assert!(p.is_zero());
        for seed in 0..4 {
            let d = p.draw(seed, 5);
            assert!(d.joint_offsets_rad.iter().all(|&x| x == 0.0));
            assert_eq!((d.base_yaw_rad, d.base_xy_m), (0.0, Vector2::zeros()));
        }
    }

    #[test]
    fn draws_stay_within_the_half_widths_and_differ_between_seeds() {
        let p = InitialPerturbation {
            joint_offset_rad: 0.02,
            base_yaw_rad: 0.1,
            base_position_m: 0.05,
        };
        let draws: Vec<InitialOffsets> = (0..200).map(|s| p.draw(s, 12)).collect();
        for d in &draws {
            assert!(d.joint_offsets_rad.iter().all(|x| x.abs() <= 0.02));
            assert!(d.base_yaw_rad.abs() <= 0.1);
            assert!(d.base_xy_m.x.abs() <= 0.05 && d.base_xy_m.y.abs() <= 0.05);
        }
        assert_eq!(draws[3], p.draw(3, 12), "same seed, same draw");
        assert_ne!(draws[3], draws[4], "another seed, another draw");
        // uniform on [−h, h]: mean 0, variance h²/3 (200 draws: within 4 σ of the mean)
        let yaws: Vec<f64> = draws.iter().map(|d| d.base_yaw_rad).collect();
        let mean = yaws.iter().sum::<f64>() / 200.0;
        let var = yaws.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / 199.0;
        let sd = (0.1f64.powi(2) / 3.0).sqrt();
        assert!(mean.abs() < 4.0 * sd / 200f64.sqrt(), "mean {mean}");
        assert!(
            (var.sqrt() / sd - 1.0).abs() < 0.15,
            "sd {} vs {sd}",
            var.sqrt()
        );
        // the base draws do not depend on the joint count
        assert_eq!(p.draw(7, 3).base_yaw_rad, p.draw(7, 30).base_yaw_rad);
    }

    #[test]
    fn yaw_turns_the_base_about_world_z_and_keeps_its_height() {
        let d = InitialOffsets {
            joint_offsets_rad: vec![],
            base_yaw_rad: 0.3,
            base_xy_m: Vector2::new(0.01, -0.02),
        };
        let start = Isometry3::translation(0.0, 0.0, 0.3);
        let p = d.apply_to_base(&start);
        assert!((p.translation.vector - Vector3::new(0.01, -0.02, 0.3)).norm() < 1e-15);
        let (roll, pitch, yaw) = p.rotation.euler_angles();
        assert!(roll.abs() < 1e-15 && pitch.abs() < 1e-15);
        assert!((yaw - 0.3).abs() < 1e-15);
    }

    fn observed() -> Observed {
        Observed {
            world_from_base: Isometry3::rotation(Vector3::new(0.0, 0.0, 0.7)),
            base_lin_vel_world_mps: Vector3::new(0.1, 0.0, 0.0),
            base_ang_vel_world_radps: Vector3::zeros(),
            q_rad: vec![0.5; 4],
            qd_radps: vec![0.0; 4],
        }
    }

    #[test]
    fn each_term_is_noised_alone_within_its_half_width() {
        let clean = observed();
        let mut noise = NoiseSource::new(
            ObservationNoise {
                joint_pos_rad: 0.01,
                ..Default::default()
            },
            1,
        );
        let mut obs = clean.clone();
        noise.apply(&mut obs);
        assert_eq!(obs.world_from_base, clean.world_from_base);
        assert_eq!(obs.base_lin_vel_world_mps, clean.base_lin_vel_world_mps);
        assert_eq!(obs.qd_radps, clean.qd_radps);
        assert!(obs.q_rad.iter().all(|q| (q - 0.5).abs() <= 0.01));
        assert!(obs.q_rad.iter().any(|q| *q != 0.5));
        // base-frame velocity noise: bounded per base axis
        let mut noise = NoiseSource::new(
            ObservationNoise {
                base_lin_vel_mps: 0.1,
                projected_gravity: 0.05,
                ..Default::default()
            },
            2,
        );
        for _ in 0..100 {
            let mut obs = clean.clone();
            noise.apply(&mut obs);
            let d_base = clean.world_from_base.rotation.inverse()
                * (obs.base_lin_vel_world_mps - clean.base_lin_vel_world_mps);
            assert!(d_base.iter().all(|x| x.abs() <= 0.1 + 1e-15), "{d_base}");
            // projected gravity moves by at most the half-width per component (first order)
            let g = |iso: &Isometry3<f64>| iso.rotation.inverse() * Vector3::new(0.0, 0.0, -1.0);
            let dg = g(&obs.world_from_base) - g(&clean.world_from_base);
            assert!(dg.x.abs() <= 0.051 && dg.y.abs() <= 0.051, "{dg}");
        }
    }

    #[test]
    fn zero_noise_changes_nothing() {
        let clean = observed();
        let mut obs = clean.clone();
        NoiseSource::new(ObservationNoise::default(), 5).apply(&mut obs);
        assert_eq!(obs, clean);
    }
}
