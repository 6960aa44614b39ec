//! The robot model as a scenario makes it: the built-in robot or the URDF
//! (with its repairs), links removed, ballast, the simulation's added mass,
//! the rope hardware at the attachment, the initial joint positions and the
//! feet. Both the load-time checks ([`super::Scenario::validate`], so that
//! `check` refuses what `run` would) and the simulation's build
//! (`crate::sim::build`) use it; it depends on the scenario and the robot
//! crate only.

use nalgebra::{Point3, Vector3};
use robot::magnecko;
use robot::model::RobotModel;

use super::actuators::ActuatorGroup;
use super::{BuiltinRobot, Environment, RobotModel as ScenarioRobot, Scenario};

/// A scenario field whose robot model cannot be built, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct ModelBuildError {
    /// Dotted field, e.g. `robot.feet[0]`.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

fn build_error(field: impl Into<String>, message: impl Into<String>) -> ModelBuildError {
    ModelBuildError {
        field: field.into(),
        message: message.into(),
    }
}

/// The robot model as the scenario modifies it (before merging fixed
/// joints), and whether it is the built-in Magnecko.
pub fn robot_model(scenario: &Scenario) -> Result<(RobotModel, bool), ModelBuildError> {
    robot_model_with_notes(scenario).map(|(model, builtin, _)| (model, builtin))
}

/// [`robot_model`] and what loading it did: the URDF's repairs (one line
/// counting them by kind) and the feet, when found automatically.
pub fn robot_model_with_notes(
    scenario: &Scenario,
) -> Result<(RobotModel, bool, Vec<String>), ModelBuildError> {
    let mut notes = Vec::new();
    let (mut model, builtin) = match scenario.robot.model() {
        ScenarioRobot::Builtin(BuiltinRobot::Magnecko) => (magnecko::model(), true),
        ScenarioRobot::Urdf(path) => {
            let loaded = robot::urdf::load_urdf_file(path)
                .map_err(|e| build_error("robot.urdf", format!("{}: {e}", path.display())))?;
            if !loaded.warnings.is_empty() {
                let lines: Vec<String> = loaded.warnings.iter().map(ToString::to_string).collect();
                notes.push(format!(
                    "URDF {}: {} (`offload-twin robot FILE` lists them)",
                    path.file_name()
                        .map(|f| f.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    robot::urdf::repair_summary(&lines)
                ));
            }
            (loaded.model, false)
        }
    };
    if scenario.robot.actuators.is_empty() && builtin {
        apply_profile(&magnecko_profile(), &mut model)?;
    } else {
        apply_profile(&scenario.robot.actuators, &mut model)?;
    }
    for (i, name) in scenario.robot.remove_links.iter().enumerate() {
        model
            .remove_link(name)
            .map_err(|e| build_error(format!("robot.remove_links[{i}]"), e.to_string()))?;
    }
    for (i, ballast) in scenario.robot.ballast.iter().enumerate() {
        model
            .add_point_mass(
                &ballast.link,
                Vector3::from(ballast.offset_m),
                ballast.mass_kg,
            )
            .map_err(|e| build_error(format!("robot.ballast[{i}]"), e.to_string()))?;
    }
    let base_name = model.links[0].name.clone();
    match scenario.environment {
        Environment::Ideal { .. } if scenario.robot.sim_added_mass_kg > 0.0 => {
            let com = model.links[0].com_in_link_m;
            model
                .add_point_mass(&base_name, com, scenario.robot.sim_added_mass_kg)
                .map_err(|e| build_error("robot.sim_added_mass_kg", e.to_string()))?;
        }
        Environment::Rig { .. } => {
            let hardware_kg = scenario.rig.attachment_mass_kg();
            if hardware_kg > 0.0 {
                let (link, offset) = attachment_in_model(&model, scenario)?;
                let name = model.links[link].name.clone();
                model
                    .add_point_mass(&name, offset, hardware_kg)
                    .map_err(|e| build_error("rig.rope.attachment_mass_kg", e.to_string()))?;
            }
        }
        _ => {}
    }
    apply_initial_joint_pos(&mut model, &scenario.robot.initial_joint_pos_rad)?;
    apply_feet(&mut model, scenario.robot.feet.as_deref())?;
    if scenario.robot.feet.is_none() && !builtin {
        notes.push(format!(
            "feet: {} (the lowest leaf links at the initial pose; set robot.feet to choose)",
            model.feet.join(", ")
        ));
    }
    Ok((model, builtin, notes))
}

/// The built-in Magnecko's own profile, in the scenario's
/// `[[robot.actuators]]` format (`assets/profiles/magnecko.toml`).
pub fn magnecko_profile() -> Vec<ActuatorGroup> {
    #[derive(serde::Deserialize)]
    struct Fragment {
        robot: Robot,
    }
    #[derive(serde::Deserialize)]
    struct Robot {
        actuators: Vec<ActuatorGroup>,
    }
    let text = include_str!("../../assets/profiles/magnecko.toml");
    match toml::from_str::<Fragment>(text) {
        Ok(f) => f.robot.actuators,
        // a constant file of this crate: a failure is a programming error
        // that the profile's own test catches
        Err(e) => unreachable!("assets/profiles/magnecko.toml is malformed: {e}"),
    }
}

fn apply_profile(groups: &[ActuatorGroup], model: &mut RobotModel) -> Result<(), ModelBuildError> {
    super::actuators::apply(groups, model).map_err(|e| build_error(e.field, e.message))?;
    super::actuators::power_motors(model).map_err(|e| build_error(e.field, e.message))?;
    Ok(())
}

/// `robot.initial_joint_pos_rad` into the model's default joint positions
/// (the state at t = 0, the hold pose, the policy's defaults).
fn apply_initial_joint_pos(
    model: &mut RobotModel,
    table: &std::collections::BTreeMap<String, f64>,
) -> Result<(), ModelBuildError> {
    if table.is_empty() {
        return Ok(());
    }
    let names: Vec<String> = model.actuated_joints().map(|j| j.name.clone()).collect();
    let values =
        robot::control::joint_map::resolve_by_name(table, &names, "robot.initial_joint_pos_rad")
            .map_err(|e| build_error("robot.initial_joint_pos_rad", e.to_string()))?;
    let limits: Vec<_> = model.actuated_joints().map(|j| j.limits).collect();
    for (j, v) in values.into_iter().enumerate() {
        let Some(v) = v else { continue };
        if let (Some(lo), Some(hi)) = (limits[j].lower, limits[j].upper)
            && !(lo - 1e-9..=hi + 1e-9).contains(&v)
        {
            return Err(build_error(
                "robot.initial_joint_pos_rad",
                format!(
                    "joint `{}`: {v} rad is outside its range [{lo}, {hi}] rad",
                    names[j]
                ),
            ));
        }
        model.default_q[j] = v;
    }
    Ok(())
}

/// `robot.feet` (names or regular expressions over link and frame names), or
/// the default: the lowest leaf links at the initial pose.
fn apply_feet(model: &mut RobotModel, feet: Option<&[String]>) -> Result<(), ModelBuildError> {
    let names: Vec<String> = match feet {
        Some(entries) => {
            let candidates: Vec<String> = model
                .links
                .iter()
                .map(|l| l.name.clone())
                .chain(model.frames.iter().map(|f| f.name.clone()))
                .collect();
            let mut out = Vec::new();
            for (i, entry) in entries.iter().enumerate() {
                let field = format!("robot.feet[{i}]");
                let matched: Vec<String> = if candidates.contains(entry) {
                    vec![entry.clone()]
                } else {
                    let re = regex::Regex::new(&format!("^(?:{entry})$")).map_err(|e| {
                        build_error(
                            &field,
                            format!(
                                "`{entry}` is neither a link name nor a regular expression: {e}"
                            ),
                        )
                    })?;
                    candidates
                        .iter()
                        .filter(|c| re.is_match(c))
                        .cloned()
                        .collect()
                };
                if matched.is_empty() {
                    return Err(build_error(
                        field,
                        format!(
                            "`{entry}` names no link of the robot (links: {})",
                            model
                                .links
                                .iter()
                                .map(|l| l.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
                out.extend(matched);
            }
            out
        }
        None => {
            let merged = model.merged();
            if merged.links.len() < 2 {
                // a single body (a hanging box): nothing to walk on, no feet
                Vec::new()
            } else {
                let (feet, _) = default_feet(&merged, &model.default_q)
                    .map_err(|m| build_error("robot.feet", m))?;
                feet.into_iter()
                    .map(|l| merged.links[l].name.clone())
                    .collect()
            }
        }
    };
    model
        .set_feet(&names)
        .map_err(|e| build_error("robot.feet", e.to_string()))
}

/// The attachment link (index in `model`) and the tie point in its frame.
/// The link may also be a named frame (e.g. a link merged into its parent).
pub fn attachment_in_model(
    model: &RobotModel,
    scenario: &Scenario,
) -> Result<(usize, Vector3<f64>), ModelBuildError> {
    let name = scenario
        .robot
        .attachment_link
        .as_deref()
        .unwrap_or(&model.links[0].name);
    let offset = Vector3::from(scenario.robot.attachment_offset_m);
    if let Some(link) = model.link_index(name) {
        return Ok((link, offset));
    }
    if let Some(frame) = model.frame(name) {
        let p = frame.link_from_frame * Point3::from(offset);
        return Ok((frame.link, p.coords));
    }
    let links: Vec<&str> = model.links.iter().map(|l| l.name.as_str()).collect();
    Err(build_error(
        "robot.attachment_link",
        format!(
            "`{name}` is neither a link nor a frame of the robot (links: {})",
            links.join(", ")
        ),
    ))
}

/// Height above the floor of a link's lowest collision point (any shape), m.
pub fn lowest_point_z(
    model: &RobotModel,
    poses: &[nalgebra::Isometry3<f64>],
    link: usize,
) -> Option<f64> {
    use robot::model::Geometry;
    let mut lowest: Option<f64> = None;
    for shape in &model.links[link].collisions {
        let w = poses[link] * shape.link_from_shape;
        let c = w.translation.vector;
        let z = match shape.geometry {
            Geometry::Sphere { radius_m } => c.z - radius_m,
            Geometry::Box { size_m } => {
                let r = w.rotation.to_rotation_matrix();
                let m = r.matrix();
                c.z - 0.5 * (0..3).map(|k| m[(2, k)].abs() * size_m[k]).sum::<f64>()
            }
            Geometry::Cylinder { radius_m, length_m } => {
                let axis = w.rotation * nalgebra::Vector3::z();
                let radial = (1.0 - axis.z * axis.z).max(0.0).sqrt();
                c.z - 0.5 * length_m * axis.z.abs() - radius_m * radial
            }
        };
        lowest = Some(lowest.map_or(z, |l: f64| l.min(z)));
    }
    lowest
}

/// Leaf links whose lowest point is within this of the robot's lowest leaf point at the initial pose, m.
pub const FOOT_HEIGHT_TOLERANCE_M: f64 = 0.02;

/// The default feet of a (merged) model at joint positions `q`: the leaf
/// links with collision shapes whose lowest point lies within
/// [`FOOT_HEIGHT_TOLERANCE_M`] of the lowest such point (a humanoid's hands
/// hang higher than its feet); and the base height that puts that lowest
/// point on the floor.
pub fn default_feet(merged: &RobotModel, q: &[f64]) -> Result<(Vec<usize>, f64), String> {
    let poses = merged.link_poses(q).map_err(|e| e.to_string())?;
    let leaves: Vec<usize> = (1..merged.links.len())
        .filter(|&l| !merged.joints.iter().any(|j| j.parent == l))
        .collect();
    let lows: Vec<(usize, f64)> = leaves
        .iter()
        .filter_map(|&l| lowest_point_z(merged, &poses, l).map(|z| (l, z)))
        .collect();
    let Some(min) = lows.iter().map(|(_, z)| *z).reduce(f64::min) else {
        return Err("no leaf link has a collision shape to stand on".into());
    };
    let all_min = (0..merged.links.len())
        .filter_map(|l| lowest_point_z(merged, &poses, l))
        .fold(min, f64::min);
    let feet = lows
        .iter()
        .filter(|(_, z)| *z <= min + FOOT_HEIGHT_TOLERANCE_M)
        .map(|(l, _)| *l)
        .collect();
    Ok((feet, -all_min))
}
