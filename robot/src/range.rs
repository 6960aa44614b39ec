//! Allowed ranges of parameters, each stated once with its unit.
//!
//! A [`ParamRange`] is an interval of allowed values (each end open or
//! closed, possibly unbounded) with the unit of the quantity. The robot crate
//! validates its parameters against these constants, and the scenario layer
//! checks the same fields against the same constants, so that `check` and
//! `run` accept exactly the same values. The notation of a range is the
//! interval notation, e.g. `[0.0001, 0.01] s`, `(0, 1]`, `[0, ∞) m`.

use std::fmt;
use thiserror::Error;

/// An interval of allowed values with its unit. NaN and infinite values never
/// lie in a range, whatever its ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamRange {
    /// Lower end (may be `f64::NEG_INFINITY`: unbounded below).
    pub min: f64,
    /// Upper end (may be `f64::INFINITY`: unbounded above).
    pub max: f64,
    /// Whether `min` itself is allowed.
    pub min_inclusive: bool,
    /// Whether `max` itself is allowed.
    pub max_inclusive: bool,
    /// Unit of the quantity (`"s"`, `"m/s"`; empty for a pure number).
    pub unit: &'static str,
}

/// A value outside its [`ParamRange`].
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error("{name} = {value} is out of range; allowed range {range}")]
pub struct RangeError {
    /// The parameter's name (dotted path inside its struct).
    pub name: &'static str,
    /// The value given.
    pub value: f64,
    /// What is allowed.
    pub range: ParamRange,
}

impl ParamRange {
    /// `[min, max]`.
    pub const fn closed(min: f64, max: f64, unit: &'static str) -> Self {
        Self {
            min,
            max,
            min_inclusive: true,
            max_inclusive: true,
            unit,
        }
    }

    /// `(min, max]`.
    pub const fn open_closed(min: f64, max: f64, unit: &'static str) -> Self {
        Self {
            min,
            max,
            min_inclusive: false,
            max_inclusive: true,
            unit,
        }
    }

    /// `[min, ∞)`.
    pub const fn at_least(min: f64, unit: &'static str) -> Self {
        Self {
            min,
            max: f64::INFINITY,
            min_inclusive: true,
            max_inclusive: false,
            unit,
        }
    }

    /// `(min, ∞)`.
    pub const fn above(min: f64, unit: &'static str) -> Self {
        Self {
            min,
            max: f64::INFINITY,
            min_inclusive: false,
            max_inclusive: false,
            unit,
        }
    }

    /// Whether `value` is finite and inside the interval.
    pub fn contains(&self, value: f64) -> bool {
        let above_min = if self.min_inclusive {
            value >= self.min
        } else {
            value > self.min
        };
        let below_max = if self.max_inclusive {
            value <= self.max
        } else {
            value < self.max
        };
        value.is_finite() && above_min && below_max
    }

    /// `Ok` when `value` lies in the range, else a [`RangeError`] naming
    /// `name`, the value and the range.
    pub fn check(&self, name: &'static str, value: f64) -> Result<(), RangeError> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(RangeError {
                name,
                value,
                range: *self,
            })
        }
    }

    /// [`Self::check`] for a count (solver passes, iterations).
    pub fn check_count(&self, name: &'static str, value: usize) -> Result<(), RangeError> {
        self.check(name, value as f64)
    }
}

fn end(x: f64) -> String {
    if x == f64::INFINITY {
        "∞".to_owned()
    } else if x == f64::NEG_INFINITY {
        "−∞".to_owned()
    } else {
        x.to_string()
    }
}

impl fmt::Display for ParamRange {
    /// Interval notation with the unit: `[0.0001, 0.01] s`, `[0, ∞) m`, `[1, 16]`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.min_inclusive { '[' } else { '(' };
        let close = if self.max_inclusive { ']' } else { ')' };
        write!(f, "{open}{}, {}{close}", end(self.min), end(self.max))?;
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_are_open_or_closed_as_stated_and_nan_never_fits() {
        let r = ParamRange::open_closed(0.0, 1.0, "");
        assert!(!r.contains(0.0));
        assert!(r.contains(1.0));
        assert!(r.contains(0.5));
        assert!(!r.contains(1.0 + 1e-12));
        assert!(!r.contains(f64::NAN));
        let c = ParamRange::closed(1e-4, 0.01, "s");
        assert!(c.contains(1e-4) && c.contains(0.01));
        let unbounded = ParamRange::at_least(0.0, "m");
        assert!(unbounded.contains(0.0) && unbounded.contains(1e300));
        assert!(!unbounded.contains(f64::INFINITY));
        assert!(!ParamRange::above(0.0, "m/s").contains(0.0));
    }

    #[test]
    fn notation_names_the_interval_and_unit() {
        assert_eq!(
            ParamRange::closed(1e-4, 0.01, "s").to_string(),
            "[0.0001, 0.01] s"
        );
        assert_eq!(ParamRange::closed(1.0, 16.0, "").to_string(), "[1, 16]");
        assert_eq!(ParamRange::at_least(0.0, "m").to_string(), "[0, ∞) m");
        assert_eq!(ParamRange::above(0.0, "").to_string(), "(0, ∞)");
        let e = ParamRange::closed(1.0, 16.0, "")
            .check_count("solver_iterations", 17)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "solver_iterations = 17 is out of range; allowed range [1, 16]"
        );
    }
}
