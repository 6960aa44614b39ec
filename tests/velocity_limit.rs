//! Velocity limits are reported, not enforced: a run whose joints move faster
//! than their `velocity_limit_radps` names each such joint in the summary
//! (`joint_speed_over_limit`) with its largest speed and the time above the
//! limit, taken from the run's own joint speeds; a run within its limits
//! reports none.

use offload_twin::scenario::Scenario;
use offload_twin::sim::{RunOptions, run_scenario};

fn walk(velocity_limit_radps: f64) -> offload_twin::sim::RunResult {
    // one group for every joint that sets only the velocity limit (the rest
    // as the model gives it)
    let set = format!(
        "robot.actuators=[{{ joint_names_expr = [\".*\"], velocity_limit_radps = {velocity_limit_radps:?} }}]"
    );
    let scenario = Scenario::builtin_with_overrides("magnecko-moon-rig-walk", &[set]).unwrap();
    run_scenario(
        &scenario,
        &RunOptions {
            duration_s: Some(3.0),
            ..RunOptions::default()
        },
    )
    .unwrap()
}

#[test]
fn joints_faster_than_their_limit_are_reported_with_their_speed_and_time() {
    let limit = 1.0;
    let r = walk(limit);
    let over = &r.summary.joint_speed_over_limit;
    assert!(!over.is_empty(), "a 1 rad/s limit on a trot is exceeded");
    for x in over {
        let k = r
            .joint_names
            .iter()
            .position(|n| *n == x.joint)
            .expect("a joint");
        // from the run's own control steps
        let max = r
            .series
            .iter()
            .map(|s| s.qd_radps[k].abs())
            .fold(0.0, f64::max);
        assert_eq!(x.limit_radps, limit);
        assert!(
            (x.max_speed_radps - max).abs() < 1e-12,
            "{} {max}",
            x.max_speed_radps
        );
        assert!(x.max_speed_radps > limit);
        let steps_over = r
            .series
            .iter()
            .filter(|s| s.qd_radps[k].abs() > limit)
            .count();
        assert!(steps_over > 0 && x.time_over_s > 0.0 && x.time_over_s <= 3.0 + 1e-9);
    }
    // a joint left out never exceeded the limit
    for (k, name) in r.joint_names.iter().enumerate() {
        if !over.iter().any(|x| &x.joint == name) {
            assert!(
                r.series.iter().all(|s| s.qd_radps[k].abs() <= limit),
                "{name}"
            );
        }
    }
    // and summary.json carries it
    let json = serde_json::to_value(&r.summary).unwrap();
    assert_eq!(
        json["joint_speed_over_limit"].as_array().map(|a| a.len()),
        Some(over.len())
    );
    // a limit well above the walk's joint speeds is not reached
    let within = walk(20.0);
    assert!(within.summary.joint_speed_over_limit.is_empty());
    let json = serde_json::to_value(&within.summary).unwrap();
    assert!(json.get("joint_speed_over_limit").is_none());
}
