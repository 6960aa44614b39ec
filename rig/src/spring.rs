//! Constant-force spring pack: several coils in parallel pulling on one rope.
//!
//! The spring's coordinate is its extension `x` (m) along the rope path, 0 when
//! the strip is fully wound. The pack pulls on the rope with
//! `F_pull(x, v) = F_static(x) + F_friction(v) + F_stop(x, v)`, see
//! [`static_force_n`], [`friction_force_n`] and [`end_stop_force_n`], and
//! carries an effective moving mass along the rope (the rotating coils and
//! drums). Sources of defaults: `shared/reference/rig-facts.md`; see
//! `docs/rig-models.md`.

use crate::error::{RigError, check_positive, check_range};
use serde::{Deserialize, Serialize};

/// Parameters of the constant-force spring pack.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpringParams {
    /// Number of coils in parallel. Default 2 (paper). Range 1 to 16.
    pub coil_count: u32,
    /// Measured total force of the pack at the start extension, N.
    /// Default 117.2 N (paper, robot weighed on a scale). Range (0, 5000].
    /// Ignored when `nominal_force_per_coil_n` is set.
    pub total_force_n: f64,
    /// Optional catalogue force of one coil, N; when set, the pack's rated force
    /// is `coil_count × nominal_force_per_coil_n` instead of `total_force_n`.
    /// Default unset. Range (0, 2500].
    pub nominal_force_per_coil_n: Option<f64>,
    /// Outer diameter of a coil, m. Default 0.05 m (*estimate*: a ~60 N stock
    /// coil). Range (0, 0.5]. Sets the initial ramp length.
    pub coil_diameter_m: f64,
    /// Extension over which the force ramps up to its rated value, as a
    /// multiple of `coil_diameter_m`. Default 1.25 (springipedia, Lee Spring).
    /// Range 0 to 5 (0: no ramp).
    pub ramp_diameters: f64,
    /// Extension of the spring when the attachment is at its start position, m;
    /// the rated force is the force at this extension. Default 0.6 m
    /// (*estimate*). Range: at least the ramp length, below `max_extension_m`.
    pub start_extension_m: f64,
    /// Linear trend of the static force over the stroke, as a fraction of the
    /// rated force per metre of extension from `start_extension_m`.
    /// Default 0.02 per m (*estimate*: "a few per cent" over the stroke).
    /// Range -0.5 to 0.5. Switch: `switches.spring_trend`.
    pub trend_fraction_per_m: f64,
    /// Half-width of the direction-dependent friction (hysteresis) band of the
    /// whole pack, N: extending pulls `+friction_n`, retracting `-friction_n`.
    /// Default 1.0 N (*estimate*; no published figure). Range 0 to 100.
    /// Switch: `switches.spring_hysteresis`.
    pub friction_n: f64,
    /// Speed scale of the smooth friction law `tanh(v / v_s)`, m/s: below it
    /// the band fades to zero so that the model does not chatter at rest.
    /// Default 0.005 m/s (*assumption*). Range (0, 1].
    pub friction_smoothing_mps: f64,
    /// Effective mass of the rotating coils and drums along the rope, kg
    /// (whole pack). Default 1.2 kg (*estimate*: 1.2 of the paper's ~1.5 kg
    /// parasitic mass; the rest is attachment hardware, `rope.attachment_mass_kg`).
    /// Range 0 to 50. Switch: `switches.parasitic_mass`.
    pub effective_mass_kg: f64,
    /// Maximum extension before the strip reaches its end stop, m.
    /// Default 1.5 m (*estimate*: springs stay enclosed in the extrusion).
    /// Range (0, 20].
    pub max_extension_m: f64,
    /// Stiffness of the end stops at 0 and `max_extension_m`, N/m.
    /// Default 1e5 N/m (*assumption*). Range (0, 1e8].
    pub end_stop_stiffness_n_per_m: f64,
    /// Damping of the end stops, N·s/m. Default 200 N·s/m (*assumption*).
    /// Range 0 to 1e6.
    pub end_stop_damping_ns_per_m: f64,
    /// Where `total_force_n` (or the catalogue force) is measured. Default
    /// `attachment`: at the robot's attachment with the attachment hardware
    /// hanging, as a scale under the robot reads it (paper: "measured on a
    /// scale"), so the hardware's weight is already in the figure and the
    /// coupled simulation, which adds the hardware as mass, raises the pack's
    /// force by its weight to keep the net pull as measured. `spring`: the
    /// force of the pack itself (a catalogue rating), the hardware's weight
    /// coming off it.
    pub measured_at: ForceReference,
}

/// Where a spring pack's force figure is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceReference {
    /// At the robot's attachment with the hardware hanging (a scale reading):
    /// net upward pull on the robot without the hardware.
    #[default]
    Attachment,
    /// At the spring: the pack's own pull on the rope.
    Spring,
}

impl Default for SpringParams {
    fn default() -> Self {
        Self {
            coil_count: 2,
            total_force_n: 117.2,
            nominal_force_per_coil_n: None,
            coil_diameter_m: 0.05,
            ramp_diameters: 1.25,
            start_extension_m: 0.6,
            trend_fraction_per_m: 0.02,
            friction_n: 1.0,
            friction_smoothing_mps: 0.005,
            effective_mass_kg: 1.2,
            max_extension_m: 1.5,
            end_stop_stiffness_n_per_m: 1.0e5,
            end_stop_damping_ns_per_m: 200.0,
            measured_at: ForceReference::Attachment,
        }
    }
}

impl SpringParams {
    /// The same spring pack with its measured total force set to `force_n`
    /// (and no per-coil nominal force). The coupled simulation uses it when
    /// `switches.spring_shortfall` is off, to set the force to the required offload.
    pub fn with_total_force_n(&self, force_n: f64) -> Self {
        Self {
            total_force_n: force_n,
            nominal_force_per_coil_n: None,
            ..self.clone()
        }
    }

    /// Rated total force of the pack at `start_extension_m`, N.
    pub fn rated_total_force_n(&self) -> f64 {
        match self.nominal_force_per_coil_n {
            Some(per_coil_n) => per_coil_n * f64::from(self.coil_count),
            None => self.total_force_n,
        }
    }

    /// Extension at which the ramp reaches the rated force, m.
    pub fn ramp_length_m(&self) -> f64 {
        self.ramp_diameters * self.coil_diameter_m
    }

    /// Check every field's range and their consistency.
    pub fn validate(&self) -> Result<(), RigError> {
        check_range("spring.coil_count", f64::from(self.coil_count), 1.0, 16.0)?;
        check_positive("spring.total_force_n", self.total_force_n, 5000.0)?;
        if let Some(per_coil_n) = self.nominal_force_per_coil_n {
            check_positive("spring.nominal_force_per_coil_n", per_coil_n, 2500.0)?;
        }
        check_positive("spring.coil_diameter_m", self.coil_diameter_m, 0.5)?;
        check_range("spring.ramp_diameters", self.ramp_diameters, 0.0, 5.0)?;
        check_positive("spring.max_extension_m", self.max_extension_m, 20.0)?;
        check_range(
            "spring.start_extension_m",
            self.start_extension_m,
            self.ramp_length_m(),
            self.max_extension_m,
        )?;
        if self.start_extension_m >= self.max_extension_m {
            return Err(RigError::Inconsistent {
                field: "spring.start_extension_m".into(),
                reason: format!(
                    "{} m must be below spring.max_extension_m = {} m",
                    self.start_extension_m, self.max_extension_m
                ),
            });
        }
        check_range(
            "spring.trend_fraction_per_m",
            self.trend_fraction_per_m,
            -0.5,
            0.5,
        )?;
        // The trended force must stay positive over the whole stroke.
        for x_m in [0.0, self.max_extension_m] {
            let factor = 1.0 + self.trend_fraction_per_m * (x_m - self.start_extension_m);
            if factor <= 0.0 {
                return Err(RigError::Inconsistent {
                    field: "spring.trend_fraction_per_m".into(),
                    reason: format!(
                        "{} per m makes the force non-positive at extension {x_m} m",
                        self.trend_fraction_per_m
                    ),
                });
            }
        }
        check_range("spring.friction_n", self.friction_n, 0.0, 100.0)?;
        check_positive(
            "spring.friction_smoothing_mps",
            self.friction_smoothing_mps,
            1.0,
        )?;
        check_range(
            "spring.effective_mass_kg",
            self.effective_mass_kg,
            0.0,
            50.0,
        )?;
        check_positive(
            "spring.end_stop_stiffness_n_per_m",
            self.end_stop_stiffness_n_per_m,
            1.0e8,
        )?;
        check_range(
            "spring.end_stop_damping_ns_per_m",
            self.end_stop_damping_ns_per_m,
            0.0,
            1.0e6,
        )?;
        Ok(())
    }
}

/// Which end stop of the spring's stroke.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndStopSide {
    /// Fully retracted: the strip is wound up (extension 0).
    Retracted,
    /// Fully extended: `max_extension_m` reached.
    Extended,
}

/// State of the spring pack: its extension along the rope and its rate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SpringState {
    /// Extension of the spring along the rope path, m (0 = fully wound).
    pub extension_m: f64,
    /// Rate of extension, m/s (positive = paying rope out towards the robot).
    pub velocity_mps: f64,
}

/// Static (rate-independent) pull of the pack at extension `x_m`, N:
///
/// `F_static(x) = F_rated · ramp(x) · (1 + k_trend · (x − x_start))`, with
/// `ramp(x) = 1 − (1 − x/x_r)²` for `0 ≤ x < x_r` (C¹ at `x_r`), 1 beyond, and
/// 0 for `x ≤ 0`; `x_r = ramp_diameters · coil_diameter_m`.
///
/// Sources: rated force 117.2 N (paper), ramp to ≈1.25 × coil diameter
/// (springipedia, Lee Spring), the trend is an *estimate* (rig-facts).
/// The quadratic ramp shape is an *assumption*. Pass `trend_fraction_per_m = 0`
/// to switch the trend off.
pub fn static_force_n(
    rated_force_n: f64,
    ramp_length_m: f64,
    start_extension_m: f64,
    trend_fraction_per_m: f64,
    x_m: f64,
) -> f64 {
    let ramp = if x_m <= 0.0 {
        0.0
    } else if x_m < ramp_length_m {
        let s = 1.0 - x_m / ramp_length_m;
        1.0 - s * s
    } else {
        1.0
    };
    rated_force_n * ramp * (1.0 + trend_fraction_per_m * (x_m - start_extension_m))
}

/// Slope `dF_static/dx` of [`static_force_n`], N/m (for implicit integration).
pub fn static_force_slope_n_per_m(
    rated_force_n: f64,
    ramp_length_m: f64,
    start_extension_m: f64,
    trend_fraction_per_m: f64,
    x_m: f64,
) -> f64 {
    let trend = 1.0 + trend_fraction_per_m * (x_m - start_extension_m);
    if x_m <= 0.0 {
        0.0
    } else if x_m < ramp_length_m {
        let s = 1.0 - x_m / ramp_length_m;
        rated_force_n * (2.0 * s / ramp_length_m * trend + (1.0 - s * s) * trend_fraction_per_m)
    } else {
        rated_force_n * trend_fraction_per_m
    }
}

/// Smooth direction-dependent friction of the pack, N, added to the pull:
///
/// `F_friction(v) = F_band · tanh(v / v_s)`.
///
/// Extending (`v > 0`, rope paying out) the pack pulls harder, retracting it
/// pulls less: the force seen by the robot depends on the direction of motion.
/// The band `F_band` is an *estimate* (rig-facts: no published figure); the
/// `tanh` smoothing with speed scale `v_s` is an *assumption* that keeps the
/// law continuous at rest (no chatter). Its power `F_friction · v ≥ 0` is
/// always dissipated.
pub fn friction_force_n(band_n: f64, smoothing_mps: f64, v_mps: f64) -> f64 {
    band_n * (v_mps / smoothing_mps).tanh()
}

/// Slope `dF_friction/dv` of [`friction_force_n`], N·s/m.
pub fn friction_force_slope_ns_per_m(band_n: f64, smoothing_mps: f64, v_mps: f64) -> f64 {
    let c = (v_mps / smoothing_mps).cosh();
    band_n / (smoothing_mps * c * c)
}

/// End-stop force added to the pull, N, and which stop is engaged:
///
/// beyond `x_max`: `F = k (x − x_max) + c v` (pulls back, never pushes out);
/// below 0: `F = k x + c v` (pushes out, never pulls in). Zero in between.
/// Stiffness and damping are *assumptions*. Engagement must be reported by the
/// caller; the stop is never a silent clamp of the coordinate.
pub fn end_stop_force_n(
    max_extension_m: f64,
    stiffness_n_per_m: f64,
    damping_ns_per_m: f64,
    x_m: f64,
    v_mps: f64,
) -> (f64, Option<EndStopSide>) {
    if x_m > max_extension_m {
        let f = stiffness_n_per_m * (x_m - max_extension_m) + damping_ns_per_m * v_mps;
        (f.max(0.0), Some(EndStopSide::Extended))
    } else if x_m < 0.0 {
        let f = stiffness_n_per_m * x_m + damping_ns_per_m * v_mps;
        (f.min(0.0), Some(EndStopSide::Retracted))
    } else {
        (0.0, None)
    }
}

/// The pack's force law with its parameters and switches resolved once.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringLaw {
    /// Rated total force at the start extension, N.
    pub rated_force_n: f64,
    /// Ramp length, m.
    pub ramp_length_m: f64,
    /// Start extension, m.
    pub start_extension_m: f64,
    /// Trend (0 when switched off), 1/m.
    pub trend_fraction_per_m: f64,
    /// Friction band half-width (0 when switched off), N.
    pub friction_n: f64,
    /// Friction smoothing speed, m/s.
    pub friction_smoothing_mps: f64,
    /// Maximum extension, m.
    pub max_extension_m: f64,
    /// End-stop stiffness, N/m.
    pub end_stop_stiffness_n_per_m: f64,
    /// End-stop damping, N·s/m.
    pub end_stop_damping_ns_per_m: f64,
}

impl SpringLaw {
    /// Resolve the law from validated parameters and the two spring switches.
    pub fn new(params: &SpringParams, trend_on: bool, hysteresis_on: bool) -> Self {
        Self {
            rated_force_n: params.rated_total_force_n(),
            ramp_length_m: params.ramp_length_m(),
            start_extension_m: params.start_extension_m,
            trend_fraction_per_m: if trend_on {
                params.trend_fraction_per_m
            } else {
                0.0
            },
            friction_n: if hysteresis_on {
                params.friction_n
            } else {
                0.0
            },
            friction_smoothing_mps: params.friction_smoothing_mps,
            max_extension_m: params.max_extension_m,
            end_stop_stiffness_n_per_m: params.end_stop_stiffness_n_per_m,
            end_stop_damping_ns_per_m: params.end_stop_damping_ns_per_m,
        }
    }

    /// Total pull on the rope `F_static + F_friction + F_stop`, N, its slopes
    /// `(dF/dx, dF/dv)` and the engaged end stop.
    pub fn pull(&self, x_m: f64, v_mps: f64) -> (f64, f64, f64, Option<EndStopSide>) {
        let f_static = static_force_n(
            self.rated_force_n,
            self.ramp_length_m,
            self.start_extension_m,
            self.trend_fraction_per_m,
            x_m,
        );
        let df_dx = static_force_slope_n_per_m(
            self.rated_force_n,
            self.ramp_length_m,
            self.start_extension_m,
            self.trend_fraction_per_m,
            x_m,
        );
        let f_fric = friction_force_n(self.friction_n, self.friction_smoothing_mps, v_mps);
        let df_dv =
            friction_force_slope_ns_per_m(self.friction_n, self.friction_smoothing_mps, v_mps);
        let (f_stop, side) = end_stop_force_n(
            self.max_extension_m,
            self.end_stop_stiffness_n_per_m,
            self.end_stop_damping_ns_per_m,
            x_m,
            v_mps,
        );
        let (ds_dx, ds_dv) = if side.is_some() && f_stop != 0.0 {
            (
                self.end_stop_stiffness_n_per_m,
                self.end_stop_damping_ns_per_m,
            )
        } else {
            (0.0, 0.0)
        };
        (
            f_static + f_fric + f_stop,
            df_dx + ds_dx,
            df_dv + ds_dv,
            side,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn law(hysteresis_on: bool) -> SpringLaw {
        SpringLaw::new(&SpringParams::default(), true, hysteresis_on)
    }

    /// Net work done on the spring over one sinusoidal extension cycle, J.
    fn cycle_work_j(law: &SpringLaw, amplitude_m: f64, period_s: f64) -> (f64, f64) {
        let n = 20_000;
        let dt_s = period_s / f64::from(n);
        let omega = std::f64::consts::TAU / period_s;
        let (mut work_j, mut work_in_j) = (0.0, 0.0);
        for i in 0..n {
            let t_s = (f64::from(i) + 0.5) * dt_s;
            let x_m = law.start_extension_m + amplitude_m * (omega * t_s).sin();
            let v_mps = amplitude_m * omega * (omega * t_s).cos();
            // The rope does work F·v on the spring while pulling it out.
            let power_w = law.pull(x_m, v_mps).0 * v_mps;
            work_j += power_w * dt_s;
            if power_w > 0.0 {
                work_in_j += power_w * dt_s;
            }
        }
        (work_j, work_in_j)
    }

    #[test]
    fn rated_force_at_start_extension_and_ramp_from_zero() {
        let l = law(false);
        assert_relative_eq!(l.pull(l.start_extension_m, 0.0).0, 117.2, epsilon = 1e-12);
        assert_eq!(l.pull(0.0, 0.0).0, 0.0);
        let half = l.pull(0.5 * l.ramp_length_m, 0.0).0;
        assert_relative_eq!(half / 117.2, 0.75, epsilon = 0.01);
        // Trend: +2 % per metre beyond the start extension.
        let f_end = l.pull(l.start_extension_m + 0.5, 0.0).0;
        assert_relative_eq!(f_end, 117.2 * 1.01, epsilon = 1e-9);
    }

    #[test]
    fn per_coil_nominal_force_overrides_total() {
        let params = SpringParams {
            nominal_force_per_coil_n: Some(64.1),
            ..SpringParams::default()
        };
        assert_relative_eq!(params.rated_total_force_n(), 128.2, epsilon = 1e-12);
        let set = params.with_total_force_n(128.2);
        assert_eq!(set.nominal_force_per_coil_n, None);
        assert_relative_eq!(set.rated_total_force_n(), 128.2);
    }

    #[test]
    fn frictionless_spring_returns_the_work_done_on_it() {
        let (work_j, work_in_j) = cycle_work_j(&law(false), 0.2, 2.0);
        assert!(work_in_j > 10.0, "work put in {work_in_j} J");
        assert!(work_j.abs() < 1e-6 * work_in_j, "net work {work_j} J");
    }

    #[test]
    fn friction_only_dissipates() {
        let (work_j, _) = cycle_work_j(&law(true), 0.2, 2.0);
        // Band 1 N over a path of 4 × 0.2 m: almost 0.8 J dissipated.
        assert!(work_j > 0.0, "friction returned energy: {work_j} J");
        assert_relative_eq!(work_j, 0.8, epsilon = 0.05);
        // And its power is never negative at any speed.
        for v_mps in [-1.0, -0.01, -1e-4, 0.0, 1e-4, 0.01, 1.0] {
            assert!(friction_force_n(1.0, 0.005, v_mps) * v_mps >= 0.0);
        }
    }

    #[test]
    fn direction_dependent_and_smooth_at_rest() {
        let l = law(true);
        let x = l.start_extension_m;
        let out = l.pull(x, 0.1).0;
        let back = l.pull(x, -0.1).0;
        assert_relative_eq!(out - back, 2.0, epsilon = 1e-6);
        // Continuous through zero speed: no jump of the band at v = 0.
        let jump = l.pull(x, 1e-7).0 - l.pull(x, -1e-7).0;
        assert!(jump.abs() < 1e-4, "jump {jump} N");
    }

    #[test]
    fn end_stop_is_reported_and_resists() {
        let l = law(false);
        let and_side = |x_m: f64| {
            let (f, _, _, side) = l.pull(x_m, 0.0);
            (f, side)
        };
        let (f_in, side_in) = and_side(l.max_extension_m - 0.01);
        assert_eq!(side_in, None);
        let (f_out, side_out) = and_side(l.max_extension_m + 0.01);
        assert_eq!(side_out, Some(EndStopSide::Extended));
        assert!(
            f_out > f_in + 900.0,
            "stop adds k·δ = 1000 N: {f_out} vs {f_in}"
        );
        let (_, side_neg) = and_side(-0.01);
        assert_eq!(side_neg, Some(EndStopSide::Retracted));
    }
}
