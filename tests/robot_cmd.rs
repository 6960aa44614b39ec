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

/// A two-link arm on a base, both joints about +y: link 1 (m1, length l1, CoM
/// at l1/2) and link 2 (m2, length l2, CoM at l2/2), stretched along +x at q = 0.
const ARM_URDF: &str = r#"<robot name="arm">
  <link name="base"><inertial><mass value="5"/><origin xyz="0 0 0"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="upper"><inertial><mass value="2"/><origin xyz="0.2 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="fore"><inertial><mass value="1"/><origin xyz="0.15 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="40" velocity="10"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="10"/></joint>
</robot>"#;

fn gravity_torques(args: &[&str]) -> serde_json::Value {
    let dir = std::env::temp_dir().join(format!("offload-twin-gravity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("arm.urdf");
    std::fs::write(&urdf, ARM_URDF).unwrap();
    let mut all = vec![urdf.to_str().unwrap(), "--gravity-torques", "--json"];
    all.extend_from_slice(args);
    let out = robot(&all);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn torque(v: &serde_json::Value, joint: &str) -> f64 {
    v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["joint"] == joint)
        .and_then(|j| j["torque"].as_f64())
        .unwrap_or_else(|| panic!("no joint {joint} in {v}"))
}

#[test]
fn gravity_torques_match_the_lever_arms_of_a_two_link_arm() {
    let (m1, l1, m2, l2) = (2.0, 0.4, 1.0, 0.3);
    // Stretched along +x: holding it against −z about +y takes a negative torque.
    let g = 9.81;
    let v = gravity_torques(&[]);
    assert_eq!(v["gravity_mps2"].as_f64(), Some(g), "Earth by default");
    let elbow = -m2 * g * l2 / 2.0;
    let shoulder = -(m1 * g * l1 / 2.0 + m2 * g * (l1 + l2 / 2.0));
    assert!((torque(&v, "elbow") - elbow).abs() < 1e-9, "{v}");
    assert!((torque(&v, "shoulder") - shoulder).abs() < 1e-9, "{v}");
    let share = v["joints"][0]["share_of_limit"].as_f64().unwrap();
    assert!((share - shoulder.abs() / 40.0).abs() < 1e-12, "{v}");
    // Forearm hanging straight down (+90° about +y turns +x into −z): the
    // elbow holds nothing, the shoulder holds the forearm at l1.
    let v = gravity_torques(&[
        "--pose",
        "elbow=1.5707963267948966",
        "--gravity-mps2",
        "1.62",
    ]);
    let g = 1.62;
    assert!(torque(&v, "elbow").abs() < 1e-9, "{v}");
    let shoulder = -(m1 * g * l1 / 2.0 + m2 * g * l1);
    assert!((torque(&v, "shoulder") - shoulder).abs() < 1e-9, "{v}");
}

#[test]
fn gravity_torques_refuse_an_unknown_joint_and_a_bad_gravity() {
    let out = robot(&["magnecko", "--gravity-torques", "--pose", "kne=1"]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no actuated joint `kne`"), "{err}");
    let out = robot(&["magnecko", "--gravity-torques", "--gravity-mps2", "nan"]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("allowed range [0, 1000] m/s²"));
    let out = robot(&["magnecko", "--gravity-torques"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("gravity torques g(q) of `magnecko` at 9.81 m/s²"),
        "{text}"
    );
    assert_eq!(
        text.lines().count(),
        2 + 12,
        "a header and 12 joints: {text}"
    );
}

/// `robot magnecko --export-urdf FILE` writes a URDF that `robot FILE --json`
/// reads back with no repair: the same total mass, links and joints; a path in
/// a missing directory is exit code 2 naming the path.
#[test]
fn export_urdf_reads_back_as_the_same_robot() {
    let dir = std::env::temp_dir().join(format!("ot-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("magnecko.urdf");
    let out = robot(&["magnecko", "--export-urdf", file.to_str().unwrap()]);
    assert!(out.status.success(), "{out:?}");
    let original: serde_json::Value =
        serde_json::from_slice(&robot(&["magnecko", "--json"]).stdout).unwrap();
    let back: serde_json::Value =
        serde_json::from_slice(&robot(&[file.to_str().unwrap(), "--json"]).stdout).unwrap();
    assert_eq!(back["warnings"].as_array().map(Vec::len), Some(0), "{back}");
    let (a, b) = (
        original["total_mass_kg"].as_f64().unwrap(),
        back["total_mass_kg"].as_f64().unwrap(),
    );
    assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    // links by name and mass (a URDF has no `removable` flag)
    let links = |v: &serde_json::Value| -> Vec<(String, f64)> {
        v["links"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| (l["name"].to_string(), l["mass_kg"].as_f64().unwrap()))
            .collect()
    };
    assert_eq!(links(&original), links(&back));
    // joints: names, types, parents, children; limits of the moving ones (a
    // fixed joint's limits mean nothing and are not written)
    let joints = |v: &serde_json::Value| -> Vec<serde_json::Value> {
        v["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| {
                let mut j = j.clone();
                if j["type"] == "fixed" {
                    j["limits"] = serde_json::Value::Null;
                }
                j
            })
            .collect()
    };
    assert_eq!(joints(&original), joints(&back));
    let bad = robot(&["magnecko", "--export-urdf", "/nonexistent-dir/x.urdf"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("/nonexistent-dir/x.urdf"));
    std::fs::remove_dir_all(&dir).ok();
}
