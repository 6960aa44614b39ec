//! Dyneema rope: a tension-only axial spring-damper that detects slack.
//!
//! Law (see [`rope_tension_n`]): with unstretched length `L0`, current length
//! `L` and its rate `L'`, `T = max(0, EA (L - L0) / L0 + c L')` while `L > L0`,
//! and `T = 0` (slack) otherwise. A rope pulls its two ends towards each other
//! with equal and opposite forces ([`rope_end_forces`]).

use crate::error::{RigError, check_positive, check_range};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Parameters of the rope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RopeParams {
    /// Axial stiffness E·A of the rope, N. Default 75 kN (*estimate*: braided
    /// 2 mm Dyneema, 50–100 kN in rig-facts). Range (0, 1e7].
    /// Switch: `switches.rope_elasticity` (off: inextensible).
    pub ea_n: f64,
    /// Axial damping coefficient of the whole rope, N·s/m. Default 50 N·s/m
    /// (*estimate*: damping ratio ~0.1 with the spring's effective mass).
    /// Range 0 to 1e5.
    pub damping_ns_per_m: f64,
    /// Mass of the attachment hardware rigidly fixed to the robot's base
    /// (knot, carabiner, plate), kg. Default 0.3 kg (*estimate*: the rest of
    /// the paper's ~1.5 kg parasitic mass after `spring.effective_mass_kg`).
    /// Range 0 to 10. Switch: `switches.parasitic_mass`.
    pub attachment_mass_kg: f64,
}

impl Default for RopeParams {
    fn default() -> Self {
        Self {
            ea_n: 75_000.0,
            damping_ns_per_m: 50.0,
            attachment_mass_kg: 0.3,
        }
    }
}

impl RopeParams {
    /// Check every field's range.
    pub fn validate(&self) -> Result<(), RigError> {
        check_positive("rope.ea_n", self.ea_n, 1.0e7)?;
        check_range("rope.damping_ns_per_m", self.damping_ns_per_m, 0.0, 1.0e5)?;
        check_range(
            "rope.attachment_mass_kg",
            self.attachment_mass_kg,
            0.0,
            10.0,
        )?;
        Ok(())
    }
}

/// Tension of a tension-only axial spring-damper rope, N, and whether it is slack:
///
/// `T = max(0, EA (L − L0)/L0 + c L')` for `L > L0`; `T = 0` and slack for
/// `L ≤ L0`. The rope never pushes. EA is an *estimate* (rig-facts: 50–100 kN
/// for braided 2 mm Dyneema); the damping is an *estimate*.
pub fn rope_tension_n(
    ea_n: f64,
    damping_ns_per_m: f64,
    unstretched_length_m: f64,
    length_m: f64,
    length_rate_mps: f64,
) -> (f64, bool) {
    let stretch_m = length_m - unstretched_length_m;
    if stretch_m <= 0.0 {
        return (0.0, true);
    }
    let tension_n = ea_n * stretch_m / unstretched_length_m + damping_ns_per_m * length_rate_mps;
    (tension_n.max(0.0), false)
}

/// Forces of a straight rope segment on its two ends `a` and `b`, N, world
/// frame, and its tension: the rope pulls each end towards the other,
/// `f_a = T (p_b − p_a)/|p_b − p_a|`, `f_b = −f_a` (Newton's third law; the
/// rope's own mass is neglected: ~2.5 g/m).
pub fn rope_end_forces(
    params: &RopeParams,
    unstretched_length_m: f64,
    a_world_m: &Vector3<f64>,
    b_world_m: &Vector3<f64>,
    a_vel_world_mps: &Vector3<f64>,
    b_vel_world_mps: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>, f64) {
    let a_to_b = b_world_m - a_world_m;
    let length_m = a_to_b.norm();
    if length_m <= 0.0 {
        return (Vector3::zeros(), Vector3::zeros(), 0.0);
    }
    let unit = a_to_b / length_m;
    let length_rate_mps = unit.dot(&(b_vel_world_mps - a_vel_world_mps));
    let (tension_n, _) = rope_tension_n(
        params.ea_n,
        params.damping_ns_per_m,
        unstretched_length_m,
        length_m,
        length_rate_mps,
    );
    let f_on_a = unit * tension_n;
    (f_on_a, -f_on_a, tension_n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rope_never_pushes() {
        let p = RopeParams::default();
        // Shorter than its length, or stretched but closing fast: no push.
        for (length_m, rate_mps) in [(1.9, 0.0), (1.0, -5.0), (2.0001, -100.0), (2.0, 3.0)] {
            let (t, _) = rope_tension_n(p.ea_n, p.damping_ns_per_m, 2.0, length_m, rate_mps);
            assert!(t >= 0.0, "T = {t} at L = {length_m}, L' = {rate_mps}");
        }
        let (t, slack) = rope_tension_n(p.ea_n, p.damping_ns_per_m, 2.0, 1.99, 0.0);
        assert_eq!((t, slack), (0.0, true));
        let (t, slack) = rope_tension_n(p.ea_n, 0.0, 2.0, 2.002, 0.0);
        assert!(!slack);
        assert_relative_eq!(t, 75_000.0 * 0.001, epsilon = 1e-9);
    }

    #[test]
    fn newtons_third_law_between_rope_ends() {
        let p = RopeParams::default();
        let a = Vector3::new(0.1, 0.2, 0.3);
        let b = Vector3::new(0.25, 0.0, 2.2);
        let l0 = (b - a).norm() * 0.998;
        let (fa, fb, t) = rope_end_forces(
            &p,
            l0,
            &a,
            &b,
            &Vector3::new(0.0, 0.0, -0.1),
            &Vector3::zeros(),
        );
        assert!(t > 0.0);
        assert_relative_eq!((fa + fb).norm(), 0.0, epsilon = 1e-12);
        // Each end is pulled towards the other.
        assert!(fa.dot(&(b - a)) > 0.0 && fb.dot(&(a - b)) > 0.0);
        assert_relative_eq!(fa.norm(), t, epsilon = 1e-9);
    }
}
