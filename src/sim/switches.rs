//! The two rig imperfection switches that the coupled simulation applies,
//! because they need the robot: one function each. Every other switch is
//! applied inside the rig crate; the list of all of them is
//! [`rig::switches::SWITCHES`].

use nalgebra::Vector3;
use rig::spring::SpringParams;
use robot::model::RobotModel;

use crate::scenario::{EARTH_GRAVITY_MPS2, GravityCompensation};

/// An ideal upward force on one link at its centre of mass (mode `rig` with
/// `switches.legs_feel_earth_gravity` off).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkLift {
    /// Link (merged-model index).
    pub link: usize,
    /// Centre of mass in the link frame, m.
    pub com_in_link_m: Vector3<f64>,
    /// Upward force, N.
    pub force_n: f64,
}

/// What `legs_feel_earth_gravity` decides for a run.
#[derive(Debug, Clone, PartialEq)]
pub struct LegGravity {
    /// Gravity the leg gravity compensation works at, m/s² (0 with the
    /// compensation off).
    pub compensation_gravity_mps2: f64,
    /// Ideal lifts on every non-base link (empty unless mode `rig` with the
    /// switch off).
    pub link_lifts: Vec<LinkLift>,
    /// The rope's share of the offload, (m − m_lifted)/m: 1 unless links are
    /// lifted ideally.
    pub rope_share: f64,
}

/// Switch `legs_feel_earth_gravity`: on (or without a rig), the legs feel the
/// world's gravity and the compensation works at g_E on the rig (at the
/// target gravity in mode `ideal`); off, every non-base link of `model` gets
/// an ideal lift m_link·(g_E − g_target) at its centre of mass, the legs are
/// compensated at the target gravity, and the rope carries only the base's
/// share of the offload, so that the total offload is redistributed, not
/// increased.
pub fn legs_feel_earth_gravity(
    on: bool,
    has_rig: bool,
    leg_gravity_compensation: GravityCompensation,
    model: &RobotModel,
    rigged_mass_kg: f64,
    target_gravity_mps2: f64,
) -> LegGravity {
    let legs_feel_earth = !has_rig || on;
    let compensation_gravity_mps2 = match leg_gravity_compensation {
        GravityCompensation::None => 0.0,
        GravityCompensation::Full if has_rig && legs_feel_earth => EARTH_GRAVITY_MPS2,
        GravityCompensation::Full => target_gravity_mps2,
        GravityCompensation::Excess if has_rig && legs_feel_earth => {
            EARTH_GRAVITY_MPS2 - target_gravity_mps2
        }
        GravityCompensation::Excess => 0.0,
    };
    let mut link_lifts = Vec::new();
    if has_rig && !legs_feel_earth {
        for (i, link) in model.links.iter().enumerate().skip(1) {
            link_lifts.push(LinkLift {
                link: i,
                com_in_link_m: link.com_in_link_m,
                force_n: link.mass_kg * (EARTH_GRAVITY_MPS2 - target_gravity_mps2),
            });
        }
    }
    let legs_kg: f64 = link_lifts.iter().map(|l| model.links[l.link].mass_kg).sum();
    LegGravity {
        compensation_gravity_mps2,
        link_lifts,
        rope_share: (rigged_mass_kg - legs_kg) / rigged_mass_kg,
    }
}

/// Switch `spring_shortfall`: on, the pack keeps its rated force (scaled to
/// the rope's share when links are lifted ideally); off, its total force is
/// set to the required offload times the rope's share
/// ([`SpringParams::with_total_force_n`]).
pub fn spring_shortfall(
    on: bool,
    spring: &SpringParams,
    required_offload_n: f64,
    rope_share: f64,
) -> SpringParams {
    let spring_force_n = if on {
        spring.rated_total_force_n()
    } else {
        required_offload_n
    };
    if !on || rope_share < 1.0 {
        spring.with_total_force_n(spring_force_n * rope_share)
    } else {
        spring.clone()
    }
}
