//! Typed errors of the rig crate.
//!
//! Every message names the parameter by its dotted path in the `[rig]` section
//! of a scenario file (for example `spring.coil_count`), the offending value,
//! and the allowed range, so that a user can fix the file without reading code.

use thiserror::Error;

/// An error raised by a rig model: a bad parameter, bad input to a step, or a
/// numerical failure detected at the step where it happened.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RigError {
    /// A parameter lies outside its valid range.
    #[error("rig parameter `{field}` = {value} is out of range; allowed range {allowed}")]
    OutOfRange {
        /// Dotted path of the parameter, e.g. `spring.coil_count`.
        field: String,
        /// The value that was given.
        value: f64,
        /// The allowed range in interval notation with its unit, e.g.
        /// `[1, 16]` or `(0, 50] m`.
        allowed: String,
    },
    /// Two or more parameters are individually valid but inconsistent.
    #[error("rig parameters inconsistent: {field}: {reason}")]
    Inconsistent {
        /// Dotted path of the parameter that has to change.
        field: String,
        /// Why the combination is invalid, with the values involved.
        reason: String,
    },
    /// An input to a step (time step, attachment position or velocity) is bad.
    #[error("rig step input `{input}` = {value} is invalid: allowed {allowed}")]
    BadInput {
        /// Name of the input, e.g. `dt_s` or `attachment_world_m.z`.
        input: String,
        /// The value that was given.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The rig's state became non-finite or left its physical domain.
    #[error("rig simulation diverged: {detail}")]
    Diverged {
        /// What went wrong, with the values involved.
        detail: String,
    },
}

/// The unit of a parameter, from the SI suffix of its name (`_m` → m,
/// `_n_per_m` → N/m, …); empty for a count or a ratio.
pub fn unit_of(field: &str) -> &'static str {
    let name = field.rsplit('.').next().unwrap_or(field);
    let name = name.split('[').next().unwrap_or(name);
    const UNITS: [(&str, &str); 13] = [
        ("_ns_per_m", "N·s/m"),
        ("_n_per_m", "N/m"),
        ("_per_m", "1/m"),
        ("_mps2", "m/s²"),
        ("_mps", "m/s"),
        ("_kgm2", "kg·m²"),
        ("_kg", "kg"),
        ("_hz", "Hz"),
        ("_rad", "rad"),
        ("_m", "m"),
        ("_n", "N"),
        ("_s", "s"),
        ("_w", "W"),
    ];
    UNITS
        .iter()
        .find(|(suffix, _)| name.ends_with(suffix))
        .map_or("", |(_, unit)| unit)
}

/// `[lo, hi] unit` (or `(lo, hi] unit` when `open_lo`), the interval
/// notation of every range message.
pub fn interval(lo: f64, hi: f64, open_lo: bool, unit: &str) -> String {
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    let open = if open_lo { '(' } else { '[' };
    format!("{open}{lo}, {hi}]{unit}")
}

/// Check that `value` is finite and within `[min, max]`.
pub(crate) fn check_range(field: &str, value: f64, min: f64, max: f64) -> Result<(), RigError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(RigError::OutOfRange {
            field: field.to_owned(),
            value,
            allowed: interval(min, max, false, unit_of(field)),
        })
    }
}

/// Check that `value` is finite and strictly positive and at most `max`.
pub(crate) fn check_positive(field: &str, value: f64, max: f64) -> Result<(), RigError> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(())
    } else {
        Err(RigError::OutOfRange {
            field: field.to_owned(),
            value,
            allowed: interval(0.0, max, true, unit_of(field)),
        })
    }
}

/// Check that a list has at most `max` entries (the field is the list).
pub(crate) fn check_len(field: &str, len: usize, max: usize) -> Result<(), RigError> {
    if len <= max {
        Ok(())
    } else {
        Err(RigError::Inconsistent {
            field: field.to_owned(),
            reason: format!("has {len} entries; allowed at most {max}"),
        })
    }
}

/// Check that a step input is finite.
pub(crate) fn check_input_finite(input: &str, value: f64) -> Result<(), RigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(RigError::BadInput {
            input: input.to_owned(),
            value,
            allowed: "a finite number".to_owned(),
        })
    }
}
