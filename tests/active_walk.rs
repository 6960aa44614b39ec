//! The active offload walks the flagship walk: `scenarios/magnecko-moon-rig-walk-active.toml`
//! (the paper's lunar rig walk with `rig.offload = "active"`) over the walk
//! criterion's window (docs/controllers.md: 2 s settling, then 15 s), against
//! the spring rig's flagship walk at the same seed. Neither rig meets the
//! ideal walk's criterion (< 0.05 m/s) on this walk (at seed 0 the spring rig's
//! settled mean error is 0.053 m/s, its spread 0.056 m/s; the active rig's
//! 0.055 and 0.059 m/s); the test checks
//! that the active rig walks (no fall, the commanded speed), that it sets its
//! tension from the robot as rigged, and that its criterion figures stay
//! within 0.005 m/s of the spring rig's.

use std::path::Path;

use offload_twin::scenario::Scenario;
use offload_twin::sim::{RunOptions, run_scenario};

#[test]
fn the_active_rig_walks_the_flagship_walk() {
    let opts = RunOptions {
        duration_s: Some(17.0),
        ..RunOptions::default()
    };
    let active = Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/magnecko-moon-rig-walk-active.toml"),
        &[],
    )
    .expect("shipped scenario");
    let springs = Scenario::builtin("magnecko-moon-rig-walk").expect("builtin");
    let a = run_scenario(&active, &opts).expect("runs").summary;
    let s = run_scenario(&springs, &opts).expect("runs").summary;
    let (a_mean, a_spread) = (
        a.settled_velocity_error_mean_mps.expect("settled"),
        a.settled_velocity_error_std_mps.expect("settled"),
    );
    let (s_mean, s_spread) = (
        s.settled_velocity_error_mean_mps.expect("settled"),
        s.settled_velocity_error_std_mps.expect("settled"),
    );
    eprintln!(
        "active: settled error {a_mean:.4} m/s, spread {a_spread:.4} m/s; springs: {s_mean:.4}, {s_spread:.4}"
    );
    assert!(!a.fell && a.blow_up.is_none(), "{:?}", a.blow_up);
    assert!(
        (a.forward_velocity_mean_mps - 0.4).abs() < 0.02,
        "forward velocity {} m/s",
        a.forward_velocity_mean_mps
    );
    assert!(a_mean < s_mean + 0.005, "{a_mean} against {s_mean}");
    assert!(a_spread < s_spread + 0.005, "{a_spread} against {s_spread}");
    // the set point is the required offload of the robot as rigged
    let winch = a.winch.expect("an active rig reports its winch");
    assert!((winch.set_point_n - a.required_offload_n).abs() < 1e-9);
    assert!(
        (a.mean_offload_n - a.required_offload_n).abs() < 1.0,
        "{}",
        a.mean_offload_n
    );
    assert!(winch.energy_drawn_j > 0.0);
    assert!(s.winch.is_none());
}
