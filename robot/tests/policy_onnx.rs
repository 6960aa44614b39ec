//! ONNX policies run as Isaac Lab trained them: the pure-Rust runner must
//! reproduce the fixture's reference actions, which were computed by plain
//! numpy matrix arithmetic independent of any ONNX runtime
//! (tools/make_policy_fixture.py), to 1e-5; a declared observation whose
//! width differs from the file's input is refused with an error naming both
//! widths; and the policy controller feeds the network the observation of
//! the declared layout in policy joint order and maps its action back to the
//! robot's joint order as `q* = q_def + σ_a a`.

use std::path::PathBuf;

use approx::assert_relative_eq;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use robot::control::joint_map::{JointOrder, OrderedValues, PerJoint};
use robot::control::observation::ObservationPreset;
use robot::control::policy::{OnnxPolicy, PolicyController, PolicyParams};
use robot::control::{ControlError, ControlInput, Controller, VelocityPoseCommand};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

struct Case {
    name: String,
    obs: Vec<f32>,
    actions: Vec<f64>,
}

fn reference_cases() -> Vec<Case> {
    let text =
        std::fs::read_to_string(fixture("tiny_policy_reference.json")).expect("reference file");
    let json: serde_json::Value = serde_json::from_str(&text).expect("reference JSON");
    let floats = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .expect("array")
            .iter()
            .map(|x| x.as_f64().expect("number"))
            .collect()
    };
    json["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .map(|c| Case {
            name: c["name"].as_str().expect("name").to_owned(),
            // The obs values were written from float32, so the cast is exact.
            obs: floats(&c["obs"]).into_iter().map(|v| v as f32).collect(),
            actions: floats(&c["actions"]),
        })
        .collect()
}

#[test]
fn runner_reproduces_independent_reference_outputs() {
    let policy = OnnxPolicy::load(fixture("tiny_policy.onnx"), 48, "48 values", 12).unwrap();
    assert_eq!((policy.obs_dim(), policy.action_dim()), (48, 12));
    let cases = reference_cases();
    assert!(cases.len() >= 5, "the fixture should carry several cases");
    for case in &cases {
        let actions = policy.run(&case.obs).unwrap();
        assert_eq!(actions.len(), case.actions.len(), "{}", case.name);
        for (i, (&got, &want)) in actions.iter().zip(&case.actions).enumerate() {
            assert!(
                (f64::from(got) - want).abs() < 1e-5,
                "case {} action {i}: runner {got} vs reference {want}",
                case.name
            );
        }
    }
    // The cases must not all give the same answer, or the test could not
    // tell a broken network from a working one.
    assert!(
        cases
            .windows(2)
            .any(|w| (w[0].actions[0] - w[1].actions[0]).abs() > 1e-3),
        "reference actions do not vary between cases"
    );
}

#[test]
fn wrong_observation_width_is_refused_naming_both_widths() {
    let err = OnnxPolicy::load(fixture("tiny_policy.onnx"), 66, "paper", 12).unwrap_err();
    assert!(matches!(
        err,
        ControlError::ObservationDimMismatch {
            model_dim: 48,
            declared_dim: 66,
            ..
        }
    ));
    let msg = err.to_string();
    assert!(
        msg.contains(
            "tiny_policy.onnx expects obs of 48 values but the declared observation has 66"
        ),
        "{msg}"
    );

    // Through the controller, with the paper's 66-dim preset.
    let params = PolicyParams {
        path: fixture("tiny_policy.onnx"),
        observation_preset: ObservationPreset::PaperActor66,
        ..Default::default()
    };
    let err = PolicyController::new(&params, &robot_joints(), &[0.0; 12]).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("expects obs of 48 values but the declared observation has 66"),
        "{msg}"
    );
    assert!(
        msg.contains("imu_ang_vel_history 8×3"),
        "the layout is named: {msg}"
    );
}

#[test]
fn wrong_joint_count_is_refused_naming_both_counts() {
    let err = OnnxPolicy::load(fixture("tiny_policy.onnx"), 48, "flat", 8).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(
            err,
            ControlError::ActionDimMismatch {
                model_dim: 12,
                joint_count: 8,
                ..
            }
        ),
        "{msg}"
    );
    assert!(msg.contains("12") && msg.contains("8 joints"), "{msg}");
}

#[test]
fn missing_file_is_a_load_error_naming_the_path() {
    let err = OnnxPolicy::load(fixture("no_such_policy.onnx"), 48, "flat", 12).unwrap_err();
    assert!(matches!(err, ControlError::PolicyLoad { .. }));
    assert!(err.to_string().contains("no_such_policy.onnx"), "{err}");
}

/// Robot joints in model order: leg by leg.
fn robot_joints() -> Vec<String> {
    ["lf", "rf", "lh", "rh"]
        .iter()
        .flat_map(|leg| ["hip_yaw", "hip_pitch", "knee"].map(|j| format!("{leg}_{j}")))
        .collect()
}

/// Policy joints: Isaac Lab's breadth-first order, joint type by joint type.
fn policy_joints() -> Vec<String> {
    ["hip_yaw", "hip_pitch", "knee"]
        .iter()
        .flat_map(|j| ["lf", "rf", "lh", "rh"].map(|leg| format!("{leg}_{j}")))
        .collect()
}

#[test]
fn controller_builds_flat_observation_and_maps_actions_back() {
    let robot = robot_joints();
    let policy_names = policy_joints();
    let q_default_robot: Vec<f64> = (0..12).map(|j| 0.05 * j as f64 - 0.3).collect();
    let params = PolicyParams {
        path: fixture("tiny_policy.onnx"),
        observation_preset: ObservationPreset::IsaacLabFlatVelocity,
        policy_joint_names: policy_names.clone(),
        action_scale: PerJoint::Scalar(0.3),
        stiffness_nm_per_rad: PerJoint::Scalar(40.0),
        // a list in policy order, stated (a bare list is refused: the orders differ)
        damping_nms_per_rad: PerJoint::Ordered(OrderedValues {
            values: (0..12).map(|i| 1.0 + i as f64).collect(),
            order: JointOrder::Policy,
        }),
        ..Default::default()
    };
    let mut controller = PolicyController::new(&params, &robot, &q_default_robot).unwrap();
    assert_eq!(controller.observation().dim(), 48);
    assert_relative_eq!(
        controller.control_period_s().unwrap(),
        0.02,
        epsilon = 1e-12
    );

    let pitch = 0.2_f64;
    let world_from_base = Isometry3::from_parts(
        Translation3::new(0.3, 0.1, 0.35),
        UnitQuaternion::from_euler_angles(0.0, pitch, 0.0),
    );
    let q_robot: Vec<f64> = (0..12)
        .map(|j| q_default_robot[j] + 0.01 * (j as f64 + 1.0))
        .collect();
    let qd_robot: Vec<f64> = (0..12).map(|j| -0.1 * j as f64).collect();
    let command = VelocityPoseCommand {
        vx_mps: 0.4,
        vy_mps: -0.1,
        yaw_rate_radps: 0.2,
        ..Default::default()
    };
    let contacts = [true; 4];
    let input = ControlInput {
        t_s: 0.0,
        world_from_base,
        base_lin_vel_world_mps: Vector3::new(0.4, 0.0, 0.0),
        base_ang_vel_world_radps: Vector3::new(0.0, 0.0, 0.5),
        q_rad: &q_robot,
        qd_radps: &qd_robot,
        foot_contacts: &contacts,
        command: &command,
        configured_gravity_mps2: 1.62,
    };
    controller.reset(&input).unwrap();
    let targets = controller.step(&input).unwrap();

    // The observation, written out by hand in the flat task's order.
    let (s, c) = pitch.sin_cos();
    let mut expected_obs = vec![0.4 * c, 0.0, 0.4 * s]; // base_lin_vel, base frame
    expected_obs.extend([-0.5 * s, 0.0, 0.5 * c]); // base_ang_vel, base frame
    expected_obs.extend([s, 0.0, -c]); // projected_gravity
    expected_obs.extend([0.4, -0.1, 0.2]); // velocity_command
    let robot_index = |name: &String| robot.iter().position(|r| r == name).unwrap();
    expected_obs.extend(
        policy_names
            .iter()
            .map(|n| 0.01 * (robot_index(n) as f64 + 1.0)),
    );
    expected_obs.extend(policy_names.iter().map(|n| qd_robot[robot_index(n)]));
    expected_obs.extend([0.0; 12]); // last_action after reset
    let obs = controller.last_observation();
    assert_eq!(obs.len(), 48);
    for (i, (&got, &want)) in obs.iter().zip(&expected_obs).enumerate() {
        assert!((got - want).abs() < 1e-12, "obs[{i}]: {got} vs {want}");
    }

    // The action from the runner on that observation, mapped back.
    let obs_f32: Vec<f32> = expected_obs.iter().map(|&v| v as f32).collect();
    let actions = controller.policy().run(&obs_f32).unwrap();
    for (i, name) in policy_names.iter().enumerate() {
        let j = robot_index(name);
        let want = q_default_robot[j] + 0.3 * f64::from(actions[i]);
        assert_relative_eq!(targets.q_target_rad[j], want, epsilon = 1e-12);
        assert_relative_eq!(targets.kd_nms_per_rad[j], 1.0 + i as f64);
    }
    assert_eq!(targets.kp_nm_per_rad, vec![40.0; 12]);
    assert_eq!(targets.tau_ff_nm, vec![0.0; 12]);

    // The next step sees that action as last_action.
    controller.step(&input).unwrap();
    let last = &controller.last_observation()[36..48];
    for (i, &a) in actions.iter().enumerate() {
        assert_relative_eq!(last[i], f64::from(a), epsilon = 1e-12);
    }
}

#[test]
fn controller_rejects_input_of_the_wrong_joint_count() {
    let params = PolicyParams {
        path: fixture("tiny_policy.onnx"),
        ..Default::default()
    };
    let mut controller = PolicyController::new(&params, &robot_joints(), &[0.0; 12]).unwrap();
    let q = [0.0; 11];
    let command = VelocityPoseCommand::default();
    let input = ControlInput {
        t_s: 0.0,
        world_from_base: Isometry3::identity(),
        base_lin_vel_world_mps: Vector3::zeros(),
        base_ang_vel_world_radps: Vector3::zeros(),
        q_rad: &q,
        qd_radps: &q,
        foot_contacts: &[],
        command: &command,
        configured_gravity_mps2: 9.81,
    };
    let err = controller.step(&input).unwrap_err();
    assert!(
        err.to_string().contains("q_rad has 11 entries but 12"),
        "{err}"
    );
}

#[test]
fn policy_params_parse_from_json_and_refuse_unknown_fields() {
    let params: PolicyParams = serde_json::from_str(
        r#"{
            "path": "walk.onnx",
            "observation_terms": [
                {"term": "velocity_command"},
                {"term": "imu_ang_vel_history", "history_length": 8},
                {"term": "projected_gravity"},
                {"term": "joint_pos_abs"},
                {"term": "joint_vel", "scale": 0.05},
                {"term": "last_action", "clip": [-5.0, 5.0]}
            ],
            "action_scale": 0.3,
            "stiffness_nm_per_rad": {"lf_knee": 30.0},
            "decimation": 4
        }"#,
    )
    .unwrap();
    assert_eq!(params.resolved_terms().len(), 6);
    assert_eq!(params.action_scale, PerJoint::Scalar(0.3));
    let err =
        serde_json::from_str::<PolicyParams>(r#"{"path": "a.onnx", "decimaton": 4}"#).unwrap_err();
    assert!(err.to_string().contains("decimaton"), "{err}");
    let params: PolicyParams =
        serde_json::from_str(r#"{"path": "a.onnx", "observation_preset": "paper_actor_66"}"#)
            .unwrap();
    assert_eq!(params.observation_preset, ObservationPreset::PaperActor66);
}
