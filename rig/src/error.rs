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
    #[error("rig parameter `{field}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Dotted path of the parameter, e.g. `spring.coil_count`.
        field: String,
        /// The value that was given.
        value: f64,
        /// The allowed range, in words, e.g. `1 to 16`.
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

/// Check that `value` is finite and within `[min, max]`.
pub(crate) fn check_range(field: &str, value: f64, min: f64, max: f64) -> Result<(), RigError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(RigError::OutOfRange {
            field: field.to_owned(),
            value,
            allowed: format!("{min} to {max}"),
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
            allowed: format!("greater than 0 and at most {max}"),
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
