//! Regressions of issue #17 ("no panic, no hang, no silently mixed
//! results"): each reproducer found by fuzzing and on a Slurm cluster gives
//! a clean error (exit 2, naming the field and the allowed range) or the
//! right answer, through the binary as a user runs it.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_offload-twin"))
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A fresh folder under the system's temp folder.
fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ot-robust-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Exit 2, no panic, and every given fragment in the message.
fn assert_bad_input(out: &Output, fragments: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for f in fragments {
        assert!(err.contains(f), "`{f}` missing from: {err}");
    }
}

#[test]
fn calibrate_with_a_bad_footprint_is_an_error_not_a_panic() {
    let dir = temp("footprint");
    for (x_max, y_min) in [("-0.2", "-0.15"), ("0.2", "nan")] {
        std::fs::write(
            dir.join("s.toml"),
            format!(
                "[calibration.base_footprint]\nx_min_m = 0.2\nx_max_m = {x_max}\n\
                 y_min_m = {y_min}\ny_max_m = 0.15\n"
            ),
        )
        .unwrap();
        let out = run_in(&dir, &["calibrate", "s.toml"]);
        assert_bad_input(
            &out,
            &[
                "calibration.base_footprint",
                "allowed range",
                "s.toml, line",
            ],
        );
    }
}

#[test]
fn huge_sweep_axes_are_refused_before_allocation() {
    let dir = temp("huge-axis");
    for range in [
        "count = 18446744073709551615",
        "count = 10000000000000",
        "count = 100000000",
        "step = 1e-300",
    ] {
        std::fs::write(
            dir.join("s.toml"),
            format!(
                "base = \"magnecko-moon-rig-walk\"\n[[axis]]\npath = \"sim.seed\"\n\
                 range = {{ start = 0.0, stop = 1.0, {range} }}\n"
            ),
        )
        .unwrap();
        let out = run_in(&dir, &["sweep", "s.toml", "--out", "o"]);
        assert_bad_input(&out, &["100000"]);
    }
}

/// A chain of `n` links as URDF text.
fn chain_urdf(n: usize) -> String {
    let mut text = String::from("<robot name=\"chain\">\n");
    for i in 0..n {
        text += &format!(
            "<link name=\"l{i}\"><inertial><mass value=\"0.1\"/>\
             <inertia ixx=\"1e-4\" iyy=\"1e-4\" izz=\"1e-4\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>\
             </inertial></link>\n"
        );
        if i > 0 {
            text += &format!(
                "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/>\
                 <child link=\"l{i}\"/><origin xyz=\"0 0 0.01\"/><axis xyz=\"0 0 1\"/>\
                 <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
                i - 1
            );
        }
    }
    text + "</robot>\n"
}

#[test]
fn a_closed_stdout_ends_quietly_with_status_141() {
    let dir = temp("pipe");
    // Far more output than a pipe buffers, so the write must meet the
    // closed pipe.
    std::fs::write(dir.join("chain.urdf"), chain_urdf(3000)).unwrap();
    let mut child = bin()
        .current_dir(&dir)
        .args(["robot", "chain.urdf"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away, as `| head` does
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(141), "{err}");
    assert!(err.is_empty(), "not quiet: {err}");
}

#[test]
fn identify_refuses_an_infinite_or_huge_reference_height() {
    let dir = temp("identify-height");
    let mut csv = String::from("height_m,direction,reading_n,weight_n\n");
    for i in 0..12 {
        let dir = if i % 2 == 0 { "down" } else { "up" };
        csv += &format!(
            "{},{dir},{},150\n",
            0.3 + 0.05 * f64::from(i),
            40.0 + f64::from(i)
        );
    }
    std::fs::write(dir.join("m.csv"), csv).unwrap();
    let huge = format!("1{}", "0".repeat(400));
    for h in ["inf", "-inf", "nan", huge.as_str()] {
        let out = run_in(
            &dir,
            &["identify", "m.csv", &format!("--reference-height-m={h}")],
        );
        assert_bad_input(
            &out,
            &["--reference-height-m", "allowed range [-100, 100] m"],
        );
    }
}

#[test]
fn sweep_threads_are_capped_by_the_runs() {
    assert_eq!(offload_twin::sweep::runner::worker_threads(100_000, 3), 3);
    assert_eq!(offload_twin::sweep::runner::worker_threads(0, 3), 1);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert!(offload_twin::sweep::runner::worker_threads(100_000, 100_000) <= 4 * cores);
}

#[test]
fn a_long_urdf_chain_loads_in_linear_time() {
    // 20,000 links took minutes when every name look-up was a scan.
    let loaded = robot::urdf::parse_urdf(&chain_urdf(20_000), None).unwrap();
    assert_eq!(loaded.model.links.len(), 20_000);
    assert_eq!(loaded.model.joints.len(), 19_999);
    let merged = loaded.model.merged();
    assert_eq!(merged.links.len(), 20_000);
}

#[test]
fn many_invalid_schedule_entries_are_all_reported() {
    let dir = temp("many-errors");
    let n = 20_000;
    let mut text = String::new();
    for i in 0..n {
        text += &format!("[[command.schedule]]\nt_s = {}\nvx_mps = 99.0\n", i);
    }
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let out = run_in(&dir, &["check", "s.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    let reported = err.lines().filter(|l| l.contains(".vx_mps`")).count();
    assert_eq!(reported, n, "{}", &err[..err.len().min(500)]);
    assert!(
        err.contains(&format!("s.toml, line {}", 3 * n)),
        "last line named"
    );
}

#[test]
fn check_refuses_what_run_would_refuse() {
    let dir = temp("check-run");
    let cases: [(&str, &[&str]); 6] = [
        (
            "[environment]\nmode = \"ideal\"\ngravity_mps2 = 0\n",
            &["environment.gravity_mps2", "allowed range [0.001, 30] m/s²"],
        ),
        (
            "[environment]\nmode = \"rig\"\ntarget_gravity_mps2 = 5e-324\n",
            &["environment.target_gravity_mps2", "5e-324", "[0.001, 9.81)"],
        ),
        (
            "[controller.policy]\ndecimation = 0\n",
            &["controller.policy.decimation", "[1, 1000]", "line 2"],
        ),
        (
            "[controller.policy]\nsim_dt_s = nan\n",
            &["controller.policy.sim_dt_s", "(0, 0.1] s"],
        ),
        (
            "[robot]\nremove_links = [\"no_such_link\"]\n",
            &["robot.remove_links[0]", "no_such_link"],
        ),
        (
            "[calibration]\nremovable_links = [\"batery\"]\n",
            &["calibration.removable_links[0]", "did you mean `battery`"],
        ),
    ];
    for (text, fragments) in cases {
        std::fs::write(dir.join("s.toml"), text).unwrap();
        let out = run_in(&dir, &["check", "s.toml"]);
        assert_bad_input(&out, fragments);
    }
}

#[test]
fn seeds_up_to_the_toml_limit_are_accepted_and_beyond_it_named() {
    let dir = temp("seeds");
    let ok = run_in(
        &dir,
        &[
            "check",
            "magnecko-moon-rig-walk",
            "--set",
            "sim.seed=9223372036854775807",
        ],
    );
    assert!(ok.status.success(), "{}", stderr(&ok));
    std::fs::write(dir.join("s.toml"), "[sim]\nseed = 9223372036854775808\n").unwrap();
    let out = run_in(&dir, &["check", "s.toml"]);
    assert_bad_input(&out, &["line 2", "sim.seed", "9223372036854775807"]);
    let out = run_in(
        &dir,
        &[
            "check",
            "magnecko-moon-rig-walk",
            "--set",
            "sim.seed=18446744073709551615",
        ],
    );
    assert_bad_input(
        &out,
        &["--set sim.seed=18446744073709551615", "out of range"],
    );
}

#[test]
fn toml_syntax_errors_name_the_key_and_line() {
    let dir = temp("syntax");
    for (text, key) in [
        ("[sim]\ndt_s = \n", "sim.dt_s"),
        ("[sim]\ndt_s = 0.0.1\n", "sim.dt_s"),
        (
            "[rig.mount]\nmount_height_m = 1.9 2\n",
            "rig.mount.mount_height_m",
        ),
    ] {
        std::fs::write(dir.join("s.toml"), text).unwrap();
        let out = run_in(&dir, &["check", "s.toml"]);
        assert_bad_input(&out, &["s.toml, line 2", key]);
    }
}

#[test]
fn a_missing_base_file_is_an_error_not_the_builtin_copy() {
    let dir = temp("base");
    std::fs::write(
        dir.join("s.toml"),
        "base = \"scenarios/magnecko-moon-rig-walk.toml\"\n[[axis]]\npath = \"sim.seed\"\n\
         values = [0]\n",
    )
    .unwrap();
    let out = run_in(&dir, &["sweep", "s.toml", "--out", "o"]);
    assert_bad_input(&out, &["there is no file", "bare name"]);
    assert!(!dir.join("o").exists(), "nothing ran");
    // Commands that take a scenario: a path is a file, never a built-in.
    let out = run_in(&dir, &["check", "nowhere/magnecko-moon-rig-walk.toml"]);
    assert_bad_input(&out, &["cannot read scenario file", "bare name"]);
}

#[test]
fn two_identical_runs_write_byte_identical_summaries() {
    let dir = temp("summary");
    for out in ["a", "b"] {
        let o = run_in(
            &dir,
            &[
                "run",
                "magnecko-moon-ideal-walk",
                "--duration-s",
                "0.1",
                "--no-record",
                "--out",
                out,
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let a = std::fs::read(dir.join("a/summary.json")).unwrap();
    let b = std::fs::read(dir.join("b/summary.json")).unwrap();
    assert_eq!(a, b, "summary.json differs between identical runs");
    let summary: serde_json::Value = serde_json::from_slice(&a).unwrap();
    assert!(summary.get("steps_per_s").is_none(), "timing left out");
    let timing: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("a/timing.json")).unwrap()).unwrap();
    assert!(timing["steps_per_s"].as_f64().unwrap() > 0.0);
    assert!(timing["wall_time_split_s"]["physics_s"].is_number());
}
