//! What a seed varies: with `[sim.perturbation]` the start (joint offsets,
//! base yaw and position, within the stated half-widths) and so the run;
//! with `[sim.observation_noise]` what the controller reads; the same seed
//! gives the same run, and a scenario that varies nothing gives the same run
//! for every seed.

use offload_twin::scenario::Scenario;
use offload_twin::sim::{RunOptions, build::build_sim, run_scenario};

fn scenario(extra: &[&str]) -> Scenario {
    let mut overrides = vec!["sim.duration_s=0.6".to_owned()];
    overrides.extend(extra.iter().map(|s| s.to_string()));
    Scenario::builtin_with_overrides("magnecko-moon-ideal-walk", &overrides).unwrap()
}

/// Base x, y and forward velocity at the end of the run, and the mean joint
/// power: enough to tell two runs apart.
fn fingerprint(s: &Scenario) -> [f64; 4] {
    let r = run_scenario(s, &RunOptions::default()).unwrap();
    let last = r.series.last().unwrap();
    [
        last.base_position_m[0],
        last.base_position_m[1],
        last.base_lin_vel_world_mps[0],
        r.summary.mean_joint_power_w,
    ]
}

#[test]
fn the_start_is_drawn_within_the_stated_ranges_and_differs_between_seeds() {
    let base = scenario(&[]);
    let p = base.sim.perturbation;
    assert!(
        p.joint_offset_rad > 0.0 && p.base_yaw_rad > 0.0 && p.base_position_m > 0.0,
        "the flagship's ideal walk states what its seed varies: {p:?}"
    );
    let nominal = build_sim(&scenario(&[
        "sim.perturbation.joint_offset_rad=0",
        "sim.perturbation.base_yaw_rad=0",
        "sim.perturbation.base_position_m=0",
    ]))
    .unwrap();
    let q_nominal = nominal.closed_loop.world().joint_positions();
    let mut yaws = Vec::new();
    for seed in 0..6 {
        let built = build_sim(&scenario(&[&format!("sim.seed={seed}")])).unwrap();
        let world = built.closed_loop.world();
        let pose = world.world_from_base();
        let (_, _, yaw) = pose.rotation.euler_angles();
        assert!(
            yaw.abs() <= p.base_yaw_rad + 1e-12,
            "seed {seed}: yaw {yaw}"
        );
        assert!(pose.translation.x.abs() <= p.base_position_m + 1e-12);
        assert!(pose.translation.y.abs() <= p.base_position_m + 1e-12);
        let q = world.joint_positions();
        for (a, b) in q.iter().zip(&q_nominal) {
            assert!((a - b).abs() <= p.joint_offset_rad + 1e-12, "seed {seed}");
        }
        assert_ne!(q, q_nominal, "seed {seed} leaves the joints at the default");
        yaws.push(yaw);
    }
    yaws.dedup();
    assert_eq!(yaws.len(), 6, "every seed its own yaw: {yaws:?}");
}

#[test]
fn ideal_runs_with_different_seeds_differ_and_the_same_seed_repeats() {
    let a = fingerprint(&scenario(&["sim.seed=0"]));
    let b = fingerprint(&scenario(&["sim.seed=1"]));
    assert_ne!(a, b, "two seeds gave the same ideal run");
    assert_eq!(a, fingerprint(&scenario(&["sim.seed=0"])), "same seed");
    // nothing varied: every seed the same run
    let none = [
        "sim.perturbation.joint_offset_rad=0",
        "sim.perturbation.base_yaw_rad=0",
        "sim.perturbation.base_position_m=0",
    ];
    let c = fingerprint(&scenario(&[&none[..], &["sim.seed=0"]].concat()));
    let d = fingerprint(&scenario(&[&none[..], &["sim.seed=5"]].concat()));
    assert_eq!(c, d);
    // observation noise alone makes seeds differ
    let noisy = [&none[..], &["sim.observation_noise.joint_pos_rad=0.01"]].concat();
    let e = fingerprint(&scenario(&[&noisy[..], &["sim.seed=0"]].concat()));
    let f = fingerprint(&scenario(&[&noisy[..], &["sim.seed=1"]].concat()));
    assert_ne!(e, f);
    assert_ne!(e, c, "the noise changed nothing");
}
