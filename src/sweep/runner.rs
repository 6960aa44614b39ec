//! Running a study: validate every run, skip the finished ones on resume,
//! run the rest in parallel (rayon) with a progress bar (indicatif), and
//! append each row to `results.csv` the moment its run finishes.
//!
//! The runner does not know what a run is: it is handed a function from a
//! validated [`Scenario`] to its [`Figures`] (one `results.csv` column per
//! figure), so the machinery is tested with a cheap stand-in and used with
//! the coupled simulation ([`super::simulate`]).

use std::collections::BTreeSet;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::error::SweepError;
use super::results::{Header, RESULTS_FILE, ResultsWriter};
use super::study::{PlotSpec, RunSpec, Study, cell_text};
use crate::figures::Figures;
use crate::scenario::Scenario;

/// Name of the manifest a sweep writes beside `results.csv`.
pub const MANIFEST_FILE: &str = "sweep.json";

/// A deterministic part of a study: run `run_id` belongs to shard
/// `run_id % count`. Indices are 0-based, as Slurm's
/// `SLURM_ARRAY_TASK_ID` (with `--array=0-N-1`) and Kubernetes'
/// `JOB_COMPLETION_INDEX` are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, in `0..count`.
    pub index: usize,
    /// Number of shards, at least 1.
    pub count: usize,
}

impl Default for Shard {
    /// The whole study.
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

impl Shard {
    /// Parse `K/N` (0 ≤ K < N).
    pub fn parse(arg: &str) -> Result<Shard, SweepError> {
        let bad = |message: String| SweepError::Shard {
            arg: arg.to_owned(),
            message,
        };
        let (k, n) = arg
            .split_once('/')
            .ok_or_else(|| bad("expected `K/N`, e.g. `--shard 0/4`".to_owned()))?;
        let index = k
            .trim()
            .parse::<usize>()
            .map_err(|_| bad(format!("K `{k}` is not a whole number")))?;
        let count = n
            .trim()
            .parse::<usize>()
            .map_err(|_| bad(format!("N `{n}` is not a whole number")))?;
        if count == 0 {
            return Err(bad("N must be at least 1".to_owned()));
        }
        if index >= count {
            return Err(bad(format!(
                "K = {index} must be in 0..{count} (shards are numbered from 0)"
            )));
        }
        Ok(Shard { index, count })
    }

    /// Whether run `run_id` belongs to this shard.
    pub fn contains(&self, run_id: usize) -> bool {
        run_id % self.count == self.index
    }

    /// Whether this is the whole study.
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// An axis as `sweep.json` records it: its path and every value.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct AxisRecord {
    /// Dotted scenario path.
    pub path: String,
    /// The values, as TOML value text.
    pub values: Vec<String>,
}

/// What `sweep.json` records: enough for `merge` and `plot` to read the
/// results without the study file, and the provenance of the results (the
/// binary's version, the study and base files' hashes, the command line's
/// overrides, the shard and the axes), which `--resume` and `merge` check so
/// that runs of different settings never end up in one file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Study name.
    pub study: String,
    /// What the study asks.
    pub description: String,
    /// The base scenario as resolved.
    pub base: PathBuf,
    /// Version of the `offload-twin` that ran the sweep (empty in folders
    /// written before it was recorded).
    #[serde(default)]
    pub version: String,
    /// SHA-256 of the study file's text, hex.
    #[serde(default)]
    pub study_sha256: String,
    /// SHA-256 of the base scenario's text, hex.
    #[serde(default)]
    pub base_sha256: String,
    /// The command line's `--set` overrides, applied to every run after the
    /// axes, in order.
    #[serde(default)]
    pub overrides: Vec<String>,
    /// Runs in the whole study.
    pub run_count: usize,
    /// The shard this folder holds.
    pub shard: Shard,
    /// The axes and their values.
    #[serde(default)]
    pub axes: Vec<AxisRecord>,
    /// Replicates per design point (the study's `seeds`: `sim.seed` = 0 …
    /// N−1), `null` when the study has none.
    #[serde(default)]
    pub seeds: Option<usize>,
    /// Parameter columns.
    pub params: Vec<String>,
    /// Metric columns.
    pub metrics: Vec<String>,
    /// The study's plots.
    pub plots: Vec<PlotSpec>,
}

/// The version string recorded in `sweep.json`.
pub fn binary_version() -> String {
    format!("offload-twin {}", env!("CARGO_PKG_VERSION"))
}

impl Manifest {
    /// Read `DIR/sweep.json`.
    pub fn read(dir: &Path) -> Result<Manifest, SweepError> {
        let path = dir.join(MANIFEST_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| SweepError::Io {
            path: path.clone(),
            source,
        })?;
        let manifest: Manifest = serde_json::from_str(&text).map_err(|e| SweepError::Results {
            path: path.clone(),
            message: format!("not a sweep manifest: {e}"),
        })?;
        // A hand-edited or corrupt manifest must not make `merge` divide by
        // zero or list 10^19 missing runs.
        let bad = |message: String| SweepError::Results {
            path: path.clone(),
            message,
        };
        if manifest.run_count > super::study::MAX_RUNS {
            return Err(bad(format!(
                "run_count = {} is out of range; allowed range [0, {}]",
                manifest.run_count,
                super::study::MAX_RUNS
            )));
        }
        if manifest.shard.count == 0 || manifest.shard.index >= manifest.shard.count {
            return Err(bad(format!(
                "shard {}/{} is not a shard: K must be in 0..N, N at least 1",
                manifest.shard.index, manifest.shard.count
            )));
        }
        Ok(manifest)
    }

    /// Write `DIR/sweep.json`.
    pub fn write(&self, dir: &Path) -> Result<(), SweepError> {
        let path = dir.join(MANIFEST_FILE);
        let text = serde_json::to_string_pretty(self).map_err(|e| SweepError::Results {
            path: path.clone(),
            message: e.to_string(),
        })?;
        std::fs::write(&path, text + "\n").map_err(|source| SweepError::Io { path, source })
    }

    /// The manifest of `study` run as `shard` with the command line's
    /// `overrides`.
    pub fn of(
        study: &Study,
        shard: Shard,
        overrides: &[String],
        metric_names: &[String],
    ) -> Manifest {
        Manifest {
            study: study.name.clone(),
            description: study.description.clone(),
            base: study.base.clone(),
            version: binary_version(),
            study_sha256: study.study_sha256.clone(),
            base_sha256: study.base_sha256.clone(),
            overrides: overrides.to_vec(),
            run_count: study.run_count(),
            shard,
            axes: study
                .axes
                .iter()
                .map(|a| AxisRecord {
                    path: a.path.clone(),
                    values: a.values.clone(),
                })
                .collect(),
            seeds: study.seeds,
            params: study.axis_paths(),
            metrics: metric_names.to_vec(),
            plots: study.plots.clone(),
        }
    }

    /// The first way in which `other` was made differently from `self`, as
    /// "what: here …, there …", or `None` when both hold runs of the same
    /// study made the same way. The shard is compared only when
    /// `same_shard`.
    pub fn difference(&self, other: &Manifest, same_shard: bool) -> Option<String> {
        let list = |v: &[String]| {
            if v.is_empty() {
                "none".to_owned()
            } else {
                v.iter()
                    .map(|s| format!("`--set {s}`"))
                    .collect::<Vec<_>>()
                    .join(" ")
            }
        };
        let or_unrecorded = |s: &str| {
            if s.is_empty() {
                "(not recorded)".to_owned()
            } else {
                s.to_owned()
            }
        };
        if self.version != other.version {
            return Some(format!(
                "the binary's version: {} against {}",
                or_unrecorded(&self.version),
                or_unrecorded(&other.version)
            ));
        }
        if self.study != other.study {
            return Some(format!(
                "the study's name: `{}` against `{}`",
                self.study, other.study
            ));
        }
        if self.study_sha256 != other.study_sha256 {
            return Some(format!(
                "the study file's SHA-256: {} against {} (the study file was changed)",
                or_unrecorded(&self.study_sha256),
                or_unrecorded(&other.study_sha256)
            ));
        }
        if self.base_sha256 != other.base_sha256 {
            return Some(format!(
                "the base scenario's SHA-256: {} against {} (the base scenario {} was changed)",
                or_unrecorded(&self.base_sha256),
                or_unrecorded(&other.base_sha256),
                other.base.display()
            ));
        }
        if self.overrides != other.overrides {
            return Some(format!(
                "the command line's overrides: {} against {}",
                list(&self.overrides),
                list(&other.overrides)
            ));
        }
        if self.axes != other.axes {
            let what = self
                .axes
                .iter()
                .zip(&other.axes)
                .find(|(a, b)| a != b)
                .map(|(a, b)| {
                    if a.path != b.path {
                        format!("axis `{}` against axis `{}`", a.path, b.path)
                    } else {
                        format!(
                            "axis `{}` with {} values [{}] against {} values [{}]",
                            a.path,
                            a.values.len(),
                            preview(&a.values),
                            b.values.len(),
                            preview(&b.values)
                        )
                    }
                })
                .unwrap_or_else(|| {
                    format!("{} axes against {}", self.axes.len(), other.axes.len())
                });
            return Some(format!("the axes: {what}"));
        }
        if self.seeds != other.seeds {
            let n = |s: Option<usize>| s.map_or("none".to_owned(), |n| n.to_string());
            return Some(format!(
                "the replicates (`seeds`): {} against {}",
                n(self.seeds),
                n(other.seeds)
            ));
        }
        if self.run_count != other.run_count {
            return Some(format!(
                "the run count: {} against {}",
                self.run_count, other.run_count
            ));
        }
        if self.header() != other.header() {
            return Some(format!(
                "the columns: {} against {}",
                self.header().columns().join(","),
                other.header().columns().join(",")
            ));
        }
        if same_shard && self.shard != other.shard {
            return Some(format!(
                "the shard: --shard {} against --shard {}",
                self.shard, other.shard
            ));
        }
        None
    }

    /// The results header.
    pub fn header(&self) -> Header {
        Header {
            params: self.params.clone(),
            metrics: self.metrics.clone(),
        }
    }
}

/// The first few of `values`, for messages.
fn preview(values: &[String]) -> String {
    const SHOWN: usize = 4;
    let mut shown: Vec<String> = values.iter().take(SHOWN).map(|v| cell_text(v)).collect();
    if values.len() > SHOWN {
        shown.push("…".to_owned());
    }
    shown.join(", ")
}

/// A run with its validated scenario.
#[derive(Debug, Clone)]
pub struct PreparedRun {
    /// Which run.
    pub spec: RunSpec,
    /// Its scenario, with every override applied and validated.
    pub scenario: Scenario,
}

/// Build and validate the scenario of every run of the study (all shards,
/// so that a typo fails on every node alike), and keep those of `shard`.
/// Any invalid run fails the whole preparation, listing every invalid run.
/// `extra` are command-line `--set` overrides applied last.
pub fn prepare(
    study: &Study,
    shard: Shard,
    extra: &[String],
) -> Result<Vec<PreparedRun>, SweepError> {
    let runs = study.runs();
    let total = runs.len();
    // The base is read once, not once per run.
    let source = Scenario::source(&study.base).map_err(|e| SweepError::Study {
        origin: study.name.clone(),
        message: format!("base scenario: {e}"),
    })?;
    let checked: Vec<Result<PreparedRun, String>> = runs
        .into_par_iter()
        .map(|spec| {
            let overrides = spec.overrides(study, extra);
            match source.scenario(&overrides) {
                Ok(scenario) => Ok(PreparedRun { spec, scenario }),
                Err(e) => Err(format!(
                    "run {} ({}): {e}",
                    spec.run_id,
                    describe(study, &spec)
                )),
            }
        })
        .collect();
    let mut errors = Vec::new();
    let mut prepared = Vec::new();
    for outcome in checked {
        match outcome {
            Ok(run) if shard.contains(run.spec.run_id) => prepared.push(run),
            Ok(_) => {}
            Err(message) => errors.push(message),
        }
    }
    if !errors.is_empty() {
        // The same mistake usually repeats on every run: show a few.
        const SHOWN: usize = 5;
        let invalid = errors.len();
        let more = errors.len().saturating_sub(SHOWN);
        let mut shown: Vec<String> = errors.iter().take(SHOWN).cloned().collect();
        if more > 0 {
            shown.push(format!("… and {more} more"));
        }
        return Err(SweepError::InvalidRuns {
            invalid,
            total,
            errors: shown,
        });
    }
    Ok(prepared)
}

/// `path=value, …` of a run, for messages.
pub fn describe(study: &Study, spec: &RunSpec) -> String {
    study
        .axis_paths()
        .iter()
        .zip(&spec.values)
        .map(|(path, v)| format!("{path}={}", cell_text(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Runs at the same time (rayon threads), at least 1.
    pub jobs: usize,
    /// Which part of the study.
    pub shard: Shard,
    /// Append to an existing `results.csv` and skip the runs it already has.
    pub resume: bool,
    /// With `resume`, run again the runs recorded as failed.
    pub retry_failed: bool,
    /// Draw a progress bar on standard error (when it is a terminal).
    pub progress: bool,
    /// The command line's `--set` overrides (recorded in `sweep.json` and
    /// checked on `--resume`).
    pub overrides: Vec<String>,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            jobs: 1,
            shard: Shard::default(),
            resume: false,
            retry_failed: false,
            progress: false,
            overrides: Vec::new(),
        }
    }
}

/// What a sweep did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepReport {
    /// Runs in the whole study.
    pub study_runs: usize,
    /// Runs in this shard.
    pub shard_runs: usize,
    /// Runs skipped because `results.csv` had them.
    pub skipped: usize,
    /// Runs that ran now.
    pub ran: usize,
    /// Of those, how many failed.
    pub failed: usize,
    /// Wall time of the runs, s.
    pub wall_s: f64,
    /// The results file.
    pub results: PathBuf,
}

/// Run the prepared runs of `study` with `run`, `opts.jobs` at a time, and
/// append each row to `out_dir/results.csv` as it finishes. A run that
/// returns an error or panics is recorded as failed and the sweep goes on.
/// Without `resume`, an existing `results.csv` is an error (nothing is
/// overwritten).
pub fn run_sweep<F>(
    study: &Study,
    runs: Vec<PreparedRun>,
    out_dir: &Path,
    opts: &SweepOptions,
    run: F,
) -> Result<SweepReport, SweepError>
where
    F: Fn(&PreparedRun) -> Result<Figures, String> + Sync,
{
    std::fs::create_dir_all(out_dir).map_err(|source| SweepError::Io {
        path: out_dir.to_owned(),
        source,
    })?;
    let manifest = Manifest::of(study, opts.shard, &opts.overrides, &crate::figures::names());
    let header = manifest.header();
    let results_path = out_dir.join(RESULTS_FILE);
    let (writer, done) = if results_path.exists() {
        if !opts.resume {
            return Err(SweepError::Results {
                path: results_path,
                message: "exists already; pass --resume to continue that sweep, or choose \
                          another --out"
                    .to_owned(),
            });
        }
        // Only the same study, made the same way, may be continued: the
        // folder's provenance must match this sweep's.
        let manifest_path = out_dir.join(MANIFEST_FILE);
        if !manifest_path.exists() {
            return Err(SweepError::Mismatch {
                path: manifest_path,
                message: "is missing, so nothing tells which study and settings made \
                          results.csv; cannot resume (choose another --out)"
                    .to_owned(),
            });
        }
        let existing = Manifest::read(out_dir)?;
        if let Some(difference) = existing.difference(&manifest, true) {
            return Err(SweepError::Mismatch {
                path: manifest_path,
                message: format!(
                    "cannot resume: this folder's runs differ from this sweep in {difference} \
                     (folder first, this sweep second); resume with the same study, \
                     overrides and shard, or choose another --out"
                ),
            });
        }
        let (writer, rows) = ResultsWriter::resume(&results_path, &header)?;
        if let Some(row) = rows.iter().find(|r| !opts.shard.contains(r.run_id)) {
            return Err(SweepError::Mismatch {
                path: results_path,
                message: format!(
                    "cannot resume: run {} does not belong to shard {}",
                    row.run_id, opts.shard
                ),
            });
        }
        let done: BTreeSet<usize> = rows
            .iter()
            .filter(|r| r.is_ok() || !opts.retry_failed)
            .map(|r| r.run_id)
            .collect();
        (writer, done)
    } else {
        (
            ResultsWriter::create(&results_path, &header)?,
            BTreeSet::new(),
        )
    };
    manifest.write(out_dir)?;

    let shard_runs = runs.len();
    let todo: Vec<PreparedRun> = runs
        .into_iter()
        .filter(|r| !done.contains(&r.spec.run_id))
        .collect();
    let skipped = shard_runs - todo.len();

    let bar = if opts.progress {
        ProgressBar::with_draw_target(Some(todo.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} runs, eta {eta} {msg}",
    ) {
        bar.set_style(style);
    }
    bar.set_prefix(study.name.clone());

    let threads = worker_threads(opts.jobs, todo.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SweepError::Results {
            path: results_path.clone(),
            message: format!("cannot start {threads} worker threads: {e}"),
        })?;
    let writer = Mutex::new(writer);
    let failed = Mutex::new(0usize);
    let write_error: Mutex<Option<SweepError>> = Mutex::new(None);
    let start = Instant::now();
    pool.install(|| {
        // One run per task, so that slow runs do not hold up a whole chunk.
        todo.par_iter().with_max_len(1).for_each(|prepared| {
            if write_error.lock().map(|e| e.is_some()).unwrap_or(true) {
                return; // the results file is broken: stop starting runs
            }
            let outcome = match catch_unwind(AssertUnwindSafe(|| run(prepared))) {
                Ok(outcome) => outcome,
                Err(panic) => Err(format!("the run panicked: {}", panic_message(&panic))),
            };
            if let Err(message) = &outcome {
                if let Ok(mut n) = failed.lock() {
                    *n += 1;
                }
                bar.suspend(|| {
                    crate::errln!(
                        "run {} ({}) failed: {message}",
                        prepared.spec.run_id,
                        describe(study, &prepared.spec)
                    )
                });
            }
            let params = prepared.spec.values.iter().map(|v| cell_text(v)).collect();
            let row = header.row(prepared.spec.run_id, params, &outcome);
            let appended = match writer.lock() {
                Ok(mut w) => w.append(&row),
                Err(_) => Err(SweepError::Results {
                    path: results_path.clone(),
                    message: "the writer was poisoned by a panic".to_owned(),
                }),
            };
            if let Err(e) = appended
                && let Ok(mut slot) = write_error.lock()
            {
                slot.get_or_insert(e);
            }
            bar.inc(1);
        });
    });
    bar.finish_and_clear();
    if let Some(e) = write_error.into_inner().ok().flatten() {
        return Err(e);
    }
    Ok(SweepReport {
        study_runs: study.run_count(),
        shard_runs,
        skipped,
        ran: todo.len(),
        failed: failed.into_inner().unwrap_or(0),
        wall_s: start.elapsed().as_secs_f64(),
        results: results_path,
    })
}

/// Most worker threads per CPU core: runs are CPU-bound, so more only
/// costs memory and start-up time.
pub const MAX_THREADS_PER_CORE: usize = 4;

/// Worker threads for `jobs` requested and `runs` to do: at least 1, at
/// most one per run and [`MAX_THREADS_PER_CORE`] per core (`--jobs 100000`
/// on a 3-run study starts 3 threads, not 100,000).
pub fn worker_threads(jobs: usize, runs: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    jobs.min(runs)
        .min(cores.saturating_mul(MAX_THREADS_PER_CORE))
        .max(1)
}

/// The text of a panic payload.
pub(crate) fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::Figure;
    use crate::sweep::results::{Results, STATUS_FAILED};

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("offload-twin-runner-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    /// A study over two real scenario fields of a built-in scenario: the
    /// scenario is really built and validated, only the run is a stand-in.
    fn study() -> Study {
        Study::from_str(
            r#"
            base = "magnecko-moon-rig-walk"
            set = ["sim.duration_s=1.0"]
            [[axis]]
            path = "rig.mount.mount_height_m"
            values = [1.2, 1.9, 3.0]
            [[axis]]
            path = "sim.seed"
            values = [0, 1]
            "#,
            "test.toml",
            "test",
            None,
        )
        .unwrap()
    }

    /// Stand-in run: a metric read from the scenario, a failure at one height.
    /// (`mean_power_w` holds the mount height, `mean_joint_power_w` the seed.)
    fn fake(run: &PreparedRun) -> Result<Figures, String> {
        let h = run.scenario.rig.mount.mount_height_m;
        if h == 3.0 && run.scenario.sim.seed == 1 {
            return Err("stand-in failure\nsecond line".to_owned());
        }
        let mut f = Figures::nan();
        f.set(Figure::MeanPowerW, h);
        f.set(Figure::MeanJointPowerW, run.scenario.sim.seed as f64);
        Ok(f)
    }

    #[test]
    fn shard_parse_accepts_k_of_n_and_names_the_problem() {
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { index: 2, count: 4 });
        assert!(
            Shard::parse("4/4")
                .unwrap_err()
                .to_string()
                .contains("0..4")
        );
        assert!(
            Shard::parse("1/0")
                .unwrap_err()
                .to_string()
                .contains("at least 1")
        );
        assert!(Shard::parse("x").unwrap_err().to_string().contains("K/N"));
    }

    #[test]
    fn shards_partition_the_study() {
        let s = study();
        let mut seen = Vec::new();
        for k in 0..4 {
            let shard = Shard { index: k, count: 4 };
            let runs = prepare(&s, shard, &[]).unwrap();
            // Deterministic: the same shard gives the same runs.
            let again = prepare(&s, shard, &[]).unwrap();
            assert_eq!(
                runs.iter().map(|r| r.spec.run_id).collect::<Vec<_>>(),
                again.iter().map(|r| r.spec.run_id).collect::<Vec<_>>()
            );
            seen.extend(runs.into_iter().map(|r| r.spec.run_id));
        }
        seen.sort();
        assert_eq!(seen, (0..6).collect::<Vec<_>>());
    }

    #[test]
    fn every_run_is_validated_before_any_starts() {
        let s = Study::from_str(
            r#"
            base = "magnecko-moon-rig-walk"
            [[axis]]
            path = "rig.mount.mount_height_m"
            values = [1.9, -1.0]
            "#,
            "t.toml",
            "t",
            None,
        )
        .unwrap();
        let err = prepare(&s, Shard::default(), &[]).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("1 of 2 runs"), "{text}");
        assert!(text.contains("run 1"), "{text}");
        assert!(text.contains("mount_height_m"), "{text}");
    }

    #[test]
    fn failures_are_recorded_and_the_sweep_goes_on() {
        let s = study();
        let dir = temp_dir("failures");
        let runs = prepare(&s, Shard::default(), &[]).unwrap();
        let opts = SweepOptions {
            jobs: 2,
            ..SweepOptions::default()
        };
        let report = run_sweep(&s, runs, &dir, &opts, fake).unwrap();
        assert_eq!((report.ran, report.failed, report.skipped), (6, 1, 0));
        let results = Results::read(&dir.join(RESULTS_FILE), 2).unwrap();
        assert_eq!(results.rows.len(), 6);
        let failed: Vec<_> = results.rows.iter().filter(|r| !r.is_ok()).collect();
        assert_eq!(failed.len(), 1);
        assert_eq!(failed[0].run_id, 5);
        assert_eq!(failed[0].status, STATUS_FAILED);
        assert!(failed[0].error.contains("stand-in failure | second line"));
        assert_eq!(failed[0].params, vec!["3.0", "1"]);
        // Parameters and metrics agree row by row.
        for row in results.rows.iter().filter(|r| r.is_ok()) {
            assert_eq!(row.params[0].parse::<f64>(), row.metrics[0].parse::<f64>());
        }
        let manifest = Manifest::read(&dir).unwrap();
        assert_eq!(manifest.run_count, 6);
        assert_eq!(manifest.params, s.axis_paths());
    }

    #[test]
    fn a_panicking_run_is_a_failed_row() {
        let s = study();
        let dir = temp_dir("panic");
        let runs = prepare(&s, Shard { index: 0, count: 3 }, &[]).unwrap();
        let report = run_sweep(&s, runs, &dir, &SweepOptions::default(), |r| {
            if r.spec.run_id == 3 {
                panic!("boom");
            }
            fake(r)
        })
        .unwrap();
        assert_eq!((report.ran, report.failed), (2, 1));
        let results = Results::read(&dir.join(RESULTS_FILE), 2).unwrap();
        let row = results.rows.iter().find(|r| r.run_id == 3).unwrap();
        assert!(row.error.contains("boom"), "{}", row.error);
    }

    #[test]
    fn resume_skips_finished_runs_and_refuses_to_overwrite_without_it() {
        let s = study();
        let dir = temp_dir("resume");
        // First session: only shard 0 of 2 is "finished" (as if killed).
        let first = prepare(&s, Shard::default(), &[])
            .unwrap()
            .into_iter()
            .filter(|r| r.spec.run_id % 2 == 0)
            .collect();
        run_sweep(&s, first, &dir, &SweepOptions::default(), fake).unwrap();

        let all = prepare(&s, Shard::default(), &[]).unwrap();
        let err = run_sweep(&s, all.clone(), &dir, &SweepOptions::default(), fake).unwrap_err();
        assert!(err.to_string().contains("--resume"), "{err}");

        let ran = Mutex::new(Vec::new());
        let opts = SweepOptions {
            resume: true,
            jobs: 2,
            ..SweepOptions::default()
        };
        let report = run_sweep(&s, all.clone(), &dir, &opts, |r| {
            ran.lock().unwrap().push(r.spec.run_id);
            fake(r)
        })
        .unwrap();
        let mut ran = ran.into_inner().unwrap();
        ran.sort();
        assert_eq!(ran, vec![1, 3, 5]);
        assert_eq!((report.skipped, report.ran), (3, 3));
        let results = Results::read(&dir.join(RESULTS_FILE), 2).unwrap();
        assert_eq!(results.rows.len(), 6);

        // Resuming again runs nothing; with retry_failed the failed run 5 again.
        let report = run_sweep(&s, all.clone(), &dir, &opts, fake).unwrap();
        assert_eq!(report.ran, 0);
        let retry = SweepOptions {
            retry_failed: true,
            ..opts
        };
        let report = run_sweep(&s, all, &dir, &retry, fake).unwrap();
        assert_eq!(report.ran, 1);
    }

    /// Half of the study in `dir`, as a killed sweep leaves it.
    fn half_done(s: &Study, dir: &Path, opts: &SweepOptions) {
        let first = prepare(s, opts.shard, &opts.overrides)
            .unwrap()
            .into_iter()
            .take(1)
            .collect();
        run_sweep(s, first, dir, opts, fake).unwrap();
    }

    fn refused(result: Result<SweepReport, SweepError>, what: &str) {
        match result {
            Err(e @ SweepError::Mismatch { .. }) => {
                assert!(e.to_string().contains(what), "{e}")
            }
            Err(e) => panic!("wrong error: {e}"),
            Ok(_) => panic!("resume with another {what} was accepted"),
        }
    }

    #[test]
    fn resume_refuses_other_overrides_shards_axes_and_studies() {
        let s = study();
        let base = SweepOptions {
            resume: true,
            overrides: vec!["sim.duration_s=0.5".to_owned()],
            ..SweepOptions::default()
        };
        // Other overrides.
        let dir = temp_dir("mixed-overrides");
        half_done(&s, &dir, &base);
        let other = SweepOptions {
            overrides: vec!["sim.duration_s=0.7".to_owned()],
            ..base.clone()
        };
        let runs = prepare(&s, Shard::default(), &other.overrides).unwrap();
        refused(run_sweep(&s, runs, &dir, &other, fake), "overrides");
        // The same overrides resume.
        let runs = prepare(&s, Shard::default(), &base.overrides).unwrap();
        let report = run_sweep(&s, runs, &dir, &base, fake).unwrap();
        assert_eq!((report.skipped, report.ran), (1, 5));

        // Another shard.
        let dir = temp_dir("mixed-shard");
        let shard0 = SweepOptions {
            shard: Shard { index: 0, count: 2 },
            ..base.clone()
        };
        half_done(&s, &dir, &shard0);
        let shard1 = SweepOptions {
            shard: Shard { index: 1, count: 2 },
            ..base.clone()
        };
        let runs = prepare(&s, shard1.shard, &base.overrides).unwrap();
        refused(run_sweep(&s, runs, &dir, &shard1, fake), "shard");

        // Changed axes (a value changed: same count, other values).
        let dir = temp_dir("mixed-axes");
        half_done(&s, &dir, &base);
        let mut changed = s.clone();
        changed.axes[0].values[2] = "2.5".to_owned();
        let runs = prepare(&changed, Shard::default(), &base.overrides).unwrap();
        refused(
            run_sweep(&changed, runs, &dir, &base, fake),
            "rig.mount.mount_height_m",
        );

        // A changed study file.
        let mut edited = s.clone();
        edited.study_sha256 = "0".repeat(64);
        let runs = prepare(&edited, Shard::default(), &base.overrides).unwrap();
        refused(run_sweep(&edited, runs, &dir, &base, fake), "study file");
    }

    #[test]
    fn the_manifest_records_the_provenance() {
        let s = study();
        let dir = temp_dir("provenance");
        let opts = SweepOptions {
            overrides: vec!["sim.seed=4".to_owned()],
            shard: Shard { index: 1, count: 3 },
            ..SweepOptions::default()
        };
        let runs = prepare(&s, opts.shard, &opts.overrides).unwrap();
        run_sweep(&s, runs, &dir, &opts, fake).unwrap();
        let m = Manifest::read(&dir).unwrap();
        assert_eq!(m.version, binary_version());
        assert_eq!(m.overrides, opts.overrides);
        assert_eq!(m.shard, opts.shard);
        assert_eq!(m.study_sha256.len(), 64);
        assert_eq!(m.base_sha256.len(), 64);
        assert_eq!(m.axes.len(), 2);
        assert_eq!(m.axes[0].values, ["1.2", "1.9", "3.0"]);
    }
}
