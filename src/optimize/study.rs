//! The optimisation study file: a base scenario, fixed overrides, the
//! decision variables (`[[axis]]` with bounds or a list of choices) and the
//! `[optimize]` section (objective, constraints, replicates, the swarm's
//! size).
//!
//! ```toml
//! description = "mount height and gantry mode for a small F_r"
//! base = "../magnecko-moon-rig-walk.toml"
//! set = ["sim.duration_s=5.0"]
//!
//! [[axis]]
//! path = "rig.mount.mount_height_m"
//! min = 1.2                            # continuous in [min, max]
//! max = 3.0
//!
//! [[axis]]
//! path = "rig.gantry.mode"
//! values = ["passive", "operator", "motorized"]   # a choice
//!
//! [optimize]
//! objective = "max_radial_error_n"
//! goal = "minimize"
//! seeds = [0, 1, 2]
//! particles = 8
//! iterations = 6
//!
//! [[optimize.constraint]]
//! figure = "max_radial_error_n"
//! max = 3.0
//! ```
//!
//! Every field is documented in `docs/studies.md`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::OptimizeError;
use crate::figures::Figure;
use crate::scenario::Scenario;
use crate::sweep::study::{check_study_name, float_text, resolve_base, sha256_hex, value_text};

/// Most runs one optimisation may ask for (particles × (iterations + 1) ×
/// seeds): a guard against a typo such as `particles = 10000`.
pub const MAX_RUNS: usize = 100_000;

/// One decision variable as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariableSpec {
    /// Dotted scenario path, as for `--set`.
    pub path: String,
    /// Lower bound (in the path's unit), with `max`.
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper bound (in the path's unit), with `min`; not below `min`.
    #[serde(default)]
    pub max: Option<f64>,
    /// With `min`/`max`: whole numbers only. Default false.
    #[serde(default)]
    pub integer: bool,
    /// A choice from a list (any TOML values), instead of `min`/`max`.
    #[serde(default)]
    pub values: Option<Vec<toml::Value>>,
}

/// Minimise or maximise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Goal {
    /// The smaller the better.
    #[default]
    Minimize,
    /// The larger the better.
    Maximize,
}

/// How a candidate's replicates (one run per seed) reduce to one number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Statistic {
    /// Mean over the seeds.
    #[default]
    Mean,
    /// The `quantile` over the seeds (linear interpolation).
    Quantile,
}

/// A bound: a number, or `"noise_floor"` (only for a gap to the ideal run).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BoundSpec {
    /// A number in the figure's unit.
    Value(f64),
    /// A word: `"noise_floor"`.
    Word(String),
}

/// One constraint as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// The figure bounded (a name of `src/figures/`).
    pub figure: String,
    /// Lower bound.
    #[serde(default)]
    pub min: Option<BoundSpec>,
    /// Upper bound.
    #[serde(default)]
    pub max: Option<BoundSpec>,
    /// Bound the gap |rig − ideal| of the figure instead of the figure: the
    /// ideal run (`gap`'s, at the target gravity) of the base scenario with
    /// the same seeds. Default false.
    #[serde(default)]
    pub gap_to_ideal: bool,
}

/// The `[optimize]` section as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizeSpec {
    /// The figure to optimise.
    #[serde(default)]
    pub objective: Option<String>,
    /// Optimise the gap |rig − ideal| of the objective figure instead of the
    /// figure: the mean of the differences paired by seed with the ideal run
    /// (`gap`'s, at the target gravity) of the base scenario, as a gap
    /// constraint takes it. Needs `statistic = "mean"`. Default false.
    #[serde(default)]
    pub objective_gap_to_ideal: bool,
    /// Minimise or maximise. Default minimize.
    #[serde(default)]
    pub goal: Goal,
    /// Mean or quantile over the seeds (objective and constraints alike).
    /// Default mean.
    #[serde(default)]
    pub statistic: Statistic,
    /// With `statistic = "quantile"`: which, in [0, 1].
    #[serde(default)]
    pub quantile: Option<f64>,
    /// The replicate seeds (`sim.seed` of each run of a candidate): a
    /// count N (seeds 0..N−1, as a sweep study's `seeds = N`) or a list.
    /// Default 1 (seed 0).
    #[serde(default = "default_seeds")]
    pub seeds: SeedsSpec,
    /// Candidates per generation (the swarm's particles), at least 2.
    /// Default 8.
    #[serde(default = "default_particles")]
    pub particles: usize,
    /// Generations after the first, at least 1. Default 6.
    #[serde(default = "default_iterations")]
    pub iterations: u64,
    /// Seed of the swarm's generator (the same seed, the same candidates).
    /// Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Constraints.
    #[serde(default)]
    pub constraint: Vec<ConstraintSpec>,
}

/// `seeds = N` or `seeds = [a, b, …]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SeedsSpec {
    /// Seeds 0..N−1.
    Count(u64),
    /// These seeds.
    List(Vec<u64>),
}

fn default_seeds() -> SeedsSpec {
    SeedsSpec::Count(1)
}
fn default_particles() -> usize {
    8
}
fn default_iterations() -> u64 {
    6
}

/// An optimisation study file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizeFile {
    /// Name. Default: the file name without `.toml`.
    #[serde(default)]
    pub name: Option<String>,
    /// What the study asks.
    #[serde(default)]
    pub description: String,
    /// The base scenario: a file relative to the study's folder, or a
    /// built-in name.
    pub base: String,
    /// Overrides applied to every run before the variables.
    #[serde(default)]
    pub set: Vec<String>,
    /// The decision variables.
    #[serde(default)]
    pub axis: Vec<VariableSpec>,
    /// The optimisation.
    #[serde(default)]
    pub optimize: Option<OptimizeSpec>,
}

/// The domain of a decision variable.
#[derive(Debug, Clone, PartialEq)]
pub enum Domain {
    /// Any number in [min, max].
    Continuous {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// A whole number in [min, max].
    Integer {
        /// Lower bound.
        min: i64,
        /// Upper bound.
        max: i64,
    },
    /// One of the values (TOML value text, as for `--set`).
    Choice(Vec<String>),
}

/// A decision variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Dotted scenario path.
    pub path: String,
    /// Its domain.
    pub domain: Domain,
}

impl Variable {
    /// The swarm's search interval for this variable: the bounds, widened
    /// by half a step for an integer (so that each whole number has the
    /// same width), `[0, n)` for a choice of n.
    pub fn search_bounds(&self) -> (f64, f64) {
        match &self.domain {
            Domain::Continuous { min, max } => (*min, *max),
            Domain::Integer { min, max } => (*min as f64 - 0.5, *max as f64 + 0.5),
            Domain::Choice(values) => (0.0, values.len() as f64),
        }
    }

    /// The value (TOML text) at search coordinate `x`: clamped to the
    /// bounds, rounded for an integer, the floor's entry for a choice.
    pub fn decode(&self, x: f64) -> String {
        match &self.domain {
            Domain::Continuous { min, max } => float_text(x.clamp(*min, *max)),
            Domain::Integer { min, max } => {
                let v = x.round().clamp(*min as f64, *max as f64) as i64;
                v.to_string()
            }
            Domain::Choice(values) => {
                let i = (x.floor().max(0.0) as usize).min(values.len() - 1);
                values[i].clone()
            }
        }
    }

    /// Every corner of the domain (both bounds, or every choice), as TOML
    /// text: what is validated before any run starts.
    pub fn corners(&self) -> Vec<String> {
        match &self.domain {
            Domain::Continuous { min, max } => vec![float_text(*min), float_text(*max)],
            Domain::Integer { min, max } => vec![min.to_string(), max.to_string()],
            Domain::Choice(values) => values.clone(),
        }
    }

    /// The domain in words, for `sweep.json` and messages.
    pub fn describe(&self) -> Vec<String> {
        match &self.domain {
            Domain::Continuous { min, max } => vec![format!("min={min:?}"), format!("max={max:?}")],
            Domain::Integer { min, max } => {
                vec![format!("integer min={min}"), format!("max={max}")]
            }
            Domain::Choice(values) => values.clone(),
        }
    }
}

/// A bound as used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// A number.
    Value(f64),
    /// The gap's noise floor (see `docs/studies.md`).
    NoiseFloor,
}

/// A constraint as used.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    /// The figure.
    pub figure: Figure,
    /// Lower bound.
    pub min: Option<Bound>,
    /// Upper bound.
    pub max: Option<Bound>,
    /// On |rig − ideal| of the figure.
    pub gap_to_ideal: bool,
}

impl Constraint {
    /// The column name of the constrained quantity (`max_radial_error_n`,
    /// `gap(mean_power_w)`).
    pub fn label(&self) -> String {
        if self.gap_to_ideal {
            format!("|gap({})|", self.figure.name())
        } else {
            self.figure.name().to_owned()
        }
    }
}

/// An optimisation study, read and checked.
#[derive(Debug, Clone)]
pub struct OptimizeStudy {
    /// Name.
    pub name: String,
    /// What it asks.
    pub description: String,
    /// The base scenario as resolved.
    pub base: PathBuf,
    /// Fixed overrides.
    pub set: Vec<String>,
    /// The decision variables, in order.
    pub variables: Vec<Variable>,
    /// The objective figure.
    pub objective: Figure,
    /// Whether the objective is the figure's gap |rig − ideal|.
    pub objective_gap_to_ideal: bool,
    /// Minimise or maximise.
    pub goal: Goal,
    /// Mean or quantile.
    pub statistic: Statistic,
    /// The quantile, with [`Statistic::Quantile`].
    pub quantile: f64,
    /// Replicate seeds.
    pub seeds: Vec<u64>,
    /// Candidates per generation.
    pub particles: usize,
    /// Generations after the first.
    pub iterations: u64,
    /// The swarm's generator seed.
    pub seed: u64,
    /// Constraints.
    pub constraints: Vec<Constraint>,
    /// SHA-256 of the study file's text.
    pub study_sha256: String,
    /// SHA-256 of the base scenario's text (empty when unreadable).
    pub base_sha256: String,
}

impl OptimizeStudy {
    /// Read the study at `path`.
    pub fn load(path: &Path) -> Result<OptimizeStudy, OptimizeError> {
        let text = std::fs::read_to_string(path).map_err(|source| OptimizeError::Io {
            path: path.to_owned(),
            source,
        })?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        OptimizeStudy::from_str(&text, &path.display().to_string(), &name, path.parent())
    }

    /// Read study text; `origin` names it in errors.
    pub fn from_str(
        text: &str,
        origin: &str,
        default_name: &str,
        base_dir: Option<&Path>,
    ) -> Result<OptimizeStudy, OptimizeError> {
        let bad = |message: String| OptimizeError::Study {
            origin: origin.to_owned(),
            message,
        };
        let file: OptimizeFile = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        let spec = file.optimize.ok_or_else(|| {
            bad(
                "there is no `[optimize]` section (a grid or Monte Carlo study runs with \
                 `offload-twin sweep`)"
                    .to_owned(),
            )
        })?;
        let objective_name = spec.objective.as_deref().ok_or_else(|| {
            bad(
                "`optimize.objective` is missing: name the figure to optimise, e.g. \
                 objective = \"max_radial_error_n\" (the figures: docs/gap.md)"
                    .to_owned(),
            )
        })?;
        let figure = |field: &str, name: &str| {
            Figure::from_name(name).map_err(|e| bad(format!("{field}: {e}")))
        };
        let objective = figure("optimize.objective", objective_name)?;
        if file.axis.is_empty() {
            return Err(bad(
                "an optimisation needs at least one `[[axis]]` (a decision variable)".to_owned(),
            ));
        }
        let mut variables: Vec<Variable> = Vec::with_capacity(file.axis.len());
        for (i, v) in file.axis.iter().enumerate() {
            let at = |m: String| bad(format!("axis[{i}] `{}`: {m}", v.path));
            if variables.iter().any(|o| o.path == v.path) {
                return Err(at("the path is a variable twice".to_owned()));
            }
            let domain = match (&v.values, v.min, v.max) {
                (Some(values), None, None) => {
                    if v.integer {
                        return Err(at("`integer` goes with `min`/`max`, not `values`".into()));
                    }
                    if values.is_empty() {
                        return Err(at("`values` is empty".to_owned()));
                    }
                    Domain::Choice(
                        values
                            .iter()
                            .map(value_text)
                            .collect::<Result<_, _>>()
                            .map_err(at)?,
                    )
                }
                (None, Some(min), Some(max)) => {
                    if !(min.is_finite() && max.is_finite()) {
                        return Err(at(format!(
                            "bounds min = {min} and max = {max} must be finite numbers"
                        )));
                    }
                    if min > max {
                        return Err(at(format!(
                            "bounds reversed: min = {min} is above max = {max}"
                        )));
                    }
                    if v.integer {
                        if min.fract() != 0.0 || max.fract() != 0.0 || min.abs() > 1e15 {
                            return Err(at(format!(
                                "integer bounds must be whole numbers; got min = {min}, \
                                 max = {max}"
                            )));
                        }
                        Domain::Integer {
                            min: min as i64,
                            max: max as i64,
                        }
                    } else {
                        Domain::Continuous { min, max }
                    }
                }
                (None, Some(_), None) | (None, None, Some(_)) => {
                    return Err(at("give both `min` and `max`".to_owned()));
                }
                _ => {
                    return Err(at(
                        "give exactly one of `values` (a choice) and `min`/`max` (bounds)"
                            .to_owned(),
                    ));
                }
            };
            variables.push(Variable {
                path: v.path.clone(),
                domain,
            });
        }
        let quantile = match (spec.statistic, spec.quantile) {
            (Statistic::Quantile, Some(q)) if (0.0..=1.0).contains(&q) => q,
            (Statistic::Quantile, Some(q)) => {
                return Err(bad(format!(
                    "optimize.quantile = {q} is out of range; allowed range [0, 1]"
                )));
            }
            (Statistic::Quantile, None) => {
                return Err(bad(
                    "statistic = \"quantile\" needs `optimize.quantile` in [0, 1]".to_owned(),
                ));
            }
            (Statistic::Mean, Some(_)) => {
                return Err(bad(
                    "`optimize.quantile` is given but statistic is \"mean\"; set \
                     statistic = \"quantile\" or remove it"
                        .to_owned(),
                ));
            }
            (Statistic::Mean, None) => 0.5,
        };
        let seeds: Vec<u64> = match &spec.seeds {
            SeedsSpec::Count(n) if *n > MAX_RUNS as u64 => {
                return Err(bad(format!(
                    "optimize.seeds = {n} is out of range; allowed range [1, {MAX_RUNS}]"
                )));
            }
            SeedsSpec::Count(n) => (0..*n).collect(),
            SeedsSpec::List(list) => list.clone(),
        };
        if seeds.is_empty() {
            return Err(bad(
                "`optimize.seeds` is empty; give at least one".to_owned()
            ));
        }
        let mut sorted = seeds.clone();
        sorted.sort_unstable();
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return Err(bad(format!("`optimize.seeds` {:?} repeats a seed", seeds)));
        }
        if spec.particles < 2 || spec.particles > 10_000 {
            return Err(bad(format!(
                "optimize.particles = {} is out of range; allowed range [2, 10000]",
                spec.particles
            )));
        }
        if spec.iterations < 1 || spec.iterations > 10_000 {
            return Err(bad(format!(
                "optimize.iterations = {} is out of range; allowed range [1, 10000]",
                spec.iterations
            )));
        }
        let runs = (spec.particles as u128) * (spec.iterations as u128 + 1) * seeds.len() as u128;
        if runs > MAX_RUNS as u128 {
            return Err(bad(format!(
                "particles × (iterations + 1) × seeds = {runs} runs; at most {MAX_RUNS} are \
                 allowed"
            )));
        }
        let mut constraints = Vec::with_capacity(spec.constraint.len());
        for (i, c) in spec.constraint.iter().enumerate() {
            let at = |m: String| bad(format!("optimize.constraint[{i}] `{}`: {m}", c.figure));
            let figure = Figure::from_name(&c.figure).map_err(|e| at(e.to_string()))?;
            let bound = |b: &Option<BoundSpec>, which: &str| -> Result<Option<Bound>, _> {
                match b {
                    None => Ok(None),
                    Some(BoundSpec::Value(x)) if x.is_finite() => Ok(Some(Bound::Value(*x))),
                    Some(BoundSpec::Value(x)) => {
                        Err(at(format!("{which} = {x} is not a finite number")))
                    }
                    Some(BoundSpec::Word(w)) if w == "noise_floor" && c.gap_to_ideal => {
                        Ok(Some(Bound::NoiseFloor))
                    }
                    Some(BoundSpec::Word(w)) if w == "noise_floor" => Err(at(format!(
                        "{which} = \"noise_floor\" bounds a gap: set gap_to_ideal = true"
                    ))),
                    Some(BoundSpec::Word(w)) => Err(at(format!(
                        "{which} = {w:?}: a bound is a number or \"noise_floor\""
                    ))),
                }
            };
            let min = bound(&c.min, "min")?;
            let max = bound(&c.max, "max")?;
            match (min, max) {
                (None, None) => return Err(at("give `min`, `max` or both".to_owned())),
                (Some(Bound::Value(lo)), Some(Bound::Value(hi))) if lo > hi => {
                    return Err(at(format!(
                        "bounds reversed: min = {lo} is above max = {hi}"
                    )));
                }
                _ => {}
            }
            if (min == Some(Bound::NoiseFloor) || max == Some(Bound::NoiseFloor)) && seeds.len() < 2
            {
                return Err(at(format!(
                    "a noise floor is measured over the seeds: give at least 2 in \
                     `optimize.seeds` (got {})",
                    seeds.len()
                )));
            }
            if c.gap_to_ideal
                && let Some(v) = variables.iter().find(|v| !v.path.starts_with("rig."))
            {
                return Err(at(format!(
                    "gap_to_ideal compares with the base scenario's ideal run, which only \
                     `rig.*` variables leave unchanged; variable `{}` would change it",
                    v.path
                )));
            }
            constraints.push(Constraint {
                figure,
                min,
                max,
                gap_to_ideal: c.gap_to_ideal,
            });
        }
        if spec.objective_gap_to_ideal {
            if spec.statistic != Statistic::Mean {
                return Err(bad(
                    "objective_gap_to_ideal takes the mean of the paired differences: \
                     use statistic = \"mean\""
                        .to_owned(),
                ));
            }
            if let Some(v) = variables.iter().find(|v| !v.path.starts_with("rig.")) {
                return Err(bad(format!(
                    "objective_gap_to_ideal compares with the base scenario's ideal run, which \
                     only `rig.*` variables leave unchanged; variable `{}` would change it",
                    v.path
                )));
            }
        }
        let base = resolve_base(&file.base, base_dir).map_err(bad)?;
        let name = file.name.clone().unwrap_or_else(|| default_name.to_owned());
        check_study_name(&name).map_err(bad)?;
        let base_sha256 = Scenario::source(&base)
            .map(|source| sha256_hex(source.text.as_bytes()))
            .unwrap_or_default();
        Ok(OptimizeStudy {
            name,
            description: file.description,
            base,
            set: file.set,
            variables,
            objective,
            objective_gap_to_ideal: spec.objective_gap_to_ideal,
            goal: spec.goal,
            statistic: spec.statistic,
            quantile,
            seeds,
            particles: spec.particles,
            iterations: spec.iterations,
            seed: spec.seed,
            constraints,
            study_sha256: sha256_hex(text.as_bytes()),
            base_sha256,
        })
    }

    /// Runs of the rig the whole optimisation asks for at most (every
    /// candidate new): particles × (iterations + 1) × seeds.
    pub fn max_runs(&self) -> usize {
        self.particles * (self.iterations as usize + 1) * self.seeds.len()
    }

    /// Whether the objective or a constraint needs the ideal runs.
    pub fn needs_ideal(&self) -> bool {
        self.objective_gap_to_ideal || self.constraints.iter().any(|c| c.gap_to_ideal)
    }

    /// The objective's column name: the figure (`max_radial_error_n`) or
    /// its gap (`|gap(mean_power_w)|`).
    pub fn objective_label(&self) -> String {
        if self.objective_gap_to_ideal {
            format!("|gap({})|", self.objective.name())
        } else {
            self.objective.name().to_owned()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
        base = "magnecko-moon-rig-walk"
        [[axis]]
        path = "rig.mount.mount_height_m"
        min = 1.2
        max = 3.0
        [[axis]]
        path = "rig.gantry.mode"
        values = ["passive", "motorized"]
        [[axis]]
        path = "rig.spring.coil_count"
        min = 1
        max = 4
        integer = true
        [optimize]
        objective = "max_radial_error_n"
        seeds = [0, 1]
        [[optimize.constraint]]
        figure = "mean_power_w"
        gap_to_ideal = true
        max = "noise_floor"
    "#;

    fn load(text: &str) -> Result<OptimizeStudy, OptimizeError> {
        OptimizeStudy::from_str(text, "t.toml", "t", None)
    }

    #[test]
    fn a_study_reads_its_variables_and_decodes_each_kind() {
        let s = load(GOOD).unwrap();
        assert_eq!(
            load(&GOOD.replace("seeds = [0, 1]", "seeds = 2"))
                .unwrap()
                .seeds,
            [0, 1]
        );
        assert_eq!(s.variables.len(), 3);
        assert_eq!(s.seeds, vec![0, 1]);
        assert_eq!(s.max_runs(), 8 * 7 * 2);
        let [h, mode, coils] = &s.variables[..] else {
            panic!()
        };
        assert_eq!(h.decode(5.0), "3.0");
        assert_eq!(h.decode(2.5), "2.5");
        assert_eq!(mode.search_bounds(), (0.0, 2.0));
        assert_eq!(mode.decode(0.99), "\"passive\"");
        assert_eq!(mode.decode(2.0), "\"motorized\"");
        assert_eq!(coils.decode(0.6), "1");
        assert_eq!(coils.decode(4.5), "4");
        assert_eq!(coils.decode(2.49), "2");
        assert_eq!(s.constraints[0].max, Some(Bound::NoiseFloor));
        assert!(!s.objective_gap_to_ideal);
        assert_eq!(s.objective_label(), "max_radial_error_n");
        let gap =
            load(&GOOD.replace("[optimize]", "[optimize]\nobjective_gap_to_ideal = true")).unwrap();
        assert!(gap.objective_gap_to_ideal && gap.needs_ideal());
        assert_eq!(gap.objective_label(), "|gap(max_radial_error_n)|");
    }

    #[test]
    fn bad_studies_are_clear_errors() {
        let cases = [
            (
                GOOD.replace("max_radial_error_n", "max_radial_eror_n"),
                "did you mean",
            ),
            (GOOD.replace("min = 1.2", "min = 3.5"), "bounds reversed"),
            (
                GOOD.replace("objective = \"max_radial_error_n\"", ""),
                "objective` is missing",
            ),
            (GOOD.replace("[optimize]", "[optimise]"), "optimise"),
            (
                GOOD.replace("gap_to_ideal = true\n", ""),
                "set gap_to_ideal = true",
            ),
            (GOOD.replace("max = 4\n", "max = 4.5\n"), "whole numbers"),
            (
                GOOD.replace("seeds = [0, 1]", "seeds = []"),
                "`optimize.seeds` is empty",
            ),
            (GOOD.replace("seeds = [0, 1]", "seeds = [3]"), "at least 2"),
            (GOOD.replace("seeds = [0, 1]", "seeds = 1"), "at least 2"),
            (
                GOOD.replace("[optimize]", "[optimize]\nparticles = 1"),
                "allowed range [2, 10000]",
            ),
            (
                GOOD.replace("[optimize]", "[optimize]\nstatistic = \"quantile\""),
                "needs `optimize.quantile`",
            ),
            (
                GOOD.replace("rig.spring.coil_count", "sim.dt_s"),
                "would change it",
            ),
            (
                GOOD.replace(
                    "[optimize]",
                    "[optimize]\nobjective_gap_to_ideal = true\nstatistic = \"quantile\"\nquantile = 0.9",
                ),
                "use statistic = \"mean\"",
            ),
            (
                GOOD.replace("gap_to_ideal = true\n", "")
                    .replace("max = \"noise_floor\"", "max = 1.0")
                    .replace("[optimize]", "[optimize]\nobjective_gap_to_ideal = true")
                    .replace("rig.spring.coil_count", "sim.dt_s"),
                "objective_gap_to_ideal compares with",
            ),
        ];
        for (text, expected) in cases {
            let e = load(&text).unwrap_err().to_string();
            assert!(e.contains(expected), "expected `{expected}` in: {e}");
        }
    }
}
