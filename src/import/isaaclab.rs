//! Isaac Lab exports, read into one intermediate [`IsaacLabExport`].
//!
//! Two layouts are read (docs/policies.md, "Importing an Isaac Lab export",
//! says how each order below was checked against the format's own code):
//!
//! - **`params/env.yaml`**, Isaac Lab's dump of the task config: the policy
//!   observation group (`observations.policy`) term by term in file order, with
//!   `scale`, `clip`, `history_length` (the group's `history_length`, when set,
//!   overrides the terms'); the joint-position action term (`scale`, `offset`,
//!   `use_default_offset`, `clip`, `joint_names`); the actuator groups of
//!   `scene.robot.actuators` (`joint_names_expr`, stiffness, damping, armature,
//!   friction, effort limit); `scene.robot.init_state` (joint positions by
//!   regular expression, base height); `sim.dt`, `decimation`, `sim.gravity`.
//! - **`params/deploy.yaml`**, unitree_rl_lab's `export_deploy_cfg`:
//!   `joint_ids_map` (the SDK motor index of each policy joint), `stiffness` and
//!   `damping` **in SDK order**, `default_joint_pos` and the action `scale`,
//!   `offset` and `clip` **in policy order**, the observation terms with per
//!   value `scale`, `clip`, `history_length`, and `step_dt`.

use std::path::{Path, PathBuf};

use robot::control::observation::ObsTerm;
use yaml_rust2::Yaml;

use super::ImportError;
use super::yaml::{Doc, as_f64, as_f64_list, as_str_list, entries, show};

/// Which file the export was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// Isaac Lab's `params/env.yaml`.
    EnvYaml,
    /// unitree_rl_lab's `params/deploy.yaml`.
    DeployYaml,
}

impl ExportFormat {
    /// The file's usual name.
    pub fn file_name(self) -> &'static str {
        match self {
            ExportFormat::EnvYaml => "env.yaml",
            ExportFormat::DeployYaml => "deploy.yaml",
        }
    }
}

/// Per-joint values as the export gives them.
#[derive(Debug, Clone, PartialEq)]
pub enum JointValues {
    /// One value for every joint.
    Scalar(f64),
    /// One value per policy joint, in policy order.
    Policy(Vec<f64>),
    /// One value per motor, in SDK order (deploy.yaml's gains).
    Sdk(Vec<f64>),
    /// Regular expression (full match, as Isaac Lab's `resolve_matching_names`) → value, in file order.
    Table(Vec<(String, f64)>),
}

/// One observation term of the policy group.
#[derive(Debug, Clone, PartialEq)]
pub struct ObsTermImport {
    /// The term's key in the file (`joint_pos`, `velocity_commands`).
    pub key: String,
    /// The Isaac Lab function it names (`joint_pos_rel`), or the key in deploy.yaml.
    pub function: String,
    /// The twin's term.
    pub term: ObsTerm,
    /// Scale: `None` for 1, one value for all, or one per value of a step.
    pub scale: Option<Vec<f64>>,
    /// Clip `[min, max]` before the scale.
    pub clip: Option<[f64; 2]>,
    /// Steps of history, oldest first (0 and 1: the current value).
    pub history_length: usize,
}

/// One actuator group of `scene.robot.actuators` (env.yaml).
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorGroup {
    /// The group's key (`legs`).
    pub name: String,
    /// Its `class_type` (`isaaclab.actuators.actuator_pd:ImplicitActuator`).
    pub class_type: String,
    /// `joint_names_expr`: regular expressions of the joints it drives.
    pub joint_names_expr: Vec<String>,
    /// Stiffness, N·m/rad (`None`: the USD's own, unknown here).
    pub stiffness: Option<JointValues>,
    /// Damping, N·m·s/rad.
    pub damping: Option<JointValues>,
    /// Armature, kg·m².
    pub armature: Option<JointValues>,
    /// Joint friction (PhysX's unitless coefficient), as given.
    pub friction: Option<JointValues>,
    /// Effort limit in simulation, N·m (`effort_limit_sim`, else `effort_limit`).
    pub effort_limit: Option<JointValues>,
}

impl ActuatorGroup {
    /// Whether Isaac Lab solves this group's PD inside the physics step.
    pub fn is_implicit(&self) -> bool {
        self.class_type.ends_with(":ImplicitActuator")
            || self.class_type.ends_with("ImplicitActuator")
    }
}

/// The commanded ranges the policy was trained on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandRanges {
    /// Forward velocity, m/s.
    pub lin_vel_x_mps: [f64; 2],
    /// Leftward velocity, m/s.
    pub lin_vel_y_mps: [f64; 2],
    /// Yaw rate, rad/s.
    pub ang_vel_z_radps: [f64; 2],
}

/// Everything the importer reads from an export, before it meets the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct IsaacLabExport {
    /// Which layout.
    pub format: ExportFormat,
    /// The file read.
    pub path: PathBuf,
    /// The policy observation, terms in order.
    pub observation: Vec<ObsTermImport>,
    /// Action scale σ_a.
    pub action_scale: JointValues,
    /// Action offset; `None`: the default joint positions (`use_default_offset`).
    pub action_offset: Option<JointValues>,
    /// Clip of the processed action (the joint target), `[min, max]` per policy joint.
    pub action_clip: Option<Vec<[f64; 2]>>,
    /// The action term's `joint_names` (regular expressions).
    pub action_joint_names: Vec<String>,
    /// The action term's `preserve_order`.
    pub action_preserve_order: bool,
    /// Default joint positions: deploy.yaml's list (policy order) or init_state's table.
    pub default_joint_pos: Option<JointValues>,
    /// deploy.yaml's `joint_ids_map`: SDK index of each policy joint.
    pub joint_ids_map: Option<Vec<usize>>,
    /// deploy.yaml's stiffness (SDK order).
    pub stiffness: Option<JointValues>,
    /// deploy.yaml's damping (SDK order).
    pub damping: Option<JointValues>,
    /// env.yaml's actuator groups, in file order.
    pub actuators: Vec<ActuatorGroup>,
    /// env.yaml's `init_state.pos` z, m.
    pub init_base_height_m: Option<f64>,
    /// Policy period, s (`step_dt`, or `sim.dt × decimation`).
    pub step_dt_s: f64,
    /// Training physics step, s (env.yaml only).
    pub sim_dt_s: Option<f64>,
    /// Training decimation (env.yaml only).
    pub decimation: Option<u32>,
    /// Training gravity vector, m/s² (env.yaml only).
    pub gravity_mps2: Option<[f64; 3]>,
    /// The command ranges.
    pub command_ranges: Option<CommandRanges>,
    /// unitree's `joint_sdk_names` (env.yaml of unitree_rl_lab tasks).
    pub joint_sdk_names: Option<Vec<String>>,
}

/// Which layout a file has: by name, else by content.
pub fn detect_format(path: &Path, doc: &Doc) -> ExportFormat {
    match path.file_name().and_then(|n| n.to_str()) {
        Some("deploy.yaml") => ExportFormat::DeployYaml,
        Some("env.yaml") => ExportFormat::EnvYaml,
        _ if doc.get("joint_ids_map").is_some() => ExportFormat::DeployYaml,
        _ => ExportFormat::EnvYaml,
    }
}

/// Read an export (either layout, detected from the name or the content).
pub fn read_export(path: &Path) -> Result<IsaacLabExport, ImportError> {
    let doc = Doc::load(path)?;
    match detect_format(path, &doc) {
        ExportFormat::DeployYaml => read_deploy(&doc),
        ExportFormat::EnvYaml => read_env(&doc),
    }
}

/// The twin's term for an Isaac Lab observation function.
fn term_of(function: &str) -> Option<ObsTerm> {
    Some(match function {
        "base_lin_vel" => ObsTerm::BaseLinVel,
        "base_ang_vel" => ObsTerm::BaseAngVel,
        "projected_gravity" => ObsTerm::ProjectedGravity,
        "velocity_commands" | "generated_commands" => ObsTerm::VelocityCommand,
        "joint_pos_rel" => ObsTerm::JointPosRel,
        "joint_pos" => ObsTerm::JointPosAbs,
        // joint_vel_rel is q̇ − q̇_default with a default velocity of zero
        "joint_vel_rel" | "joint_vel" => ObsTerm::JointVel,
        "last_action" => ObsTerm::LastAction,
        _ => return None,
    })
}

const SUPPORTED_TERMS: &str = "base_lin_vel, base_ang_vel, projected_gravity, velocity_commands \
     (generated_commands of a velocity command), joint_pos_rel, joint_pos, joint_vel_rel, joint_vel, last_action";

fn clip_pair(doc: &Doc, field: &str, y: &Yaml) -> Result<[f64; 2], ImportError> {
    match as_f64_list(y).as_deref() {
        Some([lo, hi]) if lo <= hi => Ok([*lo, *hi]),
        _ => Err(doc.error(
            field,
            format!("expected [min, max] with min ≤ max, found {}", show(y)),
        )),
    }
}

/// A per-joint value that env.yaml may give as a number or a regex table.
/// An observation term's `scale` (numbers or one number), `clip` and
/// `history_length` (whole, in [0, 1000]; `default_history` when absent), the
/// same keys in both formats.
#[allow(clippy::type_complexity)]
fn term_processing(
    doc: &Doc,
    field: &str,
    node: &Yaml,
    default_history: usize,
) -> Result<(Option<Vec<f64>>, Option<[f64; 2]>, usize), ImportError> {
    let scale = match super::yaml::get(node, "scale") {
        None => None,
        Some(y) => Some(
            as_f64_list(y)
                .or_else(|| as_f64(y).map(|v| vec![v]))
                .ok_or_else(|| {
                    doc.error(
                        &format!("{field}.scale"),
                        format!("expected numbers, found {}", show(y)),
                    )
                })?,
        ),
    };
    let clip = match super::yaml::get(node, "clip") {
        None => None,
        Some(y) => Some(clip_pair(doc, &format!("{field}.clip"), y)?),
    };
    let history = match super::yaml::get(node, "history_length") {
        None => default_history,
        Some(y) => as_f64(y)
            .filter(|h| h.fract() == 0.0 && *h >= 0.0 && *h <= 1000.0)
            .ok_or_else(|| {
                doc.error(
                    &format!("{field}.history_length"),
                    format!("expected a whole number in [0, 1000], found {}", show(y)),
                )
            })? as usize,
    };
    Ok((scale, clip, history))
}

fn joint_values(doc: &Doc, field: &str, y: &Yaml) -> Result<JointValues, ImportError> {
    if let Some(v) = as_f64(y) {
        return Ok(JointValues::Scalar(v));
    }
    if y.as_hash().is_some() {
        let mut table = Vec::new();
        for (k, v) in entries(y) {
            let value = as_f64(v).ok_or_else(|| {
                doc.error(
                    &format!("{field}.{k}"),
                    format!("expected a number, found {}", show(v)),
                )
            })?;
            table.push((k, value));
        }
        return Ok(JointValues::Table(table));
    }
    if let Some(list) = as_f64_list(y) {
        return Ok(JointValues::Policy(list));
    }
    Err(doc.error(
        field,
        format!(
            "expected a number or a table of joint regular expressions, found {}",
            show(y)
        ),
    ))
}

/// unitree_rl_lab's `deploy.yaml`.
pub fn read_deploy(doc: &Doc) -> Result<IsaacLabExport, ImportError> {
    let map = doc
        .f64_list("joint_ids_map")?
        .ok_or_else(|| doc.error("joint_ids_map", "missing"))?;
    let n = map.len();
    let mut joint_ids_map = Vec::with_capacity(n);
    for (i, v) in map.iter().enumerate() {
        if v.fract() != 0.0 || *v < 0.0 || *v >= n as f64 {
            return Err(doc.error(
                "joint_ids_map",
                format!("entry {i} = {v} is not a motor index in [0, {n})"),
            ));
        }
        joint_ids_map.push(*v as usize);
    }
    let mut seen = vec![false; n];
    for &s in &joint_ids_map {
        if std::mem::replace(&mut seen[s], true) {
            return Err(doc.error(
                "joint_ids_map",
                format!(
                    "motor index {s} appears twice; the map must name each of the {n} motors once"
                ),
            ));
        }
    }
    let step_dt_s = doc
        .f64("step_dt")?
        .ok_or_else(|| doc.error("step_dt", "missing"))?;
    if !(step_dt_s > 0.0 && step_dt_s <= 1.0) {
        return Err(doc.error(
            "step_dt",
            format!("value {step_dt_s} is out of range; allowed (0, 1] s"),
        ));
    }
    let list_n = |field: &str| -> Result<Vec<f64>, ImportError> {
        let v = doc
            .f64_list(field)?
            .ok_or_else(|| doc.error(field, "missing"))?;
        if v.len() != n {
            return Err(doc.error(
                field,
                format!("has {} values; joint_ids_map has {n} joints", v.len()),
            ));
        }
        Ok(v)
    };
    let stiffness = list_n("stiffness")?;
    let damping = list_n("damping")?;
    let default_pos = list_n("default_joint_pos")?;

    let actions = doc.require("actions")?;
    let terms = entries(actions);
    let Some((action_name, _)) = terms.first() else {
        return Err(doc.error("actions", "no action term"));
    };
    if terms.len() != 1 || action_name != "JointPositionAction" {
        return Err(doc.error(
            "actions",
            format!(
                "terms {:?}: only one `JointPositionAction` is supported",
                terms.iter().map(|(k, _)| k.as_str()).collect::<Vec<_>>()
            ),
        ));
    }
    let a = "actions.JointPositionAction";
    let scale = list_n(&format!("{a}.scale"))?;
    let offset = list_n(&format!("{a}.offset"))?;
    let action_clip = match doc.get(&format!("{a}.clip")) {
        None => None,
        Some(y) => {
            let rows = y.as_vec().filter(|r| r.len() == n).ok_or_else(|| {
                doc.error(
                    &format!("{a}.clip"),
                    format!("expected {n} pairs [min, max], found {}", show(y)),
                )
            })?;
            Some(
                rows.iter()
                    .map(|r| clip_pair(doc, &format!("{a}.clip"), r))
                    .collect::<Result<Vec<_>, _>>()?,
            )
        }
    };
    let action_joint_names = doc
        .get(&format!("{a}.joint_names"))
        .and_then(as_str_list)
        .unwrap_or_else(|| vec![".*".to_owned()]);

    let mut observation = Vec::new();
    for (key, node) in entries(doc.require("observations")?) {
        let field = format!("observations.{key}");
        let term = term_of(&key).ok_or_else(|| {
            doc.error(
                &field,
                format!("observation term `{key}` is not supported (supported: {SUPPORTED_TERMS})"),
            )
        })?;
        let (scale, clip, history) = term_processing(doc, &field, node, 1)?;
        observation.push(ObsTermImport {
            function: key.clone(),
            key,
            term,
            scale,
            clip,
            history_length: history,
        });
    }
    if observation.is_empty() {
        return Err(doc.error("observations", "no observation term"));
    }
    let command_ranges = read_ranges(doc, "commands.base_velocity.ranges")?;
    Ok(IsaacLabExport {
        format: ExportFormat::DeployYaml,
        path: doc.path().to_path_buf(),
        observation,
        action_scale: JointValues::Policy(scale),
        action_offset: Some(JointValues::Policy(offset)),
        action_clip,
        action_joint_names,
        action_preserve_order: false,
        default_joint_pos: Some(JointValues::Policy(default_pos)),
        joint_ids_map: Some(joint_ids_map),
        stiffness: Some(JointValues::Sdk(stiffness)),
        damping: Some(JointValues::Sdk(damping)),
        actuators: Vec::new(),
        init_base_height_m: None,
        step_dt_s,
        sim_dt_s: None,
        decimation: None,
        gravity_mps2: None,
        command_ranges,
        joint_sdk_names: None,
    })
}

fn read_ranges(doc: &Doc, field: &str) -> Result<Option<CommandRanges>, ImportError> {
    let Some(node) = doc.get(field) else {
        return Ok(None);
    };
    let pair = |key: &str| -> Result<[f64; 2], ImportError> {
        match super::yaml::get(node, key) {
            Some(y) => clip_pair(doc, &format!("{field}.{key}"), y),
            None => Err(doc.error(&format!("{field}.{key}"), "missing")),
        }
    };
    Ok(Some(CommandRanges {
        lin_vel_x_mps: pair("lin_vel_x")?,
        lin_vel_y_mps: pair("lin_vel_y")?,
        ang_vel_z_radps: pair("ang_vel_z")?,
    }))
}

/// Isaac Lab's `env.yaml`.
pub fn read_env(doc: &Doc) -> Result<IsaacLabExport, ImportError> {
    let sim_dt_s = doc
        .f64("sim.dt")?
        .ok_or_else(|| doc.error("sim.dt", "missing"))?;
    let decimation = doc
        .f64("decimation")?
        .ok_or_else(|| doc.error("decimation", "missing"))?;
    if !(decimation >= 1.0 && decimation.fract() == 0.0 && decimation <= 1000.0) {
        return Err(doc.error(
            "decimation",
            format!("value {decimation} is not a whole number in [1, 1000]"),
        ));
    }
    if !(sim_dt_s > 0.0 && sim_dt_s <= 0.1) {
        return Err(doc.error(
            "sim.dt",
            format!("value {sim_dt_s} is out of range; allowed (0, 0.1] s"),
        ));
    }
    let gravity = match doc.f64_list("sim.gravity")? {
        None => None,
        Some(g) if g.len() == 3 => Some([g[0], g[1], g[2]]),
        Some(g) => {
            return Err(doc.error(
                "sim.gravity",
                format!("expected 3 numbers, found {}", g.len()),
            ));
        }
    };

    // observations.policy: terms are the mapping entries that have a `func`.
    let group = "observations.policy";
    let group_node = doc.get(group).ok_or_else(|| {
        doc.error(
            group,
            "missing: the policy observation group is what the ONNX policy reads",
        )
    })?;
    let group_history = match doc.get(&format!("{group}.history_length")) {
        None => None,
        Some(y) => Some(
            as_f64(y)
                .filter(|h| h.fract() == 0.0 && *h >= 0.0 && *h <= 1000.0)
                .ok_or_else(|| {
                    doc.error(
                        &format!("{group}.history_length"),
                        format!("expected a whole number in [0, 1000], found {}", show(y)),
                    )
                })? as usize,
        ),
    };
    if let Some(Yaml::Boolean(false)) = super::yaml::get(group_node, "flatten_history_dim") {
        return Err(doc.error(
            &format!("{group}.flatten_history_dim"),
            "false: a policy with an unflattened history is not supported",
        ));
    }
    if let Some(Yaml::Boolean(false)) = super::yaml::get(group_node, "concatenate_terms") {
        return Err(doc.error(
            &format!("{group}.concatenate_terms"),
            "false: an ONNX policy reads one concatenated vector",
        ));
    }
    let mut observation = Vec::new();
    for (key, node) in entries(group_node) {
        let Some(func) = super::yaml::get(node, "func") else {
            continue;
        };
        let field = format!("{group}.{key}");
        let func = func.as_str().unwrap_or("");
        let function = func.rsplit([':', '.']).next().unwrap_or(func).to_owned();
        let term = term_of(&function).ok_or_else(|| {
            doc.error(
                &format!("{field}.func"),
                format!(
                    "observation function `{func}` is not supported (supported: {SUPPORTED_TERMS})"
                ),
            )
        })?;
        if function == "generated_commands" {
            let name = super::yaml::get(node, "params.command_name").and_then(Yaml::as_str);
            if name != Some("base_velocity") {
                return Err(doc.error(
                    &format!("{field}.params.command_name"),
                    format!(
                        "`{}`: only the velocity command `base_velocity` is supported",
                        name.unwrap_or("")
                    ),
                ));
            }
        }
        if super::yaml::get(node, "modifiers").is_some() {
            return Err(doc.error(
                &format!("{field}.modifiers"),
                "observation modifiers are not supported",
            ));
        }
        let (scale, clip, term_history) = term_processing(doc, &field, node, 0)?;
        observation.push(ObsTermImport {
            key,
            function,
            term,
            scale,
            clip,
            // ObservationManager: a group's history_length overrides its terms'
            history_length: group_history.unwrap_or(term_history),
        });
    }
    if observation.is_empty() {
        return Err(doc.error(group, "no observation term with a `func`"));
    }

    // actions: exactly one joint-position term
    let actions = doc.require("actions")?;
    let mut position_terms = entries(actions).into_iter().filter(|(_, n)| {
        super::yaml::get(n, "class_type")
            .and_then(Yaml::as_str)
            .is_some_and(|c| c.ends_with("JointPositionAction"))
    });
    let Some((action_key, action)) = position_terms.next() else {
        return Err(doc.error(
            "actions",
            "no term of class JointPositionAction (the only action supported)",
        ));
    };
    if let Some((other, _)) = position_terms.next() {
        return Err(doc.error(
            &format!("actions.{other}"),
            "a second JointPositionAction term is not supported",
        ));
    }
    if entries(actions).len() > 1 {
        let names: Vec<String> = entries(actions).into_iter().map(|(k, _)| k).collect();
        return Err(doc.error(
            "actions",
            format!("terms {names:?}: only one JointPositionAction term is supported"),
        ));
    }
    let a = format!("actions.{action_key}");
    let action_scale = match super::yaml::get(action, "scale") {
        None => JointValues::Scalar(1.0),
        Some(y) => joint_values(doc, &format!("{a}.scale"), y)?,
    };
    let use_default_offset = matches!(
        super::yaml::get(action, "use_default_offset"),
        Some(Yaml::Boolean(true))
    );
    let action_offset = if use_default_offset {
        None
    } else {
        Some(match super::yaml::get(action, "offset") {
            None => JointValues::Scalar(0.0),
            Some(y) => joint_values(doc, &format!("{a}.offset"), y)?,
        })
    };
    if super::yaml::get(action, "clip").is_some() {
        return Err(doc.error(
            &format!("{a}.clip"),
            "a clip of the joint targets by regular expression is not supported yet; remove it if it is wider than the joint limits",
        ));
    }
    let action_joint_names = super::yaml::get(action, "joint_names")
        .and_then(as_str_list)
        .unwrap_or_else(|| vec![".*".to_owned()]);
    let action_preserve_order = matches!(
        super::yaml::get(action, "preserve_order"),
        Some(Yaml::Boolean(true))
    );

    // the robot: init_state and actuators
    let robot = "scene.robot";
    let default_joint_pos = match doc.get(&format!("{robot}.init_state.joint_pos")) {
        None => None,
        Some(y) => Some(joint_values(
            doc,
            &format!("{robot}.init_state.joint_pos"),
            y,
        )?),
    };
    let init_base_height_m = doc
        .f64_list(&format!("{robot}.init_state.pos"))?
        .and_then(|p| p.get(2).copied());
    let mut actuators = Vec::new();
    if let Some(groups) = doc.get(&format!("{robot}.actuators")) {
        for (name, g) in entries(groups) {
            let field = format!("{robot}.actuators.{name}");
            let class_type = super::yaml::get(g, "class_type")
                .and_then(Yaml::as_str)
                .unwrap_or("")
                .to_owned();
            let joint_names_expr = super::yaml::get(g, "joint_names_expr")
                .and_then(as_str_list)
                .ok_or_else(|| doc.error(&format!("{field}.joint_names_expr"), "missing"))?;
            let value = |key: &str| -> Result<Option<JointValues>, ImportError> {
                match super::yaml::get(g, key) {
                    None => Ok(None),
                    Some(y) => joint_values(doc, &format!("{field}.{key}"), y).map(Some),
                }
            };
            let effort_limit = match value("effort_limit_sim")? {
                Some(v) => Some(v),
                None => value("effort_limit")?,
            };
            actuators.push(ActuatorGroup {
                stiffness: value("stiffness")?,
                damping: value("damping")?,
                armature: value("armature")?,
                friction: value("friction")?,
                effort_limit,
                name,
                class_type,
                joint_names_expr,
            });
        }
    }
    let joint_sdk_names = doc
        .get(&format!("{robot}.joint_sdk_names"))
        .and_then(as_str_list);
    let command_ranges = read_ranges(doc, "commands.base_velocity.ranges")?;
    Ok(IsaacLabExport {
        format: ExportFormat::EnvYaml,
        path: doc.path().to_path_buf(),
        observation,
        action_scale,
        action_offset,
        action_clip: None,
        action_joint_names,
        action_preserve_order,
        default_joint_pos,
        joint_ids_map: None,
        stiffness: None,
        damping: None,
        actuators,
        init_base_height_m,
        step_dt_s: sim_dt_s * decimation,
        sim_dt_s: Some(sim_dt_s),
        decimation: Some(decimation as u32),
        gravity_mps2: gravity,
        command_ranges,
        joint_sdk_names,
    })
}
