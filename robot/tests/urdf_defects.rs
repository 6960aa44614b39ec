//! Every URDF defect the issue lists gives a warning naming the link and the
//! repair, or a typed error, and never a NaN or a panic later: the repaired model
//! has positive masses and positive-definite inertias and simulates finitely.

use nalgebra::{Isometry3, SymmetricEigen};
use robot::urdf::{UrdfError, Warning, parse_urdf};
use robot::{RobotWorld, WorldParams};

fn robot(links: &str, joints: &str) -> String {
    format!(r#"<robot name="t">{links}{joints}</robot>"#)
}

const BASE: &str = r#"<link name="base"><inertial><mass value="2"/><inertia ixx="0.02" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
  <collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>"#;

fn leg(inertial: &str, collision: &str) -> String {
    format!(r#"<link name="leg">{inertial}{collision}</link>"#)
}

const JOINT: &str = r#"<joint name="hip" type="revolute"><parent link="base"/><child link="leg"/>
  <origin xyz="0 0 -0.05"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>"#;

fn assert_simulates(model: &robot::RobotModel) {
    let merged = model.merged();
    for l in &merged.links {
        assert!(l.mass_kg > 0.0 && l.mass_kg.is_finite(), "{}", l.name);
        let ev = SymmetricEigen::new(l.inertia_kgm2).eigenvalues;
        assert!(
            ev.iter().all(|e| *e > 0.0 && e.is_finite()),
            "{}: {ev:?}",
            l.name
        );
    }
    let mut w = RobotWorld::new(
        model,
        WorldParams::default(),
        Isometry3::translation(0.0, 0.0, 0.5),
        &model.default_q,
    )
    .unwrap();
    for _ in 0..200 {
        w.step().unwrap();
    }
    assert!(w.joint_positions().iter().all(|q| q.is_finite()));
}

#[test]
fn non_positive_definite_inertia_is_repaired_with_a_warning() {
    let inertial = r#"<inertial><mass value="0.5"/><inertia ixx="0.01" iyy="-0.002" izz="0.0" ixy="0" ixz="0" iyz="0"/></inertial>"#;
    let l = parse_urdf(&robot(&format!("{BASE}{}", leg(inertial, "")), JOINT), None).unwrap();
    let w = l
        .warnings
        .iter()
        .find(|w| matches!(w, Warning::InertiaRepaired { .. }))
        .expect("no inertia warning");
    let text = w.to_string();
    assert!(text.contains("`leg`") && text.contains("raised"), "{text}");
    assert_simulates(&l.model);
}

#[test]
fn zero_mass_on_a_moving_link_gets_the_minimum_mass() {
    let inertial = r#"<inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>"#;
    let l = parse_urdf(&robot(&format!("{BASE}{}", leg(inertial, "")), JOINT), None).unwrap();
    assert!(
        l.warnings
            .iter()
            .any(|w| matches!(w, Warning::ZeroMass { link, massless: false } if link == "leg"))
    );
    let leg = &l.model.links[l.model.link_index("leg").unwrap()];
    assert_eq!(leg.mass_kg, robot::urdf::MIN_LINK_MASS_KG);
    assert!(l.warnings[0].to_string().contains("leg"));
    assert_simulates(&l.model);
}

#[test]
fn missing_inertial_on_a_fixed_child_is_massless_and_merged() {
    let sensor = r#"<link name="imu"/>"#;
    let fixed =
        r#"<joint name="imu_mount" type="fixed"><parent link="base"/><child link="imu"/></joint>"#;
    let inertial = r#"<inertial><mass value="0.3"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>"#;
    let text = robot(
        &format!("{BASE}{}{sensor}", leg(inertial, "")),
        &format!("{JOINT}{fixed}"),
    );
    let l = parse_urdf(&text, None).unwrap();
    let w = l
        .warnings
        .iter()
        .find(|w| matches!(w, Warning::MissingInertial { link, massless: true } if link == "imu"))
        .unwrap();
    assert!(w.to_string().contains("massless"));
    let merged = l.model.merged();
    assert_eq!(merged.links.len(), 2);
    assert!(merged.frame("imu").is_some());
    assert_simulates(&l.model);
}

#[test]
fn missing_inertial_on_a_moving_link_gets_the_minimum_mass() {
    let l = parse_urdf(&robot(&format!("{BASE}{}", leg("", "")), JOINT), None).unwrap();
    assert!(
        l.warnings.iter().any(
            |w| matches!(w, Warning::MissingInertial { link, massless: false } if link == "leg")
        )
    );
    assert_simulates(&l.model);
}

#[test]
fn missing_mesh_is_replaced_by_the_equivalent_inertia_box() {
    let inertial = r#"<inertial><origin xyz="0 0 -0.1"/><mass value="0.5"/><inertia ixx="0.002" iyy="0.002" izz="0.0002" ixy="0" ixz="0" iyz="0"/></inertial>"#;
    let coll = r#"<collision><geometry><mesh filename="package://nowhere/meshes/leg.stl"/></geometry></collision>"#;
    let l = parse_urdf(
        &robot(&format!("{BASE}{}", leg(inertial, coll)), JOINT),
        None,
    )
    .unwrap();
    let w = l
        .warnings
        .iter()
        .find(|w| matches!(w, Warning::MeshProxy { found: false, .. }))
        .expect("no mesh warning");
    assert!(w.to_string().contains("leg.stl") && w.to_string().contains("not found"));
    let leg = &l.model.links[l.model.link_index("leg").unwrap()];
    let robot::model::Geometry::Box { size_m } = leg.collisions[0].geometry else {
        panic!("no box proxy")
    };
    // box of 0.5 kg with Izz = 0.0002 and Ixx = Iyy = 0.002: sides a = b = √(6·0.0002/0.5)
    let mut s = size_m;
    s.sort_by(f64::total_cmp);
    assert!(
        (s[0] - (6.0f64 * 0.0002 / 0.5).sqrt()).abs() < 1e-9,
        "{s:?}"
    );
    assert!(
        (s[2] - (6.0f64 * (0.002 + 0.002 - 0.0002) / 0.5).sqrt()).abs() < 1e-9,
        "{s:?}"
    );
    assert!((leg.collisions[0].link_from_shape.translation.vector.z + 0.1).abs() < 1e-12);
    assert_simulates(&l.model);
}

#[test]
fn negative_mass_and_bad_structure_are_typed_errors() {
    let inertial = r#"<inertial><mass value="-1"/></inertial>"#;
    let e = parse_urdf(&robot(&format!("{BASE}{}", leg(inertial, "")), JOINT), None).unwrap_err();
    assert!(
        matches!(e, UrdfError::InvalidMass { ref link, .. } if link == "leg"),
        "{e}"
    );
    let e = parse_urdf(&robot(BASE, JOINT), None).unwrap_err();
    assert!(matches!(e, UrdfError::UnknownLink { .. }), "{e}");
    let e = parse_urdf("<robot><link", None).unwrap_err();
    assert!(matches!(e, UrdfError::Xml(_)));
    let floating =
        r#"<joint name="f" type="floating"><parent link="base"/><child link="leg"/></joint>"#;
    let e = parse_urdf(&robot(&format!("{BASE}{}", leg("", "")), floating), None).unwrap_err();
    assert!(matches!(e, UrdfError::UnsupportedJoint { .. }));
    let e = parse_urdf(&robot(&format!("{BASE}{}", leg("", "")), ""), None).unwrap_err();
    assert!(e.to_string().contains("root"), "{e}");
    let bad = r#"<link name="leg"><inertial><mass value="abc"/></inertial></link>"#;
    let e = parse_urdf(&robot(&format!("{BASE}{bad}"), JOINT), None).unwrap_err();
    assert!(matches!(e, UrdfError::BadNumber { .. }), "{e}");
}

const INERTIAL_LEG: &str = r#"<inertial><mass value="0.3"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>"#;

/// `<dynamics damping friction>` is read per joint; a joint without it gets
/// zero friction and zero armature, never another robot's; a negative value
/// is a typed error. The world applies each joint's own friction: with the
/// leg turning at q̇ and no gains, the friction torque is −(τ_c sat(q̇/ω_c) + b q̇).
#[test]
fn urdf_dynamics_is_read_per_joint_and_applied_by_the_world() {
    let leg2 = r#"<link name="leg2"><inertial><mass value="0.3"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>"#;
    let joints = format!(
        r#"{}<joint name="hip2" type="revolute"><parent link="base"/><child link="leg2"/>
  <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/>
  <dynamics damping="0.3" friction="0.2"/></joint>"#,
        JOINT
    );
    let text = robot(&format!("{BASE}{}{leg2}", leg(INERTIAL_LEG, "")), &joints);
    let model = parse_urdf(&text, None).unwrap().model;
    let hip = &model.joints[0].actuation;
    let hip2 = &model.joints[1].actuation;
    assert_eq!(hip.viscous_friction_nms_per_rad, Some(0.0));
    assert_eq!(hip.coulomb_friction_nm, Some(0.0));
    assert_eq!(hip.armature_kgm2, Some(0.0));
    assert_eq!(hip.motor, None);
    assert_eq!(hip2.viscous_friction_nms_per_rad, Some(0.3));
    assert_eq!(hip2.coulomb_friction_nm, Some(0.2));

    let mut w = RobotWorld::new(
        &model,
        WorldParams {
            fixed_base: true,
            floor: false,
            ..WorldParams::default()
        },
        Isometry3::translation(0.0, 0.0, 0.5),
        &model.default_q,
    )
    .unwrap();
    let qd = [1.0, 2.0];
    w.set_velocity(nalgebra::Vector3::zeros(), nalgebra::Vector3::zeros(), &qd)
        .unwrap();
    w.step().unwrap();
    let omega_c = WorldParams::default().actuator.coulomb_smoothing_radps;
    let f = w.joint_friction_torques();
    assert_eq!(f[0], 0.0);
    let expected = -(0.2 * (2.0_f64 / omega_c).clamp(-1.0, 1.0) + 0.3 * 2.0);
    assert!((f[1] - expected).abs() < 1e-12, "{} vs {expected}", f[1]);

    let bad = joints.replace(r#"damping="0.3""#, r#"damping="-0.3""#);
    let text = robot(&format!("{BASE}{}{leg2}", leg(INERTIAL_LEG, "")), &bad);
    match parse_urdf(&text, None) {
        Err(e @ UrdfError::OutOfRange { .. }) => assert_eq!(
            e.to_string(),
            "joint `hip2`: attribute `dynamics damping` = -0.3 is out of range; allowed [0, ∞) N m s/rad"
        ),
        other => panic!("expected OutOfRange, got {other:?}"),
    }
}
