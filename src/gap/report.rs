//! The outputs of `gap`: `gap.json`, `gap.md` (tables and a short
//! interpretation generated from the numbers) and PNG plots of the key time
//! series with both environments overlaid.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{GapError, GapResult, RunFigures};
use crate::figures::{FIGURES, Figure, Figures};
use crate::plot::{Reference, Series, Style, xy_chart_with_references};
use crate::sim::StepRecord;

/// JSON file name.
pub const JSON_FILE: &str = "gap.json";
/// Markdown file name.
pub const MARKDOWN_FILE: &str = "gap.md";

/// The figures the attribution table shows (one column each).
pub const ATTRIBUTED: &[Figure] = &[
    Figure::MeanPowerW,
    Figure::VelocityErrorMeanMps,
    Figure::BaseHeightMeanM,
    Figure::GaitFrequencyHz,
    Figure::EffectiveGravityMps2,
    Figure::RewardTotalPower,
];

/// The paper's reward-table terms that are not computed, and why.
pub const UNAVAILABLE_REWARD_TERMS: &[(&str, &str)] = &[
    (
        "undesired contacts (n_c, weight −2.0)",
        "the run's series records foot contacts only, not contacts of other bodies",
    ),
    (
        "action rate (|a_t − a_{t−1}|², weight −0.08)",
        "the policy's actions are not part of the run's series",
    ),
];

/// Figures as a JSON object (NaN and ±∞ as null); none as `{}`.
fn json_figures(f: Option<&Figures>) -> serde_json::Value {
    f.map_or_else(
        || serde_json::Value::Object(serde_json::Map::new()),
        Figures::to_json,
    )
}

fn json_run(run: &RunFigures) -> serde_json::Value {
    let mut v = json_figures(run.figures.as_ref());
    if let (serde_json::Value::Object(map), Some(e)) = (&mut v, &run.error) {
        map.insert("error".to_owned(), serde_json::Value::String(e.clone()));
    }
    v
}

/// The `gap.json` document.
pub fn json(result: &GapResult) -> serde_json::Value {
    serde_json::json!({
        "scenario": result.scenario,
        "target_gravity_mps2": result.target_gravity_mps2,
        "ideal": json_run(&result.ideal),
        "rig": json_run(&result.rig),
        "difference": json_figures(Some(&result.difference)),
        "ablations": result.ablations.iter().map(|a| serde_json::json!({
            "switch": a.switch,
            "label": a.label,
            "rig": json_run(&a.rig),
            "effect": json_figures(a.effect.as_ref()),
            "share_of_gap": json_figures(a.share_of_gap.as_ref()),
        })).collect::<Vec<_>>(),
        "metrics": FIGURES.iter().map(|s| serde_json::json!({
            "name": s.name, "doc": s.doc,
        })).collect::<Vec<_>>(),
        "unavailable_reward_terms": UNAVAILABLE_REWARD_TERMS.iter().map(|(t, why)| {
            serde_json::json!({ "term": t, "reason": why })
        }).collect::<Vec<_>>(),
    })
}

/// A number for a table: 4 significant digits, `–` for NaN.
pub fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return "–".to_owned();
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{x:.3e}");
    }
    let decimals = (3 - mag).max(0) as usize;
    format!("{x:.decimals$}")
}

/// The `gap.md` text.
pub fn markdown(result: &GapResult) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Sim-to-real gap of `{}` (target gravity {} m/s²)\n",
        result.scenario,
        fmt_num(result.target_gravity_mps2)
    );
    let _ = writeln!(
        md,
        "(a) **ideal**: the target gravity on every link, no rig, with the scenario's \
         simulation-side compensation, as the policy was trained. (b) **rig**: the rig twin. \
         Same controller, command schedule and seed. Difference = rig − ideal.\n"
    );
    for (which, run) in [("ideal", &result.ideal), ("rig", &result.rig)] {
        if let Some(e) = &run.error {
            let _ = writeln!(md, "**The {which} run stopped early**: {e}\n");
        }
    }
    md.push_str("## Interpretation\n\n");
    for line in interpretation(result) {
        let _ = writeln!(md, "- {line}");
    }
    md.push_str("\n## Every figure\n\n| metric | ideal | rig | difference | what |\n| --- | ---: | ---: | ---: | --- |\n");
    for s in FIGURES {
        let (a, b) = (result.ideal.get(s.figure), result.rig.get(s.figure));
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | {} | {} |",
            s.name,
            fmt_num(a),
            fmt_num(b),
            fmt_num(result.difference.get(s.figure)),
            s.doc.replace('|', "\\|")
        );
    }
    if !result.ablations.is_empty() {
        md.push_str(
            "\n## Attribution\n\nEach row is the rig run with one imperfection switched off. \
             A cell is that imperfection's effect on the figure (rig − rig without it) and, \
             in brackets, its share of the gap (rig − ideal). Shares need not add up to 100 %: \
             the effects interact.\n\n",
        );
        let _ = write!(md, "| switched off |");
        for k in ATTRIBUTED {
            let _ = write!(md, " `{k}` |");
        }
        md.push_str("\n| --- |");
        for _ in ATTRIBUTED {
            md.push_str(" ---: |");
        }
        md.push('\n');
        let _ = write!(md, "| *gap (rig − ideal)* |");
        for k in ATTRIBUTED {
            let _ = write!(md, " {} |", fmt_num(result.difference.get(*k)));
        }
        md.push('\n');
        for a in &result.ablations {
            let _ = write!(md, "| {} (`{}`) |", a.label, a.switch);
            for k in ATTRIBUTED {
                let e = a.effect.map_or(f64::NAN, |f| f.get(*k));
                let share = a.share_of_gap.map_or(f64::NAN, |f| f.get(*k));
                if share.is_finite() {
                    let _ = write!(md, " {} ({:.0} %) |", fmt_num(e), 100.0 * share);
                } else {
                    let _ = write!(md, " {} |", fmt_num(e));
                }
            }
            md.push('\n');
            if let Some(e) = &a.rig.error {
                let _ = writeln!(md, "|  ↳ run stopped early: {} |", e.replace('|', "/"));
            }
        }
    }
    md.push_str("\n## Reward terms not computed\n\n");
    for (term, why) in UNAVAILABLE_REWARD_TERMS {
        let _ = writeln!(md, "- {term}: {why}.");
    }
    md.push_str(
        "\nRewards are the paper's terms with its weights, gravity-scaled with α_g = g_E/g \
         (target g), summed as Σ w·term·Δt over the control steps. Plots: `*.png` beside this \
         file; both runs side by side: `gap.rrd` (entities `ideal/…` and `rig/…`).\n",
    );
    md
}

/// Short sentences generated from the numbers.
pub fn interpretation(result: &GapResult) -> Vec<String> {
    let ideal = &result.ideal;
    let rig = &result.rig;
    let mut lines = Vec::new();
    let pct = |a: f64, b: f64| {
        if a.abs() > 1e-12 {
            format!(" ({:+.0} %)", 100.0 * (b - a) / a)
        } else {
            String::new()
        }
    };
    let (pa, pb) = (ideal.get(Figure::MeanPowerW), rig.get(Figure::MeanPowerW));
    if pa.is_finite() && pb.is_finite() {
        lines.push(format!(
            "Mean power is {} W on the rig against {} W in ideal target gravity{}.",
            fmt_num(pb),
            fmt_num(pa),
            pct(pa, pb)
        ));
    }
    let (ga, gb) = (
        ideal.get(Figure::EffectiveGravityMps2),
        rig.get(Figure::EffectiveGravityMps2),
    );
    if ga.is_finite() && gb.is_finite() {
        lines.push(format!(
            "The robot presses on the ground as if gravity were {} m/s² on the rig and {} m/s² \
             in the ideal run (target {}).",
            fmt_num(gb),
            fmt_num(ga),
            fmt_num(result.target_gravity_mps2)
        ));
    }
    let (va, vb) = (
        ideal.get(Figure::VelocityErrorMeanMps),
        rig.get(Figure::VelocityErrorMeanMps),
    );
    if va.is_finite() && vb.is_finite() {
        lines.push(format!(
            "Velocity tracking error: {} m/s on the rig, {} m/s ideal.",
            fmt_num(vb),
            fmt_num(va)
        ));
    }
    let (fa, fb) = (
        ideal.get(Figure::GaitFrequencyHz),
        rig.get(Figure::GaitFrequencyHz),
    );
    if fa.is_finite() && fb.is_finite() {
        lines.push(format!(
            "Gait frequency: {} Hz on the rig, {} Hz ideal; duty factor {} against {}.",
            fmt_num(fb),
            fmt_num(fa),
            fmt_num(rig.get(Figure::DutyFactor)),
            fmt_num(ideal.get(Figure::DutyFactor))
        ));
    }
    let fr = rig.get(Figure::MaxRadialErrorN);
    if fr.is_finite() {
        lines.push(format!(
            "The rope pushes the robot sideways with up to {} N (F_ε,r) at up to {} m radial \
             offset; the offload ranges over {} N around a required {} N.",
            fmt_num(fr),
            fmt_num(rig.get(Figure::MaxRadialOffsetM)),
            fmt_num(rig.get(Figure::OffloadRangeN)),
            fmt_num(rig.get(Figure::RequiredOffloadN))
        ));
    }
    for (which, m) in [("ideal", ideal), ("rig", rig)] {
        if m.get(Figure::Fell) > 0.5 {
            lines.push(format!("The robot fell in the {which} run."));
        }
    }
    // The largest contributors to the power and reward gaps.
    for key in [Figure::MeanPowerW, Figure::RewardTotalPower] {
        let gap = result.difference.get(key);
        if !gap.is_finite() || gap.abs() < 1e-9 {
            continue;
        }
        let mut ranked: Vec<(&str, f64)> = result
            .ablations
            .iter()
            .filter(|a| a.switch != super::ALL_OFF)
            .map(|a| (a.label.as_str(), a.effect.map_or(f64::NAN, |f| f.get(key))))
            .filter(|(_, e)| e.is_finite())
            .collect();
        ranked.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        if let Some((label, effect)) = ranked.first() {
            let name = key.name();
            let second = ranked
                .get(1)
                .map(|(l, e)| format!(", then {l} ({})", fmt_num(*e)))
                .unwrap_or_default();
            lines.push(format!(
                "Of the `{name}` gap of {}, {label} accounts for the most ({}, {:.0} %){second}.",
                fmt_num(gap),
                fmt_num(*effect),
                100.0 * effect / gap
            ));
        }
        if let Some(all) = result.ablations.iter().find(|a| a.switch == super::ALL_OFF) {
            let residual = all.rig.get(key) - ideal.get(key);
            if residual.is_finite() {
                lines.push(format!(
                    "With every imperfection off, `{key}` still differs from ideal by {} \
                     ({:.0} % of the gap): what the rig's architecture and the robot as rigged \
                     imply.",
                    fmt_num(residual),
                    100.0 * residual / gap
                ));
            }
        }
    }
    lines
}

/// A time-series panel: title, y label, and how to read the value.
type Panel = (
    &'static str,
    &'static str,
    &'static str,
    fn(&StepRecord) -> Option<f64>,
);

/// The overlay plots, ideal and rig over the zoom window ([`zoom_window`]):
/// file, title, y label, value.
pub const PANELS: &[Panel] = &[
    ("base-height.png", "Base height", "z [m]", |r| {
        Some(r.base_position_m[2])
    }),
    (
        "forward-velocity.png",
        "Forward velocity",
        "v_x [m/s]",
        |r| Some(r.actual[0]),
    ),
    ("power.png", "Power (joint + winding)", "P [W]", |r| {
        r.power_w()
    }),
    ("base-pitch.png", "Base pitch", "pitch [rad]", |r| {
        Some(r.base_rpy_rad[1])
    }),
    ("base-roll.png", "Base roll", "roll [rad]", |r| {
        Some(r.base_rpy_rad[0])
    }),
    ("ground-load.png", "Vertical ground load", "F [N]", |r| {
        Some(r.ground_load_n)
    }),
    ("radial-offset.png", "Radial offset r (rig)", "r [m]", |r| {
        r.rig.as_ref().map(|s| s.output.radial_offset_m)
    }),
];

/// The offload force over the zoom window with its reference lines.
pub const OFFLOAD_PNG: &str = "offload.png";
/// The offload force against the rope's speed: the friction loop.
pub const FRICTION_LOOP_PNG: &str = "offload-vs-rope-speed.png";

/// Gait cycles the zoomed charts show.
pub const ZOOM_GAIT_CYCLES: f64 = 3.0;
/// Window length when the gait frequency is unknown, s.
pub const ZOOM_DEFAULT_S: f64 = 1.2;

/// The run's records to chart: the samples (`output.sample_rate_hz`) where
/// kept, else the control steps.
fn records(run: &RunFigures) -> Option<&[StepRecord]> {
    let result = run.result.as_ref()?;
    Some(if result.samples.is_empty() {
        &result.series
    } else {
        &result.samples
    })
}

/// The window the charts zoom to, s: [`ZOOM_GAIT_CYCLES`] gait cycles of the
/// rig run (its `gait_frequency_hz`; [`ZOOM_DEFAULT_S`] when unknown), ending
/// in the middle of the longer part of the run that is left after the first
/// cycles (the start-up), clipped to the run.
pub fn zoom_window(result: &GapResult) -> Option<(f64, f64)> {
    let end_s = [&result.rig, &result.ideal]
        .iter()
        .filter_map(|run| records(run)?.last().map(|r| r.t_s))
        .fold(f64::NEG_INFINITY, f64::max);
    if !end_s.is_finite() || end_s <= 0.0 {
        return None;
    }
    let gait_hz = result.rig.get(Figure::GaitFrequencyHz);
    let length_s = if gait_hz.is_finite() && gait_hz > 0.0 {
        ZOOM_GAIT_CYCLES / gait_hz
    } else {
        ZOOM_DEFAULT_S
    };
    let length_s = length_s.min(end_s);
    let middle_s = 0.5 * end_s;
    let start_s = (middle_s - 0.5 * length_s).max(0.0);
    Some((start_s, (start_s + length_s).min(end_s)))
}

fn window_label((a, b): (f64, f64)) -> String {
    format!("t = {a:.2} – {b:.2} s")
}

#[allow(clippy::too_many_arguments)]
fn draw(
    path: PathBuf,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    style: Style,
    references: &[Reference],
    written: &mut Vec<PathBuf>,
) -> Result<(), GapError> {
    match xy_chart_with_references(&path, title, x_label, y_label, series, style, references) {
        Ok(()) => {
            written.push(path);
            Ok(())
        }
        Err(crate::plot::PlotError::NoData { .. }) => Ok(()),
        Err(e) => Err(GapError::Output {
            path,
            message: e.to_string(),
        }),
    }
}

/// Draw the charts into `dir`; returns the files written:
///
/// - the overlays of [`PANELS`], ideal and rig, zoomed to [`zoom_window`] so
///   that the two can be told apart (a panel with no data in either run, rig
///   figures in mode ideal, shows the rig alone; one with none is skipped);
/// - [`OFFLOAD_PNG`]: the rig's offload force (vertical rope force F_v) and
///   tension over the window, with the required offload and the run's mean
///   offload as reference lines;
/// - [`FRICTION_LOOP_PNG`]: F_v against the spring extension rate (the rope's
///   speed) over the window: friction in the springs and the guide opens the
///   loop, the rope's inertia tilts it.
pub fn plots(result: &GapResult, dir: &Path) -> Result<Vec<PathBuf>, GapError> {
    let mut written = Vec::new();
    let Some(window) = zoom_window(result) else {
        return Ok(written);
    };
    let in_window = |r: &&StepRecord| r.t_s >= window.0 && r.t_s <= window.1;
    for (file, title, y_label, value) in PANELS {
        let series: Vec<Series> = [("ideal", &result.ideal), ("rig", &result.rig)]
            .into_iter()
            .filter_map(|(label, run)| {
                let points: Vec<(f64, f64)> = records(run)?
                    .iter()
                    .filter(in_window)
                    .filter_map(|r| value(r).map(|v| (r.t_s, v)))
                    .collect();
                (!points.is_empty()).then(|| Series {
                    label: label.to_owned(),
                    points,
                })
            })
            .collect();
        if series.is_empty() {
            continue;
        }
        let title = format!("{title}, {}", window_label(window));
        draw(
            dir.join(file),
            &title,
            "t [s]",
            y_label,
            &series,
            Style::Line,
            &[],
            &mut written,
        )?;
    }
    let Some(rig) = records(&result.rig) else {
        return Ok(written);
    };
    let rig_points = |f: fn(&StepRecord) -> Option<(f64, f64)>| -> Vec<(f64, f64)> {
        rig.iter().filter(in_window).filter_map(f).collect()
    };
    let vertical = rig_points(|r| r.rig.as_ref().map(|s| (r.t_s, s.offload_n())));
    if vertical.is_empty() {
        return Ok(written);
    }
    let mut references = Vec::new();
    if let Some(summary) = result.rig.result.as_ref().map(|r| &r.summary) {
        references.push(Reference {
            label: format!("required offload {:.1} N", summary.required_offload_n),
            y: summary.required_offload_n,
        });
        references.push(Reference {
            label: format!("mean offload (whole run) {:.1} N", summary.mean_offload_n),
            y: summary.mean_offload_n,
        });
    }
    draw(
        dir.join(OFFLOAD_PNG),
        &format!("Offload force (rig), {}", window_label(window)),
        "t [s]",
        "F [N]",
        &[
            Series {
                label: "vertical rope force F_v".into(),
                points: vertical,
            },
            Series {
                label: "rope tension T".into(),
                points: rig_points(|r| {
                    r.rig
                        .as_ref()
                        .map(|s| (r.t_s, s.output.tension_robot_side_n))
                }),
            },
        ],
        Style::Line,
        &references,
        &mut written,
    )?;
    draw(
        dir.join(FRICTION_LOOP_PNG),
        &format!(
            "Offload force against rope speed (rig), {}",
            window_label(window)
        ),
        "spring extension rate = rope speed at the springs [m/s]",
        "F_v [N]",
        &[Series {
            label: "F_v".into(),
            points: rig_points(|r| {
                r.rig
                    .as_ref()
                    .map(|s| (s.output.spring_velocity_mps, s.offload_n()))
            }),
        }],
        Style::Line,
        &references[..references.len().min(1)],
        &mut written,
    )?;
    Ok(written)
}

/// Write `gap.json`, `gap.md` and the plots into `dir`.
pub fn write_all(result: &GapResult, dir: &Path) -> Result<Vec<PathBuf>, GapError> {
    let io = |path: &Path, e: std::io::Error| GapError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let json_path = dir.join(JSON_FILE);
    let text = serde_json::to_string_pretty(&json(result)).map_err(|e| GapError::Output {
        path: json_path.clone(),
        message: e.to_string(),
    })?;
    std::fs::write(&json_path, text + "\n").map_err(|e| io(&json_path, e))?;
    let md_path = dir.join(MARKDOWN_FILE);
    std::fs::write(&md_path, markdown(result)).map_err(|e| io(&md_path, e))?;
    let mut files = vec![json_path, md_path];
    files.extend(plots(result, dir)?);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(fmt_num(16.149), "16.15");
        assert_eq!(fmt_num(0.20512), "0.2051");
        assert_eq!(fmt_num(117.73), "117.7");
        assert_eq!(fmt_num(f64::NAN), "–");
        assert_eq!(fmt_num(1.5e-6), "1.500e-6");
    }
}
