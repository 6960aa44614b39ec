//! `offload-twin plot DIR --x PATH --y METRIC [--y METRIC]... [--group COL] [--kind line|scatter|histogram] [--out FILE]`:
//! a PNG chart of a sweep's `results.csv`.
//!
//! Exit codes: 0 written, 2 bad input (no such folder or column).

use std::path::PathBuf;
use std::process::ExitCode;

use crate::sweep::{self, Manifest, PlotKind, PlotSpec};

/// Arguments of `plot`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlotArgs {
    /// A sweep's output folder (with `sweep.json` and `results.csv`).
    pub dir: PathBuf,
    /// Column on the x axis: an axis path or a metric (not needed for a
    /// histogram).
    #[arg(long, value_name = "PATH", default_value = "")]
    pub x: String,
    /// Column(s) on the y axis (repeatable).
    #[arg(long, value_name = "METRIC", required = true)]
    pub y: Vec<String>,
    /// One series per value of this column.
    #[arg(long, value_name = "COLUMN")]
    pub group: Option<String>,
    /// Kind of chart.
    #[arg(long, value_enum, default_value = "line")]
    pub kind: KindArg,
    /// PNG file (default `DIR/<y>-vs-<x>.png`).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Title (default: the study's description).
    #[arg(long)]
    pub title: Option<String>,
}

/// `--kind` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum KindArg {
    /// Points joined by lines.
    Line,
    /// Points only.
    Scatter,
    /// Histogram of the first y.
    Histogram,
}

/// Run `plot`.
pub fn run(args: &PlotArgs) -> ExitCode {
    match execute(args) {
        Ok(path) => {
            crate::errln!("plot: {}", path.display());
            ExitCode::SUCCESS
        }
        Err(error) => {
            crate::errln!("error: {error}");
            ExitCode::from(2)
        }
    }
}

/// Draw the chart; the file written.
pub fn execute(args: &PlotArgs) -> Result<PathBuf, sweep::SweepError> {
    let manifest = Manifest::read(&args.dir)?;
    // Every name is an axis path of the study, a fixed column or a figure
    // of the registry, checked before the results are read.
    let x = (args.kind != KindArg::Histogram).then_some(("--x", &args.x));
    let names = x
        .into_iter()
        .chain(args.y.iter().map(|y| ("--y", y)))
        .chain(args.group.iter().map(|g| ("--group", g)));
    for (option, name) in names {
        sweep::study::check_plot_column(name, &manifest.params).map_err(|message| {
            sweep::SweepError::Plot {
                path: args.dir.clone(),
                message: format!("{option}: {message}"),
            }
        })?;
    }
    let results = sweep::Results::read(&args.dir.join(sweep::RESULTS_FILE), manifest.params.len())?;
    let kind = match args.kind {
        KindArg::Line => PlotKind::Line,
        KindArg::Scatter => PlotKind::Scatter,
        KindArg::Histogram => PlotKind::Histogram,
    };
    let safe = |s: &str| s.replace(|c: char| !c.is_ascii_alphanumeric() && c != '_', "-");
    let path = args.out.clone().unwrap_or_else(|| {
        let name = if kind == PlotKind::Histogram {
            format!("{}-histogram.png", safe(&args.y[0]))
        } else {
            format!("{}-vs-{}.png", safe(&args.y[0]), safe(&args.x))
        };
        args.dir.join(name)
    });
    let spec = PlotSpec {
        x: args.x.clone(),
        y: args.y.clone(),
        group: args.group.clone(),
        kind,
        file: None,
        title: args.title.clone(),
    };
    let title = args.title.clone().unwrap_or_else(|| {
        if manifest.description.is_empty() {
            manifest.study.clone()
        } else {
            manifest.description.clone()
        }
    });
    sweep::plots::draw(&results, &spec, &path, &title)?;
    Ok(path)
}
