//! The gait scheduler: a periodic phase φ ∈ [0, 1) shared by all legs, each leg
//! with a phase offset; a leg is in stance while its local phase
//! ψ = (φ − offset) mod 1 is below the duty factor β, and swings for the rest,
//! with swing progress s = (ψ − β)/(1 − β) ∈ [0, 1).
//!
//! Also the swing-foot height profile and the horizontal blend, both with zero
//! velocity at lift-off and touch-down.

/// Contact phase of one leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LegPhase {
    /// On the ground; `progress` ∈ [0, 1) through the stance.
    Stance {
        /// Stance progress (-).
        progress: f64,
    },
    /// In the air; `progress` ∈ [0, 1) through the swing.
    Swing {
        /// Swing progress (-).
        progress: f64,
    },
}

/// A periodic gait.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitSchedule {
    /// Gait period (s), > 0.
    pub period_s: f64,
    /// Duty factor β: stance share of the period (-), (0, 1).
    pub duty: f64,
    /// Phase offset of each leg (-), [0, 1).
    pub offsets: Vec<f64>,
    /// Current phase φ (-), [0, 1).
    pub phase: f64,
}

impl GaitSchedule {
    /// Advance the phase by `dt_s` (s).
    pub fn advance(&mut self, dt_s: f64) {
        self.phase = (self.phase + dt_s / self.period_s).rem_euclid(1.0);
    }

    /// Contact phase of leg `leg` at phase `phase`.
    pub fn leg_phase_at(&self, leg: usize, phase: f64) -> LegPhase {
        let psi = (phase - self.offsets[leg]).rem_euclid(1.0);
        if psi < self.duty {
            LegPhase::Stance {
                progress: psi / self.duty,
            }
        } else {
            LegPhase::Swing {
                progress: (psi - self.duty) / (1.0 - self.duty),
            }
        }
    }

    /// Contact phase of leg `leg` now.
    pub fn leg_phase(&self, leg: usize) -> LegPhase {
        self.leg_phase_at(leg, self.phase)
    }

    /// Stance duration (s).
    pub fn stance_s(&self) -> f64 {
        self.duty * self.period_s
    }

    /// Swing duration (s).
    pub fn swing_s(&self) -> f64 {
        (1.0 - self.duty) * self.period_s
    }

    /// Whether every leg is in stance now.
    pub fn all_in_stance(&self) -> bool {
        (0..self.offsets.len()).all(|l| matches!(self.leg_phase(l), LegPhase::Stance { .. }))
    }
}

/// Swing height profile h(s) = 16 s² (1 − s)²: 0 at s = 0 and 1 with zero slope, 1 at s = 1/2.
pub fn swing_height_profile(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    16.0 * s * s * (1.0 - s) * (1.0 - s)
}

/// Horizontal blend b(s) = 3 s² − 2 s³ (smoothstep): 0 → 1 with zero slope at both ends.
pub fn swing_blend(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// Second derivative of [`swing_height_profile`] in s: 32 (1 − 6 s + 6 s²).
pub fn swing_height_acceleration(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    32.0 * (1.0 - 6.0 * s + 6.0 * s * s)
}

/// Second derivative of [`swing_blend`] in s: 6 − 12 s.
pub fn swing_blend_acceleration(s: f64) -> f64 {
    6.0 - 12.0 * s.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trot_pairs_alternate_and_duty_sets_the_stance_share() {
        let mut g = GaitSchedule {
            period_s: 0.5,
            duty: 0.6,
            offsets: vec![0.0, 0.5, 0.5, 0.0],
            phase: 0.0,
        };
        let n = 1000;
        let mut stance = [0usize; 4];
        let mut all = 0;
        for _ in 0..n {
            for (l, c) in stance.iter_mut().enumerate() {
                if matches!(g.leg_phase(l), LegPhase::Stance { .. }) {
                    *c += 1;
                }
            }
            if g.all_in_stance() {
                all += 1;
            }
            g.advance(0.5 / n as f64);
        }
        for c in stance {
            assert!((c as f64 / n as f64 - 0.6).abs() < 2e-3);
        }
        // 4-foot support twice per cycle, each (β − 1/2) of the period
        assert!((all as f64 / n as f64 - 0.2).abs() < 3e-3, "{all}");
        assert_eq!(g.leg_phase_at(0, 0.3), g.leg_phase_at(3, 0.3));
        assert!(matches!(g.leg_phase_at(1, 0.3), LegPhase::Swing { .. }));
        assert!(
            (swing_height_profile(0.5) - 1.0).abs() < 1e-12 && swing_height_profile(0.0) == 0.0
        );
        assert!((swing_blend(0.5) - 0.5).abs() < 1e-12 && swing_blend(1.0) == 1.0);
        // second derivatives against central differences
        let h = 1e-4;
        for s in [0.2, 0.5, 0.7] {
            let fd = |f: fn(f64) -> f64| (f(s + h) - 2.0 * f(s) + f(s - h)) / (h * h);
            assert!((fd(swing_height_profile) - swing_height_acceleration(s)).abs() < 1e-5);
            assert!((fd(swing_blend) - swing_blend_acceleration(s)).abs() < 1e-5);
        }
    }
}
