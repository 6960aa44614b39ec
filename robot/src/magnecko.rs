//! The built-in Magnecko-like quadruped (`magnecko`): every number in one place,
//! each with its source or reasoning. See docs/robot-models.md.
//!
//! Sources: the seed paper (15.65 kg, 0.5 m legs, 67 % of the mass in the base and
//! hip actuators, 0.8 kg removable battery, rope tied near the CoM, 50 Hz, σ_a = 0.3,
//! base-pose protocol starting at 0.32 m) and the public Magnecko IK code (leg chain
//! hip yaw (z) → hip pitch (y) → knee pitch (y), hips at the body corners).
//! Everything else is an *estimate*, marked as such.

use crate::actuator::{ActuatorModel, ActuatorParams};
use crate::articulation::{RobotWorld, WorldError, WorldParams};
use crate::model::{
    CollisionShape, Frame, Geometry, Joint, JointActuation, JointKind, JointLimits, Link,
    RobotModel, Visual, VisualGeometry,
};
use crate::power::{MotorParams, PowerParams};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// Built-in robot name.
pub const NAME: &str = "magnecko";
/// Total mass (kg). Source: paper.
pub const TOTAL_MASS_KG: f64 = 15.65;
/// Share of the mass in the base and hip actuators. Source: paper (gravity scaling).
pub const BASE_AND_HIP_SHARE: f64 = 0.67;
/// Battery mass (kg). Source: paper (removing it lowers the weight by 7.9 N ≈ 0.8 kg · 9.81).
pub const BATTERY_MASS_KG: f64 = 0.8;
/// Leg length (m): hip-pitch axis to the foot's contact point, leg straight. Source: paper.
pub const LEG_LENGTH_M: f64 = 0.5;

/// Body box, full edge lengths x, y, z (m). *Estimate*: hips at the corners of a
/// 0.40 × 0.30 m footprint, 0.10 m deep, typical of a 15 kg climbing quadruped.
pub const BODY_SIZE_M: [f64; 3] = [0.40, 0.30, 0.10];
/// Hip-yaw axis positions in the base frame: the body corners (x, y) (m). Source: IK code (corners).
pub const HIP_OFFSET_M: [f64; 2] = [0.20, 0.15];
/// Distance hip-yaw axis → hip-pitch axis along the leg (m). *Estimate*: actuator housing size.
pub const HIP_LINK_LENGTH_M: f64 = 0.05;
/// Thigh length, hip pitch → knee (m). *Estimate*: short thigh, knee above the hip (insect style).
pub const THIGH_LENGTH_M: f64 = 0.18;
/// Foot sphere radius (m). *Estimate*: magnetic foot pad.
pub const FOOT_RADIUS_M: f64 = 0.02;
/// Shank length, knee → foot centre (m): the rest of the 0.5 m leg.
pub const SHANK_LENGTH_M: f64 = LEG_LENGTH_M - THIGH_LENGTH_M - FOOT_RADIUS_M;

/// Base body mass without battery (kg), including the four hip-yaw actuators.
/// *Estimate*: 6.0 kg of the 10.49 kg base-and-hip budget.
pub const BASE_MASS_KG: f64 = 6.0;
/// Hip link mass (kg): the hip-pitch actuator; the rest of the 67 % budget split over four hips.
pub const HIP_MASS_KG: f64 =
    (BASE_AND_HIP_SHARE * TOTAL_MASS_KG - BASE_MASS_KG - BATTERY_MASS_KG) / 4.0;
/// Thigh mass (kg) including the knee actuator. *Estimate*: 0.9 of the 1.29 kg per leg.
pub const THIGH_MASS_KG: f64 = 0.9;
/// Shank mass (kg) including the foot: the rest of the 33 % leg budget.
pub const SHANK_MASS_KG: f64 = ((1.0 - BASE_AND_HIP_SHARE) * TOTAL_MASS_KG) / 4.0 - THIGH_MASS_KG;

/// Battery box size (m) and centre in the base frame (m). *Estimate*: a 4S pack on
/// the rear of the top plate, so that removing it shifts the CoM forward (paper: the
/// rope is moved to the new CoM after removing it).
pub const BATTERY_SIZE_M: [f64; 3] = [0.12, 0.07, 0.04];
/// Battery centre in the base frame (m).
pub const BATTERY_CENTRE_M: [f64; 3] = [-0.08, 0.0, 0.07];

/// Default thigh elevation above horizontal (rad): hip pitch = −0.1 raises the
/// knee, knee = π/2 + 0.1 puts the shank vertical; base height ≈ 0.302 m
/// (the paper's base-pose protocol starts at 0.32 m).
pub const DEFAULT_THIGH_ELEVATION_RAD: f64 = 0.1;
/// Default joint positions per leg (hip yaw, hip pitch, knee) (rad).
pub const DEFAULT_LEG_Q_RAD: [f64; 3] = [
    0.0,
    -DEFAULT_THIGH_ELEVATION_RAD,
    FRAC_PI_2 + DEFAULT_THIGH_ELEVATION_RAD,
];
/// Base height above the floor at the default pose, feet on the floor (m):
/// shank + foot radius − thigh · sin(elevation) ≈ 0.302 m.
pub fn default_base_height_m() -> f64 {
    SHANK_LENGTH_M + FOOT_RADIUS_M - THIGH_LENGTH_M * DEFAULT_THIGH_ELEVATION_RAD.sin()
}

/// Joint limits (lower, upper) (rad). *Estimate*: hip yaw ±0.8 keeps neighbouring legs
/// apart; hip pitch ±1.6; knee −0.5 … 2.8 (folds back onto the thigh).
pub const LIMITS_RAD: [(f64, f64); 3] = [(-0.8, 0.8), (-1.6, 1.6), (-0.5, 2.8)];
/// Effort limit (N m). *Estimate*: quasi-direct-drive actuator of the 15 kg class
/// (static holding torque at the default pose is ≈ 7 N m at the hip pitch).
pub const EFFORT_LIMIT_NM: f64 = 24.0;
/// Velocity limit (rad/s). *Estimate*: 9:1 gearbox on a ≈ 2000 rpm motor.
pub const VELOCITY_LIMIT_RADPS: f64 = 20.0;

/// Gear ratio G. *Estimate*: 9:1 planetary, as in the quasi-direct-drive actuators
/// of robots of this size (Solo 9:1, Mini Cheetah 6:1).
pub const GEAR_RATIO: f64 = 9.0;
/// Motor torque constant k_t (N m/A, motor side). *Estimate*: an 80 mm outrunner
/// of the T-motor class.
pub const TORQUE_CONSTANT_NM_PER_A: f64 = 0.1;
/// Winding resistance R (Ω, phase-to-phase equivalent). *Estimate*: same motor class;
/// gives ≈ 9 W of winding loss at the ≈ 7 N m standing hip-pitch torque.
pub const WINDING_RESISTANCE_OHM: f64 = 0.15;
/// PD stiffness (N m/rad). *Estimate*: typical of learned-policy PD gains at this size.
pub const KP_NM_PER_RAD: f64 = 25.0;
/// PD damping (N m s/rad). *Estimate*.
pub const KD_NMS_PER_RAD: f64 = 0.6;
/// Reflected rotor inertia (armature) (kg m²). *Estimate*: rotor ≈ 6e-5 kg m² × G².
pub const ARMATURE_KGM2: f64 = 6e-5 * GEAR_RATIO * GEAR_RATIO;
/// Joint Coulomb friction (N m). *Estimate*.
pub const COULOMB_FRICTION_NM: f64 = 0.1;
/// Joint viscous friction (N m s/rad). *Estimate*.
pub const VISCOUS_FRICTION_NMS_PER_RAD: f64 = 0.02;

/// The leg prefixes in model joint order.
pub const LEGS: [&str; 4] = ["FL", "FR", "RL", "RR"];

fn box_inertia(m: f64, s: [f64; 3]) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(
        m * (s[1] * s[1] + s[2] * s[2]) / 12.0,
        m * (s[0] * s[0] + s[2] * s[2]) / 12.0,
        m * (s[0] * s[0] + s[1] * s[1]) / 12.0,
    ))
}

/// Solid cylinder along x of radius r and length l.
fn rod_inertia_x(m: f64, r: f64, l: f64) -> Matrix3<f64> {
    let a = 0.5 * m * r * r;
    let b = m * (3.0 * r * r + l * l) / 12.0;
    Matrix3::from_diagonal(&Vector3::new(a, b, b))
}

/// Visual of the hip-pitch and knee actuators: a cylinder of this radius (m)
/// and length (m) along the joint axis. *Estimate*: an 80 mm outrunner class
/// motor with its gearbox, drawn only.
pub const ACTUATOR_VISUAL_RADIUS_M: f64 = 0.04;
/// Length of the actuator visual along its axis (m). *Estimate*, drawn only.
pub const ACTUATOR_VISUAL_LENGTH_M: f64 = 0.06;
/// Radius of the thigh tube as drawn (m): the collision cylinder's.
pub const THIGH_VISUAL_RADIUS_M: f64 = 0.02;
/// Radius of the shank tube as drawn (m). *Estimate*, drawn only.
pub const SHANK_VISUAL_RADIUS_M: f64 = 0.014;

/// A visual primitive at `(x, y, z)` of the link frame, rotated by `rotation`.
fn visual(geometry: VisualGeometry, at: [f64; 3], rotation: UnitQuaternion<f64>) -> Visual {
    Visual {
        link_from_visual: Isometry3::from_parts(Translation3::new(at[0], at[1], at[2]), rotation),
        geometry,
        color_rgba: None,
    }
}

/// A capsule along the link's x axis from x = 0 to x = `length_m`.
fn rod_visual_x(radius_m: f64, length_m: f64) -> Visual {
    visual(
        VisualGeometry::Capsule { radius_m, length_m },
        [0.5 * length_m, 0.0, 0.0],
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
    )
}

/// An actuator drum on the link's y axis (the pitch axes) at x = `x_m`.
fn actuator_visual_y(x_m: f64) -> Visual {
    visual(
        VisualGeometry::Primitive(Geometry::Cylinder {
            radius_m: ACTUATOR_VISUAL_RADIUS_M,
            length_m: ACTUATOR_VISUAL_LENGTH_M,
        }),
        [x_m, 0.0, 0.0],
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
    )
}

fn cyl_x(r: f64, l: f64, centre_x: f64) -> CollisionShape {
    CollisionShape {
        link_from_shape: Isometry3::from_parts(
            Translation3::new(centre_x, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
        ),
        geometry: Geometry::Cylinder {
            radius_m: r,
            length_m: l,
        },
    }
}

/// The built-in model. Links: `base`, `battery` (fixed, removable), and per leg
/// `{leg}_hip`, `{leg}_thigh`, `{leg}_shank`; joints `{leg}_hip_yaw`,
/// `{leg}_hip_pitch`, `{leg}_knee` for FL, FR, RL, RR; frame `rope_attachment`
/// on the top plate above the default-pose CoM.
pub fn model() -> RobotModel {
    let mut links = vec![
        Link {
            name: "base".into(),
            mass_kg: BASE_MASS_KG,
            com_in_link_m: Vector3::zeros(),
            inertia_kgm2: box_inertia(BASE_MASS_KG, BODY_SIZE_M),
            collisions: vec![CollisionShape {
                link_from_shape: Isometry3::identity(),
                geometry: Geometry::Box {
                    size_m: BODY_SIZE_M,
                },
            }],
            visuals: vec![visual(
                VisualGeometry::Primitive(Geometry::Box {
                    size_m: BODY_SIZE_M,
                }),
                [0.0; 3],
                UnitQuaternion::identity(),
            )],
            removable: false,
        },
        Link {
            name: "battery".into(),
            mass_kg: BATTERY_MASS_KG,
            com_in_link_m: Vector3::zeros(),
            inertia_kgm2: box_inertia(BATTERY_MASS_KG, BATTERY_SIZE_M),
            collisions: vec![],
            visuals: vec![visual(
                VisualGeometry::Primitive(Geometry::Box {
                    size_m: BATTERY_SIZE_M,
                }),
                [0.0; 3],
                UnitQuaternion::identity(),
            )],
            removable: true,
        },
    ];
    let mut joints = vec![Joint {
        name: "battery_mount".into(),
        kind: JointKind::Fixed,
        parent: 0,
        child: 1,
        parent_from_joint: Isometry3::translation(
            BATTERY_CENTRE_M[0],
            BATTERY_CENTRE_M[1],
            BATTERY_CENTRE_M[2],
        ),
        axis: Vector3::x_axis(),
        limits: JointLimits {
            lower: None,
            upper: None,
            effort: 0.0,
            velocity: 0.0,
        },
        actuation: JointActuation::default(),
    }];
    let limits = |k: usize| JointLimits {
        lower: Some(LIMITS_RAD[k].0),
        upper: Some(LIMITS_RAD[k].1),
        effort: EFFORT_LIMIT_NM,
        velocity: VELOCITY_LIMIT_RADPS,
    };
    let corners = [
        (1.0, 1.0, FRAC_PI_4),
        (1.0, -1.0, -FRAC_PI_4),
        (-1.0, 1.0, 3.0 * FRAC_PI_4),
        (-1.0, -1.0, -3.0 * FRAC_PI_4),
    ];
    let rod_r = 0.02;
    for (leg, (sx, sy, yaw)) in LEGS.iter().zip(corners) {
        let hip = links.len();
        links.push(Link {
            name: format!("{leg}_hip"),
            mass_kg: HIP_MASS_KG,
            com_in_link_m: Vector3::new(HIP_LINK_LENGTH_M, 0.0, 0.0),
            inertia_kgm2: rod_inertia_x(HIP_MASS_KG, 0.04, 0.06),
            collisions: vec![],
            // the hip-yaw output flange to the hip-pitch actuator
            visuals: vec![
                rod_visual_x(THIGH_VISUAL_RADIUS_M, HIP_LINK_LENGTH_M),
                actuator_visual_y(HIP_LINK_LENGTH_M),
            ],
            removable: false,
        });
        links.push(Link {
            name: format!("{leg}_thigh"),
            mass_kg: THIGH_MASS_KG,
            // knee actuator near the knee: CoM at 70 % of the thigh (estimate)
            com_in_link_m: Vector3::new(0.7 * THIGH_LENGTH_M, 0.0, 0.0),
            inertia_kgm2: rod_inertia_x(THIGH_MASS_KG, 0.035, THIGH_LENGTH_M),
            collisions: vec![cyl_x(rod_r, THIGH_LENGTH_M, 0.5 * THIGH_LENGTH_M)],
            // the thigh tube and the knee actuator at its end
            visuals: vec![
                rod_visual_x(THIGH_VISUAL_RADIUS_M, THIGH_LENGTH_M),
                actuator_visual_y(THIGH_LENGTH_M),
            ],
            removable: false,
        });
        links.push(Link {
            name: format!("{leg}_shank"),
            mass_kg: SHANK_MASS_KG,
            com_in_link_m: Vector3::new(0.5 * SHANK_LENGTH_M, 0.0, 0.0),
            inertia_kgm2: rod_inertia_x(SHANK_MASS_KG, rod_r, SHANK_LENGTH_M),
            collisions: vec![CollisionShape {
                link_from_shape: Isometry3::translation(SHANK_LENGTH_M, 0.0, 0.0),
                geometry: Geometry::Sphere {
                    radius_m: FOOT_RADIUS_M,
                },
            }],
            // the shank tube down to the magnetic foot
            visuals: vec![
                rod_visual_x(SHANK_VISUAL_RADIUS_M, SHANK_LENGTH_M),
                visual(
                    VisualGeometry::Primitive(Geometry::Sphere {
                        radius_m: FOOT_RADIUS_M,
                    }),
                    [SHANK_LENGTH_M, 0.0, 0.0],
                    UnitQuaternion::identity(),
                ),
            ],
            removable: false,
        });
        let mk = |name: &str, parent, child, origin, axis, k| Joint {
            name: format!("{leg}_{name}"),
            kind: JointKind::Revolute,
            parent,
            child,
            parent_from_joint: origin,
            axis,
            limits: limits(k),
            actuation: JointActuation::default(),
        };
        joints.push(mk(
            "hip_yaw",
            0,
            hip,
            Isometry3::from_parts(
                Translation3::new(sx * HIP_OFFSET_M[0], sy * HIP_OFFSET_M[1], 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            ),
            Vector3::z_axis(),
            0,
        ));
        joints.push(mk(
            "hip_pitch",
            hip,
            hip + 1,
            Isometry3::translation(HIP_LINK_LENGTH_M, 0.0, 0.0),
            Vector3::y_axis(),
            1,
        ));
        joints.push(mk(
            "knee",
            hip + 1,
            hip + 2,
            Isometry3::translation(THIGH_LENGTH_M, 0.0, 0.0),
            Vector3::y_axis(),
            2,
        ));
    }
    let default_q: Vec<f64> = (0..4).flat_map(|_| DEFAULT_LEG_Q_RAD).collect();
    let mut m = RobotModel::new(NAME, links, joints, vec![], default_q).unwrap_or_else(|e| {
        // the built-in description is a constant; a failure here is a programming error
        unreachable!("built-in magnecko model is malformed: {e}")
    });
    let com = m.mass_properties().com_in_base_m;
    m.frames.push(Frame {
        name: "rope_attachment".into(),
        link: 0,
        link_from_frame: Isometry3::translation(com.x, com.y, 0.5 * BODY_SIZE_M[2]),
    });
    m
}

/// The Magnecko actuator parameters (estimates above), explicit PD; the
/// Coulomb smoothing velocity, policy rate and action scale are the generic
/// defaults (numerical and the paper's MDP, no robot's).
pub fn actuator_params() -> ActuatorParams {
    ActuatorParams {
        model: ActuatorModel::Explicit,
        kp_nm_per_rad: KP_NM_PER_RAD,
        kd_nms_per_rad: KD_NMS_PER_RAD,
        armature_kgm2: ARMATURE_KGM2,
        coulomb_friction_nm: COULOMB_FRICTION_NM,
        viscous_friction_nms_per_rad: VISCOUS_FRICTION_NMS_PER_RAD,
        ..ActuatorParams::default()
    }
}

/// Height of the feet above the floor when a standing world is built (m): 2 mm, so
/// that no foot starts inside the floor and the robot settles onto its feet within
/// the first control steps (*assumption*).
pub const STANDING_CLEARANCE_M: f64 = 0.002;

/// World parameters for the built-in robot in uniform gravity `g_mps2` along −z
/// (m/s²) with [`actuator_params`]; every other field is [`WorldParams::default`].
pub fn world_params(g_mps2: f64) -> WorldParams {
    WorldParams {
        gravity_mps2: [0.0, 0.0, -g_mps2],
        actuator: actuator_params(),
        ..WorldParams::default()
    }
}

/// The built-in robot ready to stand in a world with `params` (e.g. from
/// [`world_params`]): default joint positions, base level at the origin's x–y and
/// [`STANDING_CLEARANCE_M`] above [`default_base_height_m`], at rest, the command
/// holding the default joint positions.
pub fn standing_world(params: WorldParams) -> Result<RobotWorld, WorldError> {
    let m = model();
    let start = Isometry3::translation(0.0, 0.0, default_base_height_m() + STANDING_CLEARANCE_M);
    RobotWorld::new(&m, params, start, &m.default_q)
}

/// The Magnecko power-model parameters (η_recup = 0: paper) with its motors.
pub fn power_params() -> PowerParams {
    PowerParams {
        eta_recup: 0.0,
        motor: Some(MotorParams {
            gear_ratio: GEAR_RATIO,
            torque_constant_nm_per_a: TORQUE_CONSTANT_NM_PER_A,
            winding_resistance_ohm: WINDING_RESISTANCE_OHM,
        }),
        joint_motors: Vec::new(),
    }
}
