//! Range checks shared by the scenario sections: each failed check becomes a
//! [`Violation`] that names the field, the value and the allowed range.

use super::error::Violation;

/// Collects the violations of one scenario, in the order they were found.
#[derive(Debug, Default)]
pub struct Checker {
    /// What has been found so far.
    pub violations: Vec<Violation>,
}

/// Whether an end of an interval belongs to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// The end value is allowed (`[` or `]`).
    Closed,
    /// The end value is excluded (`(` or `)`).
    Open,
}

impl Checker {
    /// Record a violation of `field` with a free-form message.
    pub fn push(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.violations.push(Violation {
            field: field.into(),
            message: message.into(),
        });
    }

    /// Check that `lo ≤ value ≤ hi` (both ends allowed). NaN and infinities
    /// always fail.
    pub fn closed(&mut self, field: &str, value: f64, lo: f64, hi: f64, unit: &str) {
        self.interval(field, value, (lo, Bound::Closed), (hi, Bound::Closed), unit);
    }

    /// Check that `lo < value ≤ hi`. NaN and infinities always fail.
    pub fn open_closed(&mut self, field: &str, value: f64, lo: f64, hi: f64, unit: &str) {
        self.interval(field, value, (lo, Bound::Open), (hi, Bound::Closed), unit);
    }

    /// Check that `value` lies in the interval from `lo` to `hi` with the
    /// given bounds. NaN and infinities always fail.
    pub fn interval(
        &mut self,
        field: &str,
        value: f64,
        (lo, lo_bound): (f64, Bound),
        (hi, hi_bound): (f64, Bound),
        unit: &str,
    ) {
        let above_lo = match lo_bound {
            Bound::Closed => value >= lo,
            Bound::Open => value > lo,
        };
        let below_hi = match hi_bound {
            Bound::Closed => value <= hi,
            Bound::Open => value < hi,
        };
        if !(value.is_finite() && above_lo && below_hi) {
            let range = format_range((lo, lo_bound), (hi, hi_bound), unit);
            self.push(
                field,
                format!(
                    "value {} is out of range; allowed range {range}",
                    num(value)
                ),
            );
        }
    }

    /// Check that `value` lies in `range` (a range the robot crate states once,
    /// e.g. `robot::WorldParams::DT_S`); the message names the value and the
    /// range in interval notation with its unit. NaN and infinities always fail.
    pub fn range(&mut self, field: &str, value: f64, range: &robot::ParamRange) {
        if !range.contains(value) {
            self.push(
                field,
                format!(
                    "value {} is out of range; allowed range {range}",
                    num(value)
                ),
            );
        }
    }

    /// Check that an integer lies in `lo ..= hi`.
    pub fn closed_int(&mut self, field: &str, value: u64, lo: u64, hi: u64, unit: &str) {
        if !(lo..=hi).contains(&value) {
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            self.push(
                field,
                format!("value {value} is out of range; allowed range [{lo}, {hi}]{unit}"),
            );
        }
    }

    /// Check that a list has at most `max` entries.
    pub fn max_len(&mut self, field: &str, len: usize, max: usize) {
        if len > max {
            self.push(field, format!("has {len} entries; allowed at most {max}"));
        }
    }

    /// Check that a name (a link name, say) is not empty or blank.
    pub fn non_blank(&mut self, field: &str, value: &str) {
        self.non_blank_named(field, value, "a link name");
    }

    /// Check that a name is not empty or blank; `what` says what it names.
    pub fn non_blank_named(&mut self, field: &str, value: &str, what: &str) {
        if value.trim().is_empty() {
            self.push(field, format!("must not be empty; expected {what}"));
        }
    }
}

/// A number as messages show it: plain (`0.002`, `600`) in the usual
/// range, with an exponent (`5e-324`, `1e300`) outside it, so that a tiny or
/// huge value does not print as hundreds of digits.
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-6..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Interval notation for an allowed range, e.g. `(0, 600] s`.
pub fn format_range(
    (lo, lo_bound): (f64, Bound),
    (hi, hi_bound): (f64, Bound),
    unit: &str,
) -> String {
    let open = if lo_bound == Bound::Closed { '[' } else { '(' };
    let close = if hi_bound == Bound::Closed { ']' } else { ')' };
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    format!("{open}{}, {}{close}{unit}", num(lo), num(hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_accepts_ends_and_rejects_outside_and_nan() {
        let mut c = Checker::default();
        c.closed("a", 1.0, 1.0, 2.0, "s");
        c.closed("a", 2.0, 1.0, 2.0, "s");
        assert!(c.violations.is_empty());
        c.closed("b", 2.5, 1.0, 2.0, "s");
        c.closed("c", f64::NAN, 1.0, 2.0, "s");
        c.closed("d", f64::INFINITY, 1.0, f64::INFINITY, "s");
        assert_eq!(c.violations.len(), 3);
        assert_eq!(
            c.violations[0].message,
            "value 2.5 is out of range; allowed range [1, 2] s"
        );
    }

    #[test]
    fn open_lower_bound_rejects_the_end() {
        let mut c = Checker::default();
        c.open_closed("a", 0.0, 0.0, 600.0, "s");
        assert_eq!(
            c.violations[0].message,
            "value 0 is out of range; allowed range (0, 600] s"
        );
    }
}
