//! Replicate statistics: mean, sample standard deviation and the 95 %
//! Student-t interval of the mean over a candidate's seeds.

use serde::Serialize;

/// Two-sided 95 % Student-t quantiles t₀.₉₇₅(ν) for ν = 1..=30 degrees of
/// freedom (NIST/SEMATECH e-Handbook of Statistical Methods, table 1.3.6.7.2);
/// above 30 the normal 1.96 is used (within 2 % of t at ν = 30… ∞ it is
/// 2.042 → 1.960).
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// t₀.₉₇₅(ν); NaN for ν = 0.
pub fn t975(dof: usize) -> f64 {
    match dof {
        0 => f64::NAN,
        1..=30 => T975[dof - 1],
        _ => 1.96,
    }
}

/// A quantity over the replicates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Replicates with a finite value.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// Their sample standard deviation (n − 1); NaN for n < 2.
    pub std: f64,
    /// Half-width of the 95 % t-interval of the mean; NaN for n < 2.
    pub ci95_half: f64,
}

impl Stats {
    /// The statistics of the finite `values`.
    pub fn of(values: &[f64]) -> Stats {
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let n = finite.len();
        if n == 0 {
            return Stats {
                n,
                mean: f64::NAN,
                std: f64::NAN,
                ci95_half: f64::NAN,
            };
        }
        let mean = finite.iter().sum::<f64>() / n as f64;
        let (std, ci95_half) = if n < 2 {
            (f64::NAN, f64::NAN)
        } else {
            let var = finite.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            let std = var.sqrt();
            (std, t975(n - 1) * std / (n as f64).sqrt())
        };
        Stats {
            n,
            mean,
            std,
            ci95_half,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interval_of_a_known_sample() {
        // 1, 2, 3: mean 2, s = 1, half-width t(2) · 1 / √3 = 4.303 / 1.732.
        let s = Stats::of(&[1.0, 2.0, 3.0, f64::NAN]);
        assert_eq!(s.n, 3);
        assert!((s.mean - 2.0).abs() < 1e-12);
        assert!((s.std - 1.0).abs() < 1e-12);
        assert!((s.ci95_half - 4.303 / 3f64.sqrt()).abs() < 1e-9);
        assert!(Stats::of(&[5.0]).ci95_half.is_nan());
        assert_eq!(t975(100), 1.96);
    }
}
