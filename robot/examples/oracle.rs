//! The robot engine's side of the MuJoCo oracle suite (tools/oracle/): one JSON
//! request on stdin, one JSON answer on stdout. The default (reduced) engine is
//! driven directly, with no controller, rig or scenario in between, so that
//! what is compared is the engine alone.
//!
//! Request:
//! ```json
//! { "robot": "magnecko" | "path/to/robot.urdf",
//!   "fixed_base": false, "floor": false, "friction": 0.8,
//!   "max_iterations": 50, "tolerance_mps": 1e-6,
//!   "gravity_mps2": [0, 0, -9.81],
//!   "task": "terms" | "simulate",
//!   "states": [ { "base_pos_m": [x, y, z], "base_quat_wxyz": [w, x, y, z],
//!                 "q": [...], "v_base_mps": [...], "w_base_radps": [...],
//!                 "qd": [...] } ],
//!   "dt_s": 0.001, "steps": 1000, "sample_every": 10 }
//! ```
//! `q` and `qd` are in the model's joint order, which the answer lists
//! (`joints`); the base's angular velocity is in world axes. `terms` answers
//! H(q) and C(q, u) at every state ([`ReducedArticulation::dynamics_terms`]);
//! `simulate` steps from the first state with zero joint torque and answers
//! the base pose and twist, q, q̇ and the floor's force on each link in
//! contact (with its impulse-weighted point, the centre of pressure) every
//! `sample_every` steps.
//!
//! Run: `cargo run --example oracle < request.json` (the oracle suite runs
//! `target/debug/examples/oracle`, which `cargo test --workspace` builds).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use robot::engine::reduced::ReducedArticulation;
use robot::engine::{EngineSetup, JointDrive};
use robot::model::RobotModel;
use robot::{ContactParams, magnecko, urdf};
use serde_json::{Value, json};
use std::io::Read;
use std::process::ExitCode;

fn vec_of(v: &Value, key: &str, n: usize) -> Result<Vec<f64>, String> {
    let a = v
        .get(key)
        .and_then(Value::as_array)
        .ok_or_else(|| format!("`{key}`: expected a list of {n} numbers"))?;
    let out: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
    if out.len() != n || a.len() != n {
        return Err(format!("`{key}`: expected {n} numbers, got {}", a.len()));
    }
    Ok(out)
}

struct State {
    pose: Isometry3<f64>,
    q: Vec<f64>,
    v: Vector3<f64>,
    w: Vector3<f64>,
    qd: Vec<f64>,
}

fn state_of(v: &Value, nj: usize) -> Result<State, String> {
    let p = vec_of(v, "base_pos_m", 3)?;
    let r = vec_of(v, "base_quat_wxyz", 4)?;
    let lin = vec_of(v, "v_base_mps", 3)?;
    let ang = vec_of(v, "w_base_radps", 3)?;
    Ok(State {
        pose: Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(r[0], r[1], r[2], r[3])),
        ),
        q: vec_of(v, "q", nj)?,
        v: Vector3::new(lin[0], lin[1], lin[2]),
        w: Vector3::new(ang[0], ang[1], ang[2]),
        qd: vec_of(v, "qd", nj)?,
    })
}

fn run() -> Result<Value, String> {
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .map_err(|e| format!("stdin: {e}"))?;
    let req: Value = serde_json::from_str(&text).map_err(|e| format!("request: {e}"))?;
    let name = req
        .get("robot")
        .and_then(Value::as_str)
        .ok_or("`robot`: expected a built-in name or a URDF path")?;
    let (model, repairs): (RobotModel, Vec<String>) = if name == "magnecko" {
        (magnecko::model(), Vec::new())
    } else {
        let loaded = urdf::load_urdf_file(std::path::Path::new(name)).map_err(|e| e.to_string())?;
        let repairs = loaded.warnings.iter().map(ToString::to_string).collect();
        (loaded.model, repairs)
    };
    let merged = model.merged();
    let nj = merged.num_actuated();
    let flag = |k: &str| req.get(k).and_then(Value::as_bool).unwrap_or(false);
    let defaults = ContactParams::default();
    let contact = ContactParams {
        friction: req.get("friction").and_then(Value::as_f64).unwrap_or(0.8),
        max_iterations: req
            .get("max_iterations")
            .and_then(Value::as_u64)
            .map_or(defaults.max_iterations, |n| n as usize),
        tolerance_mps: req
            .get("tolerance_mps")
            .and_then(Value::as_f64)
            .unwrap_or(defaults.tolerance_mps),
        ..defaults
    };
    let g = vec_of(&req, "gravity_mps2", 3)?;
    let g = Vector3::new(g[0], g[1], g[2]);
    let states = req
        .get("states")
        .and_then(Value::as_array)
        .ok_or("`states`: expected a list")?
        .iter()
        .map(|s| state_of(s, nj))
        .collect::<Result<Vec<_>, _>>()?;
    let build = |s: &State| -> Result<ReducedArticulation, String> {
        let mut e = ReducedArticulation::new(&EngineSetup {
            model: &merged,
            world_from_base: s.pose,
            q0_rad: &s.q,
            fixed_base: flag("fixed_base"),
            floor: flag("floor"),
            contact,
            armature_kgm2: 0.0,
        })
        .map_err(|e| e.to_string())?;
        e.set_velocity(s.v, s.w, &s.qd).map_err(|e| e.to_string())?;
        Ok(e)
    };
    let joints: Vec<&str> = merged.actuated_joints().map(|j| j.name.as_str()).collect();
    let mut answer = json!({
        "joints": joints,
        "total_mass_kg": merged.mass_properties().total_mass_kg,
        "repairs": repairs,
    });
    match req.get("task").and_then(Value::as_str) {
        Some("terms") => {
            let mut terms = Vec::new();
            for s in &states {
                let t = build(s)?.dynamics_terms(&g);
                terms.push(json!({ "n": t.dofs, "H": t.mass_matrix, "C": t.bias }));
            }
            answer["terms"] = json!(terms);
        }
        Some("simulate") => {
            let s = states.first().ok_or("`states`: simulate needs one state")?;
            let mut e = build(s)?;
            let dt = req
                .get("dt_s")
                .and_then(Value::as_f64)
                .ok_or("`dt_s`: expected a number")?;
            let steps = req
                .get("steps")
                .and_then(Value::as_u64)
                .ok_or("`steps`: expected a count")?;
            let every = req
                .get("sample_every")
                .and_then(Value::as_u64)
                .unwrap_or(1)
                .max(1);
            let drives = vec![JointDrive::default(); nj];
            let mut samples = Vec::new();
            for k in 0..=steps {
                if k % every == 0 {
                    let pose = e.world_from_links()[0];
                    let (w, v) = e.link_twist(0);
                    let r = pose.rotation;
                    samples.push(json!({
                        "t_s": k as f64 * dt,
                        "base_pos_m": pose.translation.vector.as_slice(),
                        "base_quat_wxyz": [r.w, r.i, r.j, r.k],
                        "v_base_mps": v.as_slice(),
                        "w_base_radps": w.as_slice(),
                        "q": e.q(),
                        "qd": e.qd(),
                        "contacts": e
                            .contacts()
                            .iter()
                            .enumerate()
                            .filter(|(_, c)| c.normal_impulse_ns > 0.0)
                            .map(|(link, c)| json!({
                                "link": merged.links[link].name,
                                "force_n": c.force_world_n.as_slice(),
                                "point_m": c.point_world_m.as_slice(),
                            }))
                            .collect::<Vec<_>>(),
                    }));
                }
                if k < steps {
                    e.step(dt, &g, &drives, &[]).map_err(|e| e.to_string())?;
                }
            }
            answer["samples"] = json!(samples);
        }
        other => {
            return Err(format!(
                "`task`: expected \"terms\" or \"simulate\", got {other:?}"
            ));
        }
    }
    Ok(answer)
}

fn main() -> ExitCode {
    match run() {
        Ok(v) => {
            println!("{v}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
