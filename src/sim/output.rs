//! The files a run writes: `timeseries.csv` (one row per sample at
//! `output.sample_rate_hz`, see [`super::sampling`]; flushed after every
//! control step, so that a run that stops keeps every row so far) and
//! `summary.json`.
//!
//! Columns of `timeseries.csv`, in order:
//!
//! - `t_s`;
//! - base pose: `base_x_m`, `base_y_m`, `base_z_m`, `base_qw`, `base_qx`,
//!   `base_qy`, `base_qz`, `base_roll_rad`, `base_pitch_rad`, `base_yaw_rad`;
//! - base velocity (world): `base_vx_mps`, `base_vy_mps`, `base_vz_mps`,
//!   `base_wx_radps`, `base_wy_radps`, `base_wz_radps`;
//! - commanded and actual heading-frame velocity: `cmd_vx_mps`, `cmd_vy_mps`,
//!   `cmd_yaw_rate_radps`, `act_vx_mps`, `act_vy_mps`, `act_yaw_rate_radps`;
//! - per joint, by name: `q_<joint>_rad`, then `qd_<joint>_radps`, then
//!   `tau_<joint>_nm`;
//! - power: `joint_power_w`, `winding_power_w`, `power_w` (the last two empty
//!   when the robot's motors are not configured);
//! - rope: `rope_tension_n`, `spring_tension_n`, `spring_extension_m`,
//!   `spring_velocity_mps`, `rope_angle_rad`, `radial_offset_m` (r),
//!   `radial_error_n` (F_ε,r), `geometric_vertical_error_n` (the paper's
//!   F_ε,z = tension − vertical force), `offload_n` (vertical force F_v),
//!   `offload_error_n` (required offload − F_v);
//! - gantry: `gantry_x_m`, `gantry_y_m`, `gantry_vx_mps`, `gantry_vy_mps`;
//! - the rope's tie point on the robot (the attachment, world):
//!   `tie_x_m`, `tie_y_m`, `tie_z_m`;
//! - per foot, by link name: `contact_<foot>` (0 or 1); then per foot the
//!   force of the floor on it after the physics step that ended at the row's
//!   `t_s` (zero in the first row), world frame, normal and friction: `foot_<foot>_fx_n`, `foot_<foot>_fy_n`,
//!   `foot_<foot>_fz_n`; then `ground_load_n`, `fallen` (0 or 1).
//!
//! Rope, gantry and tie-point cells are empty in mode `ideal`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::SimError;
use super::coupled::StepRecord;
use super::metrics::Summary;

/// Names of the rope columns, in order.
pub const ROPE_COLUMNS: [&str; 10] = [
    "rope_tension_n",
    "spring_tension_n",
    "spring_extension_m",
    "spring_velocity_mps",
    "rope_angle_rad",
    "radial_offset_m",
    "radial_error_n",
    "geometric_vertical_error_n",
    "offload_n",
    "offload_error_n",
];

/// Names of the gantry columns, in order.
pub const GANTRY_COLUMNS: [&str; 4] =
    ["gantry_x_m", "gantry_y_m", "gantry_vx_mps", "gantry_vy_mps"];

/// Names of the tie-point columns, in order.
pub const TIE_COLUMNS: [&str; 3] = ["tie_x_m", "tie_y_m", "tie_z_m"];

/// The header of `timeseries.csv` for these joints and feet.
pub fn timeseries_header(joint_names: &[String], foot_names: &[String]) -> Vec<String> {
    let mut h: Vec<String> = [
        "t_s",
        "base_x_m",
        "base_y_m",
        "base_z_m",
        "base_qw",
        "base_qx",
        "base_qy",
        "base_qz",
        "base_roll_rad",
        "base_pitch_rad",
        "base_yaw_rad",
        "base_vx_mps",
        "base_vy_mps",
        "base_vz_mps",
        "base_wx_radps",
        "base_wy_radps",
        "base_wz_radps",
        "cmd_vx_mps",
        "cmd_vy_mps",
        "cmd_yaw_rate_radps",
        "act_vx_mps",
        "act_vy_mps",
        "act_yaw_rate_radps",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (prefix, unit) in [("q", "rad"), ("qd", "radps"), ("tau", "nm")] {
        h.extend(joint_names.iter().map(|j| format!("{prefix}_{j}_{unit}")));
    }
    h.extend(["joint_power_w", "winding_power_w", "power_w"].map(String::from));
    h.extend(ROPE_COLUMNS.map(String::from));
    h.extend(GANTRY_COLUMNS.map(String::from));
    h.extend(TIE_COLUMNS.map(String::from));
    h.extend(foot_names.iter().map(|f| format!("contact_{f}")));
    for f in foot_names {
        h.extend(["fx", "fy", "fz"].map(|c| format!("foot_{f}_{c}_n")));
    }
    h.extend(["ground_load_n", "fallen"].map(String::from));
    h
}

/// Writes `timeseries.csv` one row at a time.
pub struct TimeseriesWriter {
    path: PathBuf,
    writer: csv::Writer<BufWriter<File>>,
    row: Vec<String>,
}

impl TimeseriesWriter {
    /// Create the file and write the header.
    pub fn create(
        path: &Path,
        joint_names: &[String],
        foot_names: &[String],
    ) -> Result<TimeseriesWriter, SimError> {
        let io = |source| SimError::Io {
            path: path.to_owned(),
            source,
        };
        let file = File::create(path).map_err(io)?;
        let mut writer = csv::Writer::from_writer(BufWriter::new(file));
        let header = timeseries_header(joint_names, foot_names);
        writer
            .write_record(&header)
            .map_err(|e| csv_error(path, e))?;
        writer.flush().map_err(io)?;
        Ok(TimeseriesWriter {
            path: path.to_owned(),
            writer,
            row: Vec::with_capacity(header.len()),
        })
    }

    /// Append one sample (the caller flushes, once per control step).
    pub fn write(&mut self, r: &StepRecord) -> Result<(), SimError> {
        let row = &mut self.row;
        row.clear();
        let mut push = |x: f64| row.push(format!("{x}"));
        push(r.t_s);
        r.base_position_m.iter().for_each(|&x| push(x));
        r.base_quat_wxyz.iter().for_each(|&x| push(x));
        r.base_rpy_rad.iter().for_each(|&x| push(x));
        r.base_lin_vel_world_mps.iter().for_each(|&x| push(x));
        r.base_ang_vel_world_radps.iter().for_each(|&x| push(x));
        r.command.iter().for_each(|&x| push(x));
        r.actual.iter().for_each(|&x| push(x));
        r.q_rad.iter().for_each(|&x| push(x));
        r.qd_radps.iter().for_each(|&x| push(x));
        r.tau_nm.iter().for_each(|&x| push(x));
        push(r.joint_power_w);
        // not configured (no motor data): an empty cell
        for x in [r.winding_power_w, r.power_w()] {
            row.push(x.map(|x| format!("{x}")).unwrap_or_default());
        }
        let mut push = |x: f64| row.push(format!("{x}"));
        match &r.rig {
            Some(s) => {
                let o = &s.output;
                for x in [
                    o.tension_robot_side_n,
                    o.tension_spring_side_n,
                    o.spring_extension_m,
                    o.spring_velocity_mps,
                    o.rope_angle_rad,
                    o.radial_offset_m,
                    o.radial_error_n,
                    s.geometric_vertical_error_n(),
                    s.offload_n(),
                    s.offload_error_n,
                    o.gantry_position_m.x,
                    o.gantry_position_m.y,
                    o.gantry_velocity_mps.x,
                    o.gantry_velocity_mps.y,
                    s.attachment_world_m.x,
                    s.attachment_world_m.y,
                    s.attachment_world_m.z,
                ] {
                    push(x);
                }
            }
            None => {
                for _ in 0..ROPE_COLUMNS.len() + GANTRY_COLUMNS.len() + TIE_COLUMNS.len() {
                    row.push(String::new());
                }
            }
        }
        for &c in &r.foot_contacts {
            row.push(if c { "1" } else { "0" }.to_owned());
        }
        for f in &r.foot_forces_world_n {
            row.extend(f.iter().map(|x| format!("{x}")));
        }
        row.push(format!("{}", r.ground_load_n));
        row.push(if r.fallen { "1" } else { "0" }.to_owned());
        self.writer
            .write_record(&*row)
            .map_err(|e| csv_error(&self.path, e))
    }

    /// Flush what is written to the file.
    pub fn flush(&mut self) -> Result<(), SimError> {
        self.writer.flush().map_err(|source| SimError::Io {
            path: self.path.clone(),
            source,
        })
    }
}

fn csv_error(path: &Path, e: csv::Error) -> SimError {
    SimError::Io {
        path: path.to_owned(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// Write `summary.json` (pretty-printed, one key per line; no timing
/// fields, so identical runs give identical files).
pub fn write_summary(path: &Path, summary: &Summary) -> Result<(), SimError> {
    write_json(path, summary)
}

/// Write `timing.json`: the machine-dependent timing of the run.
pub fn write_timing(path: &Path, summary: &Summary) -> Result<(), SimError> {
    write_json(path, &summary.timing())
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), SimError> {
    let io = |source| SimError::Io {
        path: path.to_owned(),
        source,
    };
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| io(std::io::Error::other(e.to_string())))?;
    let mut file = File::create(path).map_err(io)?;
    file.write_all(text.as_bytes()).map_err(io)?;
    file.write_all(b"\n").map_err(io)
}
