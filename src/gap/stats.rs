//! Statistics over replicate runs: the mean of a figure over seeds with its
//! 95 % confidence interval (Student's t), paired differences over the same
//! seeds, and the tests that say whether an effect is resolved.
//!
//! The interval of a mean of n values with sample standard deviation s is
//! x̄ ± t₀.₉₇₅,ₙ₋₁ · s/√n (Student's t; e.g. Montgomery & Runger, *Applied
//! Statistics and Probability for Engineers*, 6th ed., §8.2). A difference
//! between two environments run with the same seeds is taken per seed
//! (a paired design: the seed's own variation cancels in part) and its
//! interval is the t interval of the n differences (§10.4).

use serde::Serialize;

/// Name of the interval method, as the reports print it.
pub const METHOD: &str = "Student's t, 95 %, paired over the shared seeds for differences";

/// Two-sided 95 % quantile t₀.₉₇₅,ν of Student's t distribution for
/// ν = 1 … 30 degrees of freedom (standard tables, e.g. Montgomery & Runger,
/// Table V).
const T_975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// t₀.₉₇₅,ν for ν ≥ 1 degrees of freedom: the table up to 30, beyond it
/// linear in 1/ν between the tabled 30 (2.042), 60 (2.000), 120 (1.980)
/// and ∞ (1.960) (error below 0.002).
pub fn t_975(dof: usize) -> f64 {
    match dof {
        0 => f64::NAN,
        1..=30 => T_975[dof - 1],
        _ => {
            let x = 1.0 / dof as f64;
            let knots = [
                (1.0 / 30.0, 2.042),
                (1.0 / 60.0, 2.000),
                (1.0 / 120.0, 1.980),
                (0.0, 1.960),
            ];
            for w in knots.windows(2) {
                let ((x0, y0), (x1, y1)) = (w[0], w[1]);
                if x <= x0 && x >= x1 {
                    return y1 + (y0 - y1) * (x - x1) / (x0 - x1);
                }
            }
            1.960
        }
    }
}

/// A mean over replicates with its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// Mean of the finite values.
    pub mean: f64,
    /// Lower end of the 95 % interval (NaN with fewer than 2 values).
    pub low: f64,
    /// Upper end of the 95 % interval (NaN with fewer than 2 values).
    pub high: f64,
    /// Sample standard deviation of the values (n − 1; NaN below 2).
    pub sd: f64,
    /// Number of finite values the estimate is of.
    pub n: usize,
}

impl Estimate {
    /// Mean, interval and spread of the finite entries of `values` (NaN —
    /// a failed run, a figure that does not apply — are left out and
    /// lower `n`).
    pub fn of(values: &[f64]) -> Estimate {
        let xs: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        let n = xs.len();
        if n == 0 {
            return Estimate {
                mean: f64::NAN,
                low: f64::NAN,
                high: f64::NAN,
                sd: f64::NAN,
                n,
            };
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        if n < 2 {
            return Estimate {
                mean,
                low: f64::NAN,
                high: f64::NAN,
                sd: f64::NAN,
                n,
            };
        }
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let sd = var.sqrt();
        let half = t_975(n - 1) * sd / (n as f64).sqrt();
        Estimate {
            mean,
            low: mean - half,
            high: mean + half,
            sd,
            n,
        }
    }

    /// The paired difference b − a per index (seed), as an estimate; a pair
    /// with a NaN on either side is left out.
    pub fn paired(a: &[f64], b: &[f64]) -> Estimate {
        let d: Vec<f64> = a.iter().zip(b).map(|(a, b)| b - a).collect();
        Estimate::of(&d)
    }

    /// Half-width of the interval.
    pub fn half_width(&self) -> f64 {
        0.5 * (self.high - self.low)
    }

    /// Whether the interval exists and excludes zero.
    pub fn excludes_zero(&self) -> bool {
        self.low.is_finite() && self.high.is_finite() && (self.low > 0.0 || self.high < 0.0)
    }

    /// `mean [low, high]` with `fmt` for each number; the mean alone when
    /// there is no interval.
    pub fn text(&self, fmt: impl Fn(f64) -> String) -> String {
        if self.low.is_finite() {
            format!("{} [{}, {}]", fmt(self.mean), fmt(self.low), fmt(self.high))
        } else {
            format!("{} (no interval: n = {})", fmt(self.mean), self.n)
        }
    }
}

/// Why a gap or an effect is not resolved; `None` when it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Unresolved {
    /// Fewer than two seeds gave a value: no interval.
    NoInterval,
    /// The 95 % interval contains zero.
    IntervalContainsZero,
    /// The mean gap is smaller than the noise floor (the spread of single
    /// ideal runs between seeds).
    BelowNoiseFloor,
}

impl Unresolved {
    /// In words, for the reports.
    pub fn words(self) -> &'static str {
        match self {
            Unresolved::NoInterval => "fewer than two seeds gave a value, so there is no interval",
            Unresolved::IntervalContainsZero => "its 95 % interval contains zero",
            Unresolved::BelowNoiseFloor => {
                "it is smaller than the noise floor (the spread between ideal runs of different seeds)"
            }
        }
    }
}

/// Whether a gap (rig − ideal) is resolved: its interval excludes zero and
/// its mean is at least the noise floor `floor` (NaN floor: not compared).
pub fn gap_resolution(gap: &Estimate, floor: f64) -> Option<Unresolved> {
    effect_resolution(gap).or_else(|| {
        (floor.is_finite() && gap.mean.abs() < floor).then_some(Unresolved::BelowNoiseFloor)
    })
}

/// Whether an ablation's effect is resolved: its interval excludes zero.
pub fn effect_resolution(effect: &Estimate) -> Option<Unresolved> {
    if !effect.low.is_finite() {
        Some(Unresolved::NoInterval)
    } else if !effect.excludes_zero() {
        Some(Unresolved::IntervalContainsZero)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_the_tables_and_fall_to_the_normal() {
        assert_eq!(t_975(1), 12.706);
        assert_eq!(t_975(7), 2.365);
        assert_eq!(t_975(30), 2.042);
        assert!((t_975(60) - 2.000).abs() < 1e-12);
        assert!((t_975(120) - 1.980).abs() < 1e-12);
        assert!((t_975(40) - 2.021).abs() < 0.002, "{}", t_975(40)); // table: 2.021
        assert!((t_975(100_000) - 1.960).abs() < 1e-3);
        assert!(t_975(0).is_nan());
        for dof in 1..200 {
            assert!(t_975(dof + 1) <= t_975(dof), "not falling at {dof}");
        }
    }

    #[test]
    fn the_interval_of_a_known_sample_is_the_textbook_one() {
        // 1..=8: mean 4.5, s = √6 = 2.449, t₀.₉₇₅,₇ = 2.365, half-width 2.048
        let e = Estimate::of(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        assert_eq!(e.mean, 4.5);
        assert!((e.sd - 6f64.sqrt()).abs() < 1e-12);
        assert!((e.half_width() - 2.365 * 6f64.sqrt() / 8f64.sqrt()).abs() < 1e-12);
        assert!(e.excludes_zero());
        // NaN left out
        let f = Estimate::of(&[1.0, f64::NAN, 3.0]);
        assert_eq!((f.n, f.mean), (2, 2.0));
        let one = Estimate::of(&[3.0]);
        assert!(one.low.is_nan());
        assert_eq!(effect_resolution(&one), Some(Unresolved::NoInterval));
    }

    #[test]
    fn pairing_cancels_what_the_seeds_share() {
        // seeds spread a lot, the difference is a constant 0.1
        let a = [1.0, 5.0, -3.0, 8.0, 2.0];
        let b: Vec<f64> = a.iter().map(|x| x + 0.1).collect();
        let d = Estimate::paired(&a, &b);
        assert!((d.mean - 0.1).abs() < 1e-12 && d.sd < 1e-12);
        assert_eq!(effect_resolution(&d), None);
        // the unpaired intervals would overlap widely
        assert!(Estimate::of(&a).high > Estimate::of(&b).low);
    }

    #[test]
    fn a_gap_inside_the_noise_floor_or_with_zero_in_its_interval_is_unresolved() {
        let gap = Estimate::of(&[0.9, 1.0, 1.1, 1.0]);
        assert_eq!(gap_resolution(&gap, 0.5), None);
        assert_eq!(gap_resolution(&gap, 2.0), Some(Unresolved::BelowNoiseFloor));
        let zero = Estimate::of(&[-1.0, 1.0, -0.5, 0.6]);
        assert_eq!(
            gap_resolution(&zero, 0.0),
            Some(Unresolved::IntervalContainsZero)
        );
    }

    /// The interval narrows as 1/√n: drawing from one fixed sequence of
    /// spread values, 4× the samples give about half the width.
    #[test]
    fn the_interval_narrows_as_one_over_root_n() {
        // uniform on [−1, 1) from a 64-bit LCG (Knuth's MMIX constants)
        let mut state: u64 = 9;
        let xs: Vec<f64> = (0..4000)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect();
        let width = |n: usize| {
            let w: f64 = xs
                .chunks(n)
                .take(50)
                .map(|c| Estimate::of(c).half_width())
                .sum();
            w / 50.0
        };
        let ratio = width(8) / width(32);
        // √4 = 2, and t₀.₉₇₅,₇ / t₀.₉₇₅,₃₁ = 1.16 on top
        assert!((ratio / (2.0 * 2.365 / 2.040) - 1.0).abs() < 0.1, "{ratio}");
    }
}
