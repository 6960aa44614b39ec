//! `[[robot.actuators]]`: the robot profile's actuator groups, matched by
//! joint-name regular expressions as Isaac Lab's `joint_names_expr`. Each
//! group sets, for the joints it matches, what the robot's file does not
//! give or gives differently: PD stiffness and damping, effort and velocity
//! limits, armature, Coulomb and viscous friction, and the motor model of
//! the power meter. A field a group leaves out keeps the model's value (a
//! URDF's limits and `<dynamics>`, zero where the file gives none). Every
//! actuated joint may be matched by at most one group (two: an error naming
//! the joint and both groups); once any group is declared, every actuated
//! joint must be matched by one (none: an error naming the joint), so that
//! no joint is silently left out of the profile.

use robot::model::RobotModel;
use robot::power::MotorParams;
use serde::{Deserialize, Serialize};

use super::validate::{Bound, Checker};

/// The motor behind a group's gearboxes, for the winding loss
/// P = (τ / (G k_t))² R.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupMotor {
    /// Gear ratio G (-). Required; > 0.
    pub gear_ratio: f64,
    /// Motor torque constant k_t, N m/A (motor side). Required; > 0.
    pub torque_constant_nm_per_a: f64,
    /// Winding resistance R, Ω. Required; ≥ 0.
    pub winding_resistance_ohm: f64,
}

impl GroupMotor {
    /// As the robot crate's motor parameters.
    pub fn params(&self) -> MotorParams {
        MotorParams {
            gear_ratio: self.gear_ratio,
            torque_constant_nm_per_a: self.torque_constant_nm_per_a,
            winding_resistance_ohm: self.winding_resistance_ohm,
        }
    }
}

/// One actuator group of the robot profile.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorGroup {
    /// A name for messages (Isaac Lab's actuator key, e.g. `legs`).
    /// Default: `robot.actuators[i]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Regular expressions over the actuated joint names, each matched in
    /// full (Isaac Lab's `joint_names_expr`). Required, not empty.
    pub joint_names_expr: Vec<String>,
    /// PD stiffness k_p, N m/rad, ≥ 0: the gain used when the controller
    /// gives none per joint. Default: the controller's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_nm_per_rad: Option<f64>,
    /// PD damping k_d, N m s/rad, ≥ 0. Default: the controller's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_nms_per_rad: Option<f64>,
    /// Effort limit, N m, > 0. Default: the model's (a URDF's `<limit effort>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort_limit_nm: Option<f64>,
    /// Velocity limit, rad/s, > 0. Default: the model's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_limit_radps: Option<f64>,
    /// Armature (reflected rotor inertia), kg m², ≥ 0. Default: the model's
    /// (zero for a URDF).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub armature_kgm2: Option<f64>,
    /// Coulomb joint friction, N m, ≥ 0. Default: the model's (a URDF's
    /// `<dynamics friction>`, else zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coulomb_friction_nm: Option<f64>,
    /// Viscous joint friction, N m s/rad, ≥ 0. Default: the model's (a
    /// URDF's `<dynamics damping>`, else zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous_friction_nms_per_rad: Option<f64>,
    /// `[robot.actuators.motor]`: the motor model of the power meter.
    /// Default: not configured (no winding loss is reported).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor: Option<GroupMotor>,
}

impl ActuatorGroup {
    fn label(&self, i: usize) -> String {
        match &self.name {
            Some(n) => format!("robot.actuators[{i}] (`{n}`)"),
            None => format!("robot.actuators[{i}]"),
        }
    }
}

/// A profile that cannot be applied to the model: the field and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileError {
    /// Dotted field, e.g. `robot.actuators[1].joint_names_expr[0]`.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

fn error(field: impl Into<String>, message: impl Into<String>) -> ProfileError {
    ProfileError {
        field: field.into(),
        message: message.into(),
    }
}

fn nonneg(c: &mut Checker, field: &str, value: f64, unit: &str) {
    c.interval(
        field,
        value,
        (0.0, Bound::Closed),
        (f64::INFINITY, Bound::Open),
        unit,
    );
}

fn positive(c: &mut Checker, field: &str, value: f64, unit: &str) {
    c.interval(
        field,
        value,
        (0.0, Bound::Open),
        (f64::INFINITY, Bound::Open),
        unit,
    );
}

/// Load-time range checks of every group (without the model).
pub fn check(groups: &[ActuatorGroup], c: &mut Checker) {
    for (i, g) in groups.iter().enumerate() {
        let f = format!("robot.actuators[{i}]");
        if g.joint_names_expr.is_empty() {
            c.push(
                format!("{f}.joint_names_expr"),
                "an empty list; give at least one joint-name regular expression",
            );
        }
        for (k, expr) in g.joint_names_expr.iter().enumerate() {
            let field = format!("{f}.joint_names_expr[{k}]");
            if let Err(e) = regex::Regex::new(&format!("^(?:{expr})$")) {
                c.push(field, format!("`{expr}` is not a regular expression: {e}"));
            }
        }
        let non_negative = [
            ("stiffness_nm_per_rad", g.stiffness_nm_per_rad, "N·m/rad"),
            ("damping_nms_per_rad", g.damping_nms_per_rad, "N·m·s/rad"),
            ("armature_kgm2", g.armature_kgm2, "kg·m²"),
            ("coulomb_friction_nm", g.coulomb_friction_nm, "N·m"),
            (
                "viscous_friction_nms_per_rad",
                g.viscous_friction_nms_per_rad,
                "N·m·s/rad",
            ),
        ];
        for (name, value, unit) in non_negative {
            if let Some(v) = value {
                nonneg(c, &format!("{f}.{name}"), v, unit);
            }
        }
        for (name, value, unit) in [
            ("effort_limit_nm", g.effort_limit_nm, "N·m"),
            ("velocity_limit_radps", g.velocity_limit_radps, "rad/s"),
        ] {
            if let Some(v) = value {
                positive(c, &format!("{f}.{name}"), v, unit);
            }
        }
        if let Some(m) = &g.motor {
            positive(c, &format!("{f}.motor.gear_ratio"), m.gear_ratio, "");
            positive(
                c,
                &format!("{f}.motor.torque_constant_nm_per_a"),
                m.torque_constant_nm_per_a,
                "N·m/A",
            );
            nonneg(
                c,
                &format!("{f}.motor.winding_resistance_ohm"),
                m.winding_resistance_ohm,
                "Ω",
            );
        }
    }
}

/// Which group (index) each actuated joint of `model` falls in, model order;
/// an error for a joint two groups match, for a joint no group matches (when
/// any group is declared) and for an expression that matches no joint.
pub fn assign(groups: &[ActuatorGroup], model: &RobotModel) -> Result<Vec<usize>, ProfileError> {
    let names: Vec<&str> = model.actuated_joints().map(|j| j.name.as_str()).collect();
    let mut owner: Vec<Option<usize>> = vec![None; names.len()];
    for (i, g) in groups.iter().enumerate() {
        for (k, expr) in g.joint_names_expr.iter().enumerate() {
            let field = format!("robot.actuators[{i}].joint_names_expr[{k}]");
            let re = regex::Regex::new(&format!("^(?:{expr})$"))
                .map_err(|e| error(&field, format!("`{expr}` is not a regular expression: {e}")))?;
            let mut any = false;
            for (j, name) in names.iter().enumerate() {
                if !re.is_match(name) {
                    continue;
                }
                any = true;
                match owner[j] {
                    Some(o) if o != i => {
                        return Err(error(
                            &field,
                            format!(
                                "joint `{name}` is matched by both {} and {}; each joint belongs to one group",
                                groups[o].label(o),
                                g.label(i)
                            ),
                        ));
                    }
                    _ => owner[j] = Some(i),
                }
            }
            if !any {
                return Err(error(
                    field,
                    format!(
                        "`{expr}` matches no actuated joint (joints: {})",
                        names.join(", ")
                    ),
                ));
            }
        }
    }
    owner
        .iter()
        .enumerate()
        .map(|(j, o)| {
            o.ok_or_else(|| {
                error(
                    "robot.actuators",
                    format!(
                        "joint `{}` is matched by no actuator group; add it to one (every actuated joint needs one once groups are declared)",
                        names[j]
                    ),
                )
            })
        })
        .collect()
}

/// Apply the groups to the model's joints (their `actuation` and limits).
/// No groups: the model is left as its file made it.
pub fn apply(groups: &[ActuatorGroup], model: &mut RobotModel) -> Result<(), ProfileError> {
    if groups.is_empty() {
        return Ok(());
    }
    let owner = assign(groups, model)?;
    let mut k = 0;
    for joint in model.joints.iter_mut().filter(|j| j.is_actuated()) {
        let g = &groups[owner[k]];
        k += 1;
        let a = &mut joint.actuation;
        a.kp_nm_per_rad = g.stiffness_nm_per_rad.or(a.kp_nm_per_rad);
        a.kd_nms_per_rad = g.damping_nms_per_rad.or(a.kd_nms_per_rad);
        a.armature_kgm2 = g.armature_kgm2.or(a.armature_kgm2);
        a.coulomb_friction_nm = g.coulomb_friction_nm.or(a.coulomb_friction_nm);
        a.viscous_friction_nms_per_rad = g
            .viscous_friction_nms_per_rad
            .or(a.viscous_friction_nms_per_rad);
        a.motor = g.motor.map(|m| m.params()).or(a.motor);
        if let Some(e) = g.effort_limit_nm {
            joint.limits.effort = e;
        }
        if let Some(v) = g.velocity_limit_radps {
            joint.limits.velocity = v;
        }
    }
    Ok(())
}

/// The power meter's motors for the model's joints: `(None, [])` when no
/// joint declares one (not configured); `(Some(motor), [])` when every joint
/// declares the same; `(None, per joint)` when the joints declare different
/// motors; an error naming the joint when some joints declare a motor and
/// others none (the winding loss would leave those joints out).
pub fn power_motors(
    model: &RobotModel,
) -> Result<(Option<MotorParams>, Vec<MotorParams>), ProfileError> {
    let motors: Vec<(&str, Option<MotorParams>)> = model
        .actuated_joints()
        .map(|j| (j.name.as_str(), j.actuation.motor))
        .collect();
    let Some(first) = motors.iter().find_map(|(_, m)| *m) else {
        return Ok((None, Vec::new()));
    };
    if let Some((name, _)) = motors.iter().find(|(_, m)| m.is_none()) {
        return Err(error(
            "robot.actuators",
            format!(
                "joint `{name}` declares no motor while other joints do (e.g. G = {}, k_t = {} \
                 N·m/A, R = {} Ω): the winding loss needs a motor for every joint; declare a \
                 `motor` in every group, or in none",
                first.gear_ratio, first.torque_constant_nm_per_a, first.winding_resistance_ohm
            ),
        ));
    }
    if motors.iter().all(|(_, m)| *m == Some(first)) {
        return Ok((Some(first), Vec::new()));
    }
    Ok((None, motors.iter().filter_map(|(_, m)| *m).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot::magnecko;

    fn group(exprs: &[&str]) -> ActuatorGroup {
        ActuatorGroup {
            joint_names_expr: exprs.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn groups_set_each_joints_values_and_leave_the_rest_as_the_file_gave() {
        let mut model = magnecko::model();
        let groups = vec![
            ActuatorGroup {
                stiffness_nm_per_rad: Some(40.0),
                armature_kgm2: Some(0.01),
                effort_limit_nm: Some(30.0),
                motor: Some(GroupMotor {
                    gear_ratio: 6.0,
                    torque_constant_nm_per_a: 0.08,
                    winding_resistance_ohm: 0.2,
                }),
                ..group(&[".*_hip_.*"])
            },
            ActuatorGroup {
                viscous_friction_nms_per_rad: Some(0.5),
                velocity_limit_radps: Some(12.0),
                ..group(&["FL_knee", "FR_knee|RL_knee|RR_knee"])
            },
        ];
        apply(&groups, &mut model).unwrap();
        let hip = model
            .joints
            .iter()
            .find(|j| j.name == "RR_hip_pitch")
            .unwrap();
        assert_eq!(hip.actuation.kp_nm_per_rad, Some(40.0));
        assert_eq!(hip.actuation.armature_kgm2, Some(0.01));
        assert_eq!(hip.actuation.viscous_friction_nms_per_rad, None);
        assert_eq!(hip.limits.effort, 30.0);
        assert_eq!(hip.limits.velocity, magnecko::VELOCITY_LIMIT_RADPS);
        let knee = model.joints.iter().find(|j| j.name == "FL_knee").unwrap();
        assert_eq!(knee.actuation.viscous_friction_nms_per_rad, Some(0.5));
        assert_eq!(knee.actuation.kp_nm_per_rad, None);
        assert_eq!(knee.limits.velocity, 12.0);
        assert_eq!(knee.limits.effort, magnecko::EFFORT_LIMIT_NM);
        // hips declare a motor, knees none: refused, naming a knee
        let e = power_motors(&model).unwrap_err();
        assert!(
            e.message.contains("`FL_knee` declares no motor"),
            "{}",
            e.message
        );
    }

    #[test]
    fn groups_with_different_motors_give_each_joint_its_own() {
        let mut model = magnecko::model();
        let motor = |g: f64| GroupMotor {
            gear_ratio: g,
            torque_constant_nm_per_a: 0.1,
            winding_resistance_ohm: 0.2,
        };
        let groups = vec![
            ActuatorGroup {
                motor: Some(motor(6.0)),
                ..group(&[".*_hip_.*"])
            },
            ActuatorGroup {
                motor: Some(motor(9.0)),
                ..group(&[".*_knee"])
            },
        ];
        apply(&groups, &mut model).unwrap();
        let (common, per_joint) = power_motors(&model).unwrap();
        assert_eq!(common, None);
        let names: Vec<&str> = model.actuated_joints().map(|j| j.name.as_str()).collect();
        assert_eq!(per_joint.len(), names.len());
        for (name, m) in names.iter().zip(&per_joint) {
            let g = if name.ends_with("_knee") { 9.0 } else { 6.0 };
            assert_eq!(m.gear_ratio, g, "{name}");
        }
    }

    #[test]
    fn a_joint_in_two_groups_or_in_none_is_an_error_naming_it() {
        let model = magnecko::model();
        let e = assign(&[group(&[".*"]), group(&["FL_knee"])], &model).unwrap_err();
        assert_eq!(e.field, "robot.actuators[1].joint_names_expr[0]");
        assert!(
            e.message.contains(
                "joint `FL_knee` is matched by both robot.actuators[0] and robot.actuators[1]"
            ),
            "{}",
            e.message
        );
        let e = assign(&[group(&[".*_hip_.*"])], &model).unwrap_err();
        assert_eq!(e.field, "robot.actuators");
        assert!(
            e.message
                .contains("joint `FL_knee` is matched by no actuator group"),
            "{}",
            e.message
        );
        let e = assign(&[group(&[".*"]), group(&["elbow"])], &model).unwrap_err();
        assert!(
            e.message.starts_with("`elbow` matches no actuated joint"),
            "{}",
            e.message
        );
        // matched in full: `knee` alone matches no `FL_knee`
        assert!(assign(&[group(&["knee", ".*_hip_.*"])], &model).is_err());
        // the same group matching a joint twice is fine
        assert!(assign(&[group(&[".*", "FL_knee"])], &model).is_ok());
    }

    #[test]
    fn bad_group_values_are_refused_at_load_naming_the_field() {
        let groups = vec![ActuatorGroup {
            armature_kgm2: Some(-1.0),
            effort_limit_nm: Some(0.0),
            motor: Some(GroupMotor {
                gear_ratio: 0.0,
                torque_constant_nm_per_a: 0.1,
                winding_resistance_ohm: 0.1,
            }),
            ..group(&["(unclosed"])
        }];
        let mut c = Checker::default();
        check(&groups, &mut c);
        let fields: Vec<&str> = c.violations.iter().map(|v| v.field.as_str()).collect();
        assert_eq!(
            fields,
            [
                "robot.actuators[0].joint_names_expr[0]",
                "robot.actuators[0].armature_kgm2",
                "robot.actuators[0].effort_limit_nm",
                "robot.actuators[0].motor.gear_ratio",
            ]
        );
        assert_eq!(
            c.violations[1].message,
            "value -1 is out of range; allowed range [0, inf) kg·m²"
        );
    }

    #[test]
    fn magnecko_profile_matches_the_model_constants() {
        let mut model = magnecko::model();
        let profile = crate::scenario::model::magnecko_profile();
        apply(&profile, &mut model).unwrap();
        let motor = magnecko::power_params().motor;
        for j in model.actuated_joints() {
            let a = j.actuation;
            assert_eq!(a.armature_kgm2, Some(magnecko::ARMATURE_KGM2), "{}", j.name);
            assert_eq!(a.coulomb_friction_nm, Some(magnecko::COULOMB_FRICTION_NM));
            assert_eq!(
                a.viscous_friction_nms_per_rad,
                Some(magnecko::VISCOUS_FRICTION_NMS_PER_RAD)
            );
            assert_eq!((a.kp_nm_per_rad, a.kd_nms_per_rad), (None, None));
            assert_eq!(a.motor, motor);
            assert_eq!(j.limits.effort, magnecko::EFFORT_LIMIT_NM);
            assert_eq!(j.limits.velocity, magnecko::VELOCITY_LIMIT_RADPS);
        }
        assert_eq!(power_motors(&model).unwrap(), (motor, Vec::new()));
    }
}
