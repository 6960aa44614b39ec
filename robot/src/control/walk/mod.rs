//! The built-in model-based locomotion controller (`walk`): a trot (at high
//! configured gravity with the feet drawn in under the hips), swing-foot
//! trajectories with Raibert/capture-point foot placement, closed-form leg
//! inverse kinematics from the robot model, and stance-force feed-forward with
//! body-velocity feedback. Commands: vx, vy (heading frame) and yaw rate; the
//! base-pose controller ([`super::pose`]) reuses it with base height and pitch.
//!
//! Per control step (the policy rate; nothing here runs at the physics rate):
//!
//! 1. The command is rate-limited (|dv/dt| ≤ `max_accel_mps2`) and the gait phase
//!    advances (it stops, all feet down, when the command is zero).
//! 2. Desired base pose one control period ahead: position x_b + v* Δt at height
//!    h*, heading ψ + ω* Δt, pitch θ*, roll 0.
//! 3. Stance feet keep their world position: the joint targets put them, by IK,
//!    where they must be in the desired base frame.
//! 4. Swing feet follow p(s) = p_lo + b(s)(p_td − p_lo) horizontally and
//!    z(s) = r_foot + h_step·16 s²(1−s)² vertically, with the touch-down point
//!    (Raibert, with the capture-point gain √(h/g)):
//!    p_td = x̂_b(t_td) + R_z(ψ̂ + ω* T_st/2) p_nom + v* T_st/2 + √(h*/g)(v − v*),
//!    x̂_b(t_td) = x_b + v*(t_td − t) the predicted base position at touch-down.
//! 5. Feed-forward: the stance feet push together the ground reaction
//!    F = M g ẑ + M k_v (v* − v)_xy; foot i's reference share is f_i = w_i F, w_i the
//!    stance weights (ramped in and out over `load_ramp` of the stance, summing to 1),
//!    and with `torque_weight` > 0 the feet in contact share F by the least joint
//!    torque at the same net wrench ([`force`]); τ_ff = −J_iᵀ R_wbᵀ f_i + kd q̇*_i,
//!    with q̇*_i = J_i⁻¹ ṗ*_i the joint velocities that move the stance foot with the
//!    desired body motion (cancels the PD damping's drag).
//!    The legs' own weight is compensated by the actuator layer ([`super::runner`]).
//!
//! The velocity reference v* is the rate-limited command plus an integral of the
//! velocity error (clamped to ± `velocity_integral_limit_mps`). Gravity adaptation
//! ([`GaitAdaptation`], the weight feed-forward M g and the placement gain √(h/g))
//! uses the configured gravity only, never the rig.

pub mod force;
pub mod gait;
pub mod ik;

use super::{ControlError, ControlInput, Controller, JointTargets, NamedRange, check_ranges};
use crate::ParamRange;
use crate::actuator::ActuatorParams;
use crate::model::RobotModel;
use gait::{GaitSchedule, LegPhase, swing_blend, swing_height_profile};
use ik::Leg;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Earth's gravity (m/s²), the reference of the gravity adaptation (the crate's
/// one definition).
pub use crate::constants::EARTH_GRAVITY_MPS2;

/// Parameters of the walking controller. Every field can be set from a scenario's
/// `[controller.walk]` section; ranges in [`WalkParams::ranges`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WalkParams {
    /// Gait period at Earth gravity (s). Default 0.25 (*searched*: tools/walk_search.py, four levels at once, docs/controllers.md). (0.1, 5];
    /// the period adapted to gravity is clamped to the same interval.
    pub gait_period_s: f64,
    /// Exponent of the period's gravity scaling T(g) = T_E (g_E/g)^e (-). Default 0.3
    /// (*searched*: tools/walk_search.py, four levels at once, docs/controllers.md); 0.5 would be Froude similarity). [0, 1].
    pub period_gravity_exponent: f64,
    /// Duty factor up to `high_gravity_mps2` (-). Default 0.5 (*tuned*: a pure trot; longer
    /// swings need gentler leg accelerations, which disturb the base less). [0.5, 0.9].
    pub duty_factor: f64,
    /// Duty factor at and above twice `high_gravity_mps2`, blended linearly from
    /// `duty_factor` above `high_gravity_mps2` (-). Default 0.5 (*tuned*: more four-foot
    /// support tracked worse at 19.62 m/s²; the posture change is enough). [0.5, 0.9].
    pub high_gravity_duty_factor: f64,
    /// Gravity above which the gait adapts for load (m/s²). Default 9.81. (0, 100].
    pub high_gravity_mps2: f64,
    /// Horizontal reach of the nominal foot position up to `high_gravity_mps2`, as a
    /// fraction of the default pose's hip-to-foot distance (hip: the hip-yaw axis) (-).
    /// Default 1 (the default pose's footprint). (0, 1.5].
    pub foot_reach: f64,
    /// Horizontal reach of the nominal foot position at and above twice
    /// `high_gravity_mps2`, blended linearly from `foot_reach` above `high_gravity_mps2` (-).
    /// Default 1 (*searched*: tools/walk_search.py, four levels at once, docs/controllers.md): with the taller stance of `high_gravity_height_factor`
    /// and the torque-aware force distribution the feet stay under the hips. (0, 1.5].
    pub high_gravity_reach: f64,
    /// Base height at and above twice `high_gravity_mps2`, as a factor on the base
    /// height below `high_gravity_mps2` (`base_height_m` or the default pose's), blended
    /// linearly above `high_gravity_mps2` (-): a taller stance puts the legs nearer
    /// their stretched singularity, where the weight needs less joint torque.
    /// Default 1.46 (*searched*: tools/walk_search.py, four levels at once, docs/controllers.md). (0, 3].
    pub high_gravity_height_factor: f64,
    /// Swing height (m). Default 0.024 (*searched*: tools/walk_search.py, four levels at once, docs/controllers.md). (0, 0.3].
    pub step_height_m: f64,
    /// Base height (m); `None` (default) takes the default pose's standing height. (0, 2].
    pub base_height_m: Option<f64>,
    /// Rate limit of the base-height target (m/s): from the height measured at the first
    /// step the target moves to `base_height_m` no faster than this. Default 0.1. (0, 10].
    pub height_rate_limit_mps: f64,
    /// Body-velocity feedback gain k_v (1/s). Default 15 (*searched*: tools/walk_search.py, four levels at once, docs/controllers.md). [0, 50].
    pub velocity_gain_per_s: f64,
    /// Multiplier of the capture-point foot-placement gain √(h/g) (-). Default 0.56
    /// (*searched*: tools/walk_search.py, four levels at once, docs/controllers.md). [0, 5].
    pub placement_gain: f64,
    /// Share of the swing legs' planned momentum change that the stance feet are
    /// told to push (-). Default 0 (the PD lags the planned swing, so the
    /// real leg accelerations are smaller than planned; 0 (default) tracked best). [0, 1].
    pub swing_momentum_gain: f64,
    /// Integral gain on the planar velocity error (1/s): the reference velocity used
    /// for stance motion and foot placement is v* + ∫ k_i (v* − v) dt, clamped to
    /// ± `velocity_integral_limit_mps` (the yaw rate likewise, clamped to
    /// ± `yaw_rate_integral_limit_radps`); removes a steady bias. Default 2.4
    /// (*searched*: tools/walk_search.py, four levels at once, docs/controllers.md). [0, 10].
    pub velocity_integral_gain_per_s: f64,
    /// Clamp of the planar velocity integral (m/s). Default 0.2. [0, 1].
    pub velocity_integral_limit_mps: f64,
    /// Clamp of the yaw-rate integral (rad/s). Default 0.5. [0, 2].
    pub yaw_rate_integral_limit_radps: f64,
    /// Command rate limit (m/s², and rad/s² for the yaw rate). Default 1.5. (0, 100].
    pub max_accel_mps2: f64,
    /// Share of the stance over which a foot's load ramps in and out (-). Default 0.15. (0, 0.5].
    pub load_ramp: f64,
    /// Smallest load weight of a foot in stance, before normalisation (-): a foot just
    /// touched down or about to lift still carries this share. Default 0.05. [0, 1].
    pub min_stance_weight: f64,
    /// Horizontal feed-forward force clamp, as a fraction of the normal force (-): keeps
    /// the commanded ground reaction inside a friction cone. Default 0.5. [0, 2].
    pub horizontal_force_ratio: f64,
    /// Weight w_τ of the stance legs' joint torques in the stance-force distribution
    /// ([`force`]) against its net-wrench residual (-): > 0 spends the feet's internal
    /// forces (within the friction pyramid μ = `horizontal_force_ratio`) on less joint
    /// torque and keeps the feed-forward within `effort_fraction` of the joint effort
    /// limits; 0 gives each stance foot its weight's share of the total force.
    /// Default 0.15 (*searched*: tools/walk_search.py, four levels at once, docs/controllers.md): the 19.62 m/s² walk needs it. [0, 100].
    pub torque_weight: f64,
    /// Weight w_r of the distributed forces' departure from the weights' shares (-).
    /// Default 1e-4 (a tie-break). [0, 1].
    pub force_reference_weight: f64,
    /// Share of each joint's effort limit (from the robot model; none: no bound) that
    /// the stance-force feed-forward may use (-). Default 0.8 (room for the leg gravity
    /// compensation and the PD). (0, 1].
    pub effort_fraction: f64,
    /// Depth below the floor the swing foot aims at at touch-down (m), so that it
    /// lands rather than hovers. Default 0.005. [0, 0.05].
    pub touchdown_depth_m: f64,
    /// Joint damping of stance legs (N m s/rad): with the feed-forward kd·q̇* it is a
    /// joint-velocity servo at the physics rate that holds the body velocity between
    /// control steps. Default 1.6 (*searched*: tools/walk_search.py, four levels at once, docs/controllers.md); values above the actuator's
    /// damping are emulated explicitly by the runner and stable below ≈ 10). [0, 10].
    pub stance_kd_nms_per_rad: f64,
    /// Joint stiffness (N m/rad); `None` (default): the actuator's. [0, 10000].
    pub kp_nm_per_rad: Option<f64>,
    /// Joint damping (N m s/rad); `None` (default): the actuator's. [0, 1000].
    pub kd_nms_per_rad: Option<f64>,
}

impl Default for WalkParams {
    fn default() -> Self {
        Self {
            gait_period_s: 0.25,
            period_gravity_exponent: 0.3,
            duty_factor: 0.5,
            high_gravity_duty_factor: 0.5,
            high_gravity_mps2: EARTH_GRAVITY_MPS2,
            foot_reach: 1.0,
            high_gravity_reach: 1.0,
            high_gravity_height_factor: 1.46,
            step_height_m: 0.024,
            base_height_m: None,
            height_rate_limit_mps: 0.1,
            velocity_gain_per_s: 15.0,
            placement_gain: 0.56,
            swing_momentum_gain: 0.0,
            velocity_integral_gain_per_s: 2.4,
            velocity_integral_limit_mps: 0.2,
            yaw_rate_integral_limit_radps: 0.5,
            max_accel_mps2: 1.5,
            load_ramp: 0.15,
            min_stance_weight: 0.05,
            horizontal_force_ratio: 0.5,
            touchdown_depth_m: 0.005,
            torque_weight: 0.15,
            force_reference_weight: 1e-4,
            effort_fraction: 0.8,
            stance_kd_nms_per_rad: 1.6,
            kp_nm_per_rad: None,
            kd_nms_per_rad: None,
        }
    }
}

fn invalid(name: &str, value: f64, allowed: &str) -> ControlError {
    ControlError::InvalidParameter {
        name: format!("walk.{name}"),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// Bounds of the gait period (s), also the clamp of the gravity-adapted period.
pub const GAIT_PERIOD_RANGE_S: (f64, f64) = (0.1, 5.0);

impl WalkParams {
    /// Every numeric field with its allowed interval and unit (optional fields only
    /// when given). [`WalkParams::validate`] and the scenario loader both check these.
    pub fn ranges(&self) -> Vec<NamedRange> {
        let mut r = vec![
            (
                "gait_period_s",
                self.gait_period_s,
                ParamRange::open_closed(GAIT_PERIOD_RANGE_S.0, GAIT_PERIOD_RANGE_S.1, "s"),
            ),
            (
                "period_gravity_exponent",
                self.period_gravity_exponent,
                ParamRange::closed(0.0, 1.0, ""),
            ),
            (
                "duty_factor",
                self.duty_factor,
                ParamRange::closed(0.5, 0.9, ""),
            ),
            (
                "high_gravity_duty_factor",
                self.high_gravity_duty_factor,
                ParamRange::closed(0.5, 0.9, ""),
            ),
            (
                "high_gravity_mps2",
                self.high_gravity_mps2,
                ParamRange::open_closed(0.0, 100.0, "m/s²"),
            ),
            (
                "foot_reach",
                self.foot_reach,
                ParamRange::open_closed(0.0, 1.5, ""),
            ),
            (
                "high_gravity_reach",
                self.high_gravity_reach,
                ParamRange::open_closed(0.0, 1.5, ""),
            ),
            (
                "high_gravity_height_factor",
                self.high_gravity_height_factor,
                ParamRange::open_closed(0.0, 3.0, ""),
            ),
            (
                "step_height_m",
                self.step_height_m,
                ParamRange::open_closed(0.0, 0.3, "m"),
            ),
            (
                "height_rate_limit_mps",
                self.height_rate_limit_mps,
                ParamRange::open_closed(0.0, 10.0, "m/s"),
            ),
            (
                "velocity_gain_per_s",
                self.velocity_gain_per_s,
                ParamRange::closed(0.0, 50.0, "1/s"),
            ),
            (
                "placement_gain",
                self.placement_gain,
                ParamRange::closed(0.0, 5.0, ""),
            ),
            (
                "swing_momentum_gain",
                self.swing_momentum_gain,
                ParamRange::closed(0.0, 1.0, ""),
            ),
            (
                "velocity_integral_gain_per_s",
                self.velocity_integral_gain_per_s,
                ParamRange::closed(0.0, 10.0, "1/s"),
            ),
            (
                "velocity_integral_limit_mps",
                self.velocity_integral_limit_mps,
                ParamRange::closed(0.0, 1.0, "m/s"),
            ),
            (
                "yaw_rate_integral_limit_radps",
                self.yaw_rate_integral_limit_radps,
                ParamRange::closed(0.0, 2.0, "rad/s"),
            ),
            (
                "max_accel_mps2",
                self.max_accel_mps2,
                ParamRange::open_closed(0.0, 100.0, "m/s²"),
            ),
            (
                "load_ramp",
                self.load_ramp,
                ParamRange::open_closed(0.0, 0.5, ""),
            ),
            (
                "min_stance_weight",
                self.min_stance_weight,
                ParamRange::closed(0.0, 1.0, ""),
            ),
            (
                "horizontal_force_ratio",
                self.horizontal_force_ratio,
                ParamRange::closed(0.0, 2.0, ""),
            ),
            (
                "touchdown_depth_m",
                self.touchdown_depth_m,
                ParamRange::closed(0.0, 0.05, "m"),
            ),
            (
                "torque_weight",
                self.torque_weight,
                ParamRange::closed(0.0, 100.0, ""),
            ),
            (
                "force_reference_weight",
                self.force_reference_weight,
                ParamRange::closed(0.0, 1.0, ""),
            ),
            (
                "effort_fraction",
                self.effort_fraction,
                ParamRange::open_closed(0.0, 1.0, ""),
            ),
            (
                "stance_kd_nms_per_rad",
                self.stance_kd_nms_per_rad,
                ParamRange::closed(0.0, 10.0, "N·m·s/rad"),
            ),
        ];
        if let Some(h) = self.base_height_m {
            r.push(("base_height_m", h, ParamRange::open_closed(0.0, 2.0, "m")));
        }
        if let Some(kp) = self.kp_nm_per_rad {
            r.push(("kp_nm_per_rad", kp, ParamRange::closed(0.0, 1e4, "N·m/rad")));
        }
        if let Some(kd) = self.kd_nms_per_rad {
            r.push((
                "kd_nms_per_rad",
                kd,
                ParamRange::closed(0.0, 1e3, "N·m·s/rad"),
            ));
        }
        r
    }

    /// Check every field's range.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_ranges("walk", &self.ranges())
    }

    /// The gait for configured gravity `g_mps2` (> 0).
    pub fn adaptation(&self, g_mps2: f64) -> GaitAdaptation {
        let g = g_mps2.max(1e-3);
        let period_s = (self.gait_period_s
            * (EARTH_GRAVITY_MPS2 / g).powf(self.period_gravity_exponent))
        .clamp(GAIT_PERIOD_RANGE_S.0, GAIT_PERIOD_RANGE_S.1);
        // 0 up to the threshold, 1 at twice the threshold and above
        let load = ((g - self.high_gravity_mps2) / self.high_gravity_mps2).clamp(0.0, 1.0);
        GaitAdaptation {
            period_s,
            duty: self.duty_factor + load * (self.high_gravity_duty_factor - self.duty_factor),
            reach: self.foot_reach + load * (self.high_gravity_reach - self.foot_reach),
            height_factor: 1.0 + load * (self.high_gravity_height_factor - 1.0),
            step_height_m: self.step_height_m,
        }
    }
}

/// The gait chosen for a configured gravity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GaitAdaptation {
    /// Gait period (s).
    pub period_s: f64,
    /// Duty factor (-).
    pub duty: f64,
    /// Nominal foot reach, fraction of the default pose's (-).
    pub reach: f64,
    /// Factor on the base height (-).
    pub height_factor: f64,
    /// Swing height (m).
    pub step_height_m: f64,
}

/// The desired base attitude and height a caller may impose (the pose controller).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseTarget {
    /// Base height above the floor (m); `None`: the walk default.
    pub base_height_m: Option<f64>,
    /// Base pitch (rad, positive nose down); `None`: 0.
    pub pitch_rad: Option<f64>,
}

#[derive(Debug, Clone)]
struct LegState {
    was_stance: bool,
    liftoff_world_m: Vector3<f64>,
}

/// The walking controller.
#[derive(Debug, Clone)]
pub struct WalkController {
    params: WalkParams,
    legs: Vec<Leg>,
    /// Nominal foot positions (base frame, xy) at reach 1 and the hip-yaw axis positions.
    nominal_foot_m: Vec<Vector3<f64>>,
    hip_m: Vec<Vector3<f64>>,
    default_leg_q: Vec<[f64; 3]>,
    default_height_m: f64,
    total_mass_kg: f64,
    /// Per leg: the joint effort limits (hip yaw, hip pitch, knee) from the model (N m; infinite: none).
    effort_nm: Vec<[f64; 3]>,
    /// Per leg: the mass whose horizontal momentum moves with the foot, Σ m_l |c_l − p_pitch| / |p_foot − p_pitch| (kg).
    swing_mass_kg: Vec<f64>,
    kp: f64,
    kd: f64,
    n_joints: usize,
    gait: Option<GaitSchedule>,
    leg_state: Vec<LegState>,
    v_cmd: Vector3<f64>,
    v_integral: Vector3<f64>,
    standing: bool,
    last_t_s: Option<f64>,
    /// The rate-limited base-height target (m), once started.
    h_ref_m: Option<f64>,
    name: String,
}

impl WalkController {
    /// A walking controller for `model` (four hip-yaw → hip-pitch → knee legs), with
    /// gains defaulting to `actuator`'s.
    pub fn new(
        model: &RobotModel,
        params: WalkParams,
        actuator: &ActuatorParams,
    ) -> Result<Self, ControlError> {
        params.validate()?;
        let legs = Leg::from_model(model)?;
        if legs.len() != 4 {
            return Err(ControlError::InvalidParameter {
                name: "walk: robot legs".into(),
                value: legs.len().to_string(),
                allowed: "4 (a quadruped)".into(),
            });
        }
        let q0 = &model.default_q;
        let default_leg_q: Vec<[f64; 3]> = legs.iter().map(|l| l.leg_q(q0)).collect();
        let nominal_foot_m: Vec<Vector3<f64>> = legs
            .iter()
            .zip(&default_leg_q)
            .map(|(l, q)| l.foot_in_base(*q))
            .collect();
        let hip_m: Vec<Vector3<f64>> = legs
            .iter()
            .map(|l| l.base_from_hip.translation.vector)
            .collect();
        let default_height_m = legs
            .iter()
            .zip(&nominal_foot_m)
            .map(|(l, p)| l.foot_radius_m - p.z)
            .sum::<f64>()
            / 4.0;
        let (kp, kd) = super::resolve_gains(
            "walk",
            params.kp_nm_per_rad,
            params.kd_nms_per_rad,
            actuator,
        )?;
        let merged = model.merged();
        let poses = merged
            .link_poses(q0)
            .map_err(|e| invalid("default joint positions", f64::NAN, &e.to_string()))?;
        let actuated: Vec<_> = merged.actuated_joints().collect();
        let effort_nm = legs
            .iter()
            .map(|leg| {
                leg.joint_index.map(|i| {
                    let e = actuated[i].limits.effort;
                    if e.is_finite() && e > 0.0 {
                        e
                    } else {
                        f64::INFINITY
                    }
                })
            })
            .collect();
        let swing_mass_kg = legs
            .iter()
            .zip(&nominal_foot_m)
            .map(|(leg, foot)| {
                let j = actuated[leg.joint_index[1]];
                let pivot = (poses[j.parent] * j.parent_from_joint).translation.vector;
                let reach = (foot - pivot).norm().max(1e-6);
                merged
                    .subtree(j.child)
                    .iter()
                    .map(|&l| {
                        let c = (poses[l] * nalgebra::Point3::from(merged.links[l].com_in_link_m))
                            .coords;
                        merged.links[l].mass_kg * ((c - pivot).norm() / reach).min(1.0)
                    })
                    .sum()
            })
            .collect();
        Ok(Self {
            effort_nm,
            swing_mass_kg,
            params,
            legs,
            nominal_foot_m,
            hip_m,
            default_leg_q,
            default_height_m,
            total_mass_kg: model.mass_properties().total_mass_kg,
            kp,
            kd,
            n_joints: model.num_actuated(),
            gait: None,
            leg_state: Vec::new(),
            v_cmd: Vector3::zeros(),
            v_integral: Vector3::zeros(),
            standing: true,
            last_t_s: None,
            h_ref_m: None,
            name: "walk".into(),
        })
    }

    /// The standing base height of the default pose (m).
    pub fn default_height_m(&self) -> f64 {
        self.default_height_m
    }

    /// The legs.
    pub fn legs(&self) -> &[Leg] {
        &self.legs
    }

    /// The current gait, once reset.
    pub fn gait(&self) -> Option<&GaitSchedule> {
        self.gait.as_ref()
    }

    fn nominal_foot_xy_world(&self, l: usize, heading: f64, reach: f64) -> Vector3<f64> {
        let hip = self.hip_m[l];
        let nom = hip + reach * (self.nominal_foot_m[l] - hip);
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading)
            * Vector3::new(nom.x, nom.y, 0.0)
    }

    pub(crate) fn set_name(&mut self, name: &str) {
        self.name = name.into();
    }

    fn offsets(&self) -> Vec<f64> {
        // trot: the diagonal through the front-left foot at 0, the other at 1/2
        self.nominal_foot_m
            .iter()
            .map(|p| if (p.x > 0.0) == (p.y > 0.0) { 0.0 } else { 0.5 })
            .collect()
    }

    /// One control step with an optional pose target (the pose controller's).
    pub fn step_with_pose(
        &mut self,
        input: &ControlInput,
        pose: PoseTarget,
    ) -> Result<JointTargets, ControlError> {
        super::check_len("joint positions", input.q_rad, self.n_joints)?;
        let g = input.configured_gravity_mps2;
        if !(g.is_finite() && g > 0.0) {
            return Err(invalid("configured_gravity_mps2", g, "> 0"));
        }
        let adapt = self.params.adaptation(g);
        let dt = match self.last_t_s {
            Some(t0) if input.t_s > t0 => input.t_s - t0,
            _ => 0.02,
        };
        self.last_t_s = Some(input.t_s);
        let offsets = self.offsets();
        let gait = self.gait.get_or_insert(GaitSchedule {
            period_s: adapt.period_s,
            duty: adapt.duty,
            offsets,
            phase: 0.0,
        });
        gait.period_s = adapt.period_s;
        gait.duty = adapt.duty;

        // 1. command, rate-limited; gait phase
        let cmd = input.command;
        let target = Vector3::new(cmd.vx_mps, cmd.vy_mps, cmd.yaw_rate_radps);
        let dv = target - self.v_cmd;
        let max = self.params.max_accel_mps2 * dt;
        self.v_cmd += if dv.norm() > max {
            dv * (max / dv.norm())
        } else {
            dv
        };
        let moving = target.norm() > 1e-6 || self.v_cmd.norm() > 1e-6;
        // standing: the phase stops at the first touch-down after the command went to zero
        if moving {
            self.standing = false;
        } else if gait.all_in_stance() {
            self.standing = true;
        }
        if !self.standing {
            let before: Vec<LegPhase> =
                (0..gait.offsets.len()).map(|l| gait.leg_phase(l)).collect();
            gait.advance(dt);
            let touchdown = before.iter().enumerate().any(|(l, p)| {
                matches!(p, LegPhase::Swing { .. })
                    && matches!(gait.leg_phase(l), LegPhase::Stance { .. })
            });
            if !moving && touchdown {
                self.standing = true;
            }
        }
        let gait = gait.clone();
        let standing = self.standing;

        // 2. state and desired base pose
        let t_wb = input.world_from_base;
        let heading = super::runner::heading_rad(&t_wb);
        let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading);
        let v_cmd_w = rz * Vector3::new(self.v_cmd.x, self.v_cmd.y, 0.0);
        let v = input.base_lin_vel_world_mps;
        let mut err = v_cmd_w - v;
        err.z = 0.0;
        let yaw_err = self.v_cmd.z - input.base_ang_vel_world_radps.z;
        if moving {
            let k_i = self.params.velocity_integral_gain_per_s;
            self.v_integral += k_i * Vector3::new(err.x, err.y, yaw_err) * dt;
            let n = self.v_integral.xy().norm();
            let lim = self.params.velocity_integral_limit_mps;
            if n > lim {
                self.v_integral.x *= lim / n.max(1e-12);
                self.v_integral.y *= lim / n.max(1e-12);
            }
            let yaw_lim = self.params.yaw_rate_integral_limit_radps;
            self.v_integral.z = self.v_integral.z.clamp(-yaw_lim, yaw_lim);
        } else {
            self.v_integral = Vector3::zeros();
        }
        let v_des = v_cmd_w + Vector3::new(self.v_integral.x, self.v_integral.y, 0.0);
        let omega_des = self.v_cmd.z + self.v_integral.z;
        let h_des = match pose.base_height_m {
            // the pose controller rate-limits its own target
            Some(h) => h,
            None => {
                let target = self.params.base_height_m.unwrap_or(self.default_height_m)
                    * adapt.height_factor;
                let h0 = self.h_ref_m.unwrap_or(t_wb.translation.vector.z);
                let step = self.params.height_rate_limit_mps * dt;
                let h = h0 + (target - h0).clamp(-step, step);
                self.h_ref_m = Some(h);
                h
            }
        };
        let pitch_des = pose.pitch_rad.unwrap_or(0.0);
        let x_b = t_wb.translation.vector;
        let t_des = Isometry3::from_parts(
            Translation3::new(x_b.x + v_des.x * dt, x_b.y + v_des.y * dt, h_des),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading + omega_des * dt)
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch_des),
        );
        let t_bw = t_wb.inverse();
        let t_stance = gait.stance_s();
        let t_swing = gait.swing_s();
        let raibert = self.params.placement_gain * (h_des / g).sqrt();

        // stance weights
        let phases: Vec<LegPhase> = (0..4)
            .map(|l| {
                if standing {
                    LegPhase::Stance { progress: 0.5 }
                } else {
                    gait.leg_phase(l)
                }
            })
            .collect();
        let ramp = self.params.load_ramp;
        let weights: Vec<f64> = phases
            .iter()
            .map(|p| match *p {
                LegPhase::Stance { progress } => (progress / ramp)
                    .min((1.0 - progress) / ramp)
                    .clamp(self.params.min_stance_weight, 1.0),
                LegPhase::Swing { .. } => 0.0,
            })
            .collect();
        let w_sum: f64 = weights.iter().sum::<f64>().max(1e-9);
        if self.leg_state.len() != 4 {
            self.leg_state = self
                .legs
                .iter()
                .map(|l| LegState {
                    was_stance: true,
                    liftoff_world_m: (t_wb
                        * nalgebra::Point3::from(l.foot_in_base(l.leg_q(input.q_rad))))
                    .coords,
                })
                .collect();
        }
        // swing-leg momentum: the stance feet also push what accelerates the swing legs
        let mut swing_force = Vector3::zeros();
        for (l, ph) in phases.iter().enumerate() {
            if let LegPhase::Swing { progress } = *ph {
                let lo = self
                    .leg_state
                    .get(l)
                    .map(|s| s.liftoff_world_m)
                    .unwrap_or_else(Vector3::zeros);
                let stride = (x_b
                    + self.nominal_foot_xy_world(l, heading, adapt.reach)
                    + v_des * (t_swing + 0.5 * t_stance)
                    - lo)
                    .xy();
                let a_xy =
                    stride * (gait::swing_blend_acceleration(progress) / (t_swing * t_swing));
                let a_z = adapt.step_height_m * gait::swing_height_acceleration(progress)
                    / (t_swing * t_swing);
                swing_force += self.params.swing_momentum_gain
                    * self.swing_mass_kg[l]
                    * Vector3::new(a_xy.x, a_xy.y, a_z);
            }
        }
        let mut force_total = Vector3::new(0.0, 0.0, self.total_mass_kg * g + swing_force.z);
        let f_xy = self.total_mass_kg * self.params.velocity_gain_per_s * err + swing_force;
        let f_xy_max = self.params.horizontal_force_ratio * force_total.z;
        force_total.x = f_xy.x.clamp(-f_xy_max, f_xy_max);
        force_total.y = f_xy.y.clamp(-f_xy_max, f_xy_max);

        let mut out = JointTargets {
            q_target_rad: input.q_rad.to_vec(),
            kp_nm_per_rad: vec![self.kp; self.n_joints],
            kd_nms_per_rad: vec![self.kd; self.n_joints],
            tau_ff_nm: vec![0.0; self.n_joints],
        };
        let ang_des_body = t_bw.rotation * Vector3::new(0.0, 0.0, omega_des);
        let v_des_body = t_bw.rotation * v_des;
        // stance forces: the weights' reference, redistributed for least joint torque
        let r_wb = t_wb.rotation.to_rotation_matrix();
        let mut stance_feet = Vec::with_capacity(4);
        let mut stance_legs = Vec::with_capacity(4);
        // internal forces need the feet on the ground: a stance foot not (yet) in
        // contact keeps its reference share (contacts in the model's foot order, the legs')
        let touching = |l: usize| input.foot_contacts.len() != 4 || input.foot_contacts[l];
        for (l, ph) in phases.iter().enumerate() {
            if matches!(ph, LegPhase::Stance { .. }) && touching(l) {
                let leg = &self.legs[l];
                let q_leg = leg.leg_q(input.q_rad);
                let foot_b = leg.foot_in_base(q_leg);
                stance_feet.push(force::StanceFoot {
                    r_m: r_wb * foot_b,
                    torque_map_m: leg.jacobian(q_leg).transpose() * r_wb.matrix().transpose(),
                    reference_n: force_total * (weights[l] / w_sum),
                    torque_bound_nm: self.effort_nm[l].map(|e| e * self.params.effort_fraction),
                });
                stance_legs.push(l);
            }
        }
        let distribution = force::DistributionWeights {
            torque_weight: self.params.torque_weight,
            reference_weight: self.params.force_reference_weight,
            friction_coefficient: self.params.horizontal_force_ratio,
        };
        let mut stance_force_w: [Option<Vector3<f64>>; 4] = [None; 4];
        let solved = if stance_feet.len() >= 2 {
            force::distribute(&stance_feet, &distribution)
        } else {
            None
        };
        for (k, &l) in stance_legs.iter().enumerate() {
            stance_force_w[l] = Some(match &solved {
                Some(f) => f[k],
                None => stance_feet[k].reference_n,
            });
        }

        for l in 0..4 {
            let leg = &self.legs[l];
            let q_leg = leg.leg_q(input.q_rad);
            let foot_b = leg.foot_in_base(q_leg);
            let foot_w = (t_wb * nalgebra::Point3::from(foot_b)).coords;
            let r = leg.foot_radius_m;
            let (target_b, stance) = match phases[l] {
                LegPhase::Stance { .. } => {
                    let anchor = Vector3::new(foot_w.x, foot_w.y, r);
                    self.leg_state[l].was_stance = true;
                    (
                        (t_des.inverse() * nalgebra::Point3::from(anchor)).coords,
                        true,
                    )
                }
                LegPhase::Swing { progress } => {
                    if self.leg_state[l].was_stance {
                        self.leg_state[l].was_stance = false;
                        self.leg_state[l].liftoff_world_m = foot_w;
                    }
                    let s_next = (progress + dt / t_swing).min(1.0);
                    let t_rem = (1.0 - progress) * t_swing;
                    let x_pred = x_b + v_des * t_rem;
                    let yaw_td = heading + omega_des * (t_rem + 0.5 * t_stance);
                    let hip = self.hip_m[l];
                    let nom = hip + adapt.reach * (self.nominal_foot_m[l] - hip);
                    let nom_w = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_td)
                        * Vector3::new(nom.x, nom.y, 0.0);
                    let mut td = x_pred + nom_w + v_des * (0.5 * t_stance) + raibert * (v - v_des);
                    td.z = r;
                    let lo = self.leg_state[l].liftoff_world_m;
                    let b = swing_blend(s_next);
                    let mut p = lo + (td - lo) * b;
                    p.z = lo.z * (1.0 - b)
                        + (r - self.params.touchdown_depth_m) * b
                        + adapt.step_height_m * swing_height_profile(s_next);
                    ((t_bw * nalgebra::Point3::from(p)).coords, false)
                }
            };
            let q_ref = if stance { q_leg } else { self.default_leg_q[l] };
            let q_t = leg.inverse(&target_b, q_ref);
            let jac = leg.jacobian(q_leg);
            let mut tau = [0.0; 3];
            if stance {
                let f_w = stance_force_w[l].unwrap_or(force_total * (weights[l] / w_sum));
                let f_b = t_bw.rotation * f_w;
                let t_j = -(jac.transpose() * f_b);
                // foot velocity in the base frame for the desired body motion
                let pdot = -v_des_body - ang_des_body.cross(&foot_b);
                let qdot_des = jac
                    .try_inverse()
                    .map(|ji: Matrix3<f64>| ji * pdot)
                    .unwrap_or_else(Vector3::zeros);
                let kd = self.params.stance_kd_nms_per_rad;
                for k in 0..3 {
                    tau[k] = t_j[k] + kd * qdot_des[k];
                    out.kd_nms_per_rad[leg.joint_index[k]] = kd;
                }
            }
            for k in 0..3 {
                out.q_target_rad[leg.joint_index[k]] = q_t[k];
                out.tau_ff_nm[leg.joint_index[k]] = tau[k];
            }
        }
        Ok(out)
    }
}

impl Controller for WalkController {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, input: &ControlInput) -> Result<(), ControlError> {
        super::check_len("joint positions", input.q_rad, self.n_joints)?;
        self.gait = None;
        self.leg_state.clear();
        self.v_cmd = Vector3::zeros();
        self.v_integral = Vector3::zeros();
        self.standing = true;
        self.last_t_s = None;
        self.h_ref_m = None;
        Ok(())
    }

    fn step(&mut self, input: &ControlInput) -> Result<JointTargets, ControlError> {
        self.step_with_pose(input, PoseTarget::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gait_adapts_to_configured_gravity_only_above_the_threshold() {
        let p = WalkParams::default();
        let earth = p.adaptation(9.81);
        assert_eq!(earth.reach, 1.0);
        assert_eq!(p.adaptation(1.62).reach, 1.0);
        let heavy = p.adaptation(19.62);
        assert!((heavy.reach - p.high_gravity_reach).abs() < 1e-12);
        let mid = p.adaptation(14.715);
        assert!((mid.reach - 0.5 * (1.0 + p.high_gravity_reach)).abs() < 1e-12);
        let froude = WalkParams {
            period_gravity_exponent: 0.5,
            ..p
        };
        assert!((froude.adaptation(9.81 / 4.0).period_s - 2.0 * p.gait_period_s).abs() < 1e-12);
        assert!(
            WalkParams {
                duty_factor: 0.3,
                ..p
            }
            .validate()
            .is_err()
        );
    }

    #[test]
    fn stands_still_with_zero_command_and_reads_the_default_height() {
        let model = crate::magnecko::model();
        let c = WalkController::new(
            &model,
            WalkParams::default(),
            &crate::magnecko::actuator_params(),
        )
        .unwrap();
        assert!((c.default_height_m() - crate::magnecko::default_base_height_m()).abs() < 1e-9);
        assert_eq!(c.legs().len(), 4);
    }
}
