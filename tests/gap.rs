//! `gap` end to end on a short rig walk: the outputs have the documented
//! keys, the difference is rig − ideal for every figure, every imperfection
//! has its ablation, and switching the spring shortfall off brings the mean
//! offload to the required offload (the switch does what it says).

use std::path::PathBuf;
use std::process::Command;

fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("offload-twin-it-gap-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v.get(key)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or(f64::NAN)
}

#[test]
fn gap_writes_json_markdown_plots_and_one_recording() {
    let out = temp_dir("walk");
    let output = Command::new(env!("CARGO_BIN_EXE_offload-twin"))
        .args([
            "gap",
            "magnecko-moon-rig-walk",
            "--duration-s",
            "1.0",
            "--jobs",
            "2",
            "--seeds",
            "2",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("gap.json")).unwrap()).unwrap();
    let (ideal, rig, diff) = (&json["ideal"], &json["rig"], &json["difference"]);
    for key in [
        "mean_power_w",
        "mean_joint_power_w",
        "mean_winding_power_w",
        "velocity_error_mean_mps",
        "base_height_mean_m",
        "base_pitch_std_rad",
        "gait_frequency_hz",
        "duty_factor",
        "foot_slip_mps",
        "stance_width_m",
        "reward_total_power",
        "reward_power_winding",
    ] {
        let (a, b, d) = (num(ideal, key), num(rig, key), num(diff, key));
        assert!(a.is_finite() && b.is_finite(), "{key}: ideal {a}, rig {b}");
        assert!(
            (d - (b - a)).abs() <= 1e-9 * (1.0 + a.abs() + b.abs()),
            "{key}: {d} != {b} - {a}"
        );
    }
    // The ideal run has no rope, the rig run has one.
    assert!(num(ideal, "offload_range_n").is_nan());
    assert!(num(rig, "max_radial_error_n") >= 0.0);
    assert!((num(ideal, "target_gravity_mps2") - 1.62).abs() < 1e-12);

    let ablations = json["ablations"].as_array().unwrap();
    let switches: Vec<&str> = ablations
        .iter()
        .map(|a| a["switch"].as_str().unwrap())
        .collect();
    for s in [
        "spring_shortfall",
        "spring_trend",
        "guide_friction",
        "rope_elasticity",
        "gantry_lag",
        "operator_noise",
        "parasitic_mass",
        "legs_feel_earth_gravity",
        "all_off",
    ] {
        assert!(switches.contains(&s), "no ablation for {s}: {switches:?}");
    }
    for a in ablations {
        assert!(
            a["rig"].is_object(),
            "ablation {} lacks its rig figures",
            a["switch"]
        );
    }
    // Without the shortfall the springs pull the required offload.
    let no_shortfall = &ablations
        .iter()
        .find(|a| a["switch"] == "spring_shortfall")
        .unwrap()["rig"];
    let required = num(rig, "required_offload_n");
    let err_rig = (num(rig, "mean_offload_n") - required).abs();
    let err_fixed = (num(no_shortfall, "mean_offload_n") - required).abs();
    assert!(
        err_fixed < err_rig,
        "shortfall off: |{err_fixed}| N off, rig |{err_rig}| N off"
    );

    let md = std::fs::read_to_string(out.join("gap.md")).unwrap();
    assert!(md.contains("## Attribution") && md.contains("spring shortfall"));
    for png in ["base-height.png", "power.png", "offload.png"] {
        assert!(
            std::fs::metadata(out.join(png)).unwrap().len() > 2000,
            "{png}"
        );
    }
    let rrd = std::fs::read(out.join("gap.rrd")).unwrap();
    assert!(rrd.len() > 1000);
    // Both runs' entity paths are in the one file.
    let text = String::from_utf8_lossy(&rrd);
    assert!(text.contains("ideal") && text.contains("rig"));
}

/// `gap --seeds 3`: every figure has its mean and interval, an effect whose
/// interval contains zero gets no share, `gap.md` leads with the resolved
/// effects and carries the tornado chart, and the runs and wall time are
/// reported; with one seed nothing is resolved and no share is printed.
#[test]
fn gap_over_seeds_gives_intervals_and_no_share_to_what_is_unresolved() {
    let run = |seeds: &str, name: &str| {
        let out = temp_dir(name);
        let output = Command::new(env!("CARGO_BIN_EXE_offload-twin"))
            .args([
                "gap",
                "magnecko-moon-rig-walk",
                "--duration-s",
                "0.6",
                "--jobs",
                "2",
                "--no-record",
                "--seeds",
                seeds,
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("gap.json")).unwrap()).unwrap();
        (
            out,
            json,
            String::from_utf8_lossy(&output.stdout).into_owned(),
        )
    };
    let (out, json, stdout) = run("3", "seeds3");
    assert_eq!(json["seeds"].as_array().unwrap().len(), 3);
    let ablations = json["ablations"].as_array().unwrap();
    assert_eq!(
        json["run_count"].as_u64().unwrap() as usize,
        3 * (2 + ablations.len())
    );
    assert!(
        json["interval_method"]
            .as_str()
            .unwrap()
            .contains("Student")
    );
    let timing: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("timing.json")).unwrap()).unwrap();
    assert_eq!(timing["run_count"], json["run_count"]);
    assert!(timing["wall_s"].as_f64().unwrap() > 0.0);
    // the ideal runs of three seeds differ: a noise floor above zero
    let stats = json["statistics"].as_array().unwrap();
    let power = stats
        .iter()
        .find(|s| s["figure"] == "mean_power_w")
        .unwrap();
    assert!(power["noise_floor"].as_f64().unwrap() > 0.0, "{power}");
    for key in ["ideal", "rig", "gap"] {
        let e = &power[key];
        let (lo, m, hi) = (num(e, "low"), num(e, "mean"), num(e, "high"));
        assert!(lo < m && m < hi, "{key}: {e}");
        assert_eq!(e["n"], 3);
    }
    // no share where the effect or the gap is unresolved
    let mut unresolved = 0;
    for a in ablations {
        for e in a["effects"].as_array().unwrap() {
            let figure = e["figure"].as_str().unwrap();
            let gap_resolved = stats.iter().find(|s| s["figure"] == figure).unwrap()["resolved"]
                .as_bool()
                .unwrap();
            let share = &a["share_of_gap"][figure];
            if !(e["resolved"].as_bool().unwrap() && gap_resolved) {
                assert!(
                    share.is_null(),
                    "{} on {figure}: share {share}",
                    a["switch"]
                );
                unresolved += 1;
            }
            if !e["resolved"].as_bool().unwrap() {
                let (lo, hi) = (num(&e["effect"], "low"), num(&e["effect"], "high"));
                assert!(
                    !(lo > 0.0 || hi < 0.0),
                    "unresolved yet zero outside [{lo}, {hi}]"
                );
            }
        }
    }
    assert!(
        unresolved > 0,
        "a 0.6 s walk over 3 seeds resolves every effect?"
    );
    let md = std::fs::read_to_string(out.join("gap.md")).unwrap();
    let lead = md
        .find("## Resolved effects, largest first")
        .expect("the lead section");
    assert!(lead < md.find("## Interpretation").unwrap());
    assert!(md.contains("![effects](tornado.png)") && md.contains("*unresolved*"));
    assert!(std::fs::metadata(out.join("tornado.png")).unwrap().len() > 5000);
    assert!(stdout.contains("mean_power_w: ideal ") && stdout.contains(" runs in "));
    assert!(stdout.contains("ablations:"));

    // one seed: no interval, nothing resolved, no share anywhere
    let (_, json1, stdout1) = run("1", "seeds1");
    for a in json1["ablations"].as_array().unwrap() {
        for (k, v) in a["share_of_gap"].as_object().unwrap() {
            assert!(v.is_null(), "{} {k}: {v}", a["switch"]);
        }
    }
    assert!(
        !stdout1.contains(" %)"),
        "a share printed with one seed:\n{stdout1}"
    );
}

#[test]
fn gap_refuses_a_scenario_without_a_rig() {
    let output = Command::new(env!("CARGO_BIN_EXE_offload-twin"))
        .args(["gap", "magnecko-moon-ideal-walk", "--no-record", "--out"])
        .arg(temp_dir("ideal"))
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("environment.mode"));
}
