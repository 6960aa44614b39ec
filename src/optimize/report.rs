//! The outputs of an optimisation beside `results.csv`: `best.json` (the
//! best design, every figure with its 95 % interval, the constraints and
//! which bind, the ideal references), `candidates.csv` (one row per
//! candidate, in the order proposed), `convergence.png` (the objective of
//! each generation's best and the best feasible so far, against the
//! candidates evaluated) and `best-rig.toml` (the `[rig]` fragment of the
//! best design, to paste into a scenario).

use std::path::{Path, PathBuf};

use super::OptimizeError;
use super::run::{Candidate, OptimizeReport};
use super::study::OptimizeStudy;
use crate::plot::{Series, Style, xy_chart};
use crate::sweep::study::cell_text;

/// `best.json`.
pub const BEST_FILE: &str = "best.json";
/// `candidates.csv`.
pub const CANDIDATES_FILE: &str = "candidates.csv";
/// `convergence.png`.
pub const CONVERGENCE_FILE: &str = "convergence.png";
/// `best-rig.toml`.
pub const RIG_FRAGMENT_FILE: &str = "best-rig.toml";

/// Write every output file; their paths.
pub fn write_all(
    study: &OptimizeStudy,
    report: &OptimizeReport,
    dir: &Path,
) -> Result<Vec<PathBuf>, OptimizeError> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| OptimizeError::Io { path, source }
    };
    let mut written = Vec::new();

    let best = dir.join(BEST_FILE);
    let json = serde_json::json!({
        "study": report.study,
        "objective": report.objective,
        "goal": format!("{:?}", study.goal).to_lowercase(),
        "statistic": format!("{:?}", study.statistic).to_lowercase(),
        "seeds": study.seeds,
        "feasible": report.feasible,
        "best": report.best_candidate().map(|c| serde_json::json!({
            "values": report.variables.iter().zip(&c.values)
                .map(|(p, v)| (p.clone(), serde_json::Value::String(cell_text(v))))
                .collect::<serde_json::Map<_, _>>(),
            "generation": c.generation,
            "objective": finite(c.objective),
            "set": set_lines(study, c),
        })),
        "figures": report.best_figures.iter().map(|(name, s)| (name.clone(), serde_json::json!({
            "n": s.n, "mean": finite(s.mean), "std": finite(s.std),
            "ci95_low": finite(s.mean - s.ci95_half), "ci95_high": finite(s.mean + s.ci95_half),
        }))).collect::<serde_json::Map<_, _>>(),
        "constraints": report.constraints,
        "ideal": report.ideal,
        "objective_gap": report.best_objective_gap.as_ref().map(|d| serde_json::json!({
            "n": d.n, "mean": finite(d.mean), "std": finite(d.std),
            "ci95_low": finite(d.mean - d.ci95_half), "ci95_high": finite(d.mean + d.ci95_half),
        })),
        "candidates": report.candidates.len(),
        "runs_now": report.ran,
        "runs_reused": report.reused,
    });
    let text =
        serde_json::to_string_pretty(&json).map_err(|e| OptimizeError::Internal(e.to_string()))?;
    std::fs::write(&best, text + "\n").map_err(io(&best))?;
    written.push(best);

    let csv_path = dir.join(CANDIDATES_FILE);
    let mut w = csv::Writer::from_path(&csv_path)
        .map_err(|e| OptimizeError::Internal(format!("{}: {e}", csv_path.display())))?;
    let mut head = vec![
        "candidate".to_owned(),
        "generation".to_owned(),
        "index".to_owned(),
    ];
    head.extend(report.variables.iter().cloned());
    head.push(report.objective.clone());
    head.extend(study.constraints.iter().map(|c| c.label()));
    head.extend(["feasible", "violation", "cost", "failure"].map(String::from));
    let csv_err = |e: csv::Error| OptimizeError::Internal(format!("{}: {e}", csv_path.display()));
    w.write_record(&head).map_err(csv_err)?;
    for (i, c) in report.candidates.iter().enumerate() {
        let mut rec = vec![i.to_string(), c.generation.to_string(), c.index.to_string()];
        rec.extend(c.values.iter().map(|v| cell_text(v)));
        rec.push(cell(c.objective));
        rec.extend(c.constrained.iter().map(|v| cell(*v)));
        rec.push(c.feasible().to_string());
        rec.push(cell(c.violation));
        rec.push(cell(c.cost));
        rec.push(c.failure.clone().unwrap_or_default().replace('\n', " | "));
        w.write_record(&rec).map_err(csv_err)?;
    }
    w.flush().map_err(io(&csv_path))?;
    written.push(csv_path);

    let png = dir.join(CONVERGENCE_FILE);
    let (best_so_far, generation_best, unconstrained) = convergence(report);
    let title = if study.description.is_empty() {
        study.name.clone()
    } else {
        study.description.clone()
    };
    xy_chart(
        &png,
        &title,
        "candidates evaluated",
        &format!(
            "{} ({} over {} seed{})",
            report.objective,
            format!("{:?}", study.statistic).to_lowercase(),
            study.seeds.len(),
            if study.seeds.len() == 1 { "" } else { "s" }
        ),
        &[
            Series {
                label: "best feasible so far".to_owned(),
                points: best_so_far,
            },
            Series {
                label: "best feasible of the generation".to_owned(),
                points: generation_best,
            },
            Series {
                label: "best of the generation, constraints ignored".to_owned(),
                points: unconstrained,
            },
        ],
        Style::LinePoints,
    )?;
    written.push(png);

    if let Some(c) = report.best_candidate() {
        let path = dir.join(RIG_FRAGMENT_FILE);
        std::fs::write(&path, rig_fragment(study, report, c)).map_err(io(&path))?;
        written.push(path);
    }
    Ok(written)
}

fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

fn cell(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

/// The objective of the best feasible candidate so far, of each
/// generation's best feasible one and of each generation's best objective
/// whatever the constraints, against the number of candidates evaluated
/// (x = candidates up to the generation's last).
#[allow(clippy::type_complexity)]
pub fn convergence(report: &OptimizeReport) -> (Vec<(f64, f64)>, Vec<(f64, f64)>, Vec<(f64, f64)>) {
    let mut so_far: Option<&Candidate> = None;
    let mut best_so_far = Vec::new();
    let mut generation_best = Vec::new();
    let mut unconstrained = Vec::new();
    let mut i = 0;
    let c = &report.candidates;
    while i < c.len() {
        let g = c[i].generation;
        let end = c[i..]
            .iter()
            .position(|x| x.generation != g)
            .map_or(c.len(), |n| i + n);
        let best = c[i..end]
            .iter()
            .filter(|x| x.feasible())
            .min_by(|a, b| a.cost.total_cmp(&b.cost));
        let signed = |x: &Candidate| match report.maximize {
            true => -x.objective,
            false => x.objective,
        };
        if let Some(u) = c[i..end]
            .iter()
            .filter(|x| x.objective.is_finite())
            .min_by(|a, b| signed(a).total_cmp(&signed(b)))
        {
            unconstrained.push((end as f64, u.objective));
        }
        if let Some(b) = best {
            generation_best.push((end as f64, b.objective));
            if so_far.is_none_or(|s| b.cost < s.cost) {
                so_far = Some(b);
            }
        }
        if let Some(s) = so_far {
            best_so_far.push((end as f64, s.objective));
        }
        i = end;
    }
    (best_so_far, generation_best, unconstrained)
}

/// The `--set` lines that make a run of the design `c` (the study's fixed
/// ones, then the variables).
pub fn set_lines(study: &OptimizeStudy, c: &Candidate) -> Vec<String> {
    study
        .set
        .iter()
        .cloned()
        .chain(
            study
                .variables
                .iter()
                .zip(&c.values)
                .map(|(v, x)| format!("{}={}", v.path, x)),
        )
        .collect()
}

/// The best design as a `[rig]` fragment: every `rig.*` variable as a key
/// of its table; other variables as comments with their `--set` form.
pub fn rig_fragment(study: &OptimizeStudy, report: &OptimizeReport, c: &Candidate) -> String {
    let mut text = format!(
        "# Best design of study `{}` ({} {} = {}; {}).\n# Paste into a scenario file (these tables belong to its [rig]).\n",
        study.name,
        format!("{:?}", study.statistic).to_lowercase(),
        report.objective,
        c.objective,
        if c.feasible() {
            "every constraint holds"
        } else {
            "NOT FEASIBLE: some constraint fails"
        }
    );
    // Group by table: `rig.mount.mount_height_m` → [rig.mount] mount_height_m.
    let mut tables: Vec<(String, Vec<(String, String)>)> = Vec::new();
    for (v, x) in study.variables.iter().zip(&c.values) {
        match v
            .path
            .strip_prefix("rig.")
            .and_then(|_| v.path.rsplit_once('.'))
        {
            Some((table, field)) if !v.path.contains('[') => {
                match tables.iter_mut().find(|(t, _)| t == table) {
                    Some((_, fields)) => fields.push((field.to_owned(), x.clone())),
                    None => tables.push((table.to_owned(), vec![(field.to_owned(), x.clone())])),
                }
            }
            _ => text.push_str(&format!("# not in [rig]: --set {}={}\n", v.path, x)),
        }
    }
    for (table, fields) in tables {
        text.push_str(&format!("\n[{table}]\n"));
        for (field, value) in fields {
            text.push_str(&format!("{field} = {value}\n"));
        }
    }
    text
}
