//! `[robot]`: which robot, and how it is modified for the run (parts
//! removed, ballast added, a simulation-side added mass), where the rig's
//! rope is tied to it, and where it starts.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::validate::Checker;

/// Largest ballast or added mass accepted, kg: three times the Magnecko's
/// 15.65 kg, a bound against typing errors rather than a physical limit.
pub const MAX_ADDED_MASS_KG: f64 = 50.0;

/// Largest offset of a ballast or attachment point from its link's origin
/// along any axis, m: four Magnecko leg lengths (0.5 m each).
pub const MAX_LINK_OFFSET_M: f64 = 2.0;

/// Highest starting base height accepted, m.
pub const MAX_INITIAL_BASE_HEIGHT_M: f64 = 2.0;

/// The robots built into the `robot` crate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BuiltinRobot {
    /// The Magnecko-like quadruped of the seed paper: 15.65 kg, 12 actuated
    /// joints, 0.5 m legs, a removable 0.8 kg battery.
    Magnecko,
}

/// Which robot model a scenario uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotModel<'a> {
    /// A model built into the `robot` crate.
    Builtin(BuiltinRobot),
    /// A URDF file, already resolved against the scenario file's folder.
    Urdf(&'a Path),
}

/// A point mass fixed to a link of the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ballast {
    /// The link it is fixed to. Required; checked against the model when the
    /// robot is built.
    pub link: String,
    /// Its position in the link's frame, m. Default [0, 0, 0]; each
    /// component in [−2, 2].
    #[serde(default)]
    pub offset_m: [f64; 3],
    /// Its mass, kg. Required; allowed range (0, 50].
    pub mass_kg: f64,
}

/// `[robot]`: the robot model and its modifications.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// A built-in model. Exactly one of `builtin` and `urdf`; with neither,
    /// `builtin = "magnecko"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub builtin: Option<BuiltinRobot>,
    /// A URDF file. Relative paths are relative to the scenario file's folder
    /// (to the current folder when given with `--set`); after loading it is
    /// absolute. The file must exist.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub urdf: Option<PathBuf>,
    /// Links taken off the robot, with everything below them (the paper's
    /// rig runs remove the 0.8 kg `battery`). Default none. The base cannot
    /// be removed, nor a link that carries ballast or the rope.
    pub remove_links: Vec<String>,
    /// Point masses added to links. Default none.
    pub ballast: Vec<Ballast>,
    /// Mass added at the base's centre of mass in mode `ideal` only, kg: the
    /// paper trained its lunar policy with +1.9 kg so that the simulated
    /// robot weighed what it weighed on the rig. Ignored in mode `rig`.
    /// Default 0; allowed range [0, 50].
    pub sim_added_mass_kg: f64,
    /// Height of the base origin above the floor at t = 0, m. Default: the
    /// built-in model's nominal standing height; for a URDF, the height that
    /// puts the lowest collision point 1 mm above the floor at the initial
    /// joint positions. Allowed range (0, 2].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_base_height_m: Option<f64>,
    /// Joint positions at t = 0, rad (m for prismatic joints), by joint name
    /// or regular expression (matched in full, as Isaac Lab's
    /// `init_state.joint_pos`); joints no key matches keep the model's
    /// default (a URDF's: 0 clamped into the limits). They are also the
    /// `hold` pose and the policy's default joint positions. Default: none.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub initial_joint_pos_rad: BTreeMap<String, f64>,
    /// The feet: link names (or regular expressions over the link names),
    /// whose floor contacts the gait metrics and contact outputs report.
    /// Default: the leaf links whose lowest point at the initial pose lies
    /// within 2 cm of the lowest one (so a humanoid's hands are not feet);
    /// `run` and `check` print which.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feet: Option<Vec<String>>,
    /// The link the rig's rope is tied to. Default: the model's root link
    /// (`base` for the built-in robot).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attachment_link: Option<String>,
    /// The rope's tie point in the attachment link's frame, m. Default
    /// [0, 0, 0]; each component in [−2, 2]. The paper moved it to the new
    /// centre of mass after removing the battery.
    pub attachment_offset_m: [f64; 3],
    /// `[[robot.actuators]]`: the robot profile's actuator groups, matched
    /// by joint-name regular expressions (Isaac Lab's `joint_names_expr`):
    /// gains, limits, armature, friction and motor per group
    /// ([`super::actuators`], docs/robot-models.md). Default: none, so a
    /// URDF robot keeps what its file gives (zero where it gives nothing)
    /// and the built-in robot its own profile
    /// (`assets/profiles/magnecko.toml`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub actuators: Vec<super::actuators::ActuatorGroup>,
    /// `[robot.contact]`: the feet's friction on the floor and the reduced
    /// engine's contact and joint-limit solver settings, the robot crate's
    /// `ContactParams` as it is. Every field defaults to the robot crate's
    /// default; each range is `ContactParams`'s constant for it.
    pub contact: robot::ContactParams,
}

/// Name of the base link in every model, the default attachment link.
pub const BASE_LINK: &str = "base";

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            builtin: None,
            urdf: None,
            remove_links: Vec::new(),
            ballast: Vec::new(),
            sim_added_mass_kg: 0.0,
            initial_base_height_m: None,
            initial_joint_pos_rad: BTreeMap::new(),
            feet: None,
            attachment_link: None,
            attachment_offset_m: [0.0; 3],
            actuators: Vec::new(),
            contact: robot::ContactParams::default(),
        }
    }
}

impl RobotParams {
    /// The model to build: the URDF if one is given, else the built-in one
    /// (Magnecko when neither is named).
    pub fn model(&self) -> RobotModel<'_> {
        match (&self.urdf, self.builtin) {
            (Some(path), _) => RobotModel::Urdf(path),
            (None, Some(builtin)) => RobotModel::Builtin(builtin),
            (None, None) => RobotModel::Builtin(BuiltinRobot::Magnecko),
        }
    }

    /// Total mass the modifications add, kg: ballast plus, in mode `ideal`,
    /// the simulation-side added mass (removed links not counted: their mass
    /// is the model's).
    pub fn added_mass_kg(&self, ideal: bool) -> f64 {
        let ballast: f64 = self.ballast.iter().map(|b| b.mass_kg).sum();
        ballast + if ideal { self.sim_added_mass_kg } else { 0.0 }
    }

    /// Fill in what the defaults leave open: the built-in model when none is
    /// named, and a relative URDF path joined to `base_dir`.
    pub(crate) fn resolve(&mut self, base_dir: &Path) {
        if self.builtin.is_none() && self.urdf.is_none() {
            self.builtin = Some(BuiltinRobot::Magnecko);
        }
        if let Some(urdf) = &self.urdf {
            let joined = base_dir.join(urdf);
            self.urdf = Some(std::path::absolute(&joined).unwrap_or(joined));
        }
    }

    /// The attachment link as written, or the built-in model's root `base`
    /// (`None` for a URDF without one: its root link, known once loaded).
    pub fn attachment_link_name(&self) -> Option<&str> {
        match (&self.attachment_link, self.model()) {
            (Some(name), _) => Some(name),
            (None, RobotModel::Builtin(_)) => Some(BASE_LINK),
            (None, RobotModel::Urdf(_)) => None,
        }
    }

    pub(crate) fn check(&self, c: &mut Checker) {
        if self.builtin.is_some() && self.urdf.is_some() {
            c.push(
                "robot",
                "both `builtin` and `urdf` are set; expected exactly one of them",
            );
        }
        if let Some(urdf) = &self.urdf
            && !urdf.is_file()
        {
            c.push("robot.urdf", format!("no URDF file at {}", urdf.display()));
        }
        // Sets, so that long lists are checked in linear time.
        let mut seen = std::collections::HashSet::new();
        let removed: std::collections::HashSet<&str> =
            self.remove_links.iter().map(String::as_str).collect();
        for (i, link) in self.remove_links.iter().enumerate() {
            let field = format!("robot.remove_links[{i}]");
            c.non_blank(&field, link);
            if link == BASE_LINK && matches!(self.model(), RobotModel::Builtin(_)) {
                c.push(&field, "the base link cannot be removed");
            }
            if !seen.insert(link.as_str()) {
                c.push(&field, format!("link `{link}` is listed twice"));
            }
            if Some(link.as_str()) == self.attachment_link_name() {
                c.push(
                    &field,
                    format!("link `{link}` carries the rope (`robot.attachment_link`)"),
                );
            }
        }
        for (i, ballast) in self.ballast.iter().enumerate() {
            let field = format!("robot.ballast[{i}]");
            c.non_blank(&format!("{field}.link"), &ballast.link);
            if removed.contains(ballast.link.as_str()) {
                c.push(
                    format!("{field}.link"),
                    format!("link `{}` is removed by `robot.remove_links`", ballast.link),
                );
            }
            check_offset(c, &format!("{field}.offset_m"), ballast.offset_m);
            c.open_closed(
                &format!("{field}.mass_kg"),
                ballast.mass_kg,
                0.0,
                MAX_ADDED_MASS_KG,
                "kg",
            );
        }
        c.closed(
            "robot.sim_added_mass_kg",
            self.sim_added_mass_kg,
            0.0,
            MAX_ADDED_MASS_KG,
            "kg",
        );
        if let Some(height) = self.initial_base_height_m {
            c.open_closed(
                "robot.initial_base_height_m",
                height,
                0.0,
                MAX_INITIAL_BASE_HEIGHT_M,
                "m",
            );
        }
        if let Some(link) = &self.attachment_link {
            c.non_blank("robot.attachment_link", link);
        }
        for (key, value) in &self.initial_joint_pos_rad {
            let field = format!("robot.initial_joint_pos_rad.{key}");
            c.non_blank(&field, key);
            if !value.is_finite() {
                c.push(&field, format!("value {value} is not a finite angle"));
            }
        }
        if let Some(feet) = &self.feet {
            if feet.is_empty() {
                c.push(
                    "robot.feet",
                    "an empty list; leave the field out to find the feet automatically",
                );
            }
            for (i, f) in feet.iter().enumerate() {
                c.non_blank(&format!("robot.feet[{i}]"), f);
            }
        }
        check_offset(c, "robot.attachment_offset_m", self.attachment_offset_m);
        super::actuators::check(&self.actuators, c);
        for (name, value, range) in self.contact.ranges() {
            c.range(&format!("robot.{name}"), value, &range);
        }
    }
}

fn check_offset(c: &mut Checker, field: &str, offset_m: [f64; 3]) {
    for (i, component) in offset_m.into_iter().enumerate() {
        c.closed(
            &format!("{field}[{i}]"),
            component,
            -MAX_LINK_OFFSET_M,
            MAX_LINK_OFFSET_M,
            "m",
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_model_is_magnecko() {
        let mut robot = RobotParams::default();
        assert_eq!(robot.model(), RobotModel::Builtin(BuiltinRobot::Magnecko));
        robot.resolve(Path::new("."));
        assert_eq!(robot.builtin, Some(BuiltinRobot::Magnecko));
    }

    #[test]
    fn added_mass_counts_sim_mass_only_when_ideal() {
        let robot = RobotParams {
            ballast: vec![Ballast {
                link: "base".into(),
                offset_m: [0.0; 3],
                mass_kg: 0.5,
            }],
            sim_added_mass_kg: 1.9,
            ..Default::default()
        };
        assert!((robot.added_mass_kg(true) - 2.4).abs() < 1e-12);
        assert!((robot.added_mass_kg(false) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn removed_links_cannot_carry_ballast_or_the_rope() {
        let robot = RobotParams {
            remove_links: vec!["battery".into(), "base".into(), "battery".into()],
            ballast: vec![Ballast {
                link: "battery".into(),
                offset_m: [0.0, 0.0, 3.0],
                mass_kg: 0.0,
            }],
            ..Default::default()
        };
        let mut c = Checker::default();
        robot.check(&mut c);
        let fields: Vec<&str> = c.violations.iter().map(|v| v.field.as_str()).collect();
        assert_eq!(
            fields,
            [
                "robot.remove_links[1]", // base
                "robot.remove_links[1]", // carries the rope
                "robot.remove_links[2]", // twice
                "robot.ballast[0].link",
                "robot.ballast[0].offset_m[2]",
                "robot.ballast[0].mass_kg",
            ]
        );
    }

    #[test]
    fn contact_fields_are_checked_against_the_robot_crates_ranges() {
        let robot = RobotParams {
            contact: robot::ContactParams {
                erp: 0.0,
                max_iterations: 0,
                friction: 0.3,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut c = Checker::default();
        robot.check(&mut c);
        let got: Vec<(&str, &str)> = c
            .violations
            .iter()
            .map(|v| (v.field.as_str(), v.message.as_str()))
            .collect();
        assert_eq!(
            got,
            [
                (
                    "robot.contact.erp",
                    "value 0 is out of range; allowed range (0, 1]"
                ),
                (
                    "robot.contact.max_iterations",
                    "value 0 is out of range; allowed range [1, 1000]"
                ),
            ]
        );
    }
}
