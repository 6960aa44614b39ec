//! `offload-twin robot <magnecko | path.urdf> [--json]`: describe a robot — mass,
//! centre of mass at the default pose, links, joints with limits, and the repairs
//! applied while loading it.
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
