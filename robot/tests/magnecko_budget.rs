//! The built-in robot keeps the seed paper's mass budget and geometry: 15.65 kg,
//! 67 % in the base and hip actuators, 0.5 m legs, a removable 0.8 kg battery whose
//! removal lowers the weight by 7.9 N, and a rope attachment above the CoM.

use approx::assert_relative_eq;
use nalgebra::{Point3, Vector3};
use robot::magnecko;

#[test]
fn total_mass_and_base_and_hip_share_match_the_paper() {
    let m = magnecko::model();
    let mp = m.mass_properties();
    assert_relative_eq!(mp.total_mass_kg, 15.65, epsilon = 1e-9);
    let base_and_hips: f64 = m
        .links
        .iter()
        .filter(|l| l.name == "base" || l.name == "battery" || l.name.ends_with("_hip"))
        .map(|l| l.mass_kg)
        .sum();
    assert_relative_eq!(base_and_hips / mp.total_mass_kg, 0.67, epsilon = 1e-9);
    assert!(m.links.iter().all(|l| l.mass_kg > 0.0));
    assert_eq!(m.num_actuated(), 12);
    let names: Vec<&str> = m.actuated_joints().map(|j| j.name.as_str()).collect();
    assert_eq!(&names[..3], &["FL_hip_yaw", "FL_hip_pitch", "FL_knee"]);
    assert_eq!(names[9], "RR_hip_yaw");
}

#[test]
fn leg_length_is_half_a_metre_from_hip_pitch_to_foot_contact() {
    let m = magnecko::model();
    let q = vec![0.0; 12]; // straight legs
    let poses = m.link_poses(&q).unwrap();
    for leg in magnecko::LEGS {
        let thigh = m.link_index(&format!("{leg}_thigh")).unwrap();
        let shank = m.link_index(&format!("{leg}_shank")).unwrap();
        let pitch_axis_point = poses[thigh].translation.vector;
        let foot = &m.links[shank].collisions[0];
        let centre = poses[shank] * Point3::from(foot.link_from_shape.translation.vector);
        let r = match foot.geometry {
            robot::model::Geometry::Sphere { radius_m } => radius_m,
            _ => panic!("foot is not a sphere"),
        };
        assert_relative_eq!(
            (centre.coords - pitch_axis_point).norm() + r,
            0.5,
            epsilon = 1e-12
        );
    }
}

#[test]
fn default_pose_stands_at_about_0_3_m_with_feet_on_the_floor() {
    let m = magnecko::model();
    let poses = m.link_poses(&m.default_q).unwrap();
    let h = magnecko::default_base_height_m();
    assert!((0.28..=0.33).contains(&h), "base height {h}");
    for leg in magnecko::LEGS {
        let shank = m.link_index(&format!("{leg}_shank")).unwrap();
        let c = poses[shank]
            * Point3::from(
                m.links[shank].collisions[0]
                    .link_from_shape
                    .translation
                    .vector,
            );
        assert_relative_eq!(c.z + h, magnecko::FOOT_RADIUS_M, epsilon = 1e-12);
        // sprawled: the foot lies outside the hip corner
        assert!(c.x.abs() > magnecko::HIP_OFFSET_M[0] && c.y.abs() > magnecko::HIP_OFFSET_M[1]);
    }
}

#[test]
fn battery_removal_lowers_weight_by_7_9_n_and_rope_frame_is_above_the_com() {
    let mut m = magnecko::model();
    let com = m.mass_properties().com_in_base_m;
    let rope = m
        .frame("rope_attachment")
        .unwrap()
        .link_from_frame
        .translation
        .vector;
    assert!((Vector3::new(rope.x, rope.y, 0.0) - Vector3::new(com.x, com.y, 0.0)).norm() < 1e-9);
    assert!(rope.z > com.z && rope.z - com.z < 0.15);
    let w0 = m.mass_properties().total_mass_kg * 9.81;
    m.remove_link("battery").unwrap();
    let w1 = m.mass_properties().total_mass_kg * 9.81;
    assert!((w0 - w1 - 7.9).abs() < 0.1, "weight drop {}", w0 - w1);
    // battery sits at the rear: removing it moves the CoM forward
    assert!(m.mass_properties().com_in_base_m.x > com.x);
    assert_eq!(m.num_actuated(), 12);
}
