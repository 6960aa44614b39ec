//! Physics checks of the coupled rig + robot simulation.
//!
//! Invariants protected: a robot hanging from springs set to its weight
//! stays still and the rope tension equals the spring force within the
//! friction band at every step (at the default and the largest physics step
//! accepted in mode rig: the coupling is stable and does not ring); with the gantry fixed and the robot displaced
//! horizontally by r, the horizontal rope force is the paper's closed form
//! F r / √(r² + h²) and moves the robot's centre of mass by Newton's second
//! law; a robot standing at rest on the rig feels g_E − F/m; each imperfection
//! switched off alone moves the result the way physics predicts; the same
//! scenario and seed give identical results, another seed another operator
//! push (and, with the push noise off, the same results again).

use nalgebra::{Point3, Vector3};
use offload_twin::scenario::Scenario;
use offload_twin::sim::{
    BlowUpLimits, CoupledSim, RunOptions, RunResult, StepRecord, build_sim, run_scenario,
};

const G_E: f64 = 9.81;

/// The built-in rig scenario with the hold controller and these overrides.
fn rig_scenario(overrides: &[&str]) -> Scenario {
    let mut all = vec!["controller.kind=\"hold\"".to_owned()];
    all.extend(overrides.iter().map(|s| s.to_string()));
    Scenario::builtin_with_overrides("magnecko-moon-rig-walk", &all).expect("valid scenario")
}

fn run(scenario: &Scenario, duration_s: f64) -> RunResult {
    let opts = RunOptions {
        duration_s: Some(duration_s),
        ..RunOptions::default()
    };
    run_scenario(scenario, &opts).expect("run completes")
}

fn rigged_mass_kg(scenario: &Scenario) -> f64 {
    build_sim(scenario).expect("builds").rigged_mass_kg
}

/// Overrides for a robot hanging with its feet 0.7 m off the floor and the
/// spring force `force_n`.
fn hanging(force_n: f64, extra: &[&str]) -> Scenario {
    let force = format!("rig.spring.total_force_n={force_n}");
    let mut o = vec!["robot.initial_base_height_m=1.0", force.as_str()];
    o.extend_from_slice(extra);
    rig_scenario(&o)
}

fn weight_n(extra: &[&str]) -> f64 {
    rigged_mass_kg(&hanging(100.0, extra)) * G_E
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = xs.collect();
    v.iter().sum::<f64>() / v.len() as f64
}

fn tail(series: &[StepRecord], from_s: f64) -> impl Iterator<Item = &StepRecord> {
    series.iter().filter(move |r| r.t_s >= from_s)
}

#[test]
fn hanging_robot_stays_still_and_tension_matches_spring() {
    let steady = "rig.switches.operator_noise=false";
    // The operator holds the gantry steady: the push noise would swing the
    // hanging robot like a pendulum. At the largest step accepted in mode rig
    // (8 ms) the control runs every physics step, so that every step's
    // tension is sampled: a period-2 ring would show in every other sample.
    for (dt, rate) in [
        ("sim.dt_s=0.002", "controller.policy_rate_hz=50"),
        ("sim.dt_s=0.008", "controller.policy_rate_hz=125"),
    ] {
        let w = weight_n(&[dt, steady, rate]);
        let scenario = hanging(w, &[dt, steady, rate]);
        let result = run(&scenario, 2.0);
        let s = &result.series;
        assert!(
            s.iter().all(|r| r.foot_contacts.iter().all(|c| !c)),
            "{dt}: feet touch"
        );
        let z0 = s[0].base_position_m[2];
        for r in s {
            assert!(
                (r.base_position_m[2] - z0).abs() < 0.005,
                "{dt}: base moved {} m at t = {}",
                r.base_position_m[2] - z0,
                r.t_s
            );
        }
        // After the first swing has settled: the tension equals the spring
        // force within the springs' friction band (1 N), every sample.
        let tensions: Vec<f64> = tail(s, 0.5)
            .map(|r| {
                r.rig
                    .as_ref()
                    .expect("rig sample")
                    .output
                    .tension_robot_side_n
            })
            .collect();
        let mean_t = tensions.iter().sum::<f64>() / tensions.len() as f64;
        eprintln!("{dt}: mean tension {mean_t} N, spring {w} N");
        for t in &tensions {
            assert!((t - w).abs() < 1.0, "{dt}: tension {t} N vs spring {w} N");
        }
        let last = s.last().expect("steps");
        let v = Vector3::from(last.base_lin_vel_world_mps).norm();
        assert!(v < 0.01, "{dt}: base still moving at {v} m/s");
    }
}

/// Centre of mass of the whole robot, world frame.
fn com_world_m(sim: &CoupledSim) -> Vector3<f64> {
    let model = sim.world().model();
    let poses = sim.world().world_from_links();
    let mut sum = Vector3::zeros();
    let mut m = 0.0;
    for (link, pose) in model.links.iter().zip(&poses) {
        sum += (pose * Point3::from(link.com_in_link_m)).coords * link.mass_kg;
        m += link.mass_kg;
    }
    sum / m
}

/// A coupled sim of `scenario` whose guide exit starts `offset_m` to −x of
/// the attachment (`rig.gantry.initial_offset_m`).
fn with_offset_gantry(scenario: &Scenario, offset_m: f64) -> CoupledSim {
    let mut scenario = scenario.clone();
    scenario.rig.gantry.initial_offset_m = [-offset_m, 0.0];
    CoupledSim::new(
        build_sim(&scenario).expect("builds"),
        BlowUpLimits::default(),
    )
    .expect("sim")
}

#[test]
fn fixed_gantry_radial_force_matches_closed_form_and_moves_the_com() {
    let r_m = 0.15;
    let w = weight_n(&[]);
    let scenario = hanging(w, &["rig.gantry.mode=\"fixed\""]);
    let mut sim = with_offset_gantry(&scenario, r_m);
    let m = sim.rigged_mass_kg();
    let command = scenario.command.at(0.0);
    let mut com_x = Vec::new();
    let mut fx = Vec::new();
    for _ in 0..7 {
        let record = sim.step_control(&command).expect("steps");
        let s = record.rig.expect("rig sample");
        let o = &s.output;
        let d = o.guide_exit_world_m - s.attachment_world_m;
        let (r, h) = (d.xy().norm(), d.z);
        let l = (r * r + h * h).sqrt();
        let f_r = o.tension_robot_side_n * r / l;
        let f_z = o.tension_robot_side_n * (1.0 - h / l);
        assert!((o.radial_offset_m - r).abs() < 1e-9);
        assert!(
            (o.radial_error_n - f_r).abs() < 1e-6 * f_r,
            "{} vs {f_r}",
            o.radial_error_n
        );
        assert!(
            (s.geometric_vertical_error_n() - f_z).abs() < 1e-6,
            "{} vs {f_z}",
            s.geometric_vertical_error_n()
        );
        // towards the exit (−x)
        assert!(o.force_on_robot_world_n.x < 0.0);
        com_x.push(com_world_m(&sim).x);
        fx.push(o.force_on_robot_world_n.x);
    }
    // Newton for the whole robot, after the start transient (the robot is
    // released from the offset): the second difference of the centre of mass
    // over 2 × 40 ms is F_x / m.
    let period = 2.0 * sim.control_period_s();
    let a = (com_x[6] - 2.0 * com_x[4] + com_x[2]) / (period * period);
    let expected = fx[2..=6].iter().sum::<f64>() / 5.0 / m;
    assert!(
        ((a - expected) / expected).abs() < 0.05,
        "a_com = {a} m/s², F_x/m = {expected} m/s²"
    );
}

#[test]
fn standing_robot_feels_g_minus_offload_over_m() {
    let scenario = rig_scenario(&[]);
    let m = rigged_mass_kg(&scenario);
    let result = run(&scenario, 3.0);
    let ground = mean(tail(&result.series, 1.5).map(|r| r.ground_load_n));
    let offload = mean(tail(&result.series, 1.5).map(|r| r.rig.as_ref().expect("rig").offload_n()));
    let g_eff = ground / m;
    let expected = G_E - offload / m;
    assert!(
        ((g_eff - expected) / expected).abs() < 0.005,
        "g_eff = {g_eff}, g_E − F/m = {expected}"
    );
    // and the summary's whole-run figure is the same quantity, taken over
    // the whole run (the start transient included: while the robot settles
    // a few mm the rope pays out and guide friction raises the offload)
    let s = &result.summary;
    let whole_run = mean(result.series.iter().map(|r| r.ground_load_n)) / m;
    assert!(
        (s.effective_gravity_mps2 - whole_run).abs() / whole_run < 0.005,
        "summary g_eff = {}, mean ground load / m = {whole_run}",
        s.effective_gravity_mps2
    );
    assert!(!s.fell);
}

/// Base height drop of a robot hanging 10 N heavier than its springs after
/// 0.5 s, with the given switches.
fn descent_m(extra: &[&str]) -> f64 {
    let w = weight_n(extra);
    let result = run(&hanging(w - 10.0, extra), 0.5);
    let s = &result.series;
    s[0].base_position_m[2] - s.last().expect("steps").base_position_m[2]
}

#[test]
fn friction_and_trend_slow_a_descent() {
    // Guide friction holds a 10 N deficit almost still (capstan e^(μφ)).
    let all_on = descent_m(&[]);
    let no_guide = descent_m(&["rig.switches.guide_friction=false"]);
    eprintln!("descent: all on {all_on} m, guide friction off {no_guide} m");
    assert!(all_on > 0.0 && no_guide > all_on);
    // Without it, the springs' friction band and rising trend still slow it.
    for switch in [
        "rig.switches.spring_hysteresis=false",
        "rig.switches.spring_trend=false",
    ] {
        let off = descent_m(&["rig.switches.guide_friction=false", switch]);
        eprintln!("descent with {switch} too: {off} m");
        assert!(
            off > no_guide,
            "{switch}: descent {off} m should exceed {no_guide} m with it on"
        );
    }
}

/// Effective gravity of a robot standing on the rig and the springs'
/// tension, averaged over the last 0.5 s of 1.5 s.
fn standing_g_eff(extra: &[&str]) -> (f64, f64) {
    let result = run(&rig_scenario(extra), 1.5);
    let ground = mean(tail(&result.series, 1.0).map(|r| r.ground_load_n));
    let spring = mean(
        tail(&result.series, 1.0)
            .map(|r| r.rig.as_ref().expect("rig").output.tension_spring_side_n),
    );
    (ground / result.summary.rigged_mass_kg, spring)
}

#[test]
fn statics_switches_move_effective_gravity_as_predicted() {
    let scenario = rig_scenario(&[]);
    let m = rigged_mass_kg(&scenario);
    let (on, _) = standing_g_eff(&[]);

    // Shortfall off: the springs pull m (g_E − g_t), so g_eff → g_t.
    let (off, spring) = standing_g_eff(&["rig.switches.spring_shortfall=false"]);
    let required = m * (G_E - 1.62);
    eprintln!("shortfall: g_eff on {on}, off {off}; spring {spring} N, required {required} N");
    assert!(off < on, "shortfall off: {off} vs {on}");
    assert!((spring - required).abs() < 1.5, "{spring} vs {required}");

    // The rest with guide friction off, so that the capstan's share of the
    // legs' slow sag does not mask the static effects.
    let no_guide = "rig.switches.guide_friction=false";
    let (on, _) = standing_g_eff(&[no_guide]);
    let (exact, _) = standing_g_eff(&[no_guide, "rig.switches.spring_shortfall=false"]);
    eprintln!("no guide friction: g_eff {on}, shortfall off too {exact}");
    assert!((exact - 1.62).abs() < (on - 1.62).abs() && (exact - 1.62).abs() < 0.1);
    // Parasitic mass off: no attachment hardware carried. The spring force
    // is measured at the attachment with the hardware hanging
    // (`rig.spring.measured_at = "attachment"`), so the hardware's weight is
    // in it already: the net ground load stays the same, and the lighter
    // robot feels more gravity per kilogram.
    let hardware_kg = scenario.rig.attachment_mass_kg();
    assert!(hardware_kg > 0.0);
    let (off, _) = standing_g_eff(&[no_guide, "rig.switches.parasitic_mass=false"]);
    eprintln!("parasitic mass: g_eff on {on}, off {off}");
    let (load_on, load_off) = (on * m, off * (m - hardware_kg));
    assert!(
        (load_on - load_off).abs() < 0.2,
        "ground load with the hardware {load_on} N, without {load_off} N"
    );
    assert!(off > on, "parasitic mass off: {off} vs {on}");

    // Legs lifted ideally (the rope then carries the base's share): the
    // statics stay the same, the legs' gravity torques drop to the target
    // gravity's, and with them the winding loss.
    let on_run = run(&rig_scenario(&[no_guide]), 1.5);
    let off_run = run(
        &rig_scenario(&[no_guide, "rig.switches.legs_feel_earth_gravity=false"]),
        1.5,
    );
    let g = |r: &RunResult| {
        mean(tail(&r.series, 1.0).map(|s| s.ground_load_n)) / r.summary.rigged_mass_kg
    };
    let (g_on, g_off) = (g(&on_run), g(&off_run));
    eprintln!(
        "legs: g_eff {g_on} vs {g_off}; winding {:?} W vs {:?} W",
        on_run.summary.mean_winding_power_w, off_run.summary.mean_winding_power_w
    );
    // The only static change: the rope's share carries the shortfall of the
    // base alone, the legs are lifted exactly, so
    // Δg = (m_legs / m)(g_E − g_t)(1 − F / F_required).
    let built = build_sim(&scenario).expect("builds");
    let legs_kg: f64 = built
        .closed_loop
        .world()
        .model()
        .links
        .iter()
        .skip(1)
        .map(|l| l.mass_kg)
        .sum();
    // F: the pack's pull on the rope, the measured 117.2 N plus the
    // hardware's weight (measured at the attachment, `sim::build::spring_at_the_rope`)
    let pull_n =
        offload_twin::sim::build::spring_at_the_rope(&scenario.rig, G_E).rated_total_force_n();
    assert!((pull_n - (117.2 + hardware_kg * G_E)).abs() < 1e-9);
    let predicted = legs_kg / m * (G_E - 1.62) * (1.0 - pull_n / required);
    assert!(
        ((g_on - g_off) - predicted).abs() < 0.05 * predicted,
        "Δg = {} vs {predicted}",
        g_on - g_off
    );
    let winding = |r: &RunResult| {
        r.summary
            .mean_winding_power_w
            .expect("Magnecko's motor model")
    };
    assert!(winding(&off_run) < winding(&on_run));
}

#[test]
fn off_vertical_and_gantry_lag_switches_remove_the_radial_force() {
    let w = weight_n(&[]);
    let first_sample = |extra: &[&str]| {
        let mut o = vec!["rig.gantry.mode=\"fixed\""];
        o.extend_from_slice(extra);
        let scenario = hanging(w, &o);
        let mut sim = with_offset_gantry(&scenario, 0.15);
        let record = sim.step_control(&scenario.command.at(0.0)).expect("steps");
        record.rig.expect("rig").output
    };
    let on = first_sample(&[]);
    assert!(on.radial_error_n > 0.5 && on.vertical_error_n > 0.0);
    let off = first_sample(&["rig.switches.off_vertical=false"]);
    assert!(off.radial_error_n < 1e-9 && off.vertical_error_n.abs() < 1e-9);
    assert!(off.radial_offset_m > 0.14, "the robot is still off-centre");
    let no_lag = first_sample(&["rig.switches.gantry_lag=false"]);
    assert!(no_lag.radial_offset_m < 1e-3, "{}", no_lag.radial_offset_m);
    assert!(no_lag.radial_error_n < 0.1 * on.radial_error_n);
}

#[test]
fn same_scenario_and_seed_give_identical_results() {
    let scenario = rig_scenario(&["rig.switches.gantry_lag=true"]);
    let a = run(&scenario, 0.6);
    let b = run(&scenario, 0.6);
    assert_eq!(a.summary.without_timing(), b.summary.without_timing());
    assert_eq!(a.series, b.series);

    // `sim.seed` reaches the rig: the operator pushing the gantry of the rig
    // walk pushes otherwise with another seed, so the rope figures of
    // `summary.json` differ, and with the start's perturbation off
    // (`[sim.perturbation]`, docs/scenarios.md) only through the push noise.
    let still_start = [
        "sim.perturbation.joint_offset_rad=0",
        "sim.perturbation.base_yaw_rad=0",
        "sim.perturbation.base_position_m=0",
    ];
    let seeded = |extra: &[&str]| run(&rig_scenario(&[&still_start[..], extra].concat()), 0.6);
    let other = seeded(&["sim.seed=1"]);
    assert_eq!(other.summary.seed, 1);
    let figures = |r: &RunResult| {
        [
            r.summary.max_radial_offset_m,
            r.summary.max_radial_error_n,
            r.summary.max_geometric_vertical_error_n,
        ]
    };
    let (fa, fo) = (figures(&seeded(&["sim.seed=0"])), figures(&other));
    for (i, (x, y)) in fa.iter().zip(&fo).enumerate() {
        assert!(x.is_finite() && y.is_finite());
        assert_ne!(x, y, "rope figure {i} is the same for seeds 0 and 1");
    }
    let quiet = seeded(&["rig.switches.operator_noise=false", "sim.seed=0"]);
    let quiet_other = seeded(&["rig.switches.operator_noise=false", "sim.seed=1"]);
    assert_eq!(quiet.series, quiet_other.series);
    assert_eq!(figures(&quiet), figures(&quiet_other));
}

/// The summary's pose errors are the tracking errors of the commanded height
/// and pitch: small for the pose controller holding the commanded pose on the
/// rig, and the size of the offset for a hold controller that ignores a
/// commanded height 6 cm above its own.
#[test]
fn pose_errors_measure_tracking_of_the_command() {
    let base = [
        "controller.kind=\"pose\"",
        "command.schedule[0].base_height_m=0.32",
    ];
    let scenario = rig_scenario(&base);
    let held = run(&scenario, 2.0).summary;
    let height_error = held.base_height_error_mean_m.expect("a pose command");
    assert!(height_error < 0.02, "{held:?}");
    assert!(
        held.pitch_error_mean_rad.expect("a pose command") < 0.05,
        "{held:?}"
    );
    let ignored = run(
        &rig_scenario(&["command.schedule[0].base_height_m=0.36"]),
        2.0,
    )
    .summary;
    let ignored_error = ignored.base_height_error_mean_m.expect("a pose command");
    let own_height_m = 0.36 - ignored_error;
    assert!(
        ignored_error > 0.04 && own_height_m > 0.28 && own_height_m < 0.31,
        "{ignored:?}"
    );
    // without a height or pitch in the schedule there is no pose error to report
    let walk = run(&rig_scenario(&[]), 0.5).summary;
    assert_eq!(walk.base_height_error_mean_m, None, "{walk:?}");
    assert_eq!(walk.pitch_error_mean_rad, None, "{walk:?}");
}
