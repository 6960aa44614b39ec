//! Scenario files are read once, into typed values, and every mistake in
//! them is reported with the file, the line (or the `--set` argument), the
//! field and what is allowed; valid files, the built-in ones included, load,
//! and `check`'s resolved output loads back to the same scenario.

use std::path::{Path, PathBuf};
use std::process::Command;

use offload_twin::scenario::{
    BUILTIN_SCENARIOS, ControllerKind, Environment, FieldError, Location, Scenario, ScenarioError,
};
use rig::gantry::FollowMode;

fn scenario_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

fn scenario_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenario_dir())
        .expect("scenarios/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// The single field error of a failed load.
fn field_error(result: Result<Scenario, ScenarioError>) -> FieldError {
    match result {
        Err(ScenarioError::Invalid(errors)) => {
            assert_eq!(errors.0.len(), 1, "expected one error, got: {errors}");
            errors.0[0].clone()
        }
        Err(other) => panic!("expected a field error, got: {other}"),
        Ok(_) => panic!("an invalid scenario was accepted"),
    }
}

fn line_of(error: &FieldError) -> Option<usize> {
    match &error.location {
        Location::File { line, .. } => *line,
        Location::Override { .. } => None,
    }
}

const BASE: &str = r#"description = "test"

[environment]
mode = "ideal"
gravity_mps2 = 1.62

[sim]
dt_s = 0.002
duration_s = 15.0
"#;

#[test]
fn every_scenario_file_loads_validates_and_is_built_in() {
    let files = scenario_files();
    for file in &files {
        let scenario = Scenario::load(file, &[]).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            scenario.sim.duration_s <= 15.0,
            "{}: at most 15 s",
            file.display()
        );
        let stem = file
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("utf-8 name");
        assert_eq!(scenario.name, stem);
    }
    // The four scenarios of issue 4 are built in, identical to their files.
    let names: Vec<&str> = BUILTIN_SCENARIOS.iter().map(|(name, _)| *name).collect();
    assert_eq!(
        names,
        [
            "magnecko-earth-walk",
            "magnecko-moon-ideal-walk",
            "magnecko-moon-rig-walk",
            "magnecko-moon-rig-pose"
        ]
    );
    for name in names {
        let file = scenario_dir().join(format!("{name}.toml"));
        let from_file = Scenario::load(&file, &[]).unwrap_or_else(|e| panic!("{e}"));
        let builtin = Scenario::builtin(name).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            builtin, from_file,
            "built-in copy of {name} differs from the file"
        );
    }
}

#[test]
fn the_rig_walk_is_the_papers_rig() {
    let s = Scenario::builtin("magnecko-moon-rig-walk").expect("valid");
    assert_eq!(
        s.environment,
        Environment::Rig {
            target_gravity_mps2: 1.62
        }
    );
    assert_eq!(s.rig.spring.coil_count, 2);
    assert_eq!(s.rig.spring.total_force_n, 117.2);
    assert_eq!(s.rig.mount.mount_height_m, 1.9);
    assert_eq!(s.rig.gantry.mode, FollowMode::Operator);
    assert_eq!(s.robot.remove_links, ["battery"]);
    assert_eq!(s.controller.kind, ControllerKind::Walk);
    assert_eq!(s.command.at(0.0).vx_mps, 0.4);
    assert_eq!(s.command.at(14.9).vx_mps, 0.4);
    assert_eq!(s.sim.duration_s, 15.0);
    // The gantry has room for the whole walk.
    assert!(s.rig.gantry.travel_x_m[1] > 0.4 * s.sim.duration_s);
}

#[test]
fn the_pose_scenario_follows_the_papers_protocol() {
    let s = Scenario::builtin("magnecko-moon-rig-pose").expect("valid");
    assert_eq!(s.controller.kind, ControllerKind::Pose);
    assert_eq!(s.robot.initial_base_height_m, Some(0.32));
    let start = s.command.at(0.0);
    assert_eq!(
        (start.base_height_m, start.pitch_rad, start.yaw_rate_radps),
        (0.32, 0.0, 0.0)
    );
    let pitched = s.command.at(7.0);
    assert_eq!((pitched.pitch_rad, pitched.yaw_rate_radps), (0.5, 0.0));
    let turning = s.command.at(12.0);
    assert_eq!((turning.pitch_rad, turning.yaw_rate_radps), (0.0, 0.5));
    assert_eq!(turning.base_height_m, 0.32);
    assert_eq!(s.sim.duration_s, 15.0);
}

#[test]
fn the_ideal_moon_walk_weighs_what_the_rig_walk_does() {
    // Paper: the +1.9 kg of the lunar training compensates the residual
    // 3.1 N of the rig (15.65 kg robot, 0.8 kg battery removed on the rig).
    let ideal = Scenario::builtin("magnecko-moon-ideal-walk").expect("valid");
    let rig = Scenario::builtin("magnecko-moon-rig-walk").expect("valid");
    let (robot_kg, battery_kg) = (15.65, 0.8);
    let ideal_weight_n =
        (robot_kg + ideal.robot.added_mass_kg(true)) * ideal.environment.world_gravity_mps2();
    let rig_net_n = (robot_kg - battery_kg) * rig.environment.world_gravity_mps2()
        - rig.rig.spring.total_force_n;
    assert!(
        (ideal_weight_n - rig_net_n).abs() < 0.2,
        "ideal {ideal_weight_n} N against rig {rig_net_n} N"
    );
}

#[test]
fn unknown_field_names_its_line_and_suggests_the_right_name() {
    let text = format!("{BASE}dtt = 0.001\n");
    let error = field_error(Scenario::from_str(&text, "typo.toml", &[]));
    assert_eq!(error.field, "sim.dtt");
    assert_eq!(line_of(&error), Some(10));
    let message = error.to_string();
    assert!(message.contains("typo.toml, line 10"), "{message}");
    assert!(message.contains("did you mean `dt_s`?"), "{message}");
    assert!(
        message.contains("`duration_s`"),
        "lists the expected fields: {message}"
    );
}

#[test]
fn unknown_table_and_unknown_choice_suggest_too() {
    let text = format!("{BASE}\n[controler]\nkind = \"walk\"\n");
    let error = field_error(Scenario::from_str(&text, "t.toml", &[]));
    assert_eq!(error.field, "controler");
    assert_eq!(line_of(&error), Some(11));
    assert!(
        error.message.contains("did you mean `controller`?"),
        "{error}"
    );

    let text = format!("{BASE}\n[controller]\nkind = \"wlak\"\n");
    let error = field_error(Scenario::from_str(&text, "t.toml", &[]));
    assert_eq!(error.field, "controller.kind");
    assert_eq!(line_of(&error), Some(12));
    assert!(error.message.contains("did you mean `walk`?"), "{error}");

    // Inside the environment's mode-dependent table as well.
    let text = BASE.replace("gravity_mps2 = 1.62", "gravity = 1.62");
    let error = field_error(Scenario::from_str(&text, "t.toml", &[]));
    assert_eq!(error.field, "environment.gravity");
    assert_eq!(line_of(&error), Some(5));
    assert!(
        error.message.contains("did you mean `gravity_mps2`?"),
        "{error}"
    );
}

#[test]
fn out_of_range_value_names_field_value_range_and_line() {
    let text = BASE.replace("dt_s = 0.002", "dt_s = 0.5");
    let error = field_error(Scenario::from_str(&text, "range.toml", &[]));
    assert_eq!(error.field, "sim.dt_s");
    assert_eq!(line_of(&error), Some(8));
    let message = error.to_string();
    assert!(message.contains("range.toml, line 8"), "{message}");
    assert!(message.contains("0.5"), "{message}");
    assert!(message.contains("[0.0001, 0.01] s"), "{message}");
}

#[test]
fn wrong_type_and_missing_field_are_located() {
    let text = BASE.replace("duration_s = 15.0", "duration_s = \"long\"");
    let error = field_error(Scenario::from_str(&text, "t.toml", &[]));
    assert_eq!(error.field, "sim.duration_s");
    assert_eq!(line_of(&error), Some(9));

    let text = format!("{BASE}\n[[robot.ballast]]\nlink = \"base\"\n");
    let error = field_error(Scenario::from_str(&text, "t.toml", &[]));
    assert_eq!(error.field, "robot.ballast[0]");
    assert_eq!(line_of(&error), Some(11));
    assert!(error.message.contains("mass_kg"), "{error}");
}

#[test]
fn cross_field_rules_are_checked_and_all_violations_reported() {
    // Rig mode needs a target gravity below Earth's.
    let text = "[environment]\nmode = \"rig\"\ntarget_gravity_mps2 = 9.81\n";
    let error = field_error(Scenario::from_str(text, "t.toml", &[]));
    assert_eq!(error.field, "environment.target_gravity_mps2");
    assert_eq!(line_of(&error), Some(3));
    let text = "[environment]\nmode = \"rig\"\n";
    let error = field_error(Scenario::from_str(text, "t.toml", &[]));
    assert!(error.message.contains("target_gravity_mps2"), "{error}");

    // Schedule times must start at 0 and increase; both errors at once.
    let text = "[[command.schedule]]\nt_s = 1.0\n[[command.schedule]]\nt_s = 0.5\nvx_mps = 9.0\n";
    match Scenario::from_str(text, "t.toml", &[]) {
        Err(e) => {
            let errors = e.field_errors();
            let fields: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
            assert_eq!(
                fields,
                [
                    "command.schedule[0].t_s",
                    "command.schedule[1].t_s",
                    "command.schedule[1].vx_mps"
                ]
            );
            let lines: Vec<Option<usize>> = errors.iter().map(line_of).collect();
            assert_eq!(lines, [Some(2), Some(4), Some(5)]);
        }
        Ok(_) => panic!("bad schedule accepted"),
    }

    // The rig's own validation, mapped to the [rig] field.
    let text = "[rig.spring]\ncoil_count = 0\n";
    let error = field_error(Scenario::from_str(text, "t.toml", &[]));
    assert_eq!(error.field, "rig.spring.coil_count");
    assert_eq!(line_of(&error), Some(2));
}

#[test]
fn set_overrides_a_value_and_is_validated_the_same_way() {
    let file = scenario_dir().join("magnecko-moon-rig-walk.toml");
    let set = |args: &[&str]| {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        Scenario::load(&file, &args)
    };
    let s = set(&[
        "sim.dt_s=0.001",
        "rig.switches.guide_friction=false",
        "controller.kind=hold",
    ])
    .expect("valid overrides");
    assert_eq!(s.sim.dt_s, 0.001);
    assert!(!s.rig.switches.guide_friction);
    assert_eq!(s.controller.kind, ControllerKind::Hold);
    let s = set(&["command.schedule[1].t_s=10", "command.schedule[1].vx_mps=0"]).expect("valid");
    assert_eq!(s.command.at(12.0).vx_mps, 0.0);
    assert_eq!(s.command.at(5.0).vx_mps, 0.4);

    let error = field_error(set(&["sim.duration_s=900"]));
    assert_eq!(error.field, "sim.duration_s");
    let message = error.to_string();
    assert!(message.contains("`--set sim.duration_s=900`"), "{message}");
    assert!(message.contains("(0, 600] s"), "{message}");

    let error = field_error(set(&["sim.dtt=0.001"]));
    assert_eq!(error.field, "sim.dtt");
    let message = error.to_string();
    assert!(message.contains("`--set sim.dtt=0.001`"), "{message}");
    assert!(message.contains("did you mean `dt_s`?"), "{message}");

    let error = field_error(set(&["sim.dt_s=fast"]));
    assert!(
        error.to_string().contains("`--set sim.dt_s=fast`"),
        "{error}"
    );

    // A mode switch by --set: the fixed field may stay if it agrees.
    let ideal = scenario_dir().join("magnecko-moon-ideal-walk.toml");
    let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let switched = Scenario::load(
        &ideal,
        &args(&[
            "environment.mode=rig",
            "environment.gravity_mps2=9.81",
            "environment.target_gravity_mps2=1.62",
        ]),
    )
    .expect("valid mode switch");
    assert_eq!(
        switched.environment,
        Environment::Rig {
            target_gravity_mps2: 1.62
        }
    );
    let error = field_error(Scenario::load(&ideal, &args(&["environment.mode=rig"])));
    assert_eq!(error.field, "environment");
    assert!(
        error.message.contains("`--set environment.mode=rig`"),
        "{error}"
    );
    assert!(error.message.contains("gravity_mps2"), "{error}");

    match set(&["sim.dt_s"]) {
        Err(ScenarioError::Override { arg, .. }) => assert_eq!(arg, "sim.dt_s"),
        other => panic!("malformed --set not rejected: {other:?}"),
    }
}

/// `[controller.walk]` and `[controller.pose]`: each field validated with its
/// range and unit at its line, settable with `--set`, and refused where the
/// controller kind would ignore it.
#[test]
fn walk_and_pose_sections_are_validated_and_refused_for_other_kinds() {
    let walk = format!(
        "{BASE}\n[controller]\nkind = \"walk\"\n\n[controller.walk]\ngait_period_s = 0.05\n"
    );
    let error = field_error(Scenario::from_str(&walk, "w.toml", &[]));
    assert_eq!(error.field, "controller.walk.gait_period_s");
    assert_eq!(line_of(&error), Some(15));
    let message = error.to_string();
    assert!(message.contains("w.toml, line 15"), "{message}");
    assert!(
        message.contains("0.05") && message.contains("(0.1, 5] s"),
        "{message}"
    );

    let set = |text: &str, args: &[&str]| {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        Scenario::from_str(text, "t.toml", &args)
    };
    let s = set(
        BASE,
        &[
            "controller.walk.gait_period_s=0.6",
            "controller.walk.base_height_m=0.4",
        ],
    )
    .expect("valid overrides");
    let params = s.controller.walk_params();
    assert_eq!(
        (params.gait_period_s, params.base_height_m),
        (0.6, Some(0.4))
    );
    let error = field_error(set(BASE, &["controller.walk.step_height_m=-1"]));
    assert_eq!(error.field, "controller.walk.step_height_m");
    assert!(error.to_string().contains("(0, 0.3] m"), "{error}");
    let error = field_error(set(BASE, &["controller.walk.gait_periods=1"]));
    assert!(
        error.message.contains("did you mean `gait_period_s`?"),
        "{error}"
    );

    // Sections the kind would ignore are errors, not silently validated.
    let error = field_error(set(
        BASE,
        &["controller.kind=hold", "controller.walk.gait_period_s=0.6"],
    ));
    assert_eq!(error.field, "controller.walk");
    assert!(error.message.contains("kind = \"hold\""), "{error}");
    let error = field_error(set(BASE, &["controller.pose.pitch_rate_limit_radps=2"]));
    assert_eq!(error.field, "controller.pose");
    assert!(error.message.contains("kind = \"walk\""), "{error}");
    let error = field_error(set(
        BASE,
        &["controller.kind=pose", "controller.walk.base_height_m=0.4"],
    ));
    assert_eq!(error.field, "controller.walk.base_height_m");
    let error = field_error(set(BASE, &["controller.walk.kp_nm_per_rad=10"]));
    assert!(
        error.message.contains("[controller] kp_nm_per_rad"),
        "{error}"
    );
    let s = set(
        BASE,
        &[
            "controller.kind=pose",
            "controller.pose.pitch_rate_limit_radps=2",
        ],
    )
    .expect("valid pose section");
    assert_eq!(s.controller.pose_params().pitch_rate_limit_radps, 2.0);
    let error = field_error(set(
        BASE,
        &[
            "controller.kind=pose",
            "controller.pose.height_rate_limit_mps=0",
        ],
    ));
    assert_eq!(error.field, "controller.pose.height_rate_limit_mps");
    assert!(error.to_string().contains("(0, 10] m/s"), "{error}");
}

fn check(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_offload-twin"))
        .arg("check")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

#[test]
fn check_prints_a_resolved_scenario_that_loads_to_the_same_one() {
    for file in scenario_files() {
        let path = file.to_str().expect("utf-8 path");
        let output = check(&[path, "--set", "sim.seed=7"]);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let printed = String::from_utf8(output.stdout).expect("utf-8 output");
        for section in [
            "[environment]",
            "[robot]",
            "[rig.spring]",
            "[controller]",
            "[sim]",
            "[output]",
        ] {
            assert!(printed.contains(section), "{section} missing:\n{printed}");
        }
        let reloaded = Scenario::from_str(&printed, "printed.toml", &[])
            .unwrap_or_else(|e| panic!("{e}\n{printed}"));
        let original = Scenario::load(&file, &["sim.seed=7".to_owned()]).expect("valid");
        assert_eq!(reloaded, original, "{}", file.display());
        assert_eq!(reloaded.sim.seed, 7);
    }
    // A built-in name stands in for the file.
    let output = check(&["magnecko-earth-walk"]);
    assert!(output.status.success());
}

#[test]
fn check_exits_2_with_the_error_on_bad_input() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let bad = dir.join("scenario_files_bad.toml");
    std::fs::write(&bad, BASE.replace("dt_s = 0.002", "dt_s = 0.5")).expect("writable");
    let output = check(&[bad.to_str().expect("utf-8")]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("line 8") && stderr.contains("sim.dt_s"),
        "{stderr}"
    );
    assert!(output.stdout.is_empty());

    let output = check(&["scenarios/magnecko-earth-walk.toml", "--set", "sim.dt_s=1"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--set sim.dt_s=1"));

    let output = check(&["no/such/file.toml"]);
    assert_eq!(output.status.code(), Some(2));
}

/// Every key `check` prints for the default scenario has its row in
/// docs/scenarios.md, so that every default is documented.
#[test]
fn every_field_is_documented() {
    let docs =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/scenarios.md"))
            .expect("docs/scenarios.md exists");
    let scenario = Scenario::builtin("magnecko-moon-rig-pose").expect("valid");
    let text = scenario.to_toml_string().expect("serializes");
    let value: toml::Table = toml::from_str(&text).expect("parses");
    let mut missing = Vec::new();
    // `[calibration]` belongs to `offload-twin calibrate` and is documented
    // in docs/calibration.md; docs/scenarios.md points there.
    assert!(docs.contains("## `[calibration]`") && docs.contains("docs/calibration.md"));
    let mut value = value;
    value.remove("calibration");
    fn walk(table: &toml::Table, prefix: &str, docs: &str, missing: &mut Vec<String>) {
        for (key, value) in table {
            let path = if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            };
            let sub = match value {
                toml::Value::Table(t) => Some(t),
                toml::Value::Array(a) => a.first().and_then(|v| v.as_table()),
                _ => None,
            };
            match sub {
                Some(t) => {
                    if !docs.contains(&format!("[{path}]")) && !docs.contains(&format!("`{key}`")) {
                        missing.push(path.clone());
                    }
                    walk(t, &path, docs, missing);
                }
                None => {
                    if !docs.contains(&format!("| `{key}` |")) {
                        missing.push(path);
                    }
                }
            }
        }
    }
    walk(&value, "", &docs, &mut missing);
    // Fields that the default leaves out of the printed text.
    for key in ["urdf", "gravity_mps2", "nominal_force_per_coil_n"] {
        if !docs.contains(&format!("| `{key}` |")) {
            missing.push(key.to_owned());
        }
    }
    assert!(
        missing.is_empty(),
        "undocumented in docs/scenarios.md: {missing:?}"
    );
}

#[test]
fn hold_section_sets_the_held_positions_and_is_refused_for_other_kinds() {
    let set = |args: &[&str]| {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        Scenario::from_str(BASE, "t.toml", &args)
    };
    let s = set(&[
        "controller.kind=\"hold\"",
        "controller.hold.q_hold_rad=[0.1, -0.2]",
    ])
    .expect("valid hold section");
    let hold = s.controller.hold.expect("hold section");
    assert_eq!(hold.q_hold_rad, Some(vec![0.1, -0.2]));
    let error = field_error(set(&[
        "controller.kind=\"hold\"",
        "controller.hold.q_hold_rad=[0.1, 1e9]",
    ]));
    assert_eq!(error.field, "controller.hold.q_hold_rad[1]");
    assert!(error.to_string().contains("[-100, 100] rad"), "{error}");
    let error = field_error(set(&[
        "controller.kind=\"hold\"",
        "controller.hold.kp_nm_per_rad=5",
    ]));
    assert_eq!(error.field, "controller.hold.kp_nm_per_rad");
    let error = field_error(set(&[
        "controller.kind=\"walk\"",
        "controller.hold.q_hold_rad=[0.1]",
    ]));
    assert_eq!(error.field, "controller.hold");
    assert!(error.message.contains("no effect"), "{error}");
}
