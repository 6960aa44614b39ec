//! Charts of a sweep's `results.csv`: a column against another, one series
//! per y column (or per value of a group column), numeric or categorical x,
//! or a histogram. Failed runs and empty cells are left out.

use std::path::{Path, PathBuf};

use super::error::SweepError;
use super::results::Results;
use super::study::{PlotKind, PlotSpec};
use crate::plot::{Band, Series, Style, category_chart, histogram_chart, xy_chart_with_bands};

/// Bins of a histogram.
pub const HISTOGRAM_BINS: usize = 20;

fn unknown(results: &Results, name: &str, path: &Path) -> SweepError {
    let names = results.column_names();
    let hint = names
        .iter()
        .map(|c| (strsim::jaro_winkler(c, name), c))
        .filter(|(s, _)| *s > 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default();
    SweepError::Plot {
        path: path.to_owned(),
        message: format!(
            "no column `{name}`{hint}; the columns are: {}",
            names.join(", ")
        ),
    }
}

/// Draw `spec` from `results` into the PNG `path`.
pub fn draw(
    results: &Results,
    spec: &PlotSpec,
    path: &Path,
    title: &str,
) -> Result<(), SweepError> {
    for name in spec
        .y
        .iter()
        .chain((spec.kind != PlotKind::Histogram).then_some(&spec.x))
        .chain(spec.group.as_ref())
    {
        if !matches!(name.as_str(), "run_id" | "status" | "error") && results.column(name).is_none()
        {
            return Err(unknown(results, name, path));
        }
    }
    let rows: Vec<_> = results
        .latest_by_run()
        .into_iter()
        .filter(|r| r.is_ok())
        .collect();
    let num = |s: Option<std::borrow::Cow<'_, str>>| {
        s.and_then(|s| s.trim().parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    let plot_err = |e: crate::plot::PlotError| SweepError::Plot {
        path: path.to_owned(),
        message: e.to_string(),
    };
    // The series: one per y column, or per group value with one y.
    let mut keys: Vec<(String, String, Option<String>)> = Vec::new(); // (label, y, group value)
    match &spec.group {
        Some(group) => {
            let mut values: Vec<String> = rows
                .iter()
                .filter_map(|r| results.cell(r, group).map(|c| c.into_owned()))
                .collect();
            values.sort();
            values.dedup();
            for y in &spec.y {
                for v in &values {
                    let label = if spec.y.len() > 1 {
                        format!("{y}, {group} = {v}")
                    } else {
                        format!("{group} = {v}")
                    };
                    keys.push((label, y.clone(), Some(v.clone())));
                }
            }
        }
        None => {
            for y in &spec.y {
                keys.push((y.clone(), y.clone(), None));
            }
        }
    }
    let in_group = |row: &super::results::Row, value: &Option<String>| match (&spec.group, value) {
        (Some(g), Some(v)) => results.cell(row, g).as_deref() == Some(v.as_str()),
        _ => true,
    };
    let y_label = spec.y.join(", ");
    match spec.kind {
        PlotKind::Histogram => {
            let sets: Vec<Series> = keys
                .iter()
                .map(|(label, y, g)| Series {
                    label: label.clone(),
                    points: rows
                        .iter()
                        .filter(|r| in_group(r, g))
                        .map(|r| (0.0, num(results.cell(r, y))))
                        .collect(),
                })
                .collect();
            histogram_chart(path, title, &y_label, &sets, HISTOGRAM_BINS).map_err(plot_err)
        }
        PlotKind::Line | PlotKind::Scatter => {
            let numeric_x = rows
                .iter()
                .all(|r| num(results.cell(r, &spec.x)).is_finite());
            if numeric_x {
                let raw: Vec<Vec<(f64, f64)>> = keys
                    .iter()
                    .map(|(_, y, g)| {
                        let mut points: Vec<(f64, f64)> = rows
                            .iter()
                            .filter(|r| in_group(r, g))
                            .map(|r| (num(results.cell(r, &spec.x)), num(results.cell(r, y))))
                            .collect();
                        points.sort_by(|a, b| a.0.total_cmp(&b.0));
                        points
                    })
                    .collect();
                // Replicates (a study's `seeds`, or any repeated x): a line
                // chart draws the mean at each x with its 95 % interval as a
                // band (Student's t, as `gap`); results.csv keeps every run.
                let replicated = spec.kind == PlotKind::Line
                    && raw
                        .iter()
                        .any(|pts| pts.windows(2).any(|w| w[0].0 == w[1].0));
                let mut bands = Vec::new();
                let series: Vec<Series> = keys
                    .iter()
                    .zip(raw)
                    .enumerate()
                    .map(|(i, ((label, _, _), points))| {
                        if !replicated {
                            return Series {
                                label: label.clone(),
                                points,
                            };
                        }
                        let (means, band) = means_with_intervals(&points);
                        bands.push(Band {
                            series: i,
                            points: band,
                        });
                        Series {
                            label: format!("{label} (mean, 95 % interval)"),
                            points: means,
                        }
                    })
                    .collect();
                let style = if spec.kind == PlotKind::Line {
                    Style::LinePoints
                } else {
                    Style::Scatter
                };
                xy_chart_with_bands(path, title, &spec.x, &y_label, &series, style, &[], &bands)
                    .map_err(plot_err)
            } else {
                // Text x: categories in order of first appearance.
                let mut categories: Vec<String> = Vec::new();
                for r in &rows {
                    if let Some(c) = results.cell(r, &spec.x)
                        && !categories.iter().any(|k| k == c.as_ref())
                    {
                        categories.push(c.into_owned());
                    }
                }
                let series: Vec<Series> = keys
                    .iter()
                    .map(|(label, y, g)| Series {
                        label: label.clone(),
                        points: rows
                            .iter()
                            .filter(|r| in_group(r, g))
                            .filter_map(|r| {
                                let c = results.cell(r, &spec.x)?;
                                let i = categories.iter().position(|k| k == c.as_ref())?;
                                Some((i as f64, num(results.cell(r, y))))
                            })
                            .collect(),
                    })
                    .collect();
                category_chart(path, title, &spec.x, &y_label, &categories, &series)
                    .map_err(plot_err)
            }
        }
    }
}

/// Draw every plot of a study into `dir`; returns the files written.
pub fn draw_all(
    results: &Results,
    plots: &[PlotSpec],
    dir: &Path,
    default_title: &str,
) -> Result<Vec<PathBuf>, SweepError> {
    let mut files = Vec::new();
    for (i, spec) in plots.iter().enumerate() {
        let path = dir.join(spec.file.clone().unwrap_or_else(|| format!("plot-{i}.png")));
        let title = spec
            .title
            .clone()
            .unwrap_or_else(|| default_title.to_owned());
        draw(results, spec, &path, &title)?;
        files.push(path);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::{Figure, Figures};
    use crate::sweep::results::Header;

    fn results() -> Results {
        let header = Header {
            params: vec!["rig.gantry.mode".into(), "sim.seed".into()],
            metrics: vec!["max_radial_offset_m".into()],
        };
        let mut rows = Vec::new();
        for (i, (mode, r)) in [("passive", 0.1), ("operator", 0.05), ("passive", 0.12)]
            .iter()
            .enumerate()
        {
            let mut f = Figures::nan();
            f.set(Figure::MaxRadialOffsetM, *r);
            let m: Result<Figures, String> = Ok(f);
            rows.push(header.row(i, vec![mode.to_string(), i.to_string()], &m));
        }
        rows.push(header.row(3, vec!["motorized".into(), "3".into()], &Err("x".into())));
        Results { header, rows }
    }

    #[test]
    fn unknown_columns_are_named_with_a_suggestion() {
        let spec = PlotSpec {
            x: "rig.gantry.mod".into(),
            y: vec!["max_radial_offset_m".into()],
            group: None,
            kind: PlotKind::Scatter,
            file: None,
            title: None,
        };
        let path = std::env::temp_dir().join("offload-twin-unused.png");
        let err = draw(&results(), &spec, &path, "t").unwrap_err().to_string();
        assert!(err.contains("did you mean `rig.gantry.mode`"), "{err}");
    }

    #[test]
    fn categorical_numeric_and_histogram_plots_are_drawn() {
        let dir =
            std::env::temp_dir().join(format!("offload-twin-sweep-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let r = results();
        let specs = vec![
            PlotSpec {
                x: "rig.gantry.mode".into(),
                y: vec!["max_radial_offset_m".into()],
                group: None,
                kind: PlotKind::Scatter,
                file: Some("cat.png".into()),
                title: None,
            },
            PlotSpec {
                x: "sim.seed".into(),
                y: vec!["max_radial_offset_m".into()],
                group: Some("rig.gantry.mode".into()),
                kind: PlotKind::Line,
                file: Some("line.png".into()),
                title: None,
            },
            PlotSpec {
                x: String::new(),
                y: vec!["max_radial_offset_m".into()],
                group: None,
                kind: PlotKind::Histogram,
                file: Some("hist.png".into()),
                title: None,
            },
        ];
        let files = draw_all(&r, &specs, &dir, "study").unwrap();
        assert_eq!(files.len(), 3);
        for f in files {
            assert!(
                std::fs::metadata(&f).unwrap().len() > 2000,
                "{}",
                f.display()
            );
        }
    }
}

/// The points of one series grouped by equal x (sorted by x): the mean at
/// each x and its 95 % Student-t interval `(x, low, high)` ([`Estimate::of`];
/// NaN ends with a single value).
///
/// [`Estimate::of`]: crate::gap::stats::Estimate::of
fn means_with_intervals(points: &[(f64, f64)]) -> (Vec<(f64, f64)>, Vec<(f64, f64, f64)>) {
    let mut means = Vec::new();
    let mut band = Vec::new();
    for chunk in points.chunk_by(|a, b| a.0 == b.0) {
        let ys: Vec<f64> = chunk.iter().map(|p| p.1).collect();
        let e = crate::gap::stats::Estimate::of(&ys);
        means.push((chunk[0].0, e.mean));
        band.push((chunk[0].0, e.low, e.high));
    }
    (means, band)
}

#[cfg(test)]
mod band_tests {
    use super::means_with_intervals;

    /// Replicates at each x become one mean with the t interval of its
    /// values: x = 1 has 2, 4, 6 (mean 4, sd 2, t₀.₉₇₅(2) = 4.303, half-width
    /// 4.303·2/√3); a single value has no interval.
    #[test]
    fn replicates_become_means_with_t_intervals() {
        let (means, band) = means_with_intervals(&[(1.0, 2.0), (1.0, 4.0), (1.0, 6.0), (2.0, 5.0)]);
        assert_eq!(means, vec![(1.0, 4.0), (2.0, 5.0)]);
        let half = 4.303 * 2.0 / 3f64.sqrt();
        assert!((band[0].1 - (4.0 - half)).abs() < 1e-3, "{band:?}");
        assert!((band[0].2 - (4.0 + half)).abs() < 1e-3, "{band:?}");
        assert!(band[1].1.is_nan() && band[1].2.is_nan());
    }
}
