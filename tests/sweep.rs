//! End-to-end sweeps with the real coupled simulation: a finished run's row
//! is in `results.csv` with its parameters and finite metrics, `--resume`
//! runs nothing twice, shards partition the study and `merge` reassembles it,
//! and every example study in `scenarios/studies/` expands to valid runs.

use std::path::{Path, PathBuf};
use std::process::Command;

use offload_twin::sweep::{self, Manifest, Results, Shard, Study};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_offload-twin"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "offload-twin-it-sweep-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A three-run study of half-second walks on the built-in rig scenario.
fn tiny_study(dir: &Path) -> PathBuf {
    let path = dir.join("tiny.toml");
    std::fs::write(
        &path,
        r#"
description = "tiny"
base = "magnecko-moon-rig-walk"
set = ["sim.duration_s=0.5"]
[[axis]]
path = "rig.mount.mount_height_m"
values = [1.2, 1.9, 3.0]
[[plot]]
x = "rig.mount.mount_height_m"
y = ["max_radial_error_n"]
file = "fr.png"
"#,
    )
    .unwrap();
    path
}

#[test]
fn a_tiny_real_sweep_writes_rows_resumes_and_plots() {
    let dir = temp_dir("tiny");
    let study = tiny_study(&dir);
    let out = dir.join("out");
    let status = bin()
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--jobs",
            "2",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let results = Results::read(&out.join(sweep::RESULTS_FILE), 1).unwrap();
    assert_eq!(results.rows.len(), 3);
    let mut heights: Vec<f64> = Vec::new();
    for row in &results.rows {
        assert!(row.is_ok(), "run {} failed: {}", row.run_id, row.error);
        heights.push(row.params[0].parse().unwrap());
        for name in [
            "mean_power_w",
            "max_radial_error_n",
            "duty_factor",
            "reward_total_power",
        ] {
            let cell = results.cell(row, name).unwrap();
            let value: f64 = cell.parse().unwrap_or(f64::NAN);
            assert!(value.is_finite(), "run {} {name} = `{cell}`", row.run_id);
        }
    }
    heights.sort_by(f64::total_cmp);
    assert_eq!(heights, vec![1.2, 1.9, 3.0]);
    assert!(std::fs::metadata(out.join("fr.png")).unwrap().len() > 2000);

    // Resume: nothing left to run, the file keeps its three rows.
    let output = bin()
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--resume",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("0 of 3 runs"), "{stderr}");
    assert_eq!(
        Results::read(&out.join(sweep::RESULTS_FILE), 1)
            .unwrap()
            .rows
            .len(),
        3
    );

    // The plot command on the same folder.
    let png = dir.join("duty.png");
    let status = bin()
        .args([
            "plot",
            out.to_str().unwrap(),
            "--x",
            "rig.mount.mount_height_m",
            "--y",
            "duty_factor",
            "--out",
        ])
        .arg(&png)
        .status()
        .unwrap();
    assert!(status.success());
    assert!(std::fs::metadata(&png).unwrap().len() > 2000);
    // A misspelled figure is refused where it is written, with the closest.
    let output = bin()
        .args([
            "plot",
            out.to_str().unwrap(),
            "--x",
            "rig.mount.mount_height_m",
        ])
        .args(["--y", "duty_facter"])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("--y") && stderr.contains("did you mean `duty_factor`"),
        "{stderr}"
    );
}

#[test]
fn shards_of_a_real_sweep_merge_into_the_whole_study() {
    let dir = temp_dir("shards");
    let study = tiny_study(&dir);
    let mut shard_dirs = Vec::new();
    for k in 0..2 {
        let out = dir.join(format!("shard-{k}"));
        let status = bin()
            .args(["sweep", study.to_str().unwrap(), "--jobs", "1", "--quiet"])
            .args(["--shard", &format!("{k}/2"), "--out"])
            .arg(&out)
            .status()
            .unwrap();
        assert!(status.success());
        shard_dirs.push(out);
    }
    let merged = dir.join("merged");
    let status = bin()
        .arg("merge")
        .args(&shard_dirs)
        .arg("--out")
        .arg(&merged)
        .status()
        .unwrap();
    assert!(status.success(), "merge reported missing runs or failed");
    let results = Results::read(&merged.join(sweep::RESULTS_FILE), 1).unwrap();
    assert_eq!(
        results.rows.iter().map(|r| r.run_id).collect::<Vec<_>>(),
        vec![0, 1, 2]
    );
    assert_eq!(Manifest::read(&merged).unwrap().shard, Shard::default());
    // The merged study drew its plot.
    assert!(merged.join("fr.png").exists());
}

#[test]
fn an_invalid_axis_value_stops_the_sweep_before_any_run() {
    let dir = temp_dir("invalid");
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "base = \"magnecko-moon-rig-walk\"\n[[axis]]\npath = \"rig.guide.friction_coefficient\"\nvalues = [0.1, -5.0]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let output = bin()
        .args(["sweep", path.to_str().unwrap(), "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("friction_coefficient"), "{stderr}");
    assert!(!out.join(sweep::RESULTS_FILE).exists(), "a run started");
}

#[test]
fn every_example_study_expands_to_valid_runs_with_known_plot_columns() {
    let studies = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/studies");
    let (mut count, mut optimizations) = (0, 0);
    for entry in std::fs::read_dir(&studies).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        if text
            .parse::<toml::Table>()
            .unwrap()
            .contains_key("optimize")
        {
            // An optimisation study: read, and every corner of its variables valid.
            let study = offload_twin::optimize::OptimizeStudy::load(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let source = offload_twin::scenario::Scenario::source(&study.base).unwrap();
            offload_twin::optimize::run::validate_corners(&study, &source, &[])
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            optimizations += 1;
            continue;
        }
        count += 1;
        let study = Study::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let runs = sweep::prepare(&study, Shard::default(), &[])
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(runs.len(), study.run_count());
        assert!(!study.plots.is_empty(), "{} has no plot", path.display());
        for plot in &study.plots {
            for col in plot
                .y
                .iter()
                .chain(plot.group.iter())
                .chain(Some(&plot.x).filter(|x| !x.is_empty()))
            {
                assert!(
                    offload_twin::figures::Figure::from_name(col).is_ok()
                        || study.axis_paths().contains(col),
                    "{}: plot column `{col}` is neither a metric nor an axis",
                    path.display()
                );
            }
        }
    }
    assert_eq!(count, 5);
    assert_eq!(optimizations, 2);
}

/// A study can sweep a parameter of the built-in walk: two gait periods give
/// two gait frequencies, each ≈ 1 / period (a trot: one touchdown per foot per
/// period).
#[test]
fn a_study_sweeping_the_walk_gait_period_changes_the_gait() {
    let dir = temp_dir("walk-period");
    let study = dir.join("period.toml");
    std::fs::write(
        &study,
        r#"
description = "walk gait period"
base = "magnecko-earth-walk"
set = ["sim.duration_s=4", "output.record=false"]
[[axis]]
path = "controller.walk.gait_period_s"
values = [0.3, 0.6]
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let status = bin()
        .args(["sweep", study.to_str().unwrap(), "--quiet", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let results = Results::read(&out.join(sweep::RESULTS_FILE), 1).unwrap();
    assert_eq!(results.rows.len(), 2);
    for row in &results.rows {
        assert!(row.is_ok(), "run {} failed: {}", row.run_id, row.error);
        let period: f64 = row.params[0].parse().unwrap();
        let freq: f64 = results
            .cell(row, "gait_frequency_hz")
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            (freq * period - 1.0).abs() < 0.1,
            "period {period} s: gait frequency {freq} Hz"
        );
    }
}
