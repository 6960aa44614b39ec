//! `offload-twin robot <magnecko | path.urdf> [--json]`: describe a robot — mass,
//! centre of mass at the default pose, links, joints with limits, and the repairs
//! applied while loading it.
//!
//! `offload-twin robot FILE --gravity-torques [--pose NAME=RAD …] [--gravity-mps2 G]`
//! prints g(q) per actuated joint instead: the torque that holds the links below
//! each joint against gravity with the base upright and held
//! ([`robot::gravity_comp::leg_gravity_torques`]), i.e. the legs' feed-forward,
//! with its share of the joint's effort limit as a motor-sizing figure.
//!
//! `offload-twin robot NAME --export-urdf FILE` writes the robot as the twin
//! models it to a URDF file ([`robot::urdf_export`]).
//!
//! Exit code 0 on success, 2 (bad input) when the name is not a built-in robot and
//! the file cannot be read or is not a usable URDF.

use robot::model::RobotModel;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `robot`.
#[derive(Debug, Clone, clap::Args)]
pub struct RobotArgs {
    /// A built-in robot name (`magnecko`) or the path of a URDF file.
    pub robot: String,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Print the gravity torques g(q) per actuated joint (base upright and
    /// held), with their share of each joint's effort limit.
    #[arg(long)]
    pub gravity_torques: bool,
    /// With `--gravity-torques`: a joint position, `NAME=RAD` (repeatable);
    /// joints not named keep the robot's default pose.
    #[arg(long = "pose", value_name = "NAME=RAD", requires = "gravity_torques")]
    pub pose: Vec<String>,
    /// With `--gravity-torques`: the gravity's magnitude, m/s², along −z of the
    /// upright base (default Earth's 9.81).
    #[arg(long, value_name = "G", requires = "gravity_torques")]
    pub gravity_mps2: Option<f64>,
    /// Write the robot as the twin models it (after the loader's repairs) to
    /// this URDF file, e.g. to load the built-in robot in another simulator.
    #[arg(long, value_name = "FILE", conflicts_with = "gravity_torques")]
    pub export_urdf: Option<PathBuf>,
}

/// One row of `robot --gravity-torques`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GravityTorque {
    /// Joint name.
    pub joint: String,
    /// Joint position used, rad (or m for a prismatic joint).
    pub q: f64,
    /// g(q): the torque (N m, or force N for a prismatic joint) that holds the
    /// links below the joint.
    pub torque: f64,
    /// The joint's effort limit from the model (infinite when the model gives none).
    pub effort_limit: f64,
    /// |g(q)| / effort limit (0 for an unlimited joint).
    pub share_of_limit: f64,
}

/// The joint positions of `--pose` applied to the model's default pose.
pub fn pose_from_args(model: &RobotModel, pose: &[String]) -> Result<Vec<f64>, String> {
    let mut q = model.default_q.clone();
    let names: Vec<&str> = model.actuated_joints().map(|j| j.name.as_str()).collect();
    for arg in pose {
        let (name, value) = arg.split_once('=').ok_or_else(|| {
            format!("`--pose {arg}`: expected `NAME=RAD`, e.g. `--pose knee=1.2`")
        })?;
        let index = names.iter().position(|n| *n == name).ok_or_else(|| {
            let hint = crate::scenario::loader::did_you_mean(name, names.iter().copied())
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            format!("`--pose {arg}`: the robot has no actuated joint `{name}`{hint}")
        })?;
        let v: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && v.abs() <= 1e3)
            .ok_or_else(|| {
                format!(
                    "`--pose {arg}`: value `{value}` is out of range; allowed range [-1000, 1000] rad"
                )
            })?;
        q[index] = v;
    }
    Ok(q)
}

/// g(q) per actuated joint at joint positions `q`, base upright, gravity
/// `gravity_mps2` along −z.
pub fn gravity_torques(
    model: &RobotModel,
    q: &[f64],
    gravity_mps2: f64,
) -> Result<Vec<GravityTorque>, String> {
    let poses = model.link_poses(q).map_err(|e| e.to_string())?;
    let g = nalgebra::Vector3::new(0.0, 0.0, -gravity_mps2);
    let tau = robot::gravity_comp::leg_gravity_torques(model, &poses, &g);
    Ok(model
        .actuated_joints()
        .zip(q)
        .zip(tau)
        .map(|((j, &q), torque)| GravityTorque {
            joint: j.name.clone(),
            q,
            torque,
            effort_limit: j.limits.effort,
            share_of_limit: if j.limits.effort.is_finite() && j.limits.effort > 0.0 {
                torque.abs() / j.limits.effort
            } else {
                0.0
            },
        })
        .collect())
}

fn run_gravity_torques(args: &RobotArgs, model: &RobotModel) -> ExitCode {
    let g = args.gravity_mps2.unwrap_or(robot::EARTH_GRAVITY_MPS2);
    if !(g.is_finite() && (0.0..=1000.0).contains(&g)) {
        crate::errln!(
            "error: `--gravity-mps2 {g}`: value {g} is out of range; allowed range [0, 1000] m/s²"
        );
        return ExitCode::from(2);
    }
    let rows = match pose_from_args(model, &args.pose).and_then(|q| gravity_torques(model, &q, g)) {
        Ok(rows) => rows,
        Err(e) => {
            crate::errln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if args.json {
        crate::outln!(
            "{}",
            json!({ "robot": model.name, "gravity_mps2": g, "joints": rows })
        );
        return ExitCode::SUCCESS;
    }
    crate::outln!(
        "gravity torques g(q) of `{}` at {g} m/s², base upright and held (N m; N for prismatic joints):",
        model.name
    );
    crate::outln!(
        "  {:<24} {:>10} {:>12} {:>12} {:>9}",
        "joint",
        "q",
        "g(q)",
        "effort limit",
        "of limit"
    );
    for r in &rows {
        let share = if r.effort_limit.is_finite() && r.effort_limit > 0.0 {
            format!("{:.1} %", 100.0 * r.share_of_limit)
        } else {
            "unlimited".to_owned()
        };
        crate::outln!(
            "  {:<24} {:>10.4} {:>12.4} {:>12.2} {:>9}",
            r.joint,
            r.q,
            r.torque,
            r.effort_limit,
            share
        );
    }
    ExitCode::SUCCESS
}

/// Load a robot by built-in name or URDF path, with the loading warnings.
pub fn load_robot(name_or_path: &str) -> Result<(RobotModel, Vec<String>), String> {
    if name_or_path == robot::magnecko::NAME {
        return Ok((robot::magnecko::model(), Vec::new()));
    }
    let path = PathBuf::from(name_or_path);
    if !path.exists() {
        return Err(format!(
            "`{name_or_path}` is neither a built-in robot (available: {}) nor an existing URDF file",
            robot::magnecko::NAME
        ));
    }
    let loaded =
        robot::urdf::load_urdf_file(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((
        loaded.model,
        loaded.warnings.iter().map(ToString::to_string).collect(),
    ))
}

/// The JSON description printed by `robot --json`.
pub fn describe_json(model: &RobotModel, warnings: &[String]) -> serde_json::Value {
    let mp = model.mass_properties();
    let opt = |v: Option<f64>| v.map_or(serde_json::Value::Null, |x| json!(x));
    let fin = |v: f64| {
        if v.is_finite() {
            json!(v)
        } else {
            serde_json::Value::Null
        }
    };
    json!({
        "name": model.name,
        "total_mass_kg": mp.total_mass_kg,
        "com_m": [mp.com_in_base_m.x, mp.com_in_base_m.y, mp.com_in_base_m.z],
        "links": model.links.iter().map(|l| json!({
            "name": l.name,
            "mass_kg": l.mass_kg,
            "removable": l.removable,
        })).collect::<Vec<_>>(),
        "joints": model.joints.iter().map(|j| json!({
            "name": j.name,
            "type": j.kind.as_str(),
            "parent": model.links[j.parent].name,
            "child": model.links[j.child].name,
            "limits": {
                "lower": opt(j.limits.lower),
                "upper": opt(j.limits.upper),
                "effort": fin(j.limits.effort),
                "velocity": fin(j.limits.velocity),
            },
        })).collect::<Vec<_>>(),
        "default_q": model.default_q,
        "frames": model.frames.iter().map(|f| json!({
            "name": f.name,
            "link": model.links[f.link].name,
            "xyz_m": [f.link_from_frame.translation.x, f.link_from_frame.translation.y, f.link_from_frame.translation.z],
        })).collect::<Vec<_>>(),
        "warnings": warnings,
    })
}

/// Run `robot`.
pub fn run(args: &RobotArgs) -> ExitCode {
    let (model, warnings) = match load_robot(&args.robot) {
        Ok(x) => x,
        Err(e) => {
            crate::errln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    for w in warnings.iter().filter(|_| args.gravity_torques) {
        crate::errln!("warning: {w}");
    }
    if args.gravity_torques {
        return run_gravity_torques(args, &model);
    }
    if let Some(path) = &args.export_urdf {
        if let Err(e) = std::fs::write(path, robot::urdf_export::to_urdf(&model)) {
            crate::errln!("error: `--export-urdf {}`: {e}", path.display());
            return ExitCode::from(2);
        }
        for w in &warnings {
            crate::errln!("warning: {w} (written as repaired)");
        }
        crate::outln!(
            "wrote `{}` ({} links, {} joints) to {}",
            model.name,
            model.links.len(),
            model.joints.len(),
            path.display()
        );
        return ExitCode::SUCCESS;
    }
    if args.json {
        crate::outln!("{}", describe_json(&model, &warnings));
        return ExitCode::SUCCESS;
    }
    let mp = model.mass_properties();
    crate::outln!(
        "robot `{}`: {:.3} kg, CoM in base frame at the default pose [{:.4}, {:.4}, {:.4}] m",
        model.name,
        mp.total_mass_kg,
        mp.com_in_base_m.x,
        mp.com_in_base_m.y,
        mp.com_in_base_m.z
    );
    crate::outln!("links ({}):", model.links.len());
    for l in &model.links {
        crate::outln!(
            "  {:<24} {:>8.4} kg{}",
            l.name,
            l.mass_kg,
            if l.removable { "  (removable)" } else { "" }
        );
    }
    crate::outln!(
        "joints ({}, {} actuated):",
        model.joints.len(),
        model.num_actuated()
    );
    for j in &model.joints {
        let lim = match (j.limits.lower, j.limits.upper) {
            (Some(lo), Some(hi)) => format!("[{lo:.3}, {hi:.3}]"),
            _ => "unlimited".into(),
        };
        crate::outln!(
            "  {:<24} {:<10} {lim:<18} effort {:.1} velocity {:.1}",
            j.name,
            j.kind.as_str(),
            j.limits.effort,
            j.limits.velocity
        );
    }
    for f in &model.frames {
        let t = f.link_from_frame.translation;
        crate::outln!(
            "frame {} on {} at [{:.4}, {:.4}, {:.4}] m",
            f.name,
            model.links[f.link].name,
            t.x,
            t.y,
            t.z
        );
    }
    for w in &warnings {
        crate::outln!("warning: {w}");
    }
    ExitCode::SUCCESS
}
