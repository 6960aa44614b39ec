//! The study file: a base scenario, fixed overrides, the axes to sweep and
//! the plots to draw.
//!
//! ```toml
//! name = "mount-height"                       # default: the file name
//! description = "max F_r against the guide height"
//! base = "../magnecko-moon-rig-walk.toml"      # relative to this file, or a built-in name
//! set = ["sim.duration_s=4.0"]                 # applied to every run
//! combine = "grid"                             # or "zip"
//!
//! [[axis]]
//! path = "rig.mount.mount_height_m"            # a dotted scenario path, as for --set
//! range = { start = 1.2, stop = 3.0, count = 7 }
//!
//! [[plot]]
//! x = "rig.mount.mount_height_m"
//! y = ["max_radial_error_n"]
//! ```
//!
//! An axis gives its values in exactly one of three ways: `values = [...]`
//! (any TOML values: numbers, strings, booleans), `range = { start, stop,
//! count }` or `range = { start, stop, step }` (both ends included), or
//! `random = { min, max, count, seed }` (uniform samples, `log = true` for
//! log-uniform). `seeds = N` replicates every design point over
//! `sim.seed` = 0 … N−1 (the seed varies fastest; `results.csv` keeps one
//! row per run, with a `sim.seed` column). The fields are documented in
//! `docs/studies.md`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::SweepError;
use super::results::FIXED_COLUMNS;
use crate::figures::{self, Figure};
use crate::scenario::{BUILTIN_SCENARIOS, Scenario};

/// Path of the replicate column that `seeds` adds.
pub const SEED_PATH: &str = "sim.seed";

/// Most runs one study may expand to: a guard against a typo such as
/// `count = 10000` on three grid axes.
pub const MAX_RUNS: usize = 100_000;

/// How the axes combine into runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// Every combination of the axes' values (cartesian product; the last
    /// axis varies fastest).
    #[default]
    Grid,
    /// The i-th run takes the i-th value of every axis; all axes must have
    /// the same length (a Monte Carlo design with `random` axes).
    Zip,
}

/// An inclusive range of numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    /// First value (in the axis's unit).
    pub start: f64,
    /// Last value, included (in the axis's unit).
    pub stop: f64,
    /// Number of values, evenly spaced, both ends included; at least 2
    /// (1 gives `start` alone). Exactly one of `count` and `step`.
    #[serde(default)]
    pub count: Option<usize>,
    /// Spacing between values; positive. `stop` is included when it lies on
    /// the grid (within 1e-9 of a step).
    #[serde(default)]
    pub step: Option<f64>,
}

/// Uniform random samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomSpec {
    /// Lower bound (in the axis's unit).
    pub min: f64,
    /// Upper bound (in the axis's unit); above `min`.
    pub max: f64,
    /// Number of samples, at least 1.
    pub count: usize,
    /// Seed of the generator (SplitMix64): the same seed gives the same
    /// samples on every machine. Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Sample log-uniformly (both bounds positive). Default false.
    #[serde(default)]
    pub log: bool,
}

/// One axis of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Dotted scenario path, as for `--set` (`rig.guide.friction_coefficient`,
    /// `command.schedule[0].vx_mps`).
    pub path: String,
    /// Explicit values.
    #[serde(default)]
    pub values: Option<Vec<toml::Value>>,
    /// An evenly spaced range.
    #[serde(default)]
    pub range: Option<RangeSpec>,
    /// Random samples.
    #[serde(default)]
    pub random: Option<RandomSpec>,
}

/// Kind of plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlotKind {
    /// Points joined by lines, sorted by x (numeric x only; one line per
    /// group).
    #[default]
    Line,
    /// Points only; a text x (e.g. a gantry mode) is spread over categories.
    Scatter,
    /// Histogram of the first `y` column (x is ignored).
    Histogram,
}

/// A plot `sweep` draws when it is done (or `plot` draws later).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// Column on the x axis: an axis path or a metric.
    #[serde(default)]
    pub x: String,
    /// Columns on the y axis (one series each), metrics or paths.
    pub y: Vec<String>,
    /// Column that splits the points into one series per value (e.g. an axis
    /// path). Default none.
    #[serde(default)]
    pub group: Option<String>,
    /// Line, scatter or histogram. Default line.
    #[serde(default)]
    pub kind: PlotKind,
    /// PNG file name in the output folder. Default `plot-N.png`.
    #[serde(default)]
    pub file: Option<String>,
    /// Title. Default: the study's description.
    #[serde(default)]
    pub title: Option<String>,
}

/// A study file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Name of the study. Default: the file name without `.toml`.
    #[serde(default)]
    pub name: Option<String>,
    /// What the study asks. Default empty.
    #[serde(default)]
    pub description: String,
    /// The base scenario: a file relative to the study file's folder, or the
    /// name of a built-in scenario.
    pub base: String,
    /// Overrides applied to every run before the axes, as for `--set`.
    #[serde(default)]
    pub set: Vec<String>,
    /// How the axes combine. Default grid.
    #[serde(default)]
    pub combine: Combine,
    /// The axes, in order; at least one.
    #[serde(default)]
    pub axis: Vec<AxisSpec>,
    /// Replicates of every design point: each runs with `sim.seed` = 0 … N−1
    /// (what a seed varies: `[sim.perturbation]`, `[sim.observation_noise]`,
    /// the operator's push noise). Default none: each point runs once with
    /// the base's seed. At least 1; an axis on `sim.seed` as well is an error.
    #[serde(default)]
    pub seeds: Option<usize>,
    /// Plots to draw when the sweep is done.
    #[serde(default)]
    pub plot: Vec<PlotSpec>,
}

/// An axis expanded to its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted scenario path.
    pub path: String,
    /// The values, each as TOML value text for `--set` (`1.5`, `"passive"`).
    pub values: Vec<String>,
}

/// A study, read and expanded.
#[derive(Debug, Clone)]
pub struct Study {
    /// Name of the study.
    pub name: String,
    /// What the study asks.
    pub description: String,
    /// The base scenario as resolved: a path, or a built-in name.
    pub base: PathBuf,
    /// Overrides applied to every run before the axes.
    pub set: Vec<String>,
    /// How the axes combine.
    pub combine: Combine,
    /// The axes with their values (the design, without the replicates).
    pub axes: Vec<Axis>,
    /// Replicates per design point (`seeds`), `None` when not replicated.
    pub seeds: Option<usize>,
    /// The plots.
    pub plots: Vec<PlotSpec>,
    /// SHA-256 of the study file's text, hex (recorded in `sweep.json`).
    pub study_sha256: String,
    /// SHA-256 of the base scenario's text, hex; empty when the base could
    /// not be read (the runs' preparation then reports why).
    pub base_sha256: String,
}

/// SHA-256 of `bytes`, as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// One run of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Index of the run in the study's full expansion (0-based); stable for
    /// a given study file, so it identifies the run across shards and resumes.
    pub run_id: usize,
    /// One value per parameter column ([`Study::axis_paths`]: the axes in
    /// order, then the seed when the study has `seeds`), as TOML value text.
    pub values: Vec<String>,
}

impl RunSpec {
    /// The `--set` overrides of this run: the study's fixed ones, then one per
    /// axis, then `extra` (the command line's, which win).
    pub fn overrides(&self, study: &Study, extra: &[String]) -> Vec<String> {
        let mut overrides = study.set.clone();
        overrides.extend(
            study
                .axis_paths()
                .iter()
                .zip(&self.values)
                .map(|(path, value)| format!("{path}={value}")),
        );
        overrides.extend(extra.iter().cloned());
        overrides
    }
}

/// A plot column is a fixed column (`run_id`, `status`, `error`), one of the
/// study's `axis_paths` or a figure; anything else is an error naming the
/// closest of them (used for a study's `[[plot]]` and for `plot`'s options).
pub fn check_plot_column(name: &str, axis_paths: &[String]) -> Result<(), String> {
    if FIXED_COLUMNS.contains(&name) || axis_paths.iter().any(|a| a == name) {
        return Ok(());
    }
    let unknown = match Figure::from_name(name) {
        Ok(_) => return Ok(()),
        Err(e) => e,
    };
    let axis_hint = axis_paths
        .iter()
        .map(|a| (strsim::jaro_winkler(a, name), a.as_str()))
        .filter(|(score, _)| *score > 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let figure_hint = unknown
        .suggestion
        .map(|s| (strsim::jaro_winkler(s, name), s));
    let hint = match (axis_hint, figure_hint) {
        (Some(a), Some(f)) => Some(if a.0 >= f.0 { a.1 } else { f.1 }),
        (a, f) => a.or(f).map(|(_, n)| n),
    }
    .map(|n| format!(" (did you mean `{n}`?)"))
    .unwrap_or_default();
    let paths: Vec<&str> = axis_paths.iter().map(String::as_str).collect();
    Err(format!(
        "`{name}` is not a column{hint}: a plot names an axis path ({}), `run_id`, `status`, \
         `error` or one of the {} figures (docs/studies.md)",
        paths.join(", "),
        figures::FIGURE_COUNT
    ))
}

/// The base scenario of a study: a file relative to the study's folder
/// `base_dir`, or else a built-in scenario's bare name; a file that does not
/// exist is an error, never a fallback to a built-in copy of the same name
/// (`sweep` and `optimize` studies alike).
pub fn resolve_base(base: &str, base_dir: Option<&Path>) -> Result<PathBuf, String> {
    match base_dir {
        Some(dir) if dir.join(base).exists() => Ok(dir.join(base)),
        _ if Scenario::is_builtin_name(base) => Ok(PathBuf::from(base)),
        Some(dir) => {
            let names: Vec<&str> = BUILTIN_SCENARIOS.iter().map(|(n, _)| *n).collect();
            Err(format!(
                "base `{}`: there is no file {} (relative to the study's folder), and \
                 it is not the bare name of a built-in scenario ({})",
                base,
                dir.join(base).display(),
                names.join(", ")
            ))
        }
        None => Ok(PathBuf::from(base)),
    }
}

/// A study name names its output folder: letters, digits, `-`, `_`, `.`.
pub fn check_study_name(name: &str) -> Result<(), String> {
    if name.is_empty()
        || name == "."
        || name == ".."
        || !name
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch))
    {
        return Err(format!(
            "name `{name}` is not a usable study name; expected letters, digits, `-`, `_` \
             or `.` (it names the output folder)"
        ));
    }
    Ok(())
}

impl Study {
    /// Read and expand the study file at `path`.
    pub fn load(path: &Path) -> Result<Study, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|source| SweepError::Io {
            path: path.to_owned(),
            source,
        })?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Study::from_str(&text, &path.display().to_string(), &name, path.parent())
    }

    /// Read and expand study text. `origin` names it in errors;
    /// `default_name` is the name when the text gives none; the base scenario
    /// is looked up relative to `base_dir`.
    pub fn from_str(
        text: &str,
        origin: &str,
        default_name: &str,
        base_dir: Option<&Path>,
    ) -> Result<Study, SweepError> {
        if let Ok(table) = text.parse::<toml::Table>()
            && table.contains_key("optimize")
        {
            return Err(SweepError::Study {
                origin: origin.to_owned(),
                message: "this study has an `[optimize]` section: it is an optimisation, run it \
                          with `offload-twin optimize` (docs/studies.md)"
                    .to_owned(),
            });
        }
        let file: StudyFile = toml::from_str(text).map_err(|e| SweepError::Study {
            origin: origin.to_owned(),
            message: e.to_string(),
        })?;
        let bad = |message: String| SweepError::Study {
            origin: origin.to_owned(),
            message,
        };
        if file.axis.is_empty() {
            return Err(bad("a study needs at least one `[[axis]]`".to_owned()));
        }
        let mut axes = Vec::with_capacity(file.axis.len());
        for (i, spec) in file.axis.iter().enumerate() {
            let values =
                expand_axis(spec).map_err(|m| bad(format!("axis[{i}] `{}`: {m}", spec.path)))?;
            if axes.iter().any(|a: &Axis| a.path == spec.path) {
                return Err(bad(format!(
                    "axis[{i}]: path `{}` is swept twice",
                    spec.path
                )));
            }
            axes.push(Axis {
                path: spec.path.clone(),
                values,
            });
        }
        if let Some(n) = file.seeds {
            if n == 0 {
                return Err(bad(
                    "seeds = 0: a study replicates each point at least once (allowed range [1, …])"
                        .to_owned(),
                ));
            }
            if let Some(i) = axes.iter().position(|a| a.path == SEED_PATH) {
                return Err(bad(format!(
                    "axis[{i}] sweeps `{SEED_PATH}` and `seeds = {n}` replicates over it too; \
                     keep one of them"
                )));
            }
        }
        let design_count = match file.combine {
            Combine::Grid => axes
                .iter()
                .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
                .unwrap_or(usize::MAX),
            Combine::Zip => {
                let n = axes[0].values.len();
                if let Some(a) = axes.iter().find(|a| a.values.len() != n) {
                    return Err(bad(format!(
                        "combine = \"zip\" needs axes of equal length: `{}` has {} values, \
                         `{}` has {}",
                        axes[0].path,
                        n,
                        a.path,
                        a.values.len()
                    )));
                }
                n
            }
        };
        let run_count = design_count
            .checked_mul(file.seeds.unwrap_or(1))
            .unwrap_or(usize::MAX);
        if run_count > MAX_RUNS {
            return Err(bad(format!(
                "the axes expand to {run_count} runs; at most {MAX_RUNS} are allowed"
            )));
        }
        for (i, plot) in file.plot.iter().enumerate() {
            if plot.y.is_empty() {
                return Err(bad(format!("plot[{i}]: `y` names no column")));
            }
            if plot.kind != PlotKind::Histogram && plot.x.is_empty() {
                return Err(bad(format!("plot[{i}]: `x` names no column")));
            }
            let x = (plot.kind != PlotKind::Histogram).then(|| ("x".to_owned(), &plot.x));
            let ys = plot
                .y
                .iter()
                .enumerate()
                .map(|(j, y)| (format!("y[{j}]"), y));
            let group = plot.group.as_ref().map(|g| ("group".to_owned(), g));
            let mut axis_paths: Vec<String> = axes.iter().map(|a| a.path.clone()).collect();
            if file.seeds.is_some() {
                axis_paths.push(SEED_PATH.to_owned());
            }
            for (field, name) in x.into_iter().chain(ys).chain(group) {
                check_plot_column(name, &axis_paths)
                    .map_err(|m| bad(format!("plot[{i}].{field}: {m}")))?;
            }
        }
        let base = resolve_base(&file.base, base_dir).map_err(bad)?;
        let name = file.name.clone().unwrap_or_else(|| default_name.to_owned());
        check_study_name(&name).map_err(bad)?;
        let base_sha256 = Scenario::source(&base)
            .map(|source| sha256_hex(source.text.as_bytes()))
            .unwrap_or_default();
        Ok(Study {
            study_sha256: sha256_hex(text.as_bytes()),
            base_sha256,
            name,
            description: file.description,
            base,
            set: file.set,
            combine: file.combine,
            axes,
            seeds: file.seeds,
            plots: file.plot,
        })
    }

    /// Number of design points (runs without the replicates).
    pub fn design_count(&self) -> usize {
        match self.combine {
            Combine::Grid => self.axes.iter().map(|a| a.values.len()).product(),
            Combine::Zip => self.axes.first().map_or(0, |a| a.values.len()),
        }
    }

    /// Number of runs of the whole study: design points × replicates.
    pub fn run_count(&self) -> usize {
        self.design_count() * self.seeds.unwrap_or(1)
    }

    /// Every run of the study, in `run_id` order.
    pub fn runs(&self) -> Vec<RunSpec> {
        (0..self.run_count()).map(|i| self.run(i)).collect()
    }

    /// The run with index `run_id` (< [`Study::run_count`]): design point
    /// `run_id / seeds`, seed `run_id % seeds` (the seed varies fastest).
    pub fn run(&self, run_id: usize) -> RunSpec {
        let replicates = self.seeds.unwrap_or(1);
        let (point, seed) = (run_id / replicates, run_id % replicates);
        let mut values: Vec<String> = match self.combine {
            Combine::Zip => self.axes.iter().map(|a| a.values[point].clone()).collect(),
            Combine::Grid => {
                // Mixed radix, last axis fastest.
                let mut rest = point;
                let mut values = vec![String::new(); self.axes.len()];
                for (slot, axis) in values.iter_mut().zip(&self.axes).rev() {
                    let n = axis.values.len();
                    *slot = axis.values[rest % n].clone();
                    rest /= n;
                }
                values
            }
        };
        if self.seeds.is_some() {
            values.push(seed.to_string());
        }
        RunSpec { run_id, values }
    }

    /// The parameter columns of `results.csv`: the axis paths in order, then
    /// `sim.seed` when the study has `seeds`.
    pub fn axis_paths(&self) -> Vec<String> {
        let mut paths: Vec<String> = self.axes.iter().map(|a| a.path.clone()).collect();
        if self.seeds.is_some() {
            paths.push(SEED_PATH.to_owned());
        }
        paths
    }
}

/// Expand one axis into TOML value texts: its one source of values (`values`,
/// `range` or `random`) is found and expanded in a single match.
fn expand_axis(spec: &AxisSpec) -> Result<Vec<String>, String> {
    let numbers = |xs: Vec<f64>| -> Result<Vec<String>, String> {
        match xs.iter().find(|x| !x.is_finite()) {
            Some(x) => Err(format!(
                "the axis reaches {x}: its bounds are too far apart to be represented"
            )),
            None => Ok(xs.into_iter().map(float_text).collect()),
        }
    };
    let values: Vec<String> = match (&spec.values, &spec.range, &spec.random) {
        (Some(values), None, None) => {
            if values.len() > MAX_RUNS {
                return Err(format!(
                    "{} values; at most {MAX_RUNS} are allowed",
                    values.len()
                ));
            }
            values.iter().map(value_text).collect::<Result<_, _>>()?
        }
        (None, Some(range), None) => numbers(expand_range(range)?)?,
        (None, None, Some(random)) => numbers(expand_random(random)?)?,
        _ => return Err("give exactly one of `values`, `range` and `random`".to_owned()),
    };
    if values.is_empty() {
        return Err("the axis has no values".to_owned());
    }
    Ok(values)
}

/// `start..=stop` by count or step.
pub fn expand_range(range: &RangeSpec) -> Result<Vec<f64>, String> {
    if !(range.start.is_finite() && range.stop.is_finite()) {
        return Err(format!(
            "range start {} and stop {} must be finite numbers",
            range.start, range.stop
        ));
    }
    match (range.count, range.step) {
        (Some(count), None) => {
            // Checked before anything is allocated: `count` may be any u64.
            if count == 0 || count > MAX_RUNS {
                return Err(format!(
                    "range count = {count} is out of range; allowed range [1, {MAX_RUNS}]"
                ));
            }
            if count == 1 {
                return Ok(vec![range.start]);
            }
            let span = range.stop - range.start;
            Ok((0..count)
                .map(|i| range.start + span * i as f64 / (count - 1) as f64)
                .collect())
        }
        (None, Some(step)) => {
            if !(step.is_finite() && step > 0.0) {
                return Err(format!("range step {step} must be a positive number"));
            }
            if range.stop < range.start {
                return Err(format!(
                    "range stop {} is below start {}; with `step` it must not be",
                    range.stop, range.start
                ));
            }
            // Counted in floating point and checked before the cast and the
            // allocation: a tiny step gives an astronomically long axis.
            let n = ((range.stop - range.start) / step + 1e-9).floor() + 1.0;
            if !(n <= MAX_RUNS as f64) {
                return Err(format!(
                    "range from {:?} to {:?} by step {step:?} has {n:e} values; at most \
                     {MAX_RUNS} are allowed (choose a larger step)",
                    range.start, range.stop
                ));
            }
            let n = n as usize;
            Ok((0..n).map(|i| range.start + step * i as f64).collect())
        }
        _ => Err("give exactly one of range `count` and `step`".to_owned()),
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, portable generator, enough
/// for choosing sample points, and the same on every platform.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 bits.
    fn next_unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `count` uniform (or log-uniform) samples in [min, max).
pub fn expand_random(random: &RandomSpec) -> Result<Vec<f64>, String> {
    if !(random.min.is_finite() && random.max.is_finite() && random.max > random.min) {
        return Err(format!(
            "random needs finite min < max; got min {} and max {}",
            random.min, random.max
        ));
    }
    if random.count == 0 || random.count > MAX_RUNS {
        return Err(format!(
            "random count {} is outside [1, {MAX_RUNS}]",
            random.count
        ));
    }
    if random.log && random.min <= 0.0 {
        return Err(format!("log = true needs min > 0; got min {}", random.min));
    }
    let mut rng = SplitMix64(random.seed);
    Ok((0..random.count)
        .map(|_| {
            let u = rng.next_unit();
            if random.log {
                (random.min.ln() + u * (random.max.ln() - random.min.ln())).exp()
            } else {
                random.min + u * (random.max - random.min)
            }
        })
        .collect())
}

/// A number as TOML float text that reads back to the same `f64` (`1.0`,
/// `0.15`, `1e-7`).
pub fn float_text(x: f64) -> String {
    // `{:?}` is the shortest text that reads back exactly and always has a
    // `.` or an exponent, so TOML reads a float.
    format!("{x:?}")
}

/// A TOML value as the text of a `--set` value (a sweep's `values`, an
/// optimisation's choices).
pub fn value_text(value: &toml::Value) -> Result<String, String> {
    match value {
        toml::Value::Float(x) if !x.is_finite() => Err(format!("value {x} is not a finite number")),
        toml::Value::Float(x) => Ok(float_text(*x)),
        toml::Value::String(s) => {
            serde_json::to_string(s).map_err(|e| format!("string {s:?}: {e}"))
        }
        other => Ok(other.to_string()),
    }
}

/// The text of a `--set` value as it goes into a CSV cell: strings without
/// their quotes, everything else as written.
pub fn cell_text(value_text: &str) -> String {
    serde_json::from_str::<String>(value_text).unwrap_or_else(|_| value_text.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study(text: &str) -> Result<Study, SweepError> {
        Study::from_str(text, "test.toml", "test", None)
    }

    #[test]
    fn grid_is_the_cartesian_product_last_axis_fastest() {
        let s = study(
            r#"
            base = "magnecko-moon-rig-walk"
            [[axis]]
            path = "a"
            values = [1, 2]
            [[axis]]
            path = "b"
            values = ["x", "y", "z"]
            "#,
        )
        .unwrap();
        assert_eq!(s.run_count(), 6);
        let runs = s.runs();
        assert_eq!(runs[0].values, vec!["1", "\"x\""]);
        assert_eq!(runs[1].values, vec!["1", "\"y\""]);
        assert_eq!(runs[3].values, vec!["2", "\"x\""]);
        assert_eq!(runs[5].values, vec!["2", "\"z\""]);
        // Every combination exactly once.
        let mut all: Vec<_> = runs.iter().map(|r| r.values.join(",")).collect();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), 6);
    }

    #[test]
    fn seeds_replicate_every_design_point_with_the_seed_fastest() {
        for combine in ["grid", "zip"] {
            let s = study(&format!(
                r#"
                base = "b"
                combine = "{combine}"
                seeds = 3
                [[axis]]
                path = "a"
                values = [1.0, 2.0]
                [[plot]]
                x = "sim.seed"
                y = ["mean_power_w"]
                "#
            ))
            .unwrap();
            assert_eq!((s.design_count(), s.run_count()), (2, 6));
            assert_eq!(s.axis_paths(), ["a", "sim.seed"]);
            let values: Vec<String> = s.runs().iter().map(|r| r.values.join(",")).collect();
            assert_eq!(
                values,
                ["1.0,0", "1.0,1", "1.0,2", "2.0,0", "2.0,1", "2.0,2"]
            );
            let overrides = s.run(4).overrides(&s, &[]);
            assert_eq!(overrides, ["a=2.0", "sim.seed=1"]);
        }
        let err = study(
            r#"
            base = "b"
            seeds = 2
            [[axis]]
            path = "sim.seed"
            values = [0, 1]
            "#,
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("keep one of them"), "{err}");
        let err = study("base = \"b\"\nseeds = 0\n[[axis]]\npath = \"a\"\nvalues = [1]\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("seeds = 0"), "{err}");
    }

    #[test]
    fn zip_pairs_axes_and_rejects_unequal_lengths() {
        let s = study(
            r#"
            base = "b"
            combine = "zip"
            [[axis]]
            path = "a"
            values = [1.0, 2.0]
            [[axis]]
            path = "b"
            random = { min = 0.0, max = 1.0, count = 2, seed = 3 }
            "#,
        )
        .unwrap();
        assert_eq!(s.run_count(), 2);
        assert_eq!(s.run(1).values[0], "2.0");
        let err = study(
            r#"
            base = "b"
            combine = "zip"
            [[axis]]
            path = "a"
            values = [1.0, 2.0]
            [[axis]]
            path = "b"
            values = [1.0]
            "#,
        )
        .unwrap_err();
        assert!(err.to_string().contains("equal length"), "{err}");
    }

    #[test]
    fn range_by_count_includes_both_ends() {
        let v = expand_range(&RangeSpec {
            start: 1.2,
            stop: 3.0,
            count: Some(7),
            step: None,
        })
        .unwrap();
        assert_eq!(v.len(), 7);
        assert_eq!(v[0], 1.2);
        assert!((v[6] - 3.0).abs() < 1e-12);
        assert!((v[1] - 1.5).abs() < 1e-12);
    }

    #[test]
    fn range_by_step_includes_stop_on_the_grid() {
        let v = expand_range(&RangeSpec {
            start: 0.0,
            stop: 0.3,
            count: None,
            step: Some(0.1),
        })
        .unwrap();
        assert_eq!(v.len(), 4);
        assert!((v[3] - 0.3).abs() < 1e-12);
        assert!(
            expand_range(&RangeSpec {
                start: 0.0,
                stop: 1.0,
                count: None,
                step: Some(-0.1)
            })
            .is_err()
        );
    }

    #[test]
    fn random_samples_are_reproducible_and_in_bounds() {
        let spec = RandomSpec {
            min: 0.05,
            max: 0.15,
            count: 200,
            seed: 42,
            log: false,
        };
        let a = expand_random(&spec).unwrap();
        let b = expand_random(&spec).unwrap();
        assert_eq!(a, b);
        assert!(a.iter().all(|x| (0.05..0.15).contains(x)));
        // Roughly uniform: the mean of 200 samples is near the middle.
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        assert!((mean - 0.10).abs() < 0.01, "mean {mean}");
        let other = expand_random(&RandomSpec { seed: 43, ..spec }).unwrap();
        assert_ne!(a, other);
    }

    #[test]
    fn log_random_needs_positive_bounds() {
        let spec = RandomSpec {
            min: 0.0,
            max: 1.0,
            count: 3,
            seed: 0,
            log: true,
        };
        assert!(expand_random(&spec).unwrap_err().contains("min > 0"));
        let v = expand_random(&RandomSpec { min: 1e-3, ..spec }).unwrap();
        assert!(v.iter().all(|x| (1e-3..1.0).contains(x)));
    }

    #[test]
    fn an_axis_needs_exactly_one_source_of_values() {
        let err = study(
            r#"
            base = "b"
            [[axis]]
            path = "a"
            values = [1]
            range = { start = 0.0, stop = 1.0, count = 2 }
            "#,
        )
        .unwrap_err();
        assert!(err.to_string().contains("exactly one"), "{err}");
        let err = study("base = \"b\"\n").unwrap_err();
        assert!(err.to_string().contains("at least one"), "{err}");
        let err = study("base = \"b\"\n[[axis]]\npath = \"a\"\nvalue = [1]\n").unwrap_err();
        assert!(err.to_string().contains("value"), "{err}");
    }

    #[test]
    fn overrides_put_axes_after_fixed_sets_and_the_command_line_last() {
        let s = study(
            r#"
            base = "b"
            set = ["sim.duration_s=2.0"]
            [[axis]]
            path = "rig.gantry.mode"
            values = ["passive"]
            "#,
        )
        .unwrap();
        let o = s.run(0).overrides(&s, &["sim.seed=3".to_owned()]);
        assert_eq!(
            o,
            vec![
                "sim.duration_s=2.0",
                "rig.gantry.mode=\"passive\"",
                "sim.seed=3"
            ]
        );
        assert_eq!(cell_text("\"passive\""), "passive");
        assert_eq!(cell_text("1.5"), "1.5");
    }

    #[test]
    fn an_optimisation_study_is_refused_naming_the_command_that_runs_it() {
        let e = study("base = \"b\"\n[[axis]]\npath = \"a\"\nmin = 0.0\nmax = 1.0\n[optimize]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("offload-twin optimize"), "{e}");
    }

    #[test]
    fn float_text_reads_back_as_the_same_float() {
        for x in [1.0, 0.1, 1e-7, 2.5e10, -3.25] {
            let text = float_text(x);
            let v: toml::Value = toml::from_str(&format!("v = {text}")).unwrap();
            assert_eq!(v["v"].as_float(), Some(x), "{text}");
        }
    }

    #[test]
    fn a_misspelled_plot_column_is_an_error_at_load_naming_the_closest() {
        let text = |y: &str| {
            format!(
                "base = \"b\"\n[[axis]]\npath = \"rig.guide.friction_coefficient\"\nvalues = [0.1]\n\
                 [[plot]]\nx = \"rig.guide.friction_coefficient\"\ny = [\"{y}\"]\n"
            )
        };
        assert!(study(&text("offload_hysteresis_n")).is_ok());
        assert!(study(&text("run_id")).is_ok());
        let e = study(&text("offload_hysteresis")).unwrap_err().to_string();
        assert!(
            e.contains("plot[0].y[0]") && e.contains("did you mean `offload_hysteresis_n`"),
            "{e}"
        );
        let e = study(&text("rig.guide.friction_coeficient"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("did you mean `rig.guide.friction_coefficient`"),
            "{e}"
        );
    }
}
