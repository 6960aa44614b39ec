//! Floor contact settings: the Coulomb friction of the robot's feet on the
//! floor (every engine) and the numerical settings of the reduced engine's
//! contact and joint-limit solver (`engine::reduced`; rapier's engines ignore
//! them). The `[robot.contact]` scenario section is this struct as it is.

use crate::range::{ParamRange, RangeError};
use serde::{Deserialize, Serialize};

/// Floor contact: friction and the contact solver's settings. The solver
/// settings are not physical: a scheme's settings, documented and swept in
/// docs/robot-models.md.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactParams {
    /// Coulomb friction coefficient μ of robot and floor, default 0.8
    /// (*estimate*: rubber or magnetic pad on concrete); [`Self::FRICTION`].
    /// rapier combines the robot's and the floor's (both μ) by its average
    /// rule, so μ is the coefficient in every engine.
    pub friction: f64,
    /// Fraction of the penetration (beyond `slop_m`) removed per step
    /// (Baumgarte error reduction), default 0.2; [`Self::ERP`].
    pub erp: f64,
    /// Penetration allowed without correction (m), default 0.0005; [`Self::SLOP_M`].
    pub slop_m: f64,
    /// Largest velocity of the penetration correction (m/s), default 0.5;
    /// [`Self::MAX_CORRECTION_MPS`].
    pub max_correction_mps: f64,
    /// A point enters the contact problem when its height after the step, at its
    /// velocity at the step's start (descent only), is below this (m); one above
    /// the floor enters as a speculative contact (it may close the gap, not cross
    /// it). Default 0.001 (the gap a point descending at 0.5 m/s closes in one
    /// 2 ms step); [`Self::MARGIN_M`].
    pub margin_m: f64,
    /// Gauss–Seidel sweeps at most, default 50; [`Self::MAX_ITERATIONS`]. (On the
    /// walk about 1 % of the steps, with sliding feet, cycle instead of
    /// converging and stop here.)
    pub max_iterations: usize,
    /// A sweep whose largest constraint-velocity change is below this (m/s or
    /// rad/s) ends the solve, default 1e-6; [`Self::TOLERANCE_MPS`].
    pub tolerance_mps: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            friction: 0.8,
            erp: 0.2,
            slop_m: 0.0005,
            max_correction_mps: 0.5,
            margin_m: 0.001,
            max_iterations: 50,
            tolerance_mps: 1e-6,
        }
    }
}

impl ContactParams {
    /// Allowed friction coefficients: [0, 10] (an upper bound against typing
    /// errors; measured pads reach about 1.5).
    pub const FRICTION: ParamRange = ParamRange::closed(0.0, 10.0, "");
    /// Allowed `erp`: (0, 1].
    pub const ERP: ParamRange = ParamRange::open_closed(0.0, 1.0, "");
    /// Allowed `slop_m`: [0, 0.01] m.
    pub const SLOP_M: ParamRange = ParamRange::closed(0.0, 0.01, "m");
    /// Allowed `max_correction_mps`: (0, 10] m/s.
    pub const MAX_CORRECTION_MPS: ParamRange = ParamRange::open_closed(0.0, 10.0, "m/s");
    /// Allowed `margin_m`: [0, 0.1] m.
    pub const MARGIN_M: ParamRange = ParamRange::closed(0.0, 0.1, "m");
    /// Allowed `max_iterations`: [1, 1000] (the cost of a step grows with it).
    pub const MAX_ITERATIONS: ParamRange = ParamRange::closed(1.0, 1000.0, "");
    /// Allowed `tolerance_mps`: (0, 1] m/s.
    pub const TOLERANCE_MPS: ParamRange = ParamRange::open_closed(0.0, 1.0, "m/s");

    /// Every field with its name (`contact.<field>`, the path inside
    /// `WorldParams` and, under `robot.`, in a scenario), value and range, in
    /// declaration order: what [`Self::validate`] checks, and what the
    /// scenario layer checks at `robot.contact.<field>`.
    pub fn ranges(&self) -> [(&'static str, f64, ParamRange); 7] {
        [
            ("contact.friction", self.friction, Self::FRICTION),
            ("contact.erp", self.erp, Self::ERP),
            ("contact.slop_m", self.slop_m, Self::SLOP_M),
            (
                "contact.max_correction_mps",
                self.max_correction_mps,
                Self::MAX_CORRECTION_MPS,
            ),
            ("contact.margin_m", self.margin_m, Self::MARGIN_M),
            (
                "contact.max_iterations",
                self.max_iterations as f64,
                Self::MAX_ITERATIONS,
            ),
            (
                "contact.tolerance_mps",
                self.tolerance_mps,
                Self::TOLERANCE_MPS,
            ),
        ]
    }

    /// Check every field's range; the first bad field's error.
    pub fn validate(&self) -> Result<(), RangeError> {
        for (name, value, range) in self.ranges() {
            range.check(name, value)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_each_bad_field_is_named() {
        let p = ContactParams::default();
        assert!(p.validate().is_ok());
        let bad = ContactParams { erp: 0.0, ..p };
        let e = bad.validate().unwrap_err();
        assert_eq!(e.name, "contact.erp");
        assert_eq!(e.range, ContactParams::ERP);
        let bad = ContactParams {
            max_iterations: 0,
            ..p
        };
        assert_eq!(bad.validate().unwrap_err().name, "contact.max_iterations");
        let bad = ContactParams {
            friction: f64::NAN,
            ..p
        };
        assert_eq!(bad.validate().unwrap_err().name, "contact.friction");
    }
}
