//! The `run` command's outputs.
//!
//! Invariants protected: a run writes `summary.json` with every required key,
//! `timeseries.csv` with the required columns and one row per control step,
//! and `recording.rrd`, and reports only the files it wrote (no
//! `timeseries.csv` with `output.timeseries = false`); a run that blows up
//! exits with code 1, names the time and the cause, and keeps the rows
//! written so far and a summary saying why it stopped.

use std::path::{Path, PathBuf};
use std::process::Command;

const SUMMARY_KEYS: [&str; 20] = [
    "duration_s",
    "fell",
    "mean_power_w",
    "mean_joint_power_w",
    "mean_winding_power_w",
    "velocity_error_mean_mps",
    "velocity_error_std_mps",
    "forward_velocity_mean_mps",
    "settled_velocity_error_mean_mps",
    "settled_velocity_error_std_mps",
    "settled_mean_power_w",
    "yaw_rate_error_mean_radps",
    "max_radial_offset_m",
    "max_radial_error_n",
    "max_geometric_vertical_error_n",
    "max_abs_offload_error_n",
    "mean_offload_n",
    "min_offload_n",
    "max_offload_n",
    "effective_gravity_mps2",
];

/// Keys of `timing.json` (kept out of `summary.json`, which is reproducible).
const TIMING_KEYS: [&str; 2] = ["steps_per_s", "real_time_factor"];

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("offload-twin-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn run(out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_offload-twin"))
        .args(["run", "magnecko-moon-rig-walk", "--out"])
        .arg(out)
        .args(["--set", "controller.kind=\"hold\""])
        .args(extra)
        .output()
        .expect("binary runs")
}

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut reader = csv::Reader::from_path(path).expect("csv opens");
    let header = reader
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    let rows = reader
        .records()
        .map(|r| r.expect("row").iter().map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn run_writes_summary_timeseries_and_recording() {
    let out = out_dir("outputs");
    let output = run(&out, &["--duration-s", "0.4"]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(stdout.contains("effective gravity"), "{stdout}");

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    for key in SUMMARY_KEYS {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    let timing: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("timing.json")).expect("timing"))
            .expect("json");
    for key in TIMING_KEYS {
        assert!(timing.get(key).is_some(), "timing lacks {key}");
        assert!(summary.get(key).is_none(), "summary has timing key {key}");
    }
    // the rig walk commands no base height or pitch: no pose errors
    assert!(
        summary.get("base_height_error_mean_m").is_none(),
        "{summary}"
    );
    assert_eq!(summary["duration_s"].as_f64(), Some(0.4));
    assert!(summary["mean_offload_n"].as_f64().expect("number") > 100.0);

    let (header, rows) = csv_rows(&out.join("timeseries.csv"));
    // the default sample rate at the default 2 ms step: 250 Hz, from t = 0
    assert_eq!(rows.len(), 100, "0.4 s at 250 Hz");
    let t_s: Vec<f64> = rows.iter().map(|r| r[0].parse().expect("t_s")).collect();
    for (n, t) in t_s.iter().enumerate() {
        assert!((t - n as f64 * 0.004).abs() < 1e-9, "row {n} at t = {t} s");
    }
    for column in [
        "t_s",
        "base_x_m",
        "base_qw",
        "base_vx_mps",
        "cmd_vx_mps",
        "act_vx_mps",
        "q_FL_knee_rad",
        "qd_FL_knee_radps",
        "tau_FL_knee_nm",
        "joint_power_w",
        "winding_power_w",
        "power_w",
        "rope_tension_n",
        "spring_extension_m",
        "rope_angle_rad",
        "radial_offset_m",
        "radial_error_n",
        "geometric_vertical_error_n",
        "offload_error_n",
        "gantry_x_m",
        "gantry_vx_mps",
        "contact_FL_shank",
    ] {
        assert!(header.iter().any(|h| h == column), "no column {column}");
    }
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let rrd = std::fs::metadata(out.join("recording.rrd")).expect("recording written");
    assert!(rrd.len() > 1000, "recording is {} bytes", rrd.len());
}

#[test]
fn timeseries_off_writes_and_reports_no_timeseries() {
    let out = out_dir("no-timeseries");
    let output = run(
        &out,
        &[
            "--duration-s",
            "0.1",
            "--no-record",
            "--set",
            "output.timeseries=false",
        ],
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let wrote: Vec<&str> = stdout.lines().filter(|l| l.starts_with("wrote ")).collect();
    assert_eq!(wrote.len(), 1, "{stdout}");
    assert!(wrote[0].contains("summary.json"), "{stdout}");
    assert!(wrote[0].contains("timing.json"), "{stdout}");
    assert!(out.join("summary.json").is_file());
    assert!(
        !out.join("timeseries.csv").exists(),
        "timeseries.csv written"
    );
    assert!(!out.join("recording.rrd").exists(), "recording.rrd written");
}

#[test]
fn blow_up_is_reported_with_time_and_cause_and_keeps_rows() {
    let out = out_dir("blowup");
    // 2000 N springs yank the 15 kg robot up until the springs hit their stop.
    let output = run(
        &out,
        &[
            "--duration-s",
            "3",
            "--no-record",
            "--set",
            "rig.spring.total_force_n=2000",
        ],
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("simulation stopped at t = "), "{stderr}");
    assert!(
        stderr.contains("end stop") || stderr.contains("slack") || stderr.contains("guide exit"),
        "{stderr}"
    );
    let (_, rows) = csv_rows(&out.join("timeseries.csv"));
    assert!(!rows.is_empty(), "rows before the blow-up are kept");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    let t_s = summary["blow_up"]["t_s"].as_f64().expect("blow-up time");
    assert!(t_s > 0.0 && t_s < 3.0);
    assert!(!out.join("recording.rrd").exists());
}

#[test]
fn bad_input_exits_with_code_2() {
    let out = out_dir("bad");
    let output = run(&out, &["--set", "robot.attachment_link=\"nose\""]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("attachment_link"));
}

/// A learned policy declared in the scenario runs end to end through `run`:
/// the shipped ONNX fixture (48 observations, 12 actions: Isaac Lab's flat
/// velocity layout for the built-in robot) drives the robot for 0.2 s.
#[test]
fn onnx_policy_from_the_scenario_runs() {
    let out = std::env::temp_dir().join(format!("offload-twin-policy-{}", std::process::id()));
    let fixture = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/robot/tests/fixtures/tiny_policy.onnx"
    );
    // a policy scenario of its own: the walk scenario's `policy_rate_hz` and
    // `action_scale` have no effect for a policy and are refused with it
    std::fs::create_dir_all(&out).expect("temp folder");
    let scenario = out.join("policy.toml");
    std::fs::write(
        &scenario,
        "[environment]\nmode = \"ideal\"\ngravity_mps2 = 1.62\n[controller]\nkind = \"policy\"\n",
    )
    .expect("scenario");
    let run_with_preset = |preset: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_offload-twin"))
            .arg("run")
            .arg(&scenario)
            .args(["--no-record", "--duration-s", "0.2", "--out"])
            .arg(&out)
            .arg("--set")
            .arg(format!("controller.policy.path=\"{fixture}\""))
            .arg("--set")
            .arg(format!("controller.policy.observation_preset=\"{preset}\""))
            .output()
            .expect("runs the binary")
    };
    let good = run_with_preset("isaac_lab_flat_velocity");
    assert!(
        good.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&good.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    assert!(summary["duration_s"].as_f64().expect("duration") > 0.19);
    // a wrong declared layout is refused with both dimensions named
    let bad = run_with_preset("paper_actor_66");
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("48") && err.contains("66"), "stderr: {err}");
    let _ = std::fs::remove_dir_all(&out);
}

/// Issue #14: `timeseries.csv` carries each foot's contact force and the
/// rope's tie point. Checked against quantities computed elsewhere: the tie
/// point's horizontal distance from the guide exit (on the gantry) is the
/// rig's radial offset r, and the feet's vertical forces sum to the ground
/// load (over the run; the ground load averages each control period).
#[test]
fn timeseries_has_foot_forces_and_the_tie_point() {
    let out = out_dir("foot-forces");
    let o = run(&out, &["--no-record", "--duration-s", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = csv_rows(&out.join("timeseries.csv"));
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    let fz: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("foot_") && h.ends_with("_fz_n"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(fz.len(), 4, "four feet: {header:?}");
    let num = |row: &[String], i: usize| row[i].parse::<f64>().expect("a number");
    let (tx, ty, gx, gy, r) = (
        col("tie_x_m"),
        col("tie_y_m"),
        col("gantry_x_m"),
        col("gantry_y_m"),
        col("radial_offset_m"),
    );
    let (mut feet, mut ground) = (0.0, 0.0);
    for row in &rows {
        let d = (num(row, tx) - num(row, gx)).hypot(num(row, ty) - num(row, gy));
        assert!(
            (d - num(row, r)).abs() < 1e-9,
            "tie point {d} m vs r {}",
            num(row, r)
        );
        feet += fz.iter().map(|&i| num(row, i)).sum::<f64>();
        ground += num(row, col("ground_load_n"));
    }
    assert!(ground > 0.0);
    let rel = (feet - ground).abs() / ground;
    assert!(
        rel < 0.02,
        "feet {feet} N·rows vs ground load {ground} N·rows ({rel})"
    );
    // In mode ideal there is no rope: the tie-point cells are empty.
    let ideal = out_dir("foot-forces-ideal");
    let o = Command::new(env!("CARGO_BIN_EXE_offload-twin"))
        .args([
            "run",
            "magnecko-moon-ideal-walk",
            "--no-record",
            "--duration-s",
            "0.5",
            "--out",
        ])
        .arg(&ideal)
        .output()
        .expect("binary runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = csv_rows(&ideal.join("timeseries.csv"));
    let tz = header.iter().position(|h| h == "tie_z_m").expect("tie_z_m");
    assert!(rows.iter().all(|row| row[tz].is_empty()));
}
