//! A profile whose groups declare different motors: the power meter takes
//! each joint's own (hips and knees here), and every sample's winding loss
//! is Σ_j (τ_j / (G_j k_t,j))² R_j over the joints with their motors (a
//! sample holds one physics step's torques; a control step's record is the
//! mean over its physics steps).

use offload_twin::scenario::Scenario;
use offload_twin::sim::{RunOptions, run_scenario};

#[test]
fn each_joints_motor_gives_its_winding_loss() {
    let group = |name: &str, expr: &str, g: f64, r: f64| {
        format!(
            "{{ name = \"{name}\", joint_names_expr = [\"{expr}\"], \
             motor = {{ gear_ratio = {g:?}, torque_constant_nm_per_a = 0.1, winding_resistance_ohm = {r:?} }} }}"
        )
    };
    let set = format!(
        "robot.actuators=[{}, {}]",
        group("hips", ".*_hip_.*", 8.0, 0.12),
        group("knees", ".*_knee", 5.0, 0.4)
    );
    let scenario = Scenario::builtin_with_overrides("magnecko-moon-rig-walk", &[set]).unwrap();
    let r = run_scenario(
        &scenario,
        &RunOptions {
            duration_s: Some(1.0),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let knee: Vec<bool> = r.joint_names.iter().map(|n| n.ends_with("_knee")).collect();
    assert!(knee.iter().any(|k| *k) && knee.iter().any(|k| !*k));
    let mut checked = 0;
    for s in r.samples.iter().filter(|s| s.t_s > 0.0) {
        let expected: f64 = s
            .tau_nm
            .iter()
            .zip(&knee)
            .map(|(t, k)| {
                let (g, res) = if *k { (5.0, 0.4) } else { (8.0, 0.12) };
                let i_a = t / (g * 0.1);
                i_a * i_a * res
            })
            .sum();
        let got = s
            .winding_power_w
            .expect("configured: every joint has a motor");
        assert!(
            (got - expected).abs() <= 1e-9 * expected.max(1.0),
            "{got} vs {expected}"
        );
        checked += 1;
    }
    assert!(checked > 10);
    assert!(r.summary.mean_winding_power_w.is_some_and(|w| w > 0.0));
}
