//! The mapping between a policy's joint order and the robot model's joint
//! order, and per-joint parameter tables given by scalar, list or name.
//!
//! A policy trained in Isaac Lab orders its joints the way the training
//! articulation did (often breadth-first: all hip joints, then all thighs, …),
//! which need not be the order of the robot model here. The scenario lists the
//! robot joint name of each policy joint, in policy order; [`JointMap`] then
//! converts arrays both ways.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::ControlError;

/// A bijection between the policy's joint order and the robot's.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JointMap {
    /// `robot_index_of_policy[i]` is the robot joint index of policy joint `i`.
    robot_index_of_policy: Vec<usize>,
    /// `policy_index_of_robot[j]` is the policy joint index of robot joint `j`.
    policy_index_of_robot: Vec<usize>,
    /// Robot joint names in policy order.
    policy_joint_names: Vec<String>,
}

impl JointMap {
    /// The identity map: the policy uses the robot's joint order.
    pub fn identity<S: AsRef<str>>(robot_joint_names: &[S]) -> Self {
        let n = robot_joint_names.len();
        Self {
            robot_index_of_policy: (0..n).collect(),
            policy_index_of_robot: (0..n).collect(),
            policy_joint_names: robot_joint_names
                .iter()
                .map(|s| s.as_ref().to_owned())
                .collect(),
        }
    }

    /// Builds the map from the robot joint name of each policy joint, in
    /// policy order. Every robot joint must appear exactly once.
    pub fn from_names<P: AsRef<str>, R: AsRef<str>>(
        policy_joint_names: &[P],
        robot_joint_names: &[R],
    ) -> Result<Self, ControlError> {
        const CONTEXT: &str = "policy_joint_names";
        let known = || {
            robot_joint_names
                .iter()
                .map(|s| s.as_ref())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut policy_index_of_robot = vec![usize::MAX; robot_joint_names.len()];
        let mut robot_index_of_policy = Vec::with_capacity(policy_joint_names.len());
        for (i, name) in policy_joint_names.iter().enumerate() {
            let name = name.as_ref();
            let j = robot_joint_names
                .iter()
                .position(|r| r.as_ref() == name)
                .ok_or_else(|| ControlError::UnknownJoint {
                    context: CONTEXT.to_owned(),
                    name: name.to_owned(),
                    known: known(),
                })?;
            if policy_index_of_robot[j] != usize::MAX {
                return Err(ControlError::DuplicateJoint {
                    context: CONTEXT.to_owned(),
                    name: name.to_owned(),
                });
            }
            policy_index_of_robot[j] = i;
            robot_index_of_policy.push(j);
        }
        if let Some(j) = policy_index_of_robot.iter().position(|&i| i == usize::MAX) {
            return Err(ControlError::MissingJoint {
                context: CONTEXT.to_owned(),
                name: robot_joint_names[j].as_ref().to_owned(),
            });
        }
        Ok(Self {
            robot_index_of_policy,
            policy_index_of_robot,
            policy_joint_names: policy_joint_names
                .iter()
                .map(|s| s.as_ref().to_owned())
                .collect(),
        })
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.robot_index_of_policy.len()
    }

    /// Whether the map has no joints.
    pub fn is_empty(&self) -> bool {
        self.robot_index_of_policy.is_empty()
    }

    /// Robot joint names in policy order.
    pub fn policy_joint_names(&self) -> &[String] {
        &self.policy_joint_names
    }

    /// Robot joint index of policy joint `i`.
    pub fn robot_index_of_policy(&self, i: usize) -> usize {
        self.robot_index_of_policy[i]
    }

    /// Reorders a robot-order array into policy order.
    pub fn to_policy<T: Copy>(&self, robot_values: &[T]) -> Result<Vec<T>, ControlError> {
        super::check_len("robot-order joint array", robot_values, self.len())?;
        Ok(self
            .robot_index_of_policy
            .iter()
            .map(|&j| robot_values[j])
            .collect())
    }

    /// Reorders a policy-order array into robot order.
    pub fn to_robot<T: Copy>(&self, policy_values: &[T]) -> Result<Vec<T>, ControlError> {
        super::check_len("policy-order joint array", policy_values, self.len())?;
        Ok(self
            .policy_index_of_robot
            .iter()
            .map(|&i| policy_values[i])
            .collect())
    }
}

/// A per-joint parameter given as one value for all joints, a list in policy
/// joint order, or a table keyed by robot joint name.
///
/// In TOML: `action_scale = 0.3`, `action_scale = [0.3, 0.3, …]` or
/// `[policy.stiffness_nm_per_rad] LF_HAA = 40.0 …`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerJoint {
    /// The same value for every joint.
    Scalar(f64),
    /// One value per joint, in the policy's joint order.
    List(Vec<f64>),
    /// One value per joint, keyed by robot joint name; every joint of the
    /// policy must be named.
    ByName(BTreeMap<String, f64>),
}

impl PerJoint {
    /// Resolves the values in policy joint order. `name` is the parameter's
    /// name for error messages.
    pub fn resolve(&self, name: &str, map: &JointMap) -> Result<Vec<f64>, ControlError> {
        let values = match self {
            PerJoint::Scalar(v) => vec![*v; map.len()],
            PerJoint::List(values) => {
                super::check_len(name, values, map.len())?;
                values.clone()
            }
            PerJoint::ByName(table) => {
                for key in table.keys() {
                    if !map.policy_joint_names().iter().any(|n| n == key) {
                        return Err(ControlError::UnknownJoint {
                            context: name.to_owned(),
                            name: key.clone(),
                            known: map.policy_joint_names().join(", "),
                        });
                    }
                }
                map.policy_joint_names()
                    .iter()
                    .map(|joint| {
                        table
                            .get(joint)
                            .copied()
                            .ok_or_else(|| ControlError::MissingJoint {
                                context: name.to_owned(),
                                name: joint.clone(),
                            })
                    })
                    .collect::<Result<Vec<_>, _>>()?
            }
        };
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::InvalidParameter {
                name: format!("{name}[{i}]"),
                value: values[i].to_string(),
                allowed: "a finite number".to_owned(),
            });
        }
        Ok(values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROBOT: [&str; 4] = ["lf_hip", "lf_knee", "rf_hip", "rf_knee"];
    /// Isaac Lab-style breadth-first order: both hips, then both knees.
    const POLICY: [&str; 4] = ["lf_hip", "rf_hip", "lf_knee", "rf_knee"];

    #[test]
    fn reorder_round_trip_restores_robot_order() {
        let map = JointMap::from_names(&POLICY, &ROBOT).unwrap();
        let robot = [10.0, 11.0, 20.0, 21.0];
        let policy = map.to_policy(&robot).unwrap();
        // Policy joint i carries the value of the robot joint it names.
        assert_eq!(policy, vec![10.0, 20.0, 11.0, 21.0]);
        assert_eq!(map.to_robot(&policy).unwrap(), robot.to_vec());
        // And the other way round.
        let p = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(map.to_policy(&map.to_robot(&p).unwrap()).unwrap(), p);
    }

    #[test]
    fn identity_map_changes_nothing() {
        let map = JointMap::identity(&ROBOT);
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(map.to_policy(&v).unwrap(), v);
        assert_eq!(map.to_robot(&v).unwrap(), v);
    }

    #[test]
    fn unknown_duplicate_and_missing_joints_are_named() {
        let err = JointMap::from_names(&["lf_hip", "rf_hip", "lf_knee", "xx"], &ROBOT).unwrap_err();
        assert!(err.to_string().contains("'xx'"), "{err}");
        let err =
            JointMap::from_names(&["lf_hip", "rf_hip", "lf_knee", "lf_hip"], &ROBOT).unwrap_err();
        assert!(matches!(err, ControlError::DuplicateJoint { .. }), "{err}");
        let err = JointMap::from_names(&["lf_hip", "rf_hip", "lf_knee"], &ROBOT).unwrap_err();
        assert!(err.to_string().contains("rf_knee"), "{err}");
    }

    #[test]
    fn per_joint_forms_resolve_in_policy_order() {
        let map = JointMap::from_names(&POLICY, &ROBOT).unwrap();
        assert_eq!(
            PerJoint::Scalar(0.3).resolve("s", &map).unwrap(),
            vec![0.3; 4]
        );
        let by_name: BTreeMap<String, f64> = ROBOT
            .iter()
            .enumerate()
            .map(|(j, n)| (n.to_string(), j as f64))
            .collect();
        assert_eq!(
            PerJoint::ByName(by_name).resolve("s", &map).unwrap(),
            vec![0.0, 2.0, 1.0, 3.0]
        );
        let err = PerJoint::List(vec![1.0; 3])
            .resolve("action_scale", &map)
            .unwrap_err();
        assert!(err.to_string().contains("action_scale"), "{err}");
    }
}
