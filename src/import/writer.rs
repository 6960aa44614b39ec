//! The imported scenario as commented TOML: every value says where it came
//! from, and every assumption is written where it applies.

use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use robot::control::observation::Scale;

use super::isaaclab::{ExportFormat, IsaacLabExport};
use super::robot_side::{Plan, RobotSide};
use super::{ImportOptions, Imported};

/// `path` relative to `base` when both are absolute and share a prefix, else absolute.
pub fn relative_to(path: &Path, base: &Path) -> PathBuf {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (path, base) = (abs(path), abs(base));
    let p: Vec<Component> = path.components().collect();
    let b: Vec<Component> = base.components().collect();
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return path;
    }
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c.as_os_str());
    }
    out
}

fn toml_str(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

fn num(v: f64) -> String {
    let s = format!("{v}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| num(*v)).collect();
    format!("[{}]", items.join(", "))
}

fn uniform(values: &[f64]) -> Option<f64> {
    let first = *values.first()?;
    values.iter().all(|v| *v == first).then_some(first)
}

fn name_table(out: &mut String, header: &str, comment: &str, names: &[String], values: &[f64]) {
    let _ = writeln!(out, "\n# {comment}\n[{header}]");
    for (n, v) in names.iter().zip(values) {
        let _ = writeln!(out, "{} = {}", toml_key(n), num(*v));
    }
}

fn toml_key(name: &str) -> String {
    if !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        name.to_owned()
    } else {
        toml_str(name)
    }
}

/// Write the scenario text.
pub fn write(
    export: &IsaacLabExport,
    robot: &RobotSide,
    plan: &Plan,
    options: &ImportOptions,
) -> Imported {
    let out_dir = options
        .out
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let out_dir = if out_dir.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        out_dir
    };
    let rel = |p: &Path| relative_to(p, &out_dir).display().to_string();
    let file = export.format.file_name();
    let format_name = match export.format {
        ExportFormat::EnvYaml => "Isaac Lab env.yaml",
        ExportFormat::DeployYaml => "unitree_rl_lab deploy.yaml",
    };
    let stem = options
        .out
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("imported")
        .to_owned();
    let name: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '-'
            }
        })
        .collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Imported by `offload-twin import isaaclab` from\n#   export  {} ({format_name})\n#   policy  {}\n#   robot   {}\n# Each value says where it came from; fields and units: docs/scenarios.md,\n# the import step by step: docs/policies.md.",
        export.path.display(),
        options.policy.display(),
        robot.path.display()
    );
    if !plan.notes.is_empty() {
        s.push_str("#\n# Assumptions and what was not imported:\n");
        for n in &plan.notes {
            let _ = writeln!(s, "#   - {n}");
        }
    }
    let _ = writeln!(
        s,
        "name = {}\ndescription = {}",
        toml_str(&name),
        toml_str(&format!(
            "{} walks the policy {} at {} m/s, ideal gravity {} m/s² (imported from {file})",
            robot.model.name,
            options
                .policy
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default(),
            plan.vx_mps,
            plan.gravity_mps2
        ))
    );

    let _ = writeln!(
        s,
        "\n[environment]\nmode = \"ideal\"\ngravity_mps2 = {}   # {}",
        num(plan.gravity_mps2),
        if export.gravity_mps2.is_some() {
            "env.yaml sim.gravity"
        } else {
            "the export gives no gravity: Earth's assumed"
        }
    );

    let _ = writeln!(
        s,
        "\n[robot]\nurdf = {}\nattachment_link = {}   # the URDF's root link\nfeet = [{}]   # the lowest leaf links at the initial pose\n# initial_base_height_m: by default the lowest foot starts on the floor ({:.4} m here)",
        toml_str(&rel(&robot.path)),
        toml_str(robot.root_link()),
        plan.feet
            .iter()
            .map(|f| toml_str(f))
            .collect::<Vec<_>>()
            .join(", "),
        plan.standing_height_m
    );
    name_table(
        &mut s,
        "robot.initial_joint_pos_rad",
        &match export.format {
            ExportFormat::DeployYaml => format!(
                "{file} default_joint_pos (policy order), by joint: the state at t = 0, the hold pose and the policy's defaults"
            ),
            ExportFormat::EnvYaml => format!(
                "{file} scene.robot.init_state.joint_pos, resolved by joint (unmatched joints 0): the state at t = 0, the hold pose and the policy's defaults"
            ),
        },
        &robot.robot_order,
        &plan.initial_pos_rad,
    );

    if !plan.actuator_groups.is_empty() {
        let _ = writeln!(
            s,
            "\n# {file} scene.robot.actuators as the robot profile (docs/robot-models.md): armature and\n\
             # effort limit per group; the gains are [controller.policy]'s; joint friction is the URDF's\n\
             # <dynamics> (PhysX's unitless friction is not imported); no motor model: no winding loss"
        );
        for g in &plan.actuator_groups {
            let _ = writeln!(
                s,
                "[[robot.actuators]]\nname = {}\njoint_names_expr = [{}]",
                toml_str(&g.name),
                g.joint_names_expr
                    .iter()
                    .map(|e| toml_str(e))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            if let Some(a) = g.armature_kgm2 {
                let _ = writeln!(s, "armature_kgm2 = {}", num(a));
            }
            if let Some(e) = g.effort_limit_nm {
                let _ = writeln!(s, "effort_limit_nm = {}", num(e));
            }
        }
    }

    let _ = writeln!(
        s,
        "\n[controller]\nkind = \"policy\"\nactuator = {}   # {}\nleg_gravity_compensation = \"none\"   # Isaac Lab trains without a gravity feed-forward",
        if plan.implicit {
            "\"implicit\""
        } else {
            "\"explicit\""
        },
        if export.actuators.is_empty() {
            "Isaac Lab's ImplicitActuator assumed: the export does not say"
        } else if plan.implicit {
            "every actuator group is an ImplicitActuator"
        } else {
            "an actuator group is not an ImplicitActuator"
        }
    );

    let _ = writeln!(
        s,
        "\n[controller.policy]\npath = {}\n# {}\npolicy_joint_names = [\n{}]",
        toml_str(&rel(&options.policy)),
        plan.policy_order_source,
        plan.policy_joints
            .iter()
            .map(|j| format!("  {},\n", toml_str(j)))
            .collect::<String>()
    );
    match uniform(&plan.action_scale) {
        Some(v) => {
            let _ = writeln!(s, "action_scale = {}   # {file}", num(v));
        }
        None => {
            let _ = writeln!(
                s,
                "action_scale = {{ values = {}, order = \"policy\" }}   # {file}",
                list(&plan.action_scale)
            );
        }
    }
    match &plan.action_offset {
        None => {
            let _ = writeln!(
                s,
                "# action_offset_rad: the default joint positions ({})",
                match export.format {
                    ExportFormat::DeployYaml => "deploy.yaml's offset equals its default_joint_pos",
                    ExportFormat::EnvYaml => "env.yaml use_default_offset = true",
                }
            );
        }
        Some(o) => {
            let _ = writeln!(
                s,
                "action_offset_rad = {{ values = {}, order = \"policy\" }}   # {file}",
                list(o)
            );
        }
    }
    if let (Some(map), ExportFormat::DeployYaml) = (&export.joint_ids_map, export.format) {
        // deploy.yaml's own arrays, SDK order, with its joint_ids_map
        let sdk = |robot_values: &[f64]| -> Vec<f64> {
            let mut v = vec![0.0; map.len()];
            for (i, p) in plan.policy_joints.iter().enumerate() {
                let j = robot.robot_order.iter().position(|r| r == p).unwrap_or(0);
                v[map[i]] = robot_values[j];
            }
            v
        };
        let ids = format!(
            "[{}]",
            map.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        );
        let _ = writeln!(
            s,
            "# deploy.yaml's gains, in SDK (motor) order; joint_ids_map[i] is the motor of policy joint i\nstiffness_nm_per_rad = {{ values = {}, joint_ids_map = {ids} }}\ndamping_nms_per_rad = {{ values = {}, joint_ids_map = {ids} }}",
            list(&sdk(&plan.stiffness)),
            list(&sdk(&plan.damping))
        );
    } else {
        let inline = |values: &[f64]| -> String {
            let items: Vec<String> = robot
                .robot_order
                .iter()
                .zip(values)
                .map(|(n, v)| format!("{} = {}", toml_key(n), num(*v)))
                .collect();
            format!("{{ {} }}", items.join(", "))
        };
        let _ = writeln!(
            s,
            "# env.yaml scene.robot.actuators, resolved by joint\nstiffness_nm_per_rad = {}\ndamping_nms_per_rad = {}",
            inline(&plan.stiffness),
            inline(&plan.damping)
        );
    }
    let _ = writeln!(
        s,
        "decimation = {}\nsim_dt_s = {}   # {}",
        plan.decimation,
        num(plan.policy_sim_dt_s),
        match export.format {
            ExportFormat::EnvYaml =>
                "env.yaml decimation and sim.dt: the policy runs every decimation × sim_dt_s",
            ExportFormat::DeployYaml =>
                "deploy.yaml step_dt: the policy period (decimation × sim_dt_s is all that is used)",
        }
    );
    let _ = writeln!(
        s,
        "\n# The policy observation, {} values: terms in {file}'s order, each clipped, then\n# scaled, then stacked with its history (oldest first, term by term).",
        plan.obs_dim
    );
    for (t, spec) in export.observation.iter().zip(&plan.terms) {
        let _ = writeln!(
            s,
            "[[controller.policy.observation_terms]]\nterm = {}   # {file} `{}`{}",
            toml_str(spec.term.name()),
            t.key,
            if t.function != t.key {
                format!(" ({})", t.function)
            } else {
                String::new()
            }
        );
        match &spec.scale {
            Scale::Scalar(v) if *v == 1.0 => {}
            Scale::Scalar(v) => {
                let _ = writeln!(s, "scale = {}", num(*v));
            }
            Scale::PerElement(v) => {
                let _ = writeln!(s, "scale = {}", list(v));
            }
        }
        if let Some(c) = spec.clip {
            let _ = writeln!(s, "clip = {}", list(&c));
        }
        if spec.history_length > 1 {
            let _ = writeln!(s, "history_length = {}", spec.history_length);
        }
    }
    let _ = writeln!(
        s,
        "\n[[command.schedule]]\nt_s = 0.0\nvx_mps = {}\n\n[sim]\ndt_s = {}   # {} physics steps per policy step\nduration_s = {}\nseed = 0",
        num(plan.vx_mps),
        num(plan.dt_s),
        (export.step_dt_s / plan.dt_s).round(),
        num(options.duration_s)
    );
    let mut notes = Vec::new();
    if !robot.repairs.is_empty() {
        notes.push(format!(
            "URDF: {} (`offload-twin robot {}` lists them)",
            super::robot_side::repair_summary(&robot.repairs),
            robot.path.display()
        ));
    }
    notes.extend(plan.notes.iter().cloned());
    notes.push(format!(
        "policy joint order: {} ({})",
        plan.policy_joints.join(", "),
        plan.policy_order_source
    ));
    notes.push(format!(
        "feet: {} (the lowest leaf links at the initial pose)",
        plan.feet.join(", ")
    ));
    Imported { toml: s, notes }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_walk_up_to_the_common_folder() {
        assert_eq!(
            relative_to(Path::new("/a/b/c.urdf"), Path::new("/a/d")),
            PathBuf::from("../b/c.urdf")
        );
        assert_eq!(
            relative_to(Path::new("/a/b/c.urdf"), Path::new("/a/b")),
            PathBuf::from("c.urdf")
        );
    }
}
