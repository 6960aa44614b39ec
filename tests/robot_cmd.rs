//! `offload-twin robot`: an unknown robot name is bad input (exit code 2, a message
//! naming the name and the built-in robots); `robot magnecko --json` prints one object
//! with the keys the issue names, and its numbers are the built-in robot's (15.65 kg
//! in total, the 0.8 kg removable battery, 12 revolute joints with limits).

use std::process::Command;

fn robot(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_offload-twin"))
        .arg("robot")
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn unknown_robot_exits_2_with_a_clear_message() {
    let out = robot(&["nosuchbot"]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("nosuchbot") && err.contains("magnecko"),
        "message should name the input and the built-in robots: {err}"
    );
    assert!(out.stdout.is_empty(), "nothing on stdout: {out:?}");
}

#[test]
fn magnecko_json_has_the_issue_keys() {
    let out = robot(&["magnecko", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in ["total_mass_kg", "com_m", "links", "joints", "warnings"] {
        assert!(v.get(key).is_some(), "missing key `{key}` in {v}");
    }
    let mass = v["total_mass_kg"].as_f64().expect("number");
    assert!((mass - 15.65).abs() < 1e-9, "total mass {mass}");
    let com = v["com_m"].as_array().expect("array");
    assert_eq!(com.len(), 3);
    assert!(com.iter().all(|c| c.as_f64().is_some_and(f64::is_finite)));
    let links = v["links"].as_array().expect("array");
    let link_mass: f64 = links.iter().filter_map(|l| l["mass_kg"].as_f64()).sum();
    assert!((link_mass - mass).abs() < 1e-9, "links sum to {link_mass}");
    assert!(
        links
            .iter()
            .any(|l| l["name"] == "battery" && l["mass_kg"].as_f64() == Some(0.8)),
        "no 0.8 kg battery link: {links:?}"
    );
    let joints = v["joints"].as_array().expect("array");
    let revolute: Vec<_> = joints.iter().filter(|j| j["type"] == "revolute").collect();
    assert_eq!(revolute.len(), 12, "{joints:?}");
    for j in &revolute {
        assert!(j["name"].is_string());
        let (lo, hi) = (j["limits"]["lower"].as_f64(), j["limits"]["upper"].as_f64());
        assert!(
            matches!((lo, hi), (Some(a), Some(b)) if a < b),
            "limits of {j}"
        );
        assert!(j["limits"]["effort"].as_f64().is_some_and(|e| e > 0.0));
    }
    assert_eq!(v["warnings"], serde_json::json!([]));
}
