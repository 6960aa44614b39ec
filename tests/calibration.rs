//! Offload calibration planning: the seed paper's figures, hand-solved QPs,
//! and infeasible problems.
//!
//! Invariants protected: the required offload is `m(g_E − g_t)`; the net
//! vertical load is `m_r g_E − F` and the planner's sim added mass makes the
//! sim robot weigh, at target gravity, what the rig robot presses on the
//! ground (the paper's +1.9 kg, within 0.1 N); an infeasible choice comes back
//! as a status naming the conflicting constraints, never as a panic.

use offload_twin::calibrate::plan::plan;
use offload_twin::calibrate::qp::QpStatus;
use offload_twin::calibrate::{
    BaseRect, CalibrationProblem, MassBudget, PlanWeights, RemovablePart, SimModel, SpringSupply,
};

const G_E: f64 = 9.81;
const G_MOON: f64 = 1.62;

/// The paper's numbers on plain data (battery CoM behind the base's centre).
fn paper(sim_model: SimModel) -> CalibrationProblem {
    CalibrationProblem {
        budget: MassBudget {
            total_mass_kg: 15.65,
            com_in_base_m: [0.004, 0.0, 0.01],
            removable_parts: vec![RemovablePart {
                name: "battery".into(),
                mass_kg: 0.8,
                com_in_base_m: [-0.08, 0.0, 0.07],
            }],
            ballast_mounts: vec![],
        },
        spring: SpringSupply {
            force_per_coil_n: 58.6,
            installed_coils: 2,
            allowed_coil_counts: vec![],
            catalogue: vec![],
        },
        earth_gravity_mps2: G_E,
        target_gravity_mps2: G_MOON,
        sim_compensation_allowed: true,
        sim_added_mass_max_kg: 3.0,
        sim_model,
        parasitic_mass_kg: 1.5,
        attachment_region: BaseRect {
            x_min_m: -0.05,
            x_max_m: 0.05,
            y_min_m: -0.05,
            y_max_m: 0.05,
        },
        attachment_z_m: 0.05,
        base_footprint: BaseRect {
            x_min_m: -0.2,
            x_max_m: 0.2,
            y_min_m: -0.15,
            y_max_m: 0.15,
        },
        weights: PlanWeights {
            inertial_mass_per_kg2: 0.0,
            ..PlanWeights::default()
        },
        net_load_tolerance_n: None,
        com_offset_tolerance_m: None,
        target_tolerance_n: 0.5,
        notes: vec![],
    }
}

#[test]
fn paper_figures_are_reproduced() {
    let r = plan(&paper(SimModel::Original)).expect("valid problem");
    // 15.65 × 8.19 = 128.17 N, the paper's 128.2 N.
    assert!(
        (r.required_offload_n - 128.2).abs() < 0.05,
        "{}",
        r.required_offload_n
    );
    assert!((r.measured_offload_n - 117.2).abs() < 1e-9);
    assert!((r.shortfall_n - 11.0).abs() < 0.05, "{}", r.shortfall_n);

    let best = &r.plans[0];
    assert_eq!(best.status, QpStatus::Solved);
    assert_eq!(best.removed_parts, vec!["battery".to_string()]);
    // Removing the battery lowers the weight by 0.8 × 9.81 = 7.85 N (paper: 7.9 N).
    let kept = r
        .plans
        .iter()
        .find(|p| p.removed_parts.is_empty())
        .expect("battery-on plan");
    let battery_drop_n = (kept.rig_mass_kg - best.rig_mass_kg) * G_E;
    assert!((battery_drop_n - 7.9).abs() < 0.06, "{battery_drop_n}");
    // Residual 128.2 − 117.2 − 7.9 = 3.1 N: the rig robot's net load above the
    // original model's lunar weight.
    let residual_n = best.net_vertical_load_n - 15.65 * G_MOON;
    assert!((residual_n - 3.1).abs() < 0.05, "{residual_n}");
    // Net load 14.85 × 9.81 − 117.2 = 28.48 N.
    assert!(
        (best.net_vertical_load_n - 28.48).abs() < 0.01,
        "{}",
        best.net_vertical_load_n
    );
    // +1.9 kg in the lunar sim (3.13 / 1.62 = 1.93 kg) ...
    assert!(
        (best.sim_added_mass_kg - 1.9).abs() < 0.05,
        "{}",
        best.sim_added_mass_kg
    );
    // ... and the paper's rounded +1.9 kg matches the rig's net weight within 0.1 N.
    let paper_sim_weight_n = (15.65 + 1.9) * G_MOON;
    assert!((paper_sim_weight_n - best.net_vertical_load_n).abs() < 0.1);
    assert!(
        best.net_load_error_n.abs() < 1e-3,
        "{}",
        best.net_load_error_n
    );
    // The rope goes to the new CoM.
    assert!(best.com_offset_m < 1e-6);
    // Effective gravity of the rig robot: net load over its mass, 1.918 m/s².
    assert!((best.effective_gravity_mps2 - 28.48 / 14.85).abs() < 1e-3);
    // Inertia differs although weight matches: 14.85 + 1.5 kg against 17.55 kg.
    assert!((best.rig_inertial_mass_kg - 16.35).abs() < 1e-9);
    assert!(
        (best.sim_inertial_mass_kg - 17.58).abs() < 0.01,
        "{}",
        best.sim_inertial_mass_kg
    );
}

/// Had the sim model lost its battery too, the paper's +1.9 kg would miss the
/// rig's net weight by ~1.35 N, and the planner asks for 4.42 / 1.62 = 2.73 kg.
#[test]
fn as_rigged_sim_model_needs_more_added_mass() {
    let r = plan(&paper(SimModel::AsRigged)).expect("valid");
    let best = r
        .plans
        .iter()
        .find(|p| p.removed_parts.len() == 1)
        .expect("battery-off plan");
    let miss_n = best.net_vertical_load_n - (14.85 + 1.9) * G_MOON;
    assert!((miss_n - 1.35).abs() < 0.05, "{miss_n}");
    let want = (14.85 * G_E - 117.2 - 14.85 * G_MOON) / G_MOON;
    assert!(
        (best.sim_added_mass_kg - want).abs() < 1e-4,
        "{} vs {want}",
        best.sim_added_mass_kg
    );
}

/// Without sim compensation the battery-off plan keeps its 3.13 N error:
/// min (r₀ − 0)², nothing to choose; the battery-on plan keeps 10.98 N. The
/// battery-off plan ranks first.
#[test]
fn without_sim_compensation_the_residual_remains() {
    let mut p = paper(SimModel::Original);
    p.sim_compensation_allowed = false;
    let r = plan(&p).expect("valid");
    assert_eq!(r.plans[0].removed_parts, vec!["battery".to_string()]);
    assert!(r.plans[0].sim_added_mass_kg.abs() < 1e-12);
    assert!((r.plans[0].net_load_error_n - 3.13).abs() < 0.01);
    assert!((r.plans[1].net_load_error_n - 10.98).abs() < 0.01);
}

/// A hard 0.5 N tolerance with no sim compensation and no ballast cannot be
/// met by either choice: both plans report PrimalInfeasible and name the
/// tolerance and the sim-mass constraint as the conflict.
#[test]
fn infeasible_tolerance_reports_status_and_binding_constraint() {
    let mut p = paper(SimModel::Original);
    p.sim_compensation_allowed = false;
    p.net_load_tolerance_n = Some(0.5);
    let r = plan(&p).expect("valid input: infeasibility is a result, not an error");
    assert_eq!(r.plans.len(), 2);
    for pl in &r.plans {
        assert!(pl.status.is_infeasible(), "{:?}", pl.status);
        assert!(
            pl.binding_constraints
                .iter()
                .any(|c| c.contains("net-load error ≤ +0.5 N")),
            "{:?}",
            pl.binding_constraints
        );
        assert!(
            pl.binding_constraints
                .iter()
                .any(|c| c.contains("sim added mass")),
            "{:?}",
            pl.binding_constraints
        );
        assert!(
            !pl.binding_constraints
                .iter()
                .any(|c| c.contains("attachment"))
        );
    }
    // Allowing 3 kg in the sim makes it feasible again.
    p.sim_compensation_allowed = true;
    let r = plan(&p).expect("valid");
    assert_eq!(r.plans[0].status, QpStatus::Solved);
}

/// Two coil counts and ballast: with springs too strong (3 coils, 175.8 N),
/// a 2 kg-max mount takes its full load, the hand solution of the clipped QP.
#[test]
fn ballast_upper_bound_binds_when_springs_are_strong() {
    let mut p = paper(SimModel::Original);
    p.sim_compensation_allowed = false;
    p.budget.removable_parts.clear();
    p.spring.allowed_coil_counts = vec![3];
    p.budget.ballast_mounts = vec![offload_twin::calibrate::BallastMount {
        name: "belly".into(),
        position_in_base_m: [0.0, 0.0, -0.05],
        max_mass_kg: 2.0,
    }];
    let r = plan(&p).expect("valid");
    let best = &r.plans[0];
    // Net 15.65·9.81 − 175.8 = −22.3 N < target 25.35 N: more mass always helps.
    assert!(
        (best.ballast[0].mass_kg - 2.0).abs() < 1e-6,
        "{:?}",
        best.ballast
    );
    assert!(
        best.binding_constraints
            .iter()
            .any(|c| c == "ballast on `belly` ≤ 2"),
        "{:?}",
        best.binding_constraints
    );
    let expect_net = 17.65 * G_E - 175.8;
    assert!((best.net_vertical_load_n - expect_net).abs() < 1e-4);
}

/// The shipped paper scenario through the robot model, the `[rig]` section
/// and the command line: the JSON has the documented keys and the paper's plan first.
#[test]
fn paper_scenario_via_cli_json() {
    let exe = env!("CARGO_BIN_EXE_offload-twin");
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/paper-calibration.toml"
    );
    let out = std::process::Command::new(exe)
        .args(["calibrate", file, "--json"])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let num = |x: &serde_json::Value| x.as_f64().expect("number");
    assert!((num(&v["required_offload_n"]) - 128.2).abs() < 0.05);
    assert!((num(&v["measured_offload_n"]) - 117.2).abs() < 1e-9);
    let best = &v["plans"][0];
    for key in [
        "actions",
        "net_vertical_load_n",
        "target_vertical_load_n",
        "effective_gravity_mps2",
        "sim_added_mass_kg",
        "attachment_point_m",
        "status",
    ] {
        assert!(!best[key].is_null(), "missing {key}");
    }
    assert_eq!(best["status"], "Solved");
    assert_eq!(best["removed_parts"][0], "battery");
    assert!((num(&best["sim_added_mass_kg"]) - 1.9).abs() < 0.05);
    assert!((num(&best["net_vertical_load_n"]) - num(&best["target_vertical_load_n"])).abs() < 0.1);
}

/// Nonsense values are bad input: exit code 2 with the field named.
#[test]
fn nonsense_values_exit_2() {
    let exe = env!("CARGO_BIN_EXE_offload-twin");
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/paper-calibration.toml"
    );
    for (set, needle) in [
        (
            "calibration.target_gravity_mps2=12.0",
            "target_gravity_mps2",
        ),
        ("calibration.parasitic_mass_kg=-1.0", "parasitic_mass_kg"),
        (
            "calibration.attachment_region={x_min_m=-0.5, x_max_m=0.5, y_min_m=-0.01, y_max_m=0.01}",
            "outside the base",
        ),
    ] {
        let out = std::process::Command::new(exe)
            .args(["calibrate", file, "--set", set])
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(2), "{set}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{set}: {err}");
    }
}

fn calibrate_json(file: &str, sets: &[&str]) -> (Option<i32>, serde_json::Value, String) {
    let exe = env!("CARGO_BIN_EXE_offload-twin");
    let mut args = vec!["calibrate", file, "--json"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let out = std::process::Command::new(exe)
        .args(&args)
        .output()
        .expect("runs");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    (
        out.status.code(),
        v,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const MARS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/paper-calibration-mars.toml"
);

/// Mars (3.73 m/s²) with the paper's 117.2 N springs: they pull 22 N too hard.
/// The shipped scenario's best plan reaches the target load within 0.5 N
/// (the residual read from the planner's output, checked against the plan's
/// own masses and forces), exit 0.
#[test]
fn mars_with_the_paper_springs_reaches_the_target() {
    let (code, v, err) = calibrate_json(MARS, &[]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(v["status"], "target_reached");
    let num = |x: &serde_json::Value| x.as_f64().expect("number");
    assert!((num(&v["shortfall_n"]) + 22.05).abs() < 0.01);
    let best = &v["plans"][0];
    let e = num(&best["net_load_error_n"]);
    assert!(e.abs() < 0.5, "{e}");
    assert!((num(&v["residual_n"]) - e).abs() < 1e-12);
    // The residual is what the plan's masses and forces give: m_r g_E − F − m_s g_t.
    let recomputed = num(&best["rig_mass_kg"]) * G_E
        - num(&best["offload_n"])
        - num(&best["sim_inertial_mass_kg"]) * 3.73;
    assert!((recomputed - e).abs() < 1e-9, "{recomputed} vs {e}");
    // The plan does something physical about the 22 N: ballast or other coils.
    let ballast: f64 = best["ballast"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| num(&b["mass_kg"]))
        .sum();
    assert!(ballast > 0.1 || !best["spring"].is_null(), "{best}");
}

/// Each remedy alone: the default ballast at the centre of mass (no
/// catalogue) reaches Mars, and so does the catalogue without ballast. With
/// neither, only the installed rating's 1 or 2 coils and the sim's ±3 kg are
/// left; the best plan is today's 3 kg removed from the sim model, 10.86 N
/// short: status, first line and exit code say so.
#[test]
fn mars_remedies_and_the_not_reached_status() {
    let num = |x: &serde_json::Value| x.as_f64().expect("number");
    // Ballast alone.
    let (code, v, err) = calibrate_json(MARS, &["calibration.spring_catalogue=[]"]);
    assert_eq!(code, Some(0), "{err}");
    let best = &v["plans"][0];
    assert!(num(&best["net_load_error_n"]).abs() < 0.5);
    assert_eq!(best["ballast"][0]["mount"], "centre of mass");
    assert!(v["notes"][0].as_str().unwrap().contains("20 %"));
    // Catalogue alone.
    let (code, v, err) = calibrate_json(MARS, &["calibration.ballast_at_com=false"]);
    assert_eq!(code, Some(0), "{err}");
    let best = &v["plans"][0];
    assert!(num(&best["net_load_error_n"]).abs() < 0.5);
    assert!(!best["spring"].is_null(), "{best}");
    // Neither: not reached.
    let sets = [
        "calibration.spring_catalogue=[]",
        "calibration.ballast_at_com=false",
    ];
    let (code, v, _) = calibrate_json(MARS, &sets);
    assert_eq!(code, Some(1));
    assert_eq!(v["status"], "target_not_reached");
    assert!(
        (num(&v["residual_n"]) + 10.86).abs() < 0.01,
        "{}",
        v["residual_n"]
    );
    let exe = env!("CARGO_BIN_EXE_offload-twin");
    let out = std::process::Command::new(exe)
        .args(["calibrate", MARS, "--set", sets[0], "--set", sets[1]])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    let first = text.lines().next().unwrap();
    assert!(
        first.starts_with("TARGET NOT REACHED") && first.contains("-10.86 N"),
        "{first}"
    );
}

/// `rig.spring` values left to the build: an "auto" coil count lets the
/// planner try 1 to 16 coils of the rating (2 × 47.5 N reach Mars with no
/// ballast and no catalogue); an "auto" total force is no measurement, so
/// calibrate refuses it (exit 2) unless `calibration.measured_offload_n` is given.
#[test]
fn auto_spring_values_are_planned_or_refused() {
    let (code, v, err) = calibrate_json(
        MARS,
        &[
            "rig.spring.coil_count=auto",
            "rig.spring.nominal_force_per_coil_n=47.5",
            "calibration.spring_catalogue=[]",
            "calibration.ballast_at_com=false",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(v["plans"][0]["coils"], 2);
    assert!(v["plans"][0]["net_load_error_n"].as_f64().unwrap().abs() < 0.5);
    assert!(v["plans"].as_array().unwrap().len() >= 16);
    let exe = env!("CARGO_BIN_EXE_offload-twin");
    let out = std::process::Command::new(exe)
        .args(["calibrate", MARS, "--set", "rig.spring.total_force_n=auto"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("calibration.measured_offload_n"));
    let (code, v, err) = calibrate_json(
        MARS,
        &[
            "rig.spring.total_force_n=auto",
            "calibration.measured_offload_n=117.2",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!((v["measured_offload_n"].as_f64().unwrap() - 117.2).abs() < 1e-9);
}
