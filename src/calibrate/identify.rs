//! Identify the spring pack and guide from scale readings of the robot
//! hanging on the rig.
//!
//! # Measurement model
//!
//! The robot stands on a scale under the rope and is moved slowly up and down
//! through the stroke. Reading `i` is taken at attachment height `hᵢ`, while
//! moving in direction `sᵢ` (+1 down: the rope pays out and the springs
//! extend; −1 up), with the rope deflected `θᵢ` from the vertical at the guide
//! exit and a total wrap `φᵢ` (routing bends plus `θᵢ`). The scale reads
//!
//! ```text
//! Rᵢ = Wᵢ − Tᵢ cos θᵢ,
//! Tᵢ = (F₀ + k·Δxᵢ + sᵢ·b) · e^(sᵢ μ φᵢ),      Δxᵢ = h_ref − hᵢ,
//! ```
//!
//! with `Wᵢ` the robot's weight, `F₀` the pack's force at the reference height
//! (`rig.spring.total_force_n`), `k = F₀·τ` its trend per metre of extension
//! (`τ = rig.spring.trend_fraction_per_m`), `b` the half-width of the spring's
//! friction band (`rig.spring.friction_n`) and `μ` the capstan friction of the
//! routing and guide (`rig.guide.friction_coefficient`; Euler–Eytelwein, the
//! high-tension side is the side that pulls the rope through). This is the
//! rig crate's static law with the speed-smoothing saturated.
//!
//! # Fit
//!
//! `θ = [F₀, k, b, μ]` minimises `½‖T(θ) − yᵢ‖²`, `yᵢ = (Wᵢ − Rᵢ)/cos θᵢ`, by
//! Gauss–Newton: each step solves the convex QP (clarabel's form
//! `minimise ½δᵀPδ + qᵀδ s.t. Aδ + s = b, s ∈ K` with `P = JᵀJ`, `q = −Jᵀr`)
//! with the physical bounds `F₀ > 0`, `|k| ≤ 0.5 F₀`, `b ≥ 0`, `0 ≤ μ ≤ 1`
//! imposed on `θ + δ` as non-negative-cone rows. The model is linear in
//! `F₀, k, b` and nearly linear in `μ` (`μφ ≲ 0.3`), so a few steps converge.
//!
//! # Identifiability
//!
//! The band `b` enters as `sᵢ·e^(sμφ)·b`, friction as `≈ sᵢ φᵢ Tᵢ·μ`: with one
//! wrap angle and an almost constant tension the two columns are parallel and
//! only their sum — the direction-dependent half-band at the rope — can be
//! known. Likewise the trend needs several heights and the band needs both
//! directions. After the fit the Jacobian's columns are scaled to unit norm
//! and its singular values computed; a direction with normalised singular
//! value below [`CONFOUNDING_THRESHOLD`] (noise amplified more than 100×) is
//! reported as confounded, naming the parameters it mixes. The least
//! identifiable of them (priority μ, then b, then k) is held at zero and the
//! rest refitted, so no arbitrary split is returned. To separate band from
//! friction, take readings at several deflections (e.g. hold the gantry
//! 0, 0.2, 0.4 m off-centre at 1.9 m), both directions, over the stroke.

use super::qp::{QpProblem, QpStatus};
use nalgebra::DMatrix;
use serde::Serialize;
use std::fmt::Write as _;

/// A normalised singular value below this marks a confounded direction.
pub const CONFOUNDING_THRESHOLD: f64 = 1e-2;

/// Parameter names in fit order.
pub const PARAMETER_NAMES: [&str; 4] = [
    "force_n",
    "trend_n_per_m",
    "friction_band_n",
    "guide_friction",
];

/// Travel direction during a reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Robot moving up: rope reeling in, springs retracting.
    Up,
    /// Robot moving down: rope paying out, springs extending.
    Down,
}

impl Direction {
    /// +1 down, −1 up.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Down => 1.0,
            Direction::Up => -1.0,
        }
    }
}

/// One scale reading.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reading {
    /// Line in the CSV file (1-based, header is line 1), 0 if not from a file.
    pub line: u64,
    /// Attachment height, m.
    pub height_m: f64,
    /// Travel direction.
    pub direction: Direction,
    /// Scale reading, N.
    pub reading_n: f64,
    /// Robot weight on the scale without the rope, N.
    pub weight_n: f64,
    /// Total wrap angle of the rope (bends plus deflection), rad.
    pub wrap_angle_rad: f64,
    /// Deflection of the rope from the vertical at the guide exit, rad.
    pub deflection_rad: f64,
}

/// Options not carried by the CSV rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyOptions {
    /// Height at which the spring sits at `rig.spring.start_extension_m`, m;
    /// `None`: the mean height of the readings.
    pub reference_height_m: Option<f64>,
}

/// Bad measurement input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentifyError {
    /// The CSV could not be read or a field is wrong.
    #[error("line {line}: {message}")]
    Line {
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// The header lacks a required column.
    #[error(
        "line 1: missing column `{0}` (required: height_m, direction, reading_n; plus weight_n or --robot-weight-n)"
    )]
    MissingColumn(String),
    /// An option is out of its range.
    #[error("{name} = {value} is out of range; allowed range {allowed}")]
    Option {
        /// The option, e.g. `--reference-height-m`.
        name: String,
        /// The value given.
        value: f64,
        /// The allowed interval with its unit.
        allowed: String,
    },
    /// An iterative step of the fit did not converge.
    #[error("the fit did not converge: {0}")]
    NotConverged(String),
    /// Not enough rows for the fit.
    #[error(
        "only {rows} data rows (lines 2 to {last_line}); at least {needed} are needed to fit 4 parameters with residuals"
    )]
    TooFewRows {
        /// Rows read.
        rows: usize,
        /// Last line read.
        last_line: u64,
        /// Rows needed.
        needed: usize,
    },
}

/// Least number of readings accepted.
pub const MIN_READINGS: usize = 6;

/// Largest |height| accepted (readings and `--reference-height-m`), m: far
/// beyond any rig's stroke, small enough that the fit's numbers stay finite.
pub const MAX_ABS_HEIGHT_M: f64 = 100.0;
/// Largest |scale reading| and weight accepted, N (a 100 t robot).
pub const MAX_ABS_FORCE_N: f64 = 1e6;
/// Most iterations of the SVD behind the identifiability check.
pub const MAX_SVD_ITERATIONS: usize = 1000;

/// Check that `value` lies in [−`max_abs`, `max_abs`] (or (0, `max_abs`]
/// when `positive`); the message names the field, value, interval and unit.
fn check_range(value: f64, max_abs: f64, positive: bool, unit: &str) -> Result<f64, String> {
    let ok = value.is_finite()
        && value <= max_abs
        && if positive {
            value > 0.0
        } else {
            value >= -max_abs
        };
    if ok {
        Ok(value)
    } else if positive {
        Err(format!(
            "value {value} is out of range; allowed range (0, {max_abs}] {unit}"
        ))
    } else {
        Err(format!(
            "value {value} is out of range; allowed range [-{max_abs}, {max_abs}] {unit}"
        ))
    }
}

/// Check `--reference-height-m`: finite, within ±[`MAX_ABS_HEIGHT_M`].
pub fn check_reference_height(value: f64) -> Result<f64, IdentifyError> {
    check_range(value, MAX_ABS_HEIGHT_M, false, "m").map_err(|_| IdentifyError::Option {
        name: "--reference-height-m".into(),
        value,
        allowed: format!("[-{MAX_ABS_HEIGHT_M}, {MAX_ABS_HEIGHT_M}] m"),
    })
}

/// Parse readings from CSV text. Columns (header names, any order):
/// `height_m`, `direction` (`up`/`down`), `reading_n` are required;
/// `weight_n` is required unless `default_weight_n` is given; optional
/// `deflection_rad` (default 0) and `wrap_angle_rad` (default
/// `bend_wrap_rad + deflection_rad`).
pub fn parse_csv(
    text: &str,
    default_weight_n: Option<f64>,
    bend_wrap_rad: f64,
) -> Result<Vec<Reading>, IdentifyError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| IdentifyError::Line {
            line: 1,
            message: format!("cannot read header: {e}"),
        })?
        .clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let need = |name: &str| col(name).ok_or_else(|| IdentifyError::MissingColumn(name.into()));
    let (c_h, c_d, c_r) = (need("height_m")?, need("direction")?, need("reading_n")?);
    let c_w = col("weight_n");
    if c_w.is_none() && default_weight_n.is_none() {
        return Err(IdentifyError::MissingColumn("weight_n".into()));
    }
    let (c_defl, c_wrap) = (col("deflection_rad"), col("wrap_angle_rad"));
    let mut out = Vec::new();
    let mut last_line = 1;
    for rec in rdr.records() {
        let rec = rec.map_err(|e| IdentifyError::Line {
            line: e.position().map_or(last_line + 1, |p| p.line()),
            message: e.to_string(),
        })?;
        let line = rec.position().map_or(last_line + 1, |p| p.line());
        last_line = line;
        let num = |c: usize, name: &str| -> Result<f64, IdentifyError> {
            let s = rec.get(c).unwrap_or("");
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(IdentifyError::Line {
                    line,
                    message: format!("column `{name}`: `{s}` is not a finite number"),
                }),
            }
        };
        let ranged = |c: usize, name: &str, max_abs: f64, positive: bool, unit: &str| {
            let v = num(c, name)?;
            check_range(v, max_abs, positive, unit).map_err(|m| IdentifyError::Line {
                line,
                message: format!("column `{name}`: {m}"),
            })
        };
        let height_m = ranged(c_h, "height_m", MAX_ABS_HEIGHT_M, false, "m")?;
        let reading_n = ranged(c_r, "reading_n", MAX_ABS_FORCE_N, false, "N")?;
        let dir = rec.get(c_d).unwrap_or("");
        let direction = match dir.to_ascii_lowercase().as_str() {
            "up" => Direction::Up,
            "down" => Direction::Down,
            _ => {
                return Err(IdentifyError::Line {
                    line,
                    message: format!("column `direction`: `{dir}` must be `up` or `down`"),
                });
            }
        };
        let weight_n = match (c_w, default_weight_n) {
            (Some(c), _) => ranged(c, "weight_n", MAX_ABS_FORCE_N, true, "N")?,
            (_, Some(w)) => w,
            (None, None) => {
                return Err(IdentifyError::MissingColumn("weight_n".into()));
            }
        };
        if !(weight_n > 0.0 && weight_n <= MAX_ABS_FORCE_N) {
            return Err(IdentifyError::Line {
                line,
                message: format!(
                    "weight_n: value {weight_n} is out of range; allowed range (0, {MAX_ABS_FORCE_N}] N"
                ),
            });
        }
        let deflection_rad = match c_defl {
            Some(c) => num(c, "deflection_rad")?,
            None => 0.0,
        };
        if deflection_rad.abs() >= 1.0 {
            return Err(IdentifyError::Line {
                line,
                message: format!(
                    "column `deflection_rad`: value {deflection_rad} is out of range; \
                     allowed range (-1, 1) rad"
                ),
            });
        }
        let wrap_angle_rad = match c_wrap {
            Some(c) => num(c, "wrap_angle_rad")?,
            None => bend_wrap_rad + deflection_rad.abs(),
        };
        if !(0.0..=2.0 * std::f64::consts::TAU).contains(&wrap_angle_rad) {
            return Err(IdentifyError::Line {
                line,
                message: format!(
                    "column `wrap_angle_rad`: value {wrap_angle_rad} is out of range; \
                     allowed range [0, {:.6}] rad (4π)",
                    2.0 * std::f64::consts::TAU
                ),
            });
        }
        out.push(Reading {
            line,
            height_m,
            direction,
            reading_n,
            weight_n,
            wrap_angle_rad,
            deflection_rad,
        });
    }
    if out.len() < MIN_READINGS {
        return Err(IdentifyError::TooFewRows {
            rows: out.len(),
            last_line,
            needed: MIN_READINGS,
        });
    }
    Ok(out)
}

/// One parameter of the fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedParameter {
    /// Name (see [`PARAMETER_NAMES`]).
    pub name: String,
    /// Estimate; `None` when not identifiable from these readings.
    pub value: Option<f64>,
    /// One-sigma standard error from the linearised covariance; `None` when not identified.
    pub std_error: Option<f64>,
    /// True when the estimate sits on a bound (its error bar is then one-sided).
    pub at_bound: bool,
}

/// A confounded direction of the design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Confounding {
    /// Parameters mixed by the near-null direction.
    pub parameters: Vec<String>,
    /// Its normalised singular value.
    pub singular_value: f64,
    /// What was held fixed, and what readings would separate them.
    pub resolution: String,
}

/// Result of [`identify`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Identification {
    /// Parameters, in [`PARAMETER_NAMES`] order.
    pub parameters: Vec<FittedParameter>,
    /// `rig.spring.trend_fraction_per_m = k / F₀`, when both are identified.
    pub trend_fraction_per_m: Option<f64>,
    /// Direction-dependent half-band at the rope at the mean wrap,
    /// `b + μ φ̄ F₀` (always identifiable with both directions), N.
    pub combined_half_band_n: f64,
    /// Reference height, m.
    pub reference_height_m: f64,
    /// Mean total wrap angle, rad.
    pub mean_wrap_angle_rad: f64,
    /// Residuals `R_model − R_measured` per reading, N.
    pub residuals_n: Vec<f64>,
    /// RMS residual, N.
    pub rms_residual_n: f64,
    /// Largest |residual|, N.
    pub max_abs_residual_n: f64,
    /// Confounded directions found (empty when all is identifiable).
    pub confounded: Vec<Confounding>,
    /// Status of the last clarabel step.
    pub status: QpStatus,
    /// Gauss–Newton iterations.
    pub iterations: u32,
}

/// Rope tension `T = (F₀ + kΔx + s b) e^(s μ φ)` and its Jacobian row.
fn model(theta: &[f64; 4], dx: f64, s: f64, phi: f64) -> (f64, [f64; 4]) {
    let e = (s * theta[3] * phi).exp();
    let inner = theta[0] + theta[1] * dx + s * theta[2];
    let t = inner * e;
    (t, [e, dx * e, s * e, s * phi * t])
}

/// Fit the readings. Never panics; a failed solve shows in `status`.
pub fn identify(
    readings: &[Reading],
    opts: IdentifyOptions,
) -> Result<Identification, IdentifyError> {
    if readings.len() < MIN_READINGS {
        return Err(IdentifyError::TooFewRows {
            rows: readings.len(),
            last_line: readings.last().map_or(1, |r| r.line),
            needed: MIN_READINGS,
        });
    }
    let n = readings.len();
    let h_ref = match opts.reference_height_m {
        Some(h) => check_reference_height(h)?,
        None => readings.iter().map(|r| r.height_m).sum::<f64>() / n as f64,
    };
    // Readings built in code (not parsed) are held to the parser's ranges too.
    if let Some(r) = readings.iter().find(|r| {
        !(r.height_m.is_finite()
            && r.height_m.abs() <= MAX_ABS_HEIGHT_M
            && r.reading_n.is_finite()
            && r.reading_n.abs() <= MAX_ABS_FORCE_N
            && r.weight_n > 0.0
            && r.weight_n <= MAX_ABS_FORCE_N
            && r.deflection_rad.abs() < 1.0
            && (0.0..=2.0 * std::f64::consts::TAU).contains(&r.wrap_angle_rad))
    }) {
        return Err(IdentifyError::Line {
            line: r.line,
            message: format!(
                "reading out of range: height {} m (allowed [-{MAX_ABS_HEIGHT_M}, {MAX_ABS_HEIGHT_M}]), \
                 reading {} N and weight {} N (allowed ±{MAX_ABS_FORCE_N}, weight > 0), \
                 deflection {} rad (allowed (-1, 1)), wrap {} rad (allowed [0, 4π])",
                r.height_m, r.reading_n, r.weight_n, r.deflection_rad, r.wrap_angle_rad
            ),
        });
    }
    let dx: Vec<f64> = readings.iter().map(|r| h_ref - r.height_m).collect();
    let s: Vec<f64> = readings.iter().map(|r| r.direction.sign()).collect();
    let phi: Vec<f64> = readings.iter().map(|r| r.wrap_angle_rad).collect();
    let y: Vec<f64> = readings
        .iter()
        .map(|r| (r.weight_n - r.reading_n) / r.deflection_rad.cos())
        .collect();
    let mean_phi = phi.iter().sum::<f64>() / n as f64;

    let mut free = [true; 4];
    let mut confounded = Vec::new();
    loop {
        let (theta, status, iterations) = gauss_newton(&y, &dx, &s, &phi, &free);
        // Identifiability of the free parameters at the estimate.
        let cols: Vec<usize> = (0..4).filter(|&j| free[j]).collect();
        let jac = DMatrix::from_fn(n, cols.len(), |i, c| {
            model(&theta, dx[i], s[i], phi[i]).1[cols[c]]
        });
        let norms: Vec<f64> = (0..cols.len()).map(|c| jac.column(c).norm()).collect();
        let scaled = DMatrix::from_fn(n, cols.len(), |i, c| {
            if norms[c] > 0.0 {
                jac[(i, c)] / norms[c]
            } else {
                0.0
            }
        });
        // An iteration limit, so that no input makes the check loop: a
        // decomposition that does not converge is reported as such.
        let Some(svd) = scaled
            .clone()
            .try_svd(false, true, f64::EPSILON, MAX_SVD_ITERATIONS)
        else {
            return Err(IdentifyError::NotConverged(format!(
                "the singular value decomposition of the {n}×{} Jacobian (identifiability \
                 check) did not converge in {MAX_SVD_ITERATIONS} iterations",
                cols.len()
            )));
        };
        let smax = svd.singular_values.max();
        let weak = svd
            .singular_values
            .iter()
            .enumerate()
            .filter(|(_, sv)| **sv < CONFOUNDING_THRESHOLD * smax)
            .min_by(|a, b| a.1.total_cmp(b.1));
        if let (Some((idx, &sv)), Some(v_t)) = (weak, svd.v_t.as_ref()) {
            let v = v_t.row(idx);
            let vmax = v.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
            let involved: Vec<usize> = (0..cols.len())
                .filter(|&c| v[c].abs() > 0.2 * vmax)
                .map(|c| cols[c])
                .collect();
            // Hold the least identifiable parameter: μ, then b, then k (never F₀).
            let hold = [3usize, 2, 1]
                .into_iter()
                .find(|j| involved.contains(j) && free[*j]);
            let Some(hold) = hold else {
                // Only F₀ is involved: the readings carry no information.
                return Err(IdentifyError::Line {
                    line: readings[0].line,
                    message: "the readings do not determine the spring force".into(),
                });
            };
            free[hold] = false;
            let advice = match hold {
                3 => {
                    "guide friction held at 0 and its effect folded into friction_band_n; take readings at several rope deflections (wrap angles) to separate them"
                }
                2 => "friction band held at 0; take readings moving both up and down",
                _ => "trend held at 0; take readings over several heights across the stroke",
            };
            confounded.push(Confounding {
                parameters: involved
                    .iter()
                    .map(|&j| PARAMETER_NAMES[j].to_string())
                    .collect(),
                singular_value: sv,
                resolution: advice.to_string(),
            });
            continue;
        }
        // Residuals in scale-reading terms: R_model − R_meas = −(T_model − y) cos θ.
        let residuals_n: Vec<f64> = (0..n)
            .map(|i| {
                -(model(&theta, dx[i], s[i], phi[i]).0 - y[i]) * readings[i].deflection_rad.cos()
            })
            .collect();
        let rss: f64 = (0..n)
            .map(|i| (model(&theta, dx[i], s[i], phi[i]).0 - y[i]).powi(2))
            .sum();
        let dof = n.saturating_sub(cols.len()).max(1) as f64;
        let sigma2 = rss / dof;
        let jtj = jac.transpose() * &jac;
        let cov = jtj.try_inverse().map(|m| m * sigma2);
        let bounds_hit = at_bounds(&theta);
        let parameters = (0..4)
            .map(|j| {
                let c = cols.iter().position(|&cj| cj == j);
                FittedParameter {
                    name: PARAMETER_NAMES[j].to_string(),
                    value: c.map(|_| theta[j]),
                    std_error: c.and_then(|c| cov.as_ref().map(|m| m[(c, c)].max(0.0).sqrt())),
                    at_bound: c.is_some() && bounds_hit[j],
                }
            })
            .collect();
        let rms = (residuals_n.iter().map(|r| r * r).sum::<f64>() / n as f64).sqrt();
        let max_abs = residuals_n.iter().fold(0.0_f64, |a, r| a.max(r.abs()));
        return Ok(Identification {
            parameters,
            trend_fraction_per_m: (free[1] && theta[0] > 0.0).then(|| theta[1] / theta[0]),
            combined_half_band_n: theta[2] + theta[3] * mean_phi * theta[0],
            reference_height_m: h_ref,
            mean_wrap_angle_rad: mean_phi,
            residuals_n,
            rms_residual_n: rms,
            max_abs_residual_n: max_abs,
            confounded,
            status,
            iterations,
        });
    }
}

fn at_bounds(theta: &[f64; 4]) -> [bool; 4] {
    let tol = 1e-6;
    [
        false,
        (theta[1].abs() - 0.5 * theta[0]).abs() < tol * (1.0 + theta[0]),
        theta[2] < tol,
        theta[3] < tol || theta[3] > 1.0 - tol,
    ]
}

/// Gauss–Newton with a clarabel QP per step; parameters with `free[j] == false` stay 0.
fn gauss_newton(
    y: &[f64],
    dx: &[f64],
    s: &[f64],
    phi: &[f64],
    free: &[bool; 4],
) -> ([f64; 4], QpStatus, u32) {
    let n = y.len();
    let mean_y = y.iter().sum::<f64>() / n as f64;
    let mut theta = [mean_y.max(1e-3), 0.0, 0.0, 0.0];
    // Beyond 100 readings the objective is scaled down to the size of 100
    // readings' sum, so that it does not grow with their number (with the
    // plain sum, 20,000 readings made clarabel stop with
    // InsufficientProgress on a good fit); small fits keep the plain sum and
    // its accuracy.
    let weight = (100.0 / n as f64).min(1.0);
    let mut status = QpStatus::Solved;
    let mut it = 0;
    while it < 50 {
        it += 1;
        let mut qp = QpProblem::new(4);
        for i in 0..n {
            let (t, row) = model(&theta, dx[i], s[i], phi[i]);
            let j: Vec<f64> = (0..4).map(|k| if free[k] { row[k] } else { 0.0 }).collect();
            qp.add_square(weight, &j, t - y[i]);
        }
        // Bounds on θ + δ, as rows on δ.
        let e = |k: usize, v: f64| {
            let mut a = vec![0.0; 4];
            a[k] = v;
            a
        };
        qp.at_most(e(0, -1.0), theta[0] - 1e-6, "force_n > 0");
        qp.at_most(
            vec![-0.5, 1.0, 0.0, 0.0],
            0.5 * theta[0] - theta[1],
            "trend ≤ +0.5 F₀ per m",
        );
        qp.at_most(
            vec![-0.5, -1.0, 0.0, 0.0],
            0.5 * theta[0] + theta[1],
            "trend ≥ −0.5 F₀ per m",
        );
        qp.at_most(e(2, -1.0), theta[2], "friction_band_n ≥ 0");
        qp.at_most(e(3, -1.0), theta[3], "guide_friction ≥ 0");
        qp.at_most(e(3, 1.0), 1.0 - theta[3], "guide_friction ≤ 1");
        for k in 0..4 {
            if !free[k] {
                qp.equal(e(k, 1.0), 0.0, format!("{} held", PARAMETER_NAMES[k]));
            }
        }
        let sol = qp.solve();
        status = sol.status;
        if !status.is_solved() {
            break;
        }
        let mut step = 0.0_f64;
        for k in 0..4 {
            theta[k] += sol.x[k];
            step = step.max(sol.x[k].abs() / (1.0 + theta[k].abs()));
        }
        if step < 1e-10 {
            break;
        }
    }
    (theta, status, it)
}

/// A `[rig]` fragment with `rig::RigParams` field names, ready to paste.
pub fn rig_section(id: &Identification) -> String {
    let v = |j: usize| id.parameters[j].value;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# identified by `offload-twin identify`; rms residual {:.3} N",
        id.rms_residual_n
    );
    let _ = writeln!(
        out,
        "# total_force_n is the force at height {:.4} m: set spring.start_extension_m to the extension there",
        id.reference_height_m
    );
    let _ = writeln!(out, "[rig.spring]");
    if let Some(f) = v(0) {
        let _ = writeln!(out, "total_force_n = {f:.3}");
    }
    match id.trend_fraction_per_m {
        Some(t) => {
            let _ = writeln!(out, "trend_fraction_per_m = {t:.5}");
        }
        None => {
            let _ = writeln!(
                out,
                "# trend_fraction_per_m not identified (readings at one height)"
            );
        }
    }
    match v(2) {
        Some(b) => {
            let _ = writeln!(out, "friction_n = {b:.3}");
        }
        None => {
            let _ = writeln!(
                out,
                "# friction_n not identified (readings in one direction only)"
            );
        }
    }
    let _ = writeln!(out, "\n[rig.guide]");
    match v(3) {
        Some(mu) => {
            let _ = writeln!(out, "friction_coefficient = {mu:.4}");
        }
        None => {
            let _ = writeln!(
                out,
                "# friction_coefficient not separable from friction_n (one wrap angle); it is folded into friction_n\nfriction_coefficient = 0.0"
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synth(phis: &[f64], theta: [f64; 4], noise: impl Fn(usize) -> f64) -> Vec<Reading> {
        let mut out = Vec::new();
        let mut i = 0;
        for &phi in phis {
            for k in 0..6 {
                for dir in [Direction::Down, Direction::Up] {
                    let h = 0.2 + 0.1 * k as f64;
                    let (t, _) = model(&theta, 0.45 - h, dir.sign(), phi);
                    out.push(Reading {
                        line: i as u64 + 2,
                        height_m: h,
                        direction: dir,
                        reading_n: 150.0 - t + noise(i),
                        weight_n: 150.0,
                        wrap_angle_rad: phi,
                        deflection_rad: 0.0,
                    });
                    i += 1;
                }
            }
        }
        out
    }

    #[test]
    fn noiseless_readings_give_back_the_parameters() {
        let truth = [117.2, 2.3, 1.0, 0.1];
        let r = synth(&[1.2, 1.57, 1.9], truth, |_| 0.0);
        let id = identify(
            &r,
            IdentifyOptions {
                reference_height_m: Some(0.45),
            },
        )
        .unwrap();
        assert!(id.confounded.is_empty(), "{:?}", id.confounded);
        for j in 0..4 {
            let v = id.parameters[j].value.unwrap();
            assert!((v - truth[j]).abs() < 1e-6 * (1.0 + truth[j]), "{j}: {v}");
        }
        assert!(id.rms_residual_n < 1e-8);
    }

    #[test]
    fn one_wrap_angle_is_reported_as_confounded() {
        let truth = [117.2, 2.3, 1.0, 0.1];
        let r = synth(&[1.57], truth, |_| 0.0);
        let id = identify(
            &r,
            IdentifyOptions {
                reference_height_m: Some(0.45),
            },
        )
        .unwrap();
        assert_eq!(id.confounded.len(), 1, "{:?}", id.confounded);
        assert!(
            id.confounded[0]
                .parameters
                .contains(&"guide_friction".to_string())
        );
        assert!(
            id.confounded[0]
                .parameters
                .contains(&"friction_band_n".to_string())
        );
        assert!(id.parameters[3].value.is_none());
        // The identifiable sum is still right: b + μφF₀ ≈ 1 + 0.157·117.2.
        let expect = 1.0 + 0.1 * 1.57 * 117.2;
        assert!(
            (id.combined_half_band_n - expect).abs() < 0.05 * expect,
            "{}",
            id.combined_half_band_n
        );
    }
}
