//! Fuzzing harness (proptest) over the four readers of user input: the
//! scenario loader (with `--set` overrides), the URDF parser, the study
//! expander and `identify`'s CSV reader. Each property is "never panics, and
//! what it accepts is within its documented bounds"; inputs are generated
//! from the shapes real files have (keys of a resolved scenario, URDF chains,
//! study axes, CSV rows) with hostile values (NaN, ±inf, huge, negative,
//! subnormal, wrong types, odd Unicode, long lists), plus raw bytes.
//!
//! CI runs a bounded number of cases per property (`FUZZ_CASES`, default 48:
//! seconds). A longer campaign, documented in `docs/scenarios.md` ("Bad
//! input, limits and fuzzing"):
//!
//! ```sh
//! FUZZ_CASES=20000 cargo test --release --test fuzz
//! ```
//!
//! A failure prints the shrunk input; proptest also keeps it in
//! `tests/fuzz.proptest-regressions` to be replayed first on the next run.

use offload_twin::calibrate::identify::{self, IdentifyOptions};
use offload_twin::scenario::Scenario;
use offload_twin::sweep::{Study, study::MAX_RUNS};
use proptest::prelude::*;
use proptest::test_runner::Config;

/// Cases per property: `FUZZ_CASES` or 48.
fn config() -> Config {
    let cases = std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(48);
    Config {
        cases,
        // Shrinking a scenario can take many steps; keep failures readable
        // but bounded.
        max_shrink_iters: 2000,
        ..Config::default()
    }
}

/// Numbers a user may type, with the hostile ones over-represented.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_owned()),
        Just("inf".to_owned()),
        Just("-inf".to_owned()),
        Just("0".to_owned()),
        Just("-0.0".to_owned()),
        Just("5e-324".to_owned()),
        Just("1e300".to_owned()),
        Just("-1e300".to_owned()),
        Just("9223372036854775807".to_owned()),
        Just("9223372036854775808".to_owned()),
        Just("-9223372036854775808".to_owned()),
        Just("18446744073709551615".to_owned()),
        Just(format!("1{}", "0".repeat(400))),
        any::<i64>().prop_map(|i| i.to_string()),
        any::<f64>().prop_map(|x| format!("{x:?}")),
        (-1e4f64..1e4).prop_map(|x| format!("{x:?}")),
    ]
}

/// TOML values of any type.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => number(),
        1 => Just("true".to_owned()),
        1 => "[a-z_]{0,12}".prop_map(|s| format!("\"{s}\"")),
        1 => Just("\"\u{1F600}\u{202E}é\u{0}\"".to_owned()),
        1 => prop::collection::vec(number(), 0..8).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => Just("{ a = 1 }".to_owned()),
        1 => Just("[]".to_owned()),
    ]
}

/// A dotted key of a resolved scenario (every leaf of the built-in rig walk
/// and of its `[calibration]` and `[controller.policy]` sections), or a
/// made-up one.
fn scenario_keys() -> Vec<String> {
    let scenario = Scenario::builtin("magnecko-moon-rig-walk").expect("built-in");
    let text = scenario.to_toml_string().expect("serialises");
    let doc: toml::Table = toml::from_str(&text).expect("reads back");
    let mut keys = Vec::new();
    fn walk(prefix: &str, value: &toml::Value, keys: &mut Vec<String>) {
        match value {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&p, v, keys);
                }
            }
            toml::Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    walk(&format!("{prefix}[{i}]"), v, keys);
                }
                keys.push(prefix.to_owned());
            }
            _ => keys.push(prefix.to_owned()),
        }
    }
    walk("", &toml::Value::Table(doc), &mut keys);
    keys.extend(
        [
            "calibration.target_gravity_mps2",
            "calibration.measured_offload_n",
            "calibration.allowed_coil_counts",
            "calibration.removable_links",
            "calibration.base_footprint.x_min_m",
            "calibration.base_footprint.x_max_m",
            "calibration.attachment_region.y_max_m",
            "calibration.parasitic_mass_kg",
            "calibration.net_load_tolerance_n",
            "controller.policy.decimation",
            "controller.policy.sim_dt_s",
            "controller.policy.action_clip",
            "controller.policy.policy_joint_names",
            "controller.policy.action_scale",
            "controller.policy.observation_terms",
            "robot.urdf",
            "robot.builtin",
            "robot.remove_links",
            "robot.ballast[0].mass_kg",
            "robot.ballast[0].link",
            "command.schedule[1].t_s",
            "environment.mode",
            "sim.seed",
            "nonsense.key",
        ]
        .map(str::to_owned),
    );
    keys.sort();
    keys.dedup();
    keys
}

/// Checks of what the loader accepted: every number it let through is
/// finite where the scenario needs it to be.
fn assert_sane(s: &Scenario) {
    assert!(s.sim.dt_s.is_finite() && s.sim.dt_s > 0.0);
    assert!(s.sim.duration_s.is_finite() && s.sim.duration_s > 0.0);
    assert!(s.environment.target_gravity_mps2() > 0.0);
    assert!(s.controller.rate_hz().is_finite());
    assert!(s.controller.policy.decimation >= 1);
    assert!(s.controller.policy.sim_dt_s.is_finite());
    if let Some(f) = s.calibration.base_footprint {
        assert!(f.x_min_m <= f.x_max_m && f.y_min_m <= f.y_max_m);
    }
}

proptest! {
    #![proptest_config(config())]

    /// `--set KEY=VALUE` on the built-in scenario: an error or a sane
    /// scenario, never a panic.
    #[test]
    fn scenario_overrides_never_panic(
        picks in prop::collection::vec((any::<prop::sample::Index>(), value()), 1..4),
    ) {
        let keys = scenario_keys();
        let sets: Vec<String> = picks
            .iter()
            .map(|(i, v)| format!("{}={v}", keys[i.index(keys.len())]))
            .collect();
        if let Ok(s) = Scenario::builtin_with_overrides("magnecko-moon-rig-walk", &sets) {
            assert_sane(&s);
        }
    }

    /// Scenario files: the resolved rig walk with one line replaced, lines
    /// duplicated or cut, or raw text.
    #[test]
    fn scenario_files_never_panic(
        pick in any::<prop::sample::Index>(),
        v in value(),
        mode in 0u8..4,
        junk in "\\PC{0,80}",
    ) {
        let base = Scenario::builtin("magnecko-moon-rig-walk")
            .unwrap()
            .to_toml_string()
            .unwrap();
        let mut lines: Vec<String> = base.lines().map(str::to_owned).collect();
        let i = pick.index(lines.len());
        match mode {
            0 => {
                if let Some((k, _)) = lines[i].clone().split_once(" = ") {
                    lines[i] = format!("{k} = {v}");
                }
            }
            1 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            2 => lines.truncate(i),
            _ => lines.insert(i, junk.clone()),
        }
        let text = lines.join("\n");
        if let Ok(s) = Scenario::from_str(&text, "fuzz.toml", &[]) {
            assert_sane(&s);
        }
        let _ = Scenario::from_str(&junk, "junk.toml", &[]);
    }

    /// URDF: chains of random length with hostile attributes, and raw text.
    #[test]
    fn urdf_never_panics(
        n in 1usize..60,
        mass in number(),
        inertia in number(),
        xyz in number(),
        lower in number(),
        upper in number(),
        kind in prop::sample::select(vec!["revolute", "continuous", "prismatic", "fixed", "floating", ""]),
        parent_shift in 0usize..3,
        junk in "\\PC{0,60}",
    ) {
        let mut text = String::from("<robot name=\"fuzz\">\n");
        for i in 0..n {
            text += &format!(
                "<link name=\"l{i}\"><inertial><origin xyz=\"{xyz} 0 0\"/><mass value=\"{mass}\"/>\
                 <inertia ixx=\"{inertia}\" iyy=\"1e-3\" izz=\"1e-3\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>\
                 </inertial><collision><geometry><box size=\"{xyz} 0.1 0.1\"/></geometry></collision></link>\n"
            );
            if i > 0 {
                let p = i.saturating_sub(1 + parent_shift);
                text += &format!(
                    "<joint name=\"j{i}\" type=\"{kind}\"><parent link=\"l{p}\"/><child link=\"l{i}\"/>\
                     <origin xyz=\"0 0 {xyz}\" rpy=\"{xyz} 0 0\"/><axis xyz=\"0 0 1\"/>\
                     <limit lower=\"{lower}\" upper=\"{upper}\" effort=\"{mass}\" velocity=\"10\"/></joint>\n"
                );
            }
        }
        text += &junk;
        text += "</robot>\n";
        if let Ok(loaded) = robot::urdf::parse_urdf(&text, None) {
            let mp = loaded.model.mass_properties();
            prop_assert!(mp.total_mass_kg.is_finite());
        }
        let _ = robot::urdf::parse_urdf(&junk, None);
    }

    /// Studies: random axes; what is accepted stays within the run limit.
    #[test]
    fn studies_never_panic(
        start in number(),
        stop in number(),
        count in number(),
        step in number(),
        kind in 0u8..4,
        combine in prop::sample::select(vec!["grid", "zip", "other"]),
        axes in 1usize..4,
    ) {
        let mut text = format!("base = \"magnecko-moon-rig-walk\"\ncombine = \"{combine}\"\n");
        for a in 0..axes {
            let source = match kind {
                0 => format!("range = {{ start = {start}, stop = {stop}, count = {count} }}"),
                1 => format!("range = {{ start = {start}, stop = {stop}, step = {step} }}"),
                2 => format!("random = {{ min = {start}, max = {stop}, count = {count}, seed = 1 }}"),
                _ => format!("values = [{start}, {stop}, {count}]"),
            };
            text += &format!("[[axis]]\npath = \"a{a}\"\n{source}\n");
        }
        if let Ok(study) = Study::from_str(&text, "fuzz.toml", "fuzz", None) {
            prop_assert!(study.run_count() <= MAX_RUNS);
            let runs = study.run_count().min(3);
            for i in 0..runs {
                prop_assert_eq!(study.run(i).values.len(), axes);
            }
        }
    }

    /// `identify`'s CSV: random rows with hostile numbers; a fit never
    /// panics or hangs.
    #[test]
    fn identify_csv_never_panics(
        rows in prop::collection::vec((number(), prop::sample::select(vec!["up", "down", "sideways", ""]), number(), number()), 0..40),
        header in prop::sample::select(vec![
            "height_m,direction,reading_n,weight_n",
            "height_m,direction,reading_n",
            "direction,height_m,weight_n,reading_n,deflection_rad",
            "a,b,c",
        ]),
        reference in prop::option::of(number()),
    ) {
        let mut text = format!("{header}\n");
        for (h, d, r, w) in &rows {
            text += &format!("{h},{d},{r},{w}\n");
        }
        let reference_height_m = reference.and_then(|r| r.parse::<f64>().ok());
        if let Ok(readings) = identify::parse_csv(&text, Some(150.0), std::f64::consts::FRAC_PI_2) {
            let _ = identify::identify(&readings, IdentifyOptions { reference_height_m });
        }
    }
}

/// Good readings with small noise are fitted, whatever their number.
#[test]
fn identify_fits_many_good_readings() {
    let mut text = String::from("height_m,direction,reading_n,weight_n,wrap_angle_rad\n");
    let mut k = 0u64;
    for i in 0..20_000 {
        let h = 0.2 + 0.6 * ((i % 100) as f64) / 99.0;
        let (dir, s) = if i % 2 == 0 {
            ("down", 1.0)
        } else {
            ("up", -1.0)
        };
        let phi = [1.2, 1.57, 1.9][(i / 2) % 3];
        let tension = (117.2 + 2.3 * (0.45 - h) + s * 1.0) * (s * 0.1 * phi).exp();
        // Deterministic noise in ±0.01 N.
        k = k
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let noise = ((k >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02;
        text += &format!("{h},{dir},{},150,{phi}\n", 150.0 - tension + noise);
    }
    let readings = identify::parse_csv(&text, None, 0.0).unwrap();
    let id = identify::identify(
        &readings,
        IdentifyOptions {
            reference_height_m: Some(0.45),
        },
    )
    .unwrap();
    assert!(id.status.is_solved(), "status {}", id.status);
    let f0 = id.parameters[0].value.unwrap();
    assert!((f0 - 117.2).abs() < 0.01, "force {f0}");
    let mu = id.parameters[3].value.unwrap();
    assert!((mu - 0.1).abs() < 1e-3, "guide friction {mu}");
}
