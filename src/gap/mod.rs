//! The sim-to-real gap that the rig causes: the same controller, command
//! schedule and seed run (a) in the ideal target-gravity environment the
//! policy was trained in and (b) on the rig twin; then (b) again once per
//! imperfection with only that one switched off, to attribute the gap.
//!
//! - [`environments`] derives the ideal run and the ablations from a rig
//!   scenario;
//! - [`crate::figures`] reduces each run to its figures (shared with
//!   `sweep`), the paper's reward terms among them;
//! - [`report`] writes `gap.json`, `gap.md` and the overlay plots.
//!
//! Usage and the meaning of each figure: `docs/gap.md`.

pub mod report;

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use thiserror::Error;

use crate::calibrate::plan::SimModel;
use crate::figures::{Figure, Figures};
use crate::scenario::{Environment, Scenario};
use crate::sim::{RecordTarget, RunOptions, RunResult, SimError};

/// Entity prefix of the ideal run in the shared recording.
pub const IDEAL_PREFIX: &str = "ideal";
/// Entity prefix of the rig run in the shared recording.
pub const RIG_PREFIX: &str = "rig";
/// The shared recording's file name.
pub const RECORDING_FILE: &str = "gap.rrd";

/// Name of the ablation with every imperfection off.
pub const ALL_OFF: &str = "all_off";

/// Errors of `gap`.
#[derive(Debug, Error)]
pub enum GapError {
    /// The scenario is not one `gap` can compare.
    #[error("scenario `{scenario}`: {message}")]
    Scenario {
        /// Scenario name.
        scenario: String,
        /// What is wrong and what is needed.
        message: String,
    },
    /// The ideal or the rig run failed outright (a blow-up keeps its partial
    /// run and is reported, not raised).
    #[error("the {which} run failed: {source}")]
    Run {
        /// `ideal` or `rig`.
        which: &'static str,
        /// The cause.
        source: SimError,
    },
    /// A derived scenario did not validate.
    #[error("the {which} scenario is invalid: {message}")]
    Invalid {
        /// Which derived scenario.
        which: String,
        /// The violations.
        message: String,
    },
    /// The outputs could not be written.
    #[error("{path}: {message}")]
    Output {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// The runs of a gap study.
#[derive(Debug, Clone)]
pub struct Environments {
    /// (a): mode `ideal` at the rig's target gravity, with the scenario's
    /// simulation-side compensation (`robot.sim_added_mass_kg`) and the robot
    /// of `calibration.sim_model` (`original`: parts not removed, no ballast,
    /// as the paper trained; `as_rigged`: as on the rig).
    pub ideal: Scenario,
    /// (b): the rig scenario as given.
    pub rig: Scenario,
    /// (b) with one imperfection off, one per entry of
    /// [`rig::switches::SWITCHES`] in its order: (switch, label, scenario).
    /// Switches already off in the scenario are left out, and so is a
    /// switch that does not matter for the scenario's rig
    /// ([`rig::SwitchSpec::matters`]: `operator_noise` when no operator
    /// pushes the gantry, a spring switch without springs, a winch switch
    /// without the active offload;
    /// pushes the gantry). Then [`ALL_OFF`].
    pub ablations: Vec<(String, String, Scenario)>,
}

fn validated(scenario: Scenario, which: &str) -> Result<Scenario, GapError> {
    scenario.validate().map_err(|v| GapError::Invalid {
        which: which.to_owned(),
        message: v
            .iter()
            .map(|v| format!("{v:?}"))
            .collect::<Vec<_>>()
            .join("; "),
    })?;
    Ok(scenario)
}

/// Derive the ideal run and the ablations from a rig scenario.
pub fn environments(scenario: &Scenario) -> Result<Environments, GapError> {
    let Environment::Rig {
        target_gravity_mps2,
    } = scenario.environment
    else {
        return Err(GapError::Scenario {
            scenario: scenario.name.clone(),
            message: "gap compares a rig with its target gravity, so it needs \
                      `environment.mode = \"rig\"` with `target_gravity_mps2`"
                .to_owned(),
        });
    };
    let mut ideal = scenario.clone();
    ideal.environment = Environment::Ideal {
        gravity_mps2: target_gravity_mps2,
    };
    if scenario.calibration.sim_model == SimModel::Original {
        ideal.robot.remove_links.clear();
        ideal.robot.ballast.clear();
    }
    let ideal = validated(ideal, "ideal")?;
    let mut ablations = Vec::new();
    for switch in rig::SWITCHES {
        if !switch.get(&scenario.rig.switches) {
            continue; // already off: nothing to attribute
        }
        let mut s = scenario.clone();
        switch.set(&mut s.rig.switches, false);
        if !switch.matters(
            &scenario.rig.switches,
            &scenario.rig.gantry,
            scenario.rig.offload,
        ) {
            continue; // e.g. no operator pushes the gantry: the same run again
        }
        ablations.push((
            switch.name.to_owned(),
            switch.label.to_owned(),
            validated(s, switch.name)?,
        ));
    }
    let mut all = scenario.clone();
    all.rig.switches = rig::RigSwitches::all_off();
    ablations.push((
        ALL_OFF.to_owned(),
        "every imperfection off".to_owned(),
        validated(all, ALL_OFF)?,
    ));
    Ok(Environments {
        ideal,
        rig: scenario.clone(),
        ablations,
    })
}

/// How to run a gap study.
#[derive(Debug, Clone)]
pub struct GapOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Runs at the same time, at least 1.
    pub jobs: usize,
    /// Write the shared recording `gap.rrd`.
    pub record: bool,
    /// Run length, s, instead of the scenario's.
    pub duration_s: Option<f64>,
    /// Skip the ablations (ideal and rig only).
    pub skip_ablations: bool,
}

/// One run of the study and its figures.
#[derive(Debug, Clone)]
pub struct RunFigures {
    /// The figures; `None` when the run failed before it produced any.
    pub figures: Option<Figures>,
    /// Set when the run stopped early (blow-up): the figures are of the run
    /// up to then.
    pub error: Option<String>,
    /// The run itself (series, model).
    pub result: Option<RunResult>,
}

impl RunFigures {
    /// The value of `figure`; NaN when the run has no figures.
    pub fn get(&self, figure: Figure) -> f64 {
        self.figures.map_or(f64::NAN, |f| f.get(figure))
    }
}

/// One ablation: the rig with `switch` off.
#[derive(Debug, Clone)]
pub struct Ablation {
    /// The `rig.switches` field switched off (or `all_off`).
    pub switch: String,
    /// What it stands for.
    pub label: String,
    /// The rig run with that imperfection off.
    pub rig: RunFigures,
    /// Its part of the gap, per figure: rig − this run (how much the figure
    /// moves because of the imperfection); `None` when the run failed.
    pub effect: Option<Figures>,
    /// `effect / (rig − ideal)` per figure: the share of the gap that this
    /// imperfection explains (NaN where the gap is zero or not a number).
    pub share_of_gap: Option<Figures>,
}

/// Everything `gap` found.
#[derive(Debug, Clone)]
pub struct GapResult {
    /// The rig scenario's name.
    pub scenario: String,
    /// The gravity the rig stands for, m/s².
    pub target_gravity_mps2: f64,
    /// (a) the ideal target-gravity run.
    pub ideal: RunFigures,
    /// (b) the rig run.
    pub rig: RunFigures,
    /// rig − ideal, per figure.
    pub difference: Figures,
    /// One per imperfection, then `all_off`.
    pub ablations: Vec<Ablation>,
}

/// Run one scenario and reduce it to figures; a blow-up keeps its partial
/// run's figures with the error.
fn run_one(scenario: &Scenario, opts: &RunOptions) -> Result<RunFigures, SimError> {
    match crate::sim::run_scenario(scenario, opts) {
        Ok(result) => Ok(RunFigures {
            figures: Some(Figures::of_run(scenario, &result)),
            error: None,
            result: Some(result),
        }),
        Err(SimError::BlowUp {
            t_s,
            cause,
            partial: Some(partial),
        }) => Ok(RunFigures {
            figures: Some(Figures::of_run(scenario, &partial)),
            error: Some(format!("simulation stopped at t = {t_s:.4} s: {cause}")),
            result: Some(*partial),
        }),
        Err(e) => Err(e),
    }
}

/// Run the study: ideal, rig and the ablations, `opts.jobs` at a time; the
/// ideal and the rig run are recorded into one `gap.rrd` under
/// [`IDEAL_PREFIX`] and [`RIG_PREFIX`].
pub fn run_gap(envs: &Environments, opts: &GapOptions) -> Result<GapResult, GapError> {
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| GapError::Output {
        path: opts.out_dir.clone(),
        message: e.to_string(),
    })?;
    let stream = if opts.record {
        let path = opts.out_dir.join(RECORDING_FILE);
        Some(
            crate::record::open_stream(
                &path,
                "offload-twin-gap",
                &crate::record::Layout::all_groups(&[IDEAL_PREFIX, RIG_PREFIX]),
            )
            .map_err(|e| GapError::Output {
                path,
                message: e.to_string(),
            })?,
        )
    } else {
        None
    };
    let run_opts = |prefix: Option<&str>| RunOptions {
        record: match (&stream, prefix) {
            (Some(stream), Some(prefix)) => RecordTarget::Stream {
                stream: stream.clone(),
                prefix: prefix.to_owned(),
            },
            _ => RecordTarget::None,
        },
        duration_s: opts.duration_s,
        ..RunOptions::default()
    };
    let mut jobs: Vec<(String, &Scenario, RunOptions)> = vec![
        (
            IDEAL_PREFIX.to_owned(),
            &envs.ideal,
            run_opts(Some(IDEAL_PREFIX)),
        ),
        (RIG_PREFIX.to_owned(), &envs.rig, run_opts(Some(RIG_PREFIX))),
    ];
    if !opts.skip_ablations {
        for (name, _, s) in &envs.ablations {
            jobs.push((name.clone(), s, run_opts(None)));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(|e| GapError::Output {
            path: opts.out_dir.clone(),
            message: format!("cannot start worker threads: {e}"),
        })?;
    let mut outcomes: Vec<Result<RunFigures, SimError>> = pool.install(|| {
        jobs.par_iter()
            .with_max_len(1)
            .map(|(_, s, o)| run_one(s, o))
            .collect()
    });
    drop(jobs);
    if let Some(stream) = stream {
        stream.flush_blocking().map_err(|e| GapError::Output {
            path: opts.out_dir.join(RECORDING_FILE),
            message: e.to_string(),
        })?;
    }
    let ablation_outcomes = outcomes.split_off(2);
    let mut main = outcomes.into_iter();
    let mut take = |which: &'static str| -> Result<RunFigures, GapError> {
        match main.next() {
            Some(Ok(figures)) => Ok(figures),
            Some(Err(source)) => Err(GapError::Run { which, source }),
            None => Err(GapError::Output {
                path: opts.out_dir.clone(),
                message: format!("the {which} run did not report"),
            }),
        }
    };
    let ideal = take("ideal")?;
    let rig = take("rig")?;
    let (Some(ideal_figures), Some(rig_figures)) = (ideal.figures, rig.figures) else {
        return Err(GapError::Output {
            path: opts.out_dir.clone(),
            message: "the ideal or the rig run reported no figures".to_owned(),
        });
    };
    let difference = ideal_figures.to(&rig_figures);
    let ablations = envs
        .ablations
        .iter()
        .zip(ablation_outcomes)
        .map(|((switch, label, _), outcome)| {
            let figures = outcome.unwrap_or_else(|e| RunFigures {
                figures: None,
                error: Some(e.to_string()),
                result: None,
            });
            let effect = figures.figures.map(|f| f.to(&rig_figures));
            let share_of_gap = effect.map(|effect| {
                let mut out = Figures::nan();
                for (figure, e) in effect.iter() {
                    out.set(figure, share(e, difference.get(figure)));
                }
                out
            });
            Ablation {
                switch: switch.clone(),
                label: label.clone(),
                rig: figures,
                effect,
                share_of_gap,
            }
        })
        .collect();
    Ok(GapResult {
        scenario: envs.rig.name.clone(),
        target_gravity_mps2: envs.rig.environment.target_gravity_mps2(),
        ideal,
        rig,
        difference,
        ablations,
    })
}

/// Share of the gap explained: effect / gap, NaN where the gap is ~0.
pub fn share(effect: f64, gap: f64) -> f64 {
    if gap.is_finite() && effect.is_finite() && gap.abs() > 1e-12 {
        effect / gap
    } else {
        f64::NAN
    }
}

/// Default output folder of `gap` for a scenario: `runs/gap/<name>`.
pub fn default_out_dir(scenario: &Scenario) -> PathBuf {
    Path::new("runs").join("gap").join(&scenario.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_ablation_per_switch_of_the_table_in_its_order() {
        // With an operator pushing the gantry, every switch has its ablation.
        let scenario = Scenario::builtin_with_overrides(
            "magnecko-moon-rig-walk",
            &["rig.gantry.mode=\"operator\"".to_owned()],
        )
        .expect("builtin scenario");
        let envs = environments(&scenario).expect("a rig scenario");
        let names: Vec<&str> = envs.ablations.iter().map(|a| a.0.as_str()).collect();
        // every switch of the spring rig: all but the active offload's
        let springs: Vec<&rig::SwitchSpec> = rig::SWITCHES
            .iter()
            .filter(|s| {
                s.matters(
                    &scenario.rig.switches,
                    &scenario.rig.gantry,
                    rig::OffloadKind::Springs,
                )
            })
            .collect();
        assert_eq!(springs.len(), rig::SWITCHES.len() - 6);
        let mut expected: Vec<&str> = springs.iter().map(|s| s.name).collect();
        expected.push(ALL_OFF);
        assert_eq!(names, expected);
        for ((name, label, s), spec) in envs.ablations.iter().zip(springs) {
            assert_eq!(label, spec.label, "{name}");
            assert!(
                !spec.get(&s.rig.switches),
                "{name} is not off in its ablation"
            );
        }
        let all = &envs.ablations.last().expect("all_off").2;
        assert_eq!(all.rig.switches, rig::RigSwitches::all_off());
        // A switch already off has no ablation.
        let off = Scenario::builtin_with_overrides(
            "magnecko-moon-rig-walk",
            &["rig.switches.guide_friction=false".to_owned()],
        )
        .expect("builtin scenario");
        let envs = environments(&off).expect("a rig scenario");
        assert!(envs.ablations.iter().all(|a| a.0 != "guide_friction"));
        // The active rig ablates the winch's imperfections and the shared
        // ones, not the springs'.
        let active = Scenario::load(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios/magnecko-moon-rig-walk-active.toml"),
            &[],
        )
        .expect("shipped scenario");
        let envs = environments(&active).expect("a rig scenario");
        let names: Vec<&str> = envs.ablations.iter().map(|a| a.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "guide_friction",
                "rope_elasticity",
                "gantry_lag",
                "operator_noise",
                "parasitic_mass",
                "off_vertical",
                "load_cell_noise",
                "load_cell_offset",
                "load_cell_filter",
                "control_delay",
                "current_loop_lag",
                "motor_saturation",
                "legs_feel_earth_gravity",
                ALL_OFF
            ]
        );
    }
}
