//! Running an optimisation: argmin's particle swarm proposes a generation of
//! candidates; each candidate is run once per replicate seed, all runs of a
//! generation in parallel on one pool; every run's row is appended to
//! `results.csv` the moment it finishes (the `sweep` format, so `plot`
//! reads it); the candidates' replicate statistics become the swarm's
//! costs.
//!
//! **Resume.** The swarm is seeded (`optimize.seed`), so the same study
//! proposes the same candidates in the same order. With `resume`, the runs
//! in `results.csv` are read into a cache keyed by their parameter cells,
//! and the replayed optimisation takes each run it finds there instead of
//! running it again; only the runs not yet done are run. The folder's
//! `sweep.json` must match (the same provenance checks as `sweep`).
//!
//! **Constraints.** The swarm knows only bounds, so constraints enter the
//! cost (Deb's feasibility rule as one number): a feasible candidate costs
//! its objective (negated to maximise); an infeasible one costs
//! [`INFEASIBLE_COST`] × (1 + its summed relative violation), so that every
//! feasible candidate beats every infeasible one and a less infeasible one
//! beats a more infeasible one; a candidate with a failed run costs
//! [`FAILED_COST`].

use std::borrow::Borrow;
use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use argmin::core::{CostFunction, Error as ArgminError, Executor, SendAlias, SyncAlias};
use argmin::solver::particleswarm::ParticleSwarm;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rayon::prelude::*;
use serde::Serialize;

use super::OptimizeError;
use super::stats::{Stats, t975};
use super::study::{Bound, Goal, OptimizeStudy, Statistic};
use crate::figures::{self, Figure, Figures};
use crate::scenario::{Scenario, ScenarioSource};
use crate::sweep::runner::{AxisRecord, Manifest, binary_version, panic_message, worker_threads};
use crate::sweep::study::cell_text;
use crate::sweep::{Header, RESULTS_FILE, ResultsWriter, Row, Shard};

/// Cost of a feasible candidate is its objective; an infeasible one costs
/// this times (1 + its relative violation), above any objective a figure
/// reaches.
pub const INFEASIBLE_COST: f64 = 1e20;
/// Largest violation the cost tells apart (so that an infeasible cost stays
/// below [`FAILED_COST`]).
pub const MAX_VIOLATION: f64 = 1e9;
/// Cost of a candidate whose runs failed (or whose objective is not a
/// number).
pub const FAILED_COST: f64 = 1e30;

/// The `environment` cell of a run of a candidate.
pub const ENV_RIG: &str = "rig";
/// The `environment` cell of an ideal reference run.
pub const ENV_IDEAL: &str = "ideal";

/// The overrides that make replicate `seed` of a candidate: `sim.seed`,
/// the path a sweep study's `seeds` replicates over (it draws the initial
/// perturbation, the observation noise and the operator's push noise).
pub fn replicate_overrides(seed: u64) -> Vec<String> {
    vec![format!("{}={seed}", crate::sweep::study::SEED_PATH)]
}

/// How to run an optimisation.
#[derive(Debug, Clone)]
pub struct OptimizeOptions {
    /// Runs at the same time, at least 1.
    pub jobs: usize,
    /// Continue the optimisation in the folder: take the runs `results.csv`
    /// has instead of running them again.
    pub resume: bool,
    /// The command line's `--set` overrides, applied last.
    pub overrides: Vec<String>,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        OptimizeOptions {
            jobs: 1,
            resume: false,
            overrides: Vec::new(),
        }
    }
}

/// One candidate as evaluated.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// 0 for the first generation.
    pub generation: usize,
    /// Index in its generation.
    pub index: usize,
    /// One value per variable, TOML value text.
    pub values: Vec<String>,
    /// The objective's statistic over the seeds.
    pub objective: f64,
    /// Each constraint's quantity, in constraint order.
    pub constrained: Vec<f64>,
    /// Summed relative violation; 0 when feasible.
    pub violation: f64,
    /// Why the candidate has no figures (a run failed), if it has none.
    pub failure: Option<String>,
    /// The swarm's cost.
    pub cost: f64,
}

impl Candidate {
    /// Whether every constraint holds and every run succeeded.
    pub fn feasible(&self) -> bool {
        self.failure.is_none() && self.violation == 0.0
    }
}

/// A constraint at the best design.
#[derive(Debug, Clone, Serialize)]
pub struct ConstraintReport {
    /// The quantity (`max_radial_error_n`, `|gap(mean_power_w)|`).
    pub quantity: String,
    /// Its value at the best design (the study's statistic; a gap's mean).
    pub value: f64,
    /// Half-width of its 95 % interval over the seeds (NaN for one seed).
    pub ci95_half: f64,
    /// The lower bound as used (a noise floor resolved to its number).
    pub min: Option<f64>,
    /// The upper bound as used.
    pub max: Option<f64>,
    /// Whether it holds.
    pub holds: bool,
    /// Whether it binds: the value within its 95 % interval or 1 % of the
    /// bound, whichever is wider, of a bound.
    pub binds: bool,
}

/// The ideal reference of a gap constraint.
#[derive(Debug, Clone, Serialize)]
pub struct IdealReference {
    /// The figure.
    pub figure: String,
    /// The ideal runs' statistics over the seeds.
    pub stats: Stats,
    /// The noise floor t₀.₉₇₅(n − 1) · s_ideal · √(2/n): the 95 % half-width
    /// of the difference of two means of n independent ideal runs.
    pub noise_floor: f64,
}

/// What an optimisation did and found.
#[derive(Debug, Clone, Serialize)]
pub struct OptimizeReport {
    /// Study name.
    pub study: String,
    /// The variables' paths.
    pub variables: Vec<String>,
    /// The objective figure.
    pub objective: String,
    /// Whether the objective is maximised.
    pub maximize: bool,
    /// Every candidate, in the order proposed.
    pub candidates: Vec<Candidate>,
    /// Index into `candidates` of the best (the lowest cost; the first of
    /// equals); `None` only for an empty run.
    pub best: Option<usize>,
    /// Whether the best is feasible.
    pub feasible: bool,
    /// Every figure at the best design over the seeds (name, stats).
    pub best_figures: Vec<(String, Stats)>,
    /// With `objective_gap_to_ideal`: the best design's paired differences
    /// rig − ideal of the objective figure over the seeds (their mean's
    /// magnitude is the objective).
    pub best_objective_gap: Option<Stats>,
    /// The constraints at the best design.
    pub constraints: Vec<ConstraintReport>,
    /// The ideal references of gap constraints.
    pub ideal: Vec<IdealReference>,
    /// Runs run now.
    pub ran: usize,
    /// Runs taken from `results.csv` (resume) or from an earlier equal
    /// candidate.
    pub reused: usize,
    /// Runs of this invocation that failed.
    pub failed: usize,
    /// Wall time, s.
    pub wall_s: f64,
    /// The output folder.
    pub out_dir: PathBuf,
}

impl OptimizeReport {
    /// The best candidate.
    pub fn best_candidate(&self) -> Option<&Candidate> {
        self.best.map(|i| &self.candidates[i])
    }
}

type Outcome = Result<Figures, String>;

/// The parameter columns of an optimisation's `results.csv`.
pub fn param_columns(study: &OptimizeStudy) -> Vec<String> {
    std::iter::once("environment".to_owned())
        .chain(study.variables.iter().map(|v| v.path.clone()))
        .chain(std::iter::once(crate::sweep::study::SEED_PATH.to_owned()))
        .collect()
}

/// The manifest (`sweep.json`) of an optimisation: the sweep's format and
/// provenance checks, one axis record per variable (its domain in words)
/// plus one for the seeds.
pub fn manifest(study: &OptimizeStudy, overrides: &[String]) -> Manifest {
    let mut axes: Vec<AxisRecord> = study
        .variables
        .iter()
        .map(|v| AxisRecord {
            path: v.path.clone(),
            values: v.describe(),
        })
        .collect();
    axes.push(AxisRecord {
        path: crate::sweep::study::SEED_PATH.to_owned(),
        values: study.seeds.iter().map(u64::to_string).collect(),
    });
    Manifest {
        study: study.name.clone(),
        description: study.description.clone(),
        base: study.base.clone(),
        version: binary_version(),
        study_sha256: study.study_sha256.clone(),
        base_sha256: study.base_sha256.clone(),
        overrides: overrides.to_vec(),
        run_count: study.max_runs(),
        shard: Shard::default(),
        axes,
        // The seeds are a list here (recorded as the last axis record).
        seeds: None,
        params: param_columns(study),
        metrics: figures::names(),
        plots: Vec::new(),
    }
}

/// The evaluation machinery shared by the swarm's calls.
struct Evaluator<'a, F> {
    study: &'a OptimizeStudy,
    source: ScenarioSource,
    opts: &'a OptimizeOptions,
    header: Header,
    writer: Mutex<ResultsWriter>,
    cache: Mutex<HashMap<String, Outcome>>,
    next_run_id: Mutex<usize>,
    pool: rayon::ThreadPool,
    run: &'a F,
    candidates: Mutex<Vec<Candidate>>,
    ideal: Vec<Option<(IdealReference, Vec<f64>)>>,
    /// The ideal reference of the objective (`objective_gap_to_ideal`).
    objective_ideal: Option<(IdealReference, Vec<f64>)>,
    counts: Mutex<(usize, usize, usize)>,
}

/// One run to do: its parameter cells (the cache key) and overrides.
struct Job {
    cells: Vec<String>,
    overrides: Vec<String>,
}

fn key(cells: &[String]) -> String {
    cells.join("\u{1f}")
}

impl<'a, F> Evaluator<'a, F>
where
    F: Fn(&Scenario) -> Outcome + Sync,
{
    /// The jobs of one candidate (one per seed).
    fn candidate_jobs(&self, values: &[String]) -> Vec<Job> {
        self.study
            .seeds
            .iter()
            .map(|&seed| {
                let mut overrides = self.study.set.clone();
                overrides.extend(
                    self.study
                        .variables
                        .iter()
                        .zip(values)
                        .map(|(v, x)| format!("{}={}", v.path, x)),
                );
                overrides.extend(replicate_overrides(seed));
                overrides.extend(self.opts.overrides.iter().cloned());
                let cells = std::iter::once(ENV_RIG.to_owned())
                    .chain(values.iter().map(|v| cell_text(v)))
                    .chain(std::iter::once(seed.to_string()))
                    .collect();
                Job { cells, overrides }
            })
            .collect()
    }

    /// Run every job not in the cache (in parallel), append its row, and
    /// return every job's outcome in order.
    fn run_jobs(
        &self,
        jobs: &[Job],
        scenario_of: impl Fn(&Job) -> Result<Scenario, String> + Sync,
    ) -> Result<Vec<Outcome>, OptimizeError> {
        let mut todo: Vec<usize> = Vec::new();
        {
            let cache = self.cache.lock().map_err(|_| poisoned())?;
            let mut seen = std::collections::HashSet::new();
            for (i, job) in jobs.iter().enumerate() {
                let k = key(&job.cells);
                if !cache.contains_key(&k) && seen.insert(k) {
                    todo.push(i);
                }
            }
        }
        let write_error: Mutex<Option<OptimizeError>> = Mutex::new(None);
        self.pool.install(|| {
            todo.par_iter().with_max_len(1).for_each(|&i| {
                let job = &jobs[i];
                let outcome = match scenario_of(job) {
                    Err(e) => Err(e),
                    Ok(scenario) => {
                        match catch_unwind(AssertUnwindSafe(|| (self.run)(&scenario))) {
                            Ok(outcome) => outcome,
                            Err(p) => Err(format!("the run panicked: {}", panic_message(&p))),
                        }
                    }
                };
                if let Err(message) = &outcome {
                    crate::errln!("run ({}) failed: {message}", job.cells.join(", "));
                }
                let appended = (|| -> Result<(), OptimizeError> {
                    let mut id = self.next_run_id.lock().map_err(|_| poisoned())?;
                    let row = self.header.row(*id, job.cells.clone(), &outcome);
                    self.writer
                        .lock()
                        .map_err(|_| poisoned())?
                        .append(&row)
                        .map_err(OptimizeError::Sweep)?;
                    *id += 1;
                    let mut counts = self.counts.lock().map_err(|_| poisoned())?;
                    counts.0 += 1;
                    if outcome.is_err() {
                        counts.2 += 1;
                    }
                    Ok(())
                })();
                if let Err(e) = appended
                    && let Ok(mut slot) = write_error.lock()
                {
                    slot.get_or_insert(e);
                }
                if let Ok(mut cache) = self.cache.lock() {
                    cache.insert(key(&job.cells), outcome);
                }
            });
        });
        if let Some(e) = write_error.into_inner().ok().flatten() {
            return Err(e);
        }
        let cache = self.cache.lock().map_err(|_| poisoned())?;
        let reused = jobs.len() - todo.len();
        if let Ok(mut counts) = self.counts.lock() {
            counts.1 += reused;
        }
        jobs.iter()
            .map(|job| cache.get(&key(&job.cells)).cloned().ok_or_else(poisoned))
            .collect()
    }

    /// Evaluate one generation of search points; their costs.
    fn generation(&self, points: &[Vec<f64>]) -> Result<Vec<f64>, OptimizeError> {
        let values: Vec<Vec<String>> = points
            .iter()
            .map(|p| {
                self.study
                    .variables
                    .iter()
                    .zip(p)
                    .map(|(v, &x)| v.decode(x))
                    .collect()
            })
            .collect();
        let per: Vec<Vec<Job>> = values.iter().map(|v| self.candidate_jobs(v)).collect();
        let flat: Vec<Job> = per.into_iter().flatten().collect();
        let outcomes = self.run_jobs(&flat, |job| {
            self.source
                .scenario(&job.overrides)
                .map_err(|e| format!("invalid scenario: {e}"))
        })?;
        let seeds = self.study.seeds.len();
        let mut candidates = self.candidates.lock().map_err(|_| poisoned())?;
        let generation = candidates
            .last()
            .map_or(0, |c: &Candidate| c.generation + 1);
        let mut costs = Vec::with_capacity(values.len());
        for (index, (vals, outs)) in values.into_iter().zip(outcomes.chunks(seeds)).enumerate() {
            let c = self.assess(generation, index, vals, outs);
            costs.push(c.cost);
            candidates.push(c);
        }
        Ok(costs)
    }

    /// A candidate's statistics, constraints and cost from its runs.
    fn assess(
        &self,
        generation: usize,
        index: usize,
        values: Vec<String>,
        outcomes: &[Outcome],
    ) -> Candidate {
        let study = self.study;
        let mut candidate = Candidate {
            generation,
            index,
            values,
            objective: f64::NAN,
            constrained: vec![f64::NAN; study.constraints.len()],
            violation: 0.0,
            failure: None,
            cost: FAILED_COST,
        };
        let figures: Vec<&Figures> = match outcomes
            .iter()
            .map(|o| o.as_ref())
            .collect::<Result<Vec<_>, _>>()
        {
            Ok(f) => f,
            Err(e) => {
                candidate.failure = Some(e.clone());
                return candidate;
            }
        };
        let series = |f: Figure| -> Vec<f64> { figures.iter().map(|x| x.get(f)).collect() };
        let stat = |values: &[f64]| self.statistic(values);
        candidate.objective = match &self.objective_ideal {
            // |mean of d_s|, d_s = rig_s − ideal_s, paired by seed
            Some((_, ideal)) => paired_gap(&series(study.objective), ideal).0,
            None => stat(&series(study.objective)),
        };
        if !candidate.objective.is_finite() {
            candidate.failure = Some(format!(
                "the objective {} is not a number in these runs",
                study.objective.name()
            ));
            return candidate;
        }
        for (i, c) in study.constraints.iter().enumerate() {
            let (value, _) = self.constrained(i, &series(c.figure), &stat);
            candidate.constrained[i] = value;
            let resolve = |b: Option<Bound>| self.resolve(i, b);
            if !value.is_finite() {
                candidate.violation += 1.0;
                continue;
            }
            if let Some(lo) = resolve(c.min)
                && value < lo
            {
                candidate.violation += (lo - value) / lo.abs().max(1e-9);
            }
            if let Some(hi) = resolve(c.max)
                && value > hi
            {
                candidate.violation += (value - hi) / hi.abs().max(1e-9);
            }
        }
        let signed = match study.goal {
            Goal::Minimize => candidate.objective,
            Goal::Maximize => -candidate.objective,
        };
        candidate.cost = if candidate.violation > 0.0 {
            // A product, not a sum: 1e20 + v would round every v < 1e4 away.
            INFEASIBLE_COST * (1.0 + candidate.violation.min(MAX_VIOLATION))
        } else {
            signed
        };
        candidate
    }

    /// Constraint `i`'s quantity over the replicates `values` and the
    /// half-width of its 95 % interval.
    fn constrained(&self, i: usize, values: &[f64], stat: &dyn Fn(&[f64]) -> f64) -> (f64, f64) {
        match &self.ideal[i] {
            Some((_, ideal)) => paired_gap(values, ideal),
            None => (stat(values), Stats::of(values).ci95_half),
        }
    }

    /// Every figure's statistics, every constraint and, with
    /// `objective_gap_to_ideal`, the objective's paired differences at the
    /// design `values` (its runs are in the cache); empty when a run failed.
    #[allow(clippy::type_complexity)]
    fn at_best(
        &self,
        values: &[String],
    ) -> Result<(Vec<(String, Stats)>, Vec<ConstraintReport>, Option<Stats>), OptimizeError> {
        let study = self.study;
        let jobs = self.candidate_jobs(values);
        let cache = self.cache.lock().map_err(|_| poisoned())?;
        let outcomes: Vec<&Outcome> = jobs
            .iter()
            .filter_map(|j| cache.get(&key(&j.cells)))
            .collect();
        let Ok(figs) = outcomes
            .into_iter()
            .map(|o| o.as_ref())
            .collect::<Result<Vec<_>, _>>()
        else {
            return Ok((Vec::new(), Vec::new(), None));
        };
        let figures = Figure::all()
            .map(|f| {
                let v: Vec<f64> = figs.iter().map(|x| x.get(f)).collect();
                (f.name().to_owned(), Stats::of(&v))
            })
            .collect();
        let stat = |values: &[f64]| self.statistic(values);
        let mut constraints = Vec::new();
        for (i, c) in study.constraints.iter().enumerate() {
            let v: Vec<f64> = figs.iter().map(|x| x.get(c.figure)).collect();
            let (value, half) = self.constrained(i, &v, &stat);
            let min = self.resolve(i, c.min);
            let max = self.resolve(i, c.max);
            let holds = value.is_finite()
                && min.is_none_or(|lo| value >= lo)
                && max.is_none_or(|hi| value <= hi);
            let near = |b: f64| {
                let tol = (0.01 * b.abs()).max(if half.is_finite() { half } else { 0.0 });
                (value - b).abs() <= tol
            };
            constraints.push(ConstraintReport {
                quantity: c.label(),
                value,
                ci95_half: half,
                min,
                max,
                holds,
                binds: min.is_some_and(near) || max.is_some_and(near),
            });
        }
        let objective_gap = self.objective_ideal.as_ref().map(|(_, ideal)| {
            let v: Vec<f64> = figs.iter().map(|x| x.get(study.objective)).collect();
            paired_differences(&v, ideal)
        });
        Ok((figures, constraints, objective_gap))
    }

    /// The study's statistic (mean or quantile) of replicate values.
    fn statistic(&self, values: &[f64]) -> f64 {
        match self.study.statistic {
            Statistic::Mean => Stats::of(values).mean,
            Statistic::Quantile => {
                crate::figures::series::quantile(values.to_vec(), self.study.quantile)
            }
        }
    }

    fn resolve(&self, i: usize, bound: Option<Bound>) -> Option<f64> {
        match bound? {
            Bound::Value(x) => Some(x),
            Bound::NoiseFloor => self.ideal[i].as_ref().map(|(r, _)| r.noise_floor),
        }
    }
}

fn poisoned() -> OptimizeError {
    OptimizeError::Internal("a worker panicked while holding the results".to_owned())
}

/// The swarm's view of the evaluator.
struct Problem<'e, 'a, F> {
    eval: &'e Evaluator<'a, F>,
}

impl<F> CostFunction for Problem<'_, '_, F>
where
    F: Fn(&Scenario) -> Outcome + Sync,
{
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, param: &Vec<f64>) -> Result<f64, ArgminError> {
        Ok(self.eval.generation(std::slice::from_ref(param))?[0])
    }

    /// A whole generation at once, so that its runs share the pool.
    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, ArgminError>
    where
        P: Borrow<Vec<f64>> + SyncAlias,
        f64: SendAlias,
        Self: SyncAlias,
    {
        let points: Vec<Vec<f64>> = params.iter().map(|p| p.borrow().clone()).collect();
        Ok(self.eval.generation(&points)?)
    }
}

/// Figures of a `results.csv` row (NaN where a cell is empty).
fn figures_of_row(header: &Header, row: &Row) -> Outcome {
    if !row.is_ok() {
        return Err(row.error.clone());
    }
    let mut f = Figures::nan();
    for (name, cell) in header.metrics.iter().zip(&row.metrics) {
        if let (Ok(fig), Ok(v)) = (Figure::from_name(name), cell.parse::<f64>()) {
            f.set(fig, v);
        }
    }
    Ok(f)
}

/// Check that every corner of the variables' domains makes a valid
/// scenario (each variable at each bound or choice, the others at their
/// first corner), before any run starts.
pub fn validate_corners(
    study: &OptimizeStudy,
    source: &ScenarioSource,
    extra: &[String],
) -> Result<(), OptimizeError> {
    let firsts: Vec<String> = study
        .variables
        .iter()
        .map(|v| v.corners()[0].clone())
        .collect();
    let mut errors = Vec::new();
    for (i, v) in study.variables.iter().enumerate() {
        for corner in v.corners() {
            let mut values = firsts.clone();
            values[i] = corner.clone();
            let mut overrides = study.set.clone();
            overrides.extend(
                study
                    .variables
                    .iter()
                    .zip(&values)
                    .map(|(v, x)| format!("{}={}", v.path, x)),
            );
            overrides.extend(replicate_overrides(study.seeds[0]));
            overrides.extend(extra.iter().cloned());
            if let Err(e) = source.scenario(&overrides) {
                errors.push(format!("{} = {}: {e}", v.path, cell_text(&corner)));
            }
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(OptimizeError::Study {
            origin: study.name.clone(),
            message: format!(
                "the variables' bounds leave the scenario's allowed ranges, so no run was \
                 started:\n{}",
                errors.join("\n")
            ),
        })
    }
}

/// Run the optimisation of `study` into `out_dir` with `run` (the coupled
/// simulation, or a stand-in in tests).
pub fn optimize<F>(
    study: &OptimizeStudy,
    out_dir: &Path,
    opts: &OptimizeOptions,
    run: &F,
) -> Result<OptimizeReport, OptimizeError>
where
    F: Fn(&Scenario) -> Outcome + Sync,
{
    let start = Instant::now();
    let source = Scenario::source(&study.base).map_err(|e| OptimizeError::Study {
        origin: study.name.clone(),
        message: format!("base scenario: {e}"),
    })?;
    validate_corners(study, &source, &opts.overrides)?;
    std::fs::create_dir_all(out_dir).map_err(|source| OptimizeError::Io {
        path: out_dir.to_owned(),
        source,
    })?;
    let manifest = manifest(study, &opts.overrides);
    let header = manifest.header();
    let results_path = out_dir.join(RESULTS_FILE);
    let (writer, rows) = if results_path.exists() {
        if !opts.resume {
            return Err(OptimizeError::Sweep(crate::sweep::SweepError::Results {
                path: results_path,
                message: "exists already; pass --resume to continue that optimisation, or \
                          choose another --out"
                    .to_owned(),
            }));
        }
        let existing = Manifest::read(out_dir).map_err(OptimizeError::Sweep)?;
        if let Some(difference) = existing.difference(&manifest, true) {
            return Err(OptimizeError::Sweep(crate::sweep::SweepError::Mismatch {
                path: out_dir.join(crate::sweep::MANIFEST_FILE),
                message: format!(
                    "cannot resume: this folder's runs differ from this optimisation in \
                     {difference} (folder first, this optimisation second); resume with the \
                     same study and overrides, or choose another --out"
                ),
            }));
        }
        ResultsWriter::resume(&results_path, &header).map_err(OptimizeError::Sweep)?
    } else {
        (
            ResultsWriter::create(&results_path, &header).map_err(OptimizeError::Sweep)?,
            Vec::new(),
        )
    };
    manifest.write(out_dir).map_err(OptimizeError::Sweep)?;
    let next_run_id = rows.iter().map(|r| r.run_id + 1).max().unwrap_or(0);
    let cache: HashMap<String, Outcome> = rows
        .iter()
        .map(|r| (key(&r.params), figures_of_row(&header, r)))
        .collect();
    let threads = worker_threads(opts.jobs, study.particles * study.seeds.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| OptimizeError::Internal(format!("cannot start {threads} threads: {e}")))?;
    let mut eval = Evaluator {
        study,
        source,
        opts,
        header,
        writer: Mutex::new(writer),
        cache: Mutex::new(cache),
        next_run_id: Mutex::new(next_run_id),
        pool,
        run,
        candidates: Mutex::new(Vec::new()),
        ideal: vec![None; study.constraints.len()],
        objective_ideal: None,
        counts: Mutex::new((0, 0, 0)),
    };
    if study.needs_ideal() {
        let (constraints, objective) = ideal_references(&eval)?;
        eval.ideal = constraints;
        eval.objective_ideal = objective;
    }

    let (lo, hi): (Vec<f64>, Vec<f64>) = study.variables.iter().map(|v| v.search_bounds()).unzip();
    let solver = ParticleSwarm::new((lo, hi), study.particles)
        .with_rng_generator(ChaCha8Rng::seed_from_u64(study.seed));
    let problem = Problem { eval: &eval };
    let outcome = Executor::new(problem, solver)
        .configure(|state| state.max_iters(study.iterations))
        .run();
    if let Err(e) = outcome {
        return Err(match e.downcast::<OptimizeError>() {
            Ok(e) => e,
            Err(e) => OptimizeError::Internal(format!("the particle swarm stopped: {e}")),
        });
    }
    let candidates = eval.candidates.lock().map_err(|_| poisoned())?.clone();
    let (ran, reused, failed) = *eval.counts.lock().map_err(|_| poisoned())?;
    let best = candidates
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.cost.total_cmp(&b.1.cost))
        .map(|(i, _)| i);
    let mut report = OptimizeReport {
        study: study.name.clone(),
        variables: study.variables.iter().map(|v| v.path.clone()).collect(),
        objective: study.objective_label(),
        maximize: study.goal == Goal::Maximize,
        feasible: best.is_some_and(|i| candidates[i].feasible()),
        candidates,
        best,
        best_figures: Vec::new(),
        best_objective_gap: None,
        constraints: Vec::new(),
        ideal: {
            let mut refs: Vec<IdealReference> = Vec::new();
            for (r, _) in eval
                .objective_ideal
                .iter()
                .chain(eval.ideal.iter().flatten())
            {
                if !refs.iter().any(|x| x.figure == r.figure) {
                    refs.push(r.clone());
                }
            }
            refs
        },
        ran,
        reused,
        failed,
        wall_s: 0.0,
        out_dir: out_dir.to_owned(),
    };
    if let Some(best) = report.best_candidate().cloned() {
        let (figures, constraints, objective_gap) = eval.at_best(&best.values)?;
        report.best_objective_gap = objective_gap;
        report.best_figures = figures;
        report.constraints = constraints;
    }
    report.wall_s = start.elapsed().as_secs_f64();
    Ok(report)
}

/// The statistics of d_s = rig_s − ideal_s, paired by seed.
fn paired_differences(values: &[f64], ideal: &[f64]) -> Stats {
    let d: Vec<f64> = values.iter().zip(ideal).map(|(r, i)| r - i).collect();
    Stats::of(&d)
}

/// |mean of d_s| and the half-width of its 95 % interval
/// ([`paired_differences`]).
fn paired_gap(values: &[f64], ideal: &[f64]) -> (f64, f64) {
    let s = paired_differences(values, ideal);
    (s.mean.abs(), s.ci95_half)
}

/// Each gap constraint's ideal reference, and the objective's.
type IdealReferences = (
    Vec<Option<(IdealReference, Vec<f64>)>>,
    Option<(IdealReference, Vec<f64>)>,
);

/// The ideal runs of the base scenario, one per seed, and each gap
/// constraint's reference and the objective's (`objective_gap_to_ideal`).
fn ideal_references<F>(eval: &Evaluator<'_, F>) -> Result<IdealReferences, OptimizeError>
where
    F: Fn(&Scenario) -> Outcome + Sync,
{
    let study = eval.study;
    let jobs: Vec<Job> = study
        .seeds
        .iter()
        .map(|&seed| {
            let mut overrides = study.set.clone();
            overrides.extend(replicate_overrides(seed));
            overrides.extend(eval.opts.overrides.iter().cloned());
            let cells = std::iter::once(ENV_IDEAL.to_owned())
                .chain(study.variables.iter().map(|_| String::new()))
                .chain(std::iter::once(seed.to_string()))
                .collect();
            Job { cells, overrides }
        })
        .collect();
    let outcomes = eval.run_jobs(&jobs, |job| {
        let rig = eval
            .source
            .scenario(&job.overrides)
            .map_err(|e| format!("invalid scenario: {e}"))?;
        crate::gap::environments(&rig)
            .map(|env| env.ideal)
            .map_err(|e| e.to_string())
    })?;
    let figures: Vec<&Figures> = outcomes
        .iter()
        .map(|o| o.as_ref())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| OptimizeError::Ideal(e.clone()))?;
    let reference = |figure: Figure| {
        let values: Vec<f64> = figures.iter().map(|f| f.get(figure)).collect();
        let stats = Stats::of(&values);
        let n = stats.n.max(1) as f64;
        let noise_floor = t975(stats.n.saturating_sub(1)) * stats.std * (2.0 / n).sqrt();
        (
            IdealReference {
                figure: figure.name().to_owned(),
                stats,
                noise_floor,
            },
            values,
        )
    };
    let constraints = study
        .constraints
        .iter()
        .map(|c| c.gap_to_ideal.then(|| reference(c.figure)))
        .collect();
    let objective = study
        .objective_gap_to_ideal
        .then(|| reference(study.objective));
    Ok((constraints, objective))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Results;
    use rig::gantry::FollowMode;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "offload-twin-optimize-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn study(extra: &str) -> OptimizeStudy {
        let text = format!(
            r#"
            base = "magnecko-moon-rig-walk"
            set = ["sim.duration_s=1.0"]
            [[axis]]
            path = "rig.mount.mount_height_m"
            min = 1.2
            max = 3.0
            [[axis]]
            path = "rig.gantry.mode"
            values = ["passive", "operator", "motorized"]
            [[axis]]
            path = "rig.spring.coil_count"
            min = 1
            max = 4
            integer = true
            [optimize]
            objective = "mean_power_w"
            seeds = [0, 1]
            particles = 12
            iterations = 12
            seed = 3
            {extra}
            "#
        );
        OptimizeStudy::from_str(&text, "t.toml", "t", None).unwrap()
    }

    /// Stand-in run with a closed-form figure: mean_power_w = (h − 2.1)² +
    /// (coils − 3)² + 1 unless the gantry is motorized, + 0.01·seed;
    /// max_radial_error_n = 3 − h. Optimum: h = 2.1, motorized, 3 coils.
    fn fake(s: &Scenario) -> Outcome {
        let h = s.rig.mount.mount_height_m;
        let coils = s.rig.spring.coil_count as f64;
        let mode = if s.rig.gantry.mode == FollowMode::Motorized {
            0.0
        } else {
            1.0
        };
        let mut f = Figures::nan();
        f.set(
            Figure::MeanPowerW,
            (h - 2.1).powi(2) + (coils - 3.0).powi(2) + mode + 0.01 * s.sim.seed as f64,
        );
        f.set(Figure::MaxRadialErrorN, 3.0 - h);
        Ok(f)
    }

    fn best(r: &OptimizeReport) -> &Candidate {
        r.best_candidate().unwrap()
    }

    #[test]
    fn finds_the_known_optimum_of_a_closed_form_figure_with_every_kind_of_variable() {
        let s = study("");
        let dir = temp_dir("optimum");
        let opts = OptimizeOptions {
            jobs: 2,
            ..OptimizeOptions::default()
        };
        let r = optimize(&s, &dir, &opts, &fake).unwrap();
        let b = best(&r);
        let h: f64 = b.values[0].parse().unwrap();
        // Stated tolerance: |h − 2.1| ≤ 0.05 m, the choice and the integer exact.
        assert!((h - 2.1).abs() <= 0.05, "h = {h}");
        assert_eq!(b.values[1], "\"motorized\"");
        assert_eq!(b.values[2], "3");
        assert!(r.feasible);
        // Mean over seeds 0 and 1 adds 0.005.
        assert!((b.objective - 0.005 - (h - 2.1).powi(2)).abs() < 1e-12);
        // Nothing lost: a row per run, every candidate listed.
        let rows = Results::read(&dir.join(RESULTS_FILE), 5).unwrap().rows;
        assert_eq!(rows.len(), r.ran);
        assert_eq!(r.candidates.len(), 12 * 13);
        assert_eq!(r.ran + r.reused, 12 * 13 * 2);
        let files = super::super::report::write_all(&s, &r, &dir).unwrap();
        assert_eq!(files.len(), 4);
        let fragment = std::fs::read_to_string(dir.join("best-rig.toml")).unwrap();
        assert!(
            fragment.contains("[rig.gantry]\nmode = \"motorized\""),
            "{fragment}"
        );
        let parsed: toml::Table = toml::from_str(&fragment).unwrap();
        assert_eq!(parsed["rig"]["spring"]["coil_count"].as_integer(), Some(3));
    }

    #[test]
    fn an_objective_gap_to_ideal_finds_the_design_nearest_the_ideal_run() {
        // The ideal run gives mean_power_w = −0.5 + 0.01·seed, the rig `fake`'s
        // (h − 2.1)² + (coils − 3)² + mode + 0.01·seed: the gap, paired by
        // seed, is (h − 2.1)² + (coils − 3)² + mode + 0.5, 0.5 at best
        // (h = 2.1, motorized, 3 coils). The figure itself (the rig's power)
        // has the same optimum; a gap whose sign can change would not, so the
        // ideal lies below every candidate here to keep the optimum unique.
        let s = study("objective_gap_to_ideal = true\n");
        let run = |sc: &Scenario| {
            if matches!(sc.environment, crate::scenario::Environment::Ideal { .. }) {
                let mut f = Figures::nan();
                f.set(Figure::MeanPowerW, -0.5 + 0.01 * sc.sim.seed as f64);
                f.set(Figure::MaxRadialErrorN, 0.0);
                Ok(f)
            } else {
                fake(sc)
            }
        };
        let dir = temp_dir("objective-gap");
        let r = optimize(&s, &dir, &OptimizeOptions::default(), &run).unwrap();
        let b = best(&r);
        let h: f64 = b.values[0].parse().unwrap();
        assert!((h - 2.1).abs() <= 0.05, "h = {h}");
        assert_eq!(b.values[1], "\"motorized\"");
        assert_eq!(b.values[2], "3");
        assert!(
            (b.objective - 0.5 - (h - 2.1).powi(2)).abs() < 1e-12,
            "{}",
            b.objective
        );
        assert_eq!(r.objective, "|gap(mean_power_w)|");
        // the ideal runs are reported, one per seed
        assert_eq!(r.ideal.len(), 1);
        assert_eq!(r.ideal[0].figure, "mean_power_w");
        assert_eq!(r.ideal[0].stats.n, 2);
        assert!((r.ideal[0].stats.mean + 0.495).abs() < 1e-12);
    }

    #[test]
    fn constraints_are_respected_and_the_binding_one_is_named() {
        // max_radial_error_n = 3 − h ≤ 0.5 needs h ≥ 2.5: the optimum moves
        // to the bound h = 2.5, where the constraint binds.
        let s = study(
            "[[optimize.constraint]]\nfigure = \"max_radial_error_n\"\nmax = 0.5\n\
             [[optimize.constraint]]\nfigure = \"mean_power_w\"\nmax = 100.0\n",
        );
        let dir = temp_dir("constraint");
        let r = optimize(&s, &dir, &OptimizeOptions::default(), &fake).unwrap();
        let b = best(&r);
        let h: f64 = b.values[0].parse().unwrap();
        assert!((2.5..=2.55).contains(&h), "h = {h}");
        assert!(r.feasible);
        assert!(
            r.constraints[0].holds && r.constraints[0].binds,
            "{:?}",
            r.constraints
        );
        assert!(r.constraints[1].holds && !r.constraints[1].binds);
        // Every candidate reported feasible meets both bounds.
        for c in r.candidates.iter().filter(|c| c.feasible()) {
            assert!(c.constrained[0] <= 0.5 && c.constrained[1] <= 100.0);
        }
        // An impossible bound: no feasible design, and the report says so.
        let s = study("[[optimize.constraint]]\nfigure = \"max_radial_error_n\"\nmax = -1.0\n");
        let r = optimize(
            &s,
            &temp_dir("infeasible"),
            &OptimizeOptions::default(),
            &fake,
        )
        .unwrap();
        assert!(!r.feasible);
        assert!(!r.constraints[0].holds);
    }

    #[test]
    fn resume_does_not_run_again_what_results_csv_has() {
        let s = study("");
        let dir = temp_dir("resume");
        let calls = AtomicUsize::new(0);
        let counting = |sc: &Scenario| {
            calls.fetch_add(1, Ordering::SeqCst);
            fake(sc)
        };
        let first = optimize(&s, &dir, &OptimizeOptions::default(), &counting).unwrap();
        let n = calls.swap(0, Ordering::SeqCst);
        assert_eq!(n, first.ran);
        // Without --resume the folder is not touched.
        let e = optimize(&s, &dir, &OptimizeOptions::default(), &counting).unwrap_err();
        assert!(e.to_string().contains("--resume"), "{e}");
        let resume = OptimizeOptions {
            resume: true,
            ..OptimizeOptions::default()
        };
        let again = optimize(&s, &dir, &resume, &counting).unwrap();
        assert_eq!(calls.load(Ordering::SeqCst), 0);
        assert_eq!(again.ran, 0);
        assert_eq!(best(&again).values, best(&first).values);
        // A killed optimisation: the last 10 rows are lost; resume runs only those.
        let path = dir.join(RESULTS_FILE);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        std::fs::write(&path, lines[..lines.len() - 10].join("\n") + "\n").unwrap();
        let resumed = optimize(&s, &dir, &resume, &counting).unwrap();
        assert_eq!(calls.load(Ordering::SeqCst), 10);
        assert_eq!(best(&resumed).values, best(&first).values);
        // Another study in the same folder is refused, naming the difference.
        let other = study("[[optimize.constraint]]\nfigure = \"fell\"\nmax = 0.0\n");
        let e = optimize(&other, &dir, &resume, &counting).unwrap_err();
        assert!(e.to_string().contains("study file"), "{e}");
    }

    #[test]
    fn bounds_outside_the_scenario_ranges_fail_before_any_run() {
        let mut s = study("");
        s.variables[0].domain = super::super::study::Domain::Continuous {
            min: -1.0,
            max: 3.0,
        };
        let calls = AtomicUsize::new(0);
        let e = optimize(
            &s,
            &temp_dir("corners"),
            &OptimizeOptions::default(),
            &|sc: &Scenario| {
                calls.fetch_add(1, Ordering::SeqCst);
                fake(sc)
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("rig.mount.mount_height_m = -1.0"), "{e}");
        assert_eq!(calls.load(Ordering::SeqCst), 0);
    }

    /// The real coupled simulation: a standing robot (pose controller, 1 s)
    /// on the springs with the force trend, friction band and guide friction
    /// off, and the force stated at the spring (`measured_at = "spring"`: the
    /// default, a scale reading at the attachment, would add the hardware's
    /// weight), so that the vertical rope force is the pack's total force. The
    /// RMS offload error is then least where the total force equals the
    /// required offload, which the built model gives (`required_offload_n`).
    #[test]
    fn finds_the_spring_force_equal_to_the_required_offload_on_the_real_model() {
        let text = r#"
            base = "magnecko-moon-rig-pose"
            set = ["sim.duration_s=1.0", "rig.switches.spring_trend=false",
                   "rig.switches.spring_hysteresis=false", "rig.switches.guide_friction=false",
                   "rig.gantry.mode=\"passive\"", "rig.spring.measured_at=\"spring\""]
            [[axis]]
            path = "rig.spring.total_force_n"
            min = 60.0
            max = 200.0
            [optimize]
            objective = "offload_error_rms_n"
            particles = 6
            iterations = 6
            seed = 1
        "#;
        let s = OptimizeStudy::from_str(text, "t.toml", "t", None).unwrap();
        let dir = temp_dir("real");
        let opts = OptimizeOptions {
            jobs: 2,
            ..OptimizeOptions::default()
        };
        let run = |sc: &Scenario| {
            crate::sim::run_scenario(sc, &crate::sim::RunOptions::default())
                .map(|r| Figures::of_run(sc, &r))
                .map_err(|e| e.to_string())
        };
        let r = optimize(&s, &dir, &opts, &run).unwrap();
        let force: f64 = best(&r).values[0].parse().unwrap();
        let required = r
            .best_figures
            .iter()
            .find(|(n, _)| n == "required_offload_n")
            .unwrap()
            .1
            .mean;
        // Stated tolerance: within 2 % of the required offload.
        assert!(
            (force - required).abs() <= 0.02 * required,
            "best total force {force} N, required offload {required} N"
        );
    }
}
