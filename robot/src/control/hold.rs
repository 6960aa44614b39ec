//! The hold controller: joint PD to fixed positions, for any robot.
//!
//! Law (per joint j, every control step): q*_j = q_hold,j, kp_j = kp, kd_j = kd,
//! τ_ff,j = 0; the actuator layer adds the legs' gravity torques
//! ([`super::runner`]), so the PD only carries the load the feet transmit.
//! q_hold is the model's default joint positions unless the scenario gives
//! positions. It reads nothing robot-specific beyond the joint count, so any URDF
//! robot can stand with it in any environment.

use super::{ControlError, ControlInput, Controller, JointTargets};
use crate::actuator::ActuatorParams;
use crate::model::RobotModel;
use serde::{Deserialize, Serialize};

/// Parameters of the hold controller.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HoldParams {
    /// Joint positions to hold (rad or m), one per actuated joint in model order;
    /// `None` (default) holds the model's default joint positions. Finite.
    pub q_hold_rad: Option<Vec<f64>>,
    /// PD stiffness (N m/rad); `None` (default) uses the world actuator's kp. ≥ 0.
    pub kp_nm_per_rad: Option<f64>,
    /// PD damping (N m s/rad); `None` (default) uses the world actuator's kd. ≥ 0.
    pub kd_nms_per_rad: Option<f64>,
}

/// Holds joint positions with PD.
#[derive(Debug, Clone)]
pub struct HoldController {
    q_hold_rad: Vec<f64>,
    kp_nm_per_rad: f64,
    kd_nms_per_rad: f64,
}

impl HoldController {
    /// A hold controller for `model`, with gains defaulting to `actuator`'s.
    pub fn new(
        model: &RobotModel,
        params: &HoldParams,
        actuator: &ActuatorParams,
    ) -> Result<Self, ControlError> {
        let n = model.num_actuated();
        let q = params
            .q_hold_rad
            .clone()
            .unwrap_or_else(|| model.default_q.clone());
        if q.len() != n {
            return Err(ControlError::LengthMismatch {
                what: "hold q_hold_rad".into(),
                expected: n,
                actual: q.len(),
            });
        }
        if let Some(i) = q.iter().position(|x| !x.is_finite()) {
            return Err(ControlError::InvalidParameter {
                name: format!("hold.q_hold_rad[{i}]"),
                value: q[i].to_string(),
                allowed: "finite".into(),
            });
        }
        let (kp, kd) = super::resolve_gains(
            "hold",
            params.kp_nm_per_rad,
            params.kd_nms_per_rad,
            actuator,
        )?;
        Ok(Self {
            q_hold_rad: q,
            kp_nm_per_rad: kp,
            kd_nms_per_rad: kd,
        })
    }

    /// The held joint positions (rad), model order.
    pub fn q_hold_rad(&self) -> &[f64] {
        &self.q_hold_rad
    }
}

impl Controller for HoldController {
    fn name(&self) -> &str {
        "hold"
    }

    fn reset(&mut self, input: &ControlInput) -> Result<(), ControlError> {
        super::check_len("joint positions", input.q_rad, self.q_hold_rad.len())
    }

    fn step(&mut self, input: &ControlInput) -> Result<JointTargets, ControlError> {
        super::check_len("joint positions", input.q_rad, self.q_hold_rad.len())?;
        let n = self.q_hold_rad.len();
        Ok(JointTargets {
            q_target_rad: self.q_hold_rad.clone(),
            kp_nm_per_rad: vec![self.kp_nm_per_rad; n],
            kd_nms_per_rad: vec![self.kd_nms_per_rad; n],
            tau_ff_nm: vec![0.0; n],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::runner::{ClosedLoop, LoopState, RunnerParams};
    use crate::magnecko;

    fn stand(
        g: f64,
        hold: HoldParams,
        seconds: f64,
    ) -> (ClosedLoop, crate::control::runner::ControlRecord) {
        let params = magnecko::world_params(g);
        let world = magnecko::standing_world(params).unwrap();
        let c = HoldController::new(world.model(), &hold, &params.actuator).unwrap();
        let mut lp = ClosedLoop::new(world, Box::new(c), RunnerParams::uniform_gravity(g)).unwrap();
        let mut last = lp.step().unwrap();
        while last.t_s < seconds {
            last = lp.step().unwrap();
        }
        (lp, last)
    }

    #[test]
    fn holds_the_default_pose_at_moon_and_twice_earth_gravity() {
        for g in [1.62, 19.62] {
            let (lp, r) = stand(g, HoldParams::default(), 2.0);
            assert_eq!(lp.decimation(), 10);
            assert_eq!(r.state, LoopState::Up);
            assert!(r.foot_contacts.iter().all(|c| *c), "{:?}", r.foot_contacts);
            // at rest: the base does not drift and the joints sit near the target
            assert!(
                r.base_lin_vel_world_mps.norm() < 1e-2,
                "g={g}: {:?}",
                r.base_lin_vel_world_mps
            );
            let sag = r
                .q_rad
                .iter()
                .zip(&magnecko::model().default_q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            // the PD carries the base weight: sag ≈ τ/kp; 19.62 m/s² needs ≈ 14 N m at the hip pitch
            assert!(sag < 0.7, "g={g}: sag {sag}");
            // a stiffer PD sags less: sag scales ≈ 1/kp
            let stiff = HoldParams {
                kp_nm_per_rad: Some(100.0),
                kd_nms_per_rad: Some(2.0),
                ..HoldParams::default()
            };
            let (_, r2) = stand(g, stiff, 2.0);
            let sag2 = r2
                .q_rad
                .iter()
                .zip(&magnecko::model().default_q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                sag2 < 0.5 * sag,
                "g={g}: kp=100 sag {sag2} vs kp=25 sag {sag}"
            );
        }
    }

    #[test]
    fn rejects_wrong_length_and_negative_gains() {
        let model = magnecko::model();
        let a = magnecko::actuator_params();
        let bad = HoldParams {
            q_hold_rad: Some(vec![0.0; 3]),
            ..HoldParams::default()
        };
        assert!(matches!(
            HoldController::new(&model, &bad, &a),
            Err(ControlError::LengthMismatch { .. })
        ));
        let neg = HoldParams {
            kp_nm_per_rad: Some(-1.0),
            ..HoldParams::default()
        };
        assert!(matches!(
            HoldController::new(&model, &neg, &a),
            Err(ControlError::InvalidParameter { .. })
        ));
    }
}
