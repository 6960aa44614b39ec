//! The `errors` command prints the paper's off-vertical error forces as JSON
//! for good input, and rejects bad input with a message and exit code 2.

use std::process::Command;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_offload-twin"))
        .arg("errors")
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn good_case_prints_json_with_both_keys() {
    let out = run(&[
        "--force-n",
        "117.2",
        "--height-m",
        "1.9",
        "--radius-m",
        "0.15",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let vertical = value["geometric_vertical_error_n"]
        .as_f64()
        .expect("geometric_vertical_error_n");
    let radial = value["radial_error_n"].as_f64().expect("radial_error_n");
    // 117.2 N gives 9.22 N radially (the paper's 9.27 N needs F ≈ 117.8 N).
    assert!((radial - 9.2239).abs() < 1e-3, "{radial}");
    assert!(vertical > 0.36 && vertical < 0.37, "{vertical}");
}

#[test]
fn human_readable_output_without_json() {
    let out = run(&[
        "--force-n",
        "117.2",
        "--height-m",
        "1.9",
        "--radius-m",
        "0.15",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("9.2239"), "{text}");
}

#[test]
fn bad_values_exit_with_code_2_and_a_clear_message() {
    for args in [
        ["--force-n", "-5", "--height-m", "1.9", "--radius-m", "0.15"],
        [
            "--force-n",
            "117.2",
            "--height-m",
            "0",
            "--radius-m",
            "0.15",
        ],
        [
            "--force-n",
            "NaN",
            "--height-m",
            "1.9",
            "--radius-m",
            "0.15",
        ],
    ] {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("allowed"), "{args:?}: {stderr}");
    }
}
