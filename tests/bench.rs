//! `offload-twin bench`: the JSON it prints has the medians, the ranges, the
//! split of the time (shares summing to 1) and every repeat, the warm-up is
//! not among the repeats, and a bad `--repeat` is
//! refused with the CLI's usage exit code. Nothing here asserts a speed: a
//! benchmark is not a timed test.

use std::process::Command;

fn bench(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_offload-twin"))
        .arg("bench")
        .args(args)
        .output()
        .expect("run offload-twin")
}

#[test]
fn json_has_medians_ranges_and_each_repeat() {
    let out = bench(&["--json", "--repeat", "3", "--duration-s", "0.1"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["repeat"], 3);
    assert_eq!(v["dt_s"], 0.002);
    assert_eq!(v["solver_substeps"], 4);
    assert_eq!(v["articulation"], "reduced");
    for kind in ["plain", "recorded"] {
        let s = &v[kind];
        let runs = s["runs"].as_array().expect("runs");
        assert_eq!(
            runs.len(),
            3,
            "{kind}: one entry per repeat, warm-up excluded"
        );
        let mut rtf: Vec<f64> = runs
            .iter()
            .map(|r| r["real_time_factor"].as_f64().unwrap())
            .collect();
        for r in runs {
            assert!((r["simulated_s"].as_f64().unwrap() - 0.1).abs() < 1e-9);
            // real-time factor is simulated over wall time, steps/s is steps over wall time
            let wall = r["wall_s"].as_f64().unwrap();
            assert!(wall > 0.0);
            let rtf_r = r["real_time_factor"].as_f64().unwrap();
            assert!((rtf_r * wall - 0.1).abs() < 1e-6 * rtf_r.max(1.0));
            let sps = r["steps_per_s"].as_f64().unwrap();
            assert!(
                (sps * wall - 50.0).abs() < 1e-6 * sps.max(1.0),
                "50 steps of 2 ms"
            );
            // end to end contains the stepping loop
            let loop_wall = r["loop_wall_s"].as_f64().unwrap();
            assert!(
                loop_wall > 0.0 && loop_wall <= wall,
                "{loop_wall} vs {wall}"
            );
            let loop_rtf = r["loop_real_time_factor"].as_f64().unwrap();
            assert!((loop_rtf * loop_wall - 0.1).abs() < 1e-6 * loop_rtf.max(1.0));
        }
        let f = &s["time_fractions"];
        let parts: Vec<f64> = ["physics_s", "rig_s", "controller_s", "other_s"]
            .iter()
            .map(|k| f[*k].as_f64().unwrap())
            .collect();
        assert!(parts.iter().all(|x| (0.0..=1.0).contains(x)), "{parts:?}");
        assert!((parts.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{parts:?}");
        // the rig walk steps the robot's engine and the rig: both take measurable time
        assert!(parts[0] > 0.0 && parts[1] > 0.0, "{parts:?}");
        rtf.sort_by(f64::total_cmp);
        assert_eq!(
            s["real_time_factor"].as_f64().unwrap(),
            rtf[1],
            "{kind}: median"
        );
        assert_eq!(s["real_time_factor_range"][0].as_f64().unwrap(), rtf[0]);
        assert_eq!(s["real_time_factor_range"][1].as_f64().unwrap(), rtf[2]);
    }
    let overhead = v["recording_overhead"].as_f64().unwrap();
    let expected = 1.0
        - v["recorded"]["real_time_factor"].as_f64().unwrap()
            / v["plain"]["real_time_factor"].as_f64().unwrap();
    assert!((overhead - expected).abs() < 1e-12);
}

#[test]
fn zero_repeats_is_a_usage_error() {
    let out = bench(&["--repeat", "0"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--repeat"), "{err}");
}
