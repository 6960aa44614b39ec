//! PNG charts with plotters: lines, scatter (numeric or categorical x) and
//! histograms, for `gap`, `sweep` and `plot`.
//!
//! Text is drawn with DejaVu Sans, compiled into the binary from
//! `assets/fonts/` (licence beside it) and registered with plotters' ab_glyph
//! backend on first use: no system font lookup, so plots work on bare CI
//! machines.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;
use thiserror::Error;

/// The bundled font (DejaVu Sans 2.37, Bitstream Vera licence:
/// `assets/fonts/DejaVuSans-LICENSE.txt`).
static FONT_TTF: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Family name the bundled font is registered under.
const FONT: &str = "sans-serif";

/// Size of every chart, pixels.
pub const CHART_SIZE_PX: (u32, u32) = (1000, 650);

/// Errors of drawing a chart.
#[derive(Debug, Error)]
pub enum PlotError {
    /// There is nothing to draw.
    #[error("plot {path}: {message}")]
    NoData {
        /// The PNG file.
        path: PathBuf,
        /// Which data is missing.
        message: String,
    },
    /// plotters failed (e.g. the file could not be written).
    #[error("plot {path}: {message}")]
    Draw {
        /// The PNG file.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
}

/// One named series of (x, y) points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// The points; non-finite ones are skipped.
    pub points: Vec<(f64, f64)>,
}

/// A horizontal reference line across a chart, e.g. the required offload.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Legend label.
    pub label: String,
    /// Its value on the y axis.
    pub y: f64,
}

/// How a numeric chart draws its series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Lines through the points in the given order.
    Line,
    /// Points only.
    Scatter,
    /// Lines and points.
    LinePoints,
}

fn register_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_TTF)
                .map_err(|_| "the bundled font could not be read".to_owned())
        })
        .clone()
}

fn color(i: usize) -> RGBColor {
    // Colour-blind safe palette (Okabe & Ito 2008).
    const PALETTE: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(240, 228, 66),
        RGBColor(0, 0, 0),
    ];
    PALETTE[i % PALETTE.len()]
}

/// Bounds of finite values with a margin; a flat range is widened.
fn bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return None;
    }
    let span = hi - lo;
    if !span.is_finite() {
        // ±1e308: no axis can span it (and plotters' ticks would not end).
        return None;
    }
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        0.5 * lo.abs().max(1.0) * 0.1
    };
    Some((lo - pad, hi + pad))
}

fn draw_err(path: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw {
        path: path.to_owned(),
        message,
    }
}

/// The chart every kind draws on: f64 axes on a PNG.
type Chart<'a, 'p> =
    ChartContext<'a, BitMapBackend<'p>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Fill `root` white and set up the chart of every kind on it: title, margins,
/// axis label areas, axes over `x` and `y`.
fn new_chart<'a, 'p>(
    root: &'a DrawingArea<BitMapBackend<'p>, Shift>,
    title: &str,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<Chart<'a, 'p>, String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    ChartBuilder::on(root)
        .caption(title, (FONT, 24))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())
}

/// Custom x tick labels: how many, and the text of the tick at x.
type TickLabels<'f> = (usize, &'f dyn Fn(&f64) -> String);

/// Draw the grid, tick labels and axis titles; `x_ticks` replaces the numeric x
/// tick labels where given.
fn draw_mesh(
    chart: &mut Chart<'_, '_>,
    x_label: &str,
    y_label: &str,
    x_ticks: Option<TickLabels<'_>>,
) -> Result<(), String> {
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17));
    if let Some((count, formatter)) = x_ticks {
        mesh.x_labels(count).x_label_formatter(formatter);
    }
    mesh.draw().map_err(|e| e.to_string())
}

/// Draw the legend (each series' label and marker) on the chart.
fn draw_legend<'a, 'p: 'a>(chart: &mut Chart<'a, 'p>) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// Draw `series` against a numeric x axis into the PNG `path`.
pub fn xy_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    style: Style,
) -> Result<(), PlotError> {
    xy_chart_with_references(path, title, x_label, y_label, series, style, &[])
}

/// [`xy_chart`] with horizontal reference lines (dashed, grey shades), which
/// the y range includes.
pub fn xy_chart_with_references(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    style: Style,
    references: &[Reference],
) -> Result<(), PlotError> {
    xy_chart_with_bands(
        path,
        title,
        x_label,
        y_label,
        series,
        style,
        references,
        &[],
    )
}

/// An interval band drawn behind series `series` (index into the chart's
/// series, in its colour, translucent): `(x, low, high)` per point, e.g. the
/// 95 % interval of a mean over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Index of the series the band belongs to.
    pub series: usize,
    /// `(x, low, high)`, in x order; non-finite entries are skipped.
    pub points: Vec<(f64, f64, f64)>,
}

/// [`xy_chart_with_references`] with interval bands behind the series, which
/// the y range includes.
#[allow(clippy::too_many_arguments)]
pub fn xy_chart_with_bands(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    style: Style,
    references: &[Reference],
    bands: &[Band],
) -> Result<(), PlotError> {
    let err = draw_err(path);
    register_font().map_err(&err)?;
    let all = || series.iter().flat_map(|s| s.points.iter().copied());
    let no_data = || PlotError::NoData {
        path: path.to_owned(),
        message: format!("no finite points for `{y_label}` against `{x_label}`"),
    };
    let (x0, x1) = bounds(all().filter(|p| p.1.is_finite()).map(|p| p.0)).ok_or_else(no_data)?;
    let band_points = || {
        bands
            .iter()
            .flat_map(|b| b.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite() && p.2.is_finite())
    };
    let (y0, y1) = bounds(
        all()
            .filter(|p| p.0.is_finite())
            .map(|p| p.1)
            .chain(references.iter().map(|r| r.y))
            .chain(band_points().flat_map(|p| [p.1, p.2])),
    )
    .ok_or_else(no_data)?;
    // room above the data for the legend (top right), so that it covers none
    let legend_rows = series.len() + references.len();
    let (y0, y1) = if legend_rows > 1 || series.iter().any(|s| !s.label.is_empty()) {
        let per_row = 0.055 * (y1 - y0);
        (y0, y1 + per_row * (legend_rows as f64 + 1.0))
    } else {
        (y0, y1)
    };

    let root = BitMapBackend::new(path, CHART_SIZE_PX).into_drawing_area();
    let mut chart = new_chart(&root, title, x0..x1, y0..y1).map_err(&err)?;
    draw_mesh(&mut chart, x_label, y_label, None).map_err(&err)?;
    for band in bands {
        let pts: Vec<(f64, f64, f64)> = band
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite() && p.2.is_finite())
            .collect();
        if pts.len() < 2 {
            continue;
        }
        // the polygon: the upper edge left to right, the lower back
        let outline: Vec<(f64, f64)> = pts
            .iter()
            .map(|p| (p.0, p.2))
            .chain(pts.iter().rev().map(|p| (p.0, p.1)))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline,
                color(band.series).mix(0.2).filled(),
            )))
            .map_err(|e| err(e.to_string()))?;
    }
    for (i, s) in series.iter().enumerate() {
        let c = color(i);
        let points: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let anno = match style {
            Style::Scatter => chart
                .draw_series(points.iter().map(|p| Circle::new(*p, 4, c.filled())))
                .map_err(|e| err(e.to_string()))?,
            Style::Line | Style::LinePoints => {
                if style == Style::LinePoints {
                    chart
                        .draw_series(points.iter().map(|p| Circle::new(*p, 3, c.filled())))
                        .map_err(|e| err(e.to_string()))?;
                }
                chart
                    .draw_series(LineSeries::new(points.iter().copied(), c.stroke_width(2)))
                    .map_err(|e| err(e.to_string()))?
            }
        };
        anno.label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
    }
    for (i, r) in references.iter().enumerate() {
        let shade = 90 + 50 * (i as u8 % 3);
        let c = RGBColor(shade, shade, shade);
        // dashes: every other 1/60 of the x range
        let dash = (x1 - x0) / 60.0;
        let dashes = (0..60).step_by(2).map(|k| {
            let a = x0 + k as f64 * dash;
            PathElement::new(vec![(a, r.y), (a + dash, r.y)], c.stroke_width(2))
        });
        chart
            .draw_series(dashes)
            .map_err(|e| err(e.to_string()))?
            .label(r.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    if legend_rows > 1 || series.iter().any(|s| !s.label.is_empty()) {
        draw_legend(&mut chart).map_err(&err)?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

/// One bar of a tornado chart: an effect's mean with its interval.
#[derive(Debug, Clone, PartialEq)]
pub struct TornadoBar {
    /// Row label (e.g. the ablated switch).
    pub label: String,
    /// The mean, drawn as a bar from 0.
    pub mean: f64,
    /// Lower end of the interval (NaN: no interval bar).
    pub low: f64,
    /// Upper end of the interval.
    pub high: f64,
    /// Resolved effects are drawn in colour, unresolved ones in grey.
    pub resolved: bool,
}

/// One panel of a tornado chart: the bars of one quantity, largest first.
#[derive(Debug, Clone, PartialEq)]
pub struct TornadoPanel {
    /// Panel title (the quantity).
    pub title: String,
    /// x axis title (with the unit).
    pub x_label: String,
    /// The bars, top to bottom.
    pub bars: Vec<TornadoBar>,
}

/// Height of one tornado panel, pixels.
const TORNADO_PANEL_PX: u32 = 380;

/// A tornado chart into the PNG `path`: one panel per entry of `panels`
/// (two columns), each a horizontal bar per row from 0 to its mean, with the
/// interval as a whisker; resolved bars in colour, unresolved in grey, a
/// vertical line at zero. A panel without finite values is left blank.
pub fn tornado_chart(path: &Path, title: &str, panels: &[TornadoPanel]) -> Result<(), PlotError> {
    let err = draw_err(path);
    register_font().map_err(&err)?;
    if panels
        .iter()
        .all(|p| p.bars.iter().all(|b| !b.mean.is_finite()))
    {
        return Err(PlotError::NoData {
            path: path.to_owned(),
            message: "no finite effect to draw".to_owned(),
        });
    }
    let rows = panels.len().div_ceil(2).max(1);
    let size = (1400, 60 + TORNADO_PANEL_PX * rows as u32);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, (FONT, 26))
        .map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((rows, 2));
    for (panel, area) in panels.iter().zip(&areas) {
        let values = panel
            .bars
            .iter()
            .flat_map(|b| [b.mean, b.low, b.high])
            .chain([0.0]);
        let Some((x0, x1)) = bounds(values) else {
            continue;
        };
        let n = panel.bars.len().max(1);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (FONT, 19))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(210)
            .build_cartesian_2d(x0..x1, -0.5..(n as f64 - 0.5))
            .map_err(|e| err(e.to_string()))?;
        // row 0 at the top
        let label_of = |y: &f64| {
            let i = y.round();
            if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < n {
                panel.bars[n - 1 - i as usize].label.clone()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_desc(panel.x_label.as_str())
            .y_labels(n)
            .y_label_formatter(&label_of)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for (k, bar) in panel.bars.iter().enumerate() {
            if !bar.mean.is_finite() {
                continue;
            }
            let y = (n - 1 - k) as f64;
            let fill = if bar.resolved {
                color(0).mix(0.8)
            } else {
                RGBColor(170, 170, 170).mix(0.8)
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(0.0, y - 0.32), (bar.mean, y + 0.32)],
                    fill.filled(),
                )))
                .map_err(|e| err(e.to_string()))?;
            if bar.low.is_finite() && bar.high.is_finite() {
                let whisker = [
                    vec![(bar.low, y), (bar.high, y)],
                    vec![(bar.low, y - 0.18), (bar.low, y + 0.18)],
                    vec![(bar.high, y - 0.18), (bar.high, y + 0.18)],
                ];
                chart
                    .draw_series(
                        whisker
                            .into_iter()
                            .map(|p| PathElement::new(p, BLACK.stroke_width(2))),
                    )
                    .map_err(|e| err(e.to_string()))?;
            }
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, -0.5), (0.0, n as f64 - 0.5)],
                BLACK.stroke_width(1),
            )))
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

/// Draw points against text categories on x (one column per category,
/// points of a column spread a little so that they do not hide each other).
/// `series` points have the category index as x.
pub fn category_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    categories: &[String],
    series: &[Series],
) -> Result<(), PlotError> {
    let err = draw_err(path);
    register_font().map_err(&err)?;
    let (y0, y1) =
        bounds(series.iter().flat_map(|s| s.points.iter().map(|p| p.1))).ok_or_else(|| {
            PlotError::NoData {
                path: path.to_owned(),
                message: format!("no finite values of `{y_label}`"),
            }
        })?;
    let n = categories.len().max(1);
    let root = BitMapBackend::new(path, CHART_SIZE_PX).into_drawing_area();
    let mut chart = new_chart(&root, title, -0.5..(n as f64 - 0.5), y0..y1).map_err(&err)?;
    let category_name = |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 {
            categories.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    draw_mesh(&mut chart, x_label, y_label, Some((n, &category_name))).map_err(&err)?;
    let groups = series.len().max(1) as f64;
    for (i, s) in series.iter().enumerate() {
        let c = color(i);
        // Side by side per series, and a small spread within a column.
        let offset = (i as f64 - (groups - 1.0) / 2.0) * 0.25 / groups;
        let mut per_cat = vec![0usize; n];
        let points: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| p.1.is_finite())
            .map(|&(cat, y)| {
                let k = (cat.max(0.0) as usize).min(n - 1);
                per_cat[k] += 1;
                let jitter = ((per_cat[k] * 7919) % 11) as f64 / 10.0 - 0.5;
                (cat + offset + 0.1 * jitter, y)
            })
            .collect();
        chart
            .draw_series(points.iter().map(|p| Circle::new(*p, 4, c.filled())))
            .map_err(|e| err(e.to_string()))?
            .label(s.label.clone())
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
    }
    if series.len() > 1 {
        draw_legend(&mut chart).map_err(&err)?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

/// Counts of `values` in `bins` equal bins over their range.
pub fn histogram_counts(values: &[f64], bins: usize) -> Option<(f64, f64, Vec<usize>)> {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let lo = finite.iter().copied().reduce(f64::min)?;
    let hi = finite.iter().copied().reduce(f64::max)?;
    let bins = bins.max(1);
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    Some((
        lo,
        hi,
        bin_counts(finite, lo, (hi - lo) / bins as f64, bins),
    ))
}

/// Counts of the finite `values` in `bins` (≥ 1) bins of `width` from `lo`; values
/// past the last bin count in it, values below `lo` in the first.
fn bin_counts(
    values: impl IntoIterator<Item = f64>,
    lo: f64,
    width: f64,
    bins: usize,
) -> Vec<usize> {
    let mut counts = vec![0usize; bins];
    for v in values.into_iter().filter(|v| v.is_finite()) {
        let k = (((v - lo) / width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    counts
}

/// Draw a histogram of each named set of values (outlined, overlaid) into
/// the PNG `path`, over the range of all values.
pub fn histogram_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    sets: &[Series],
    bins: usize,
) -> Result<(), PlotError> {
    let err = draw_err(path);
    register_font().map_err(&err)?;
    let all: Vec<f64> = sets
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .collect();
    let (lo, hi, _) = histogram_counts(&all, bins).ok_or_else(|| PlotError::NoData {
        path: path.to_owned(),
        message: format!("no finite values of `{x_label}`"),
    })?;
    let width = (hi - lo) / bins.max(1) as f64;
    let counted: Vec<Vec<usize>> = sets
        .iter()
        .map(|s| bin_counts(s.points.iter().map(|p| p.1), lo, width, bins.max(1)))
        .collect();
    let top = counted.iter().flatten().copied().max().unwrap_or(1).max(1) as f64;
    let root = BitMapBackend::new(path, CHART_SIZE_PX).into_drawing_area();
    let mut chart = new_chart(&root, title, lo..hi, 0.0..top * 1.08).map_err(&err)?;
    draw_mesh(&mut chart, x_label, "count", None).map_err(&err)?;
    for (i, (s, counts)) in sets.iter().zip(&counted).enumerate() {
        let c = color(i);
        chart
            .draw_series(counts.iter().enumerate().map(|(k, n)| {
                let x0 = lo + k as f64 * width;
                Rectangle::new([(x0, 0.0), (x0 + width, *n as f64)], c.mix(0.35).filled())
            }))
            .map_err(|e| err(e.to_string()))?
            .label(s.label.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], c.filled()));
    }
    if sets.len() > 1 {
        draw_legend(&mut chart).map_err(&err)?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("offload-twin-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    fn is_png(path: &Path) -> bool {
        std::fs::read(path).is_ok_and(|b| b.starts_with(b"\x89PNG\r\n\x1a\n") && b.len() > 2000)
    }

    #[test]
    fn histogram_counts_every_finite_value_once() {
        let values = [0.0, 0.1, 0.5, 0.99, 1.0, f64::NAN];
        let (lo, hi, counts) = histogram_counts(&values, 4).unwrap();
        assert_eq!((lo, hi), (0.0, 1.0));
        assert_eq!(counts.iter().sum::<usize>(), 5);
        assert_eq!(counts, vec![2, 0, 1, 2]);
        assert!(histogram_counts(&[f64::NAN], 3).is_none());
    }

    #[test]
    fn charts_are_written_as_png_files() {
        let s = vec![
            Series {
                label: "ideal".into(),
                points: (0..50)
                    .map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin()))
                    .collect(),
            },
            Series {
                label: "rig".into(),
                points: (0..50)
                    .map(|i| (i as f64 * 0.1, (i as f64 * 0.1).cos()))
                    .collect(),
            },
        ];
        let p = temp("xy.png");
        xy_chart(&p, "title", "t [s]", "y", &s, Style::Line).unwrap();
        assert!(is_png(&p));
        let p = temp("cat.png");
        let cats = vec!["passive".to_owned(), "operator".to_owned()];
        let pts = Series {
            label: "r".into(),
            points: vec![(0.0, 0.1), (0.0, 0.12), (1.0, 0.05)],
        };
        category_chart(&p, "t", "mode", "r [m]", &cats, &[pts]).unwrap();
        assert!(is_png(&p));
        let p = temp("hist.png");
        histogram_chart(&p, "t", "x", &s, 10).unwrap();
        assert!(is_png(&p));
    }

    #[test]
    fn a_chart_without_finite_points_is_an_error_not_a_blank_file() {
        let p = temp("empty.png");
        let s = [Series {
            label: "x".into(),
            points: vec![(f64::NAN, 1.0)],
        }];
        assert!(matches!(
            xy_chart(&p, "t", "x", "y", &s, Style::Line),
            Err(PlotError::NoData { .. })
        ));
    }
}
