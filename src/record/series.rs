//! Names of the time series, of the plots they are drawn in, and the series
//! derived from the rope.
//!
//! A series named `"<group>/<name>"` is logged to the entity
//! `<prefix>/plots/<group>/<name>`, and the blueprint draws each group of
//! [`PLOT_GROUPS`] that has data in its own time-series view. Series in any
//! other group still appear, in the view titled "other" (shown only when such a
//! series was declared to the blueprint).
//!
//! # The two vertical errors
//!
//! Two different figures are both "vertical errors"; they have different names
//! everywhere (these series, `timeseries.csv`, `summary.json`, the docs):
//!
//! - [`GEOMETRIC_VERTICAL_ERROR_N`], the paper's F_ε,z = F (1 − h/√(r² + h²)):
//!   the lift lost because the rope is tilted, tension T minus the vertical
//!   part of the rope force, T − F_v. A fraction of a newton on the rig walk.
//! - [`OFFLOAD_ERROR_N`], the offload error F_req − F_v: how far the vertical
//!   rope force falls short of the required offload F_req = m (g − g_target).
//!   It holds the tilt, the springs' force error, friction in the springs and
//!   the guide, and the rope's dynamics; tens of newtons on the rig walk.

use super::RopeFrame;

/// Plot of the offload force: rope tension, its vertical part, and the
/// reference lines required offload and rated spring force, N.
pub const OFFLOAD: &str = "offload";
/// Plot of the offload error F_req − F_v, N.
pub const OFFLOAD_ERROR: &str = "offload_error";
/// Plot of the paper's off-vertical (tilt) errors F_ε,r and F_ε,z, N.
pub const TILT_ERRORS: &str = "tilt_errors";
/// Plot of the radial offset r between guide exit and attachment, m.
pub const RADIAL_OFFSET: &str = "radial_offset";
/// Plot of the spring extension, m.
pub const SPRINGS: &str = "springs";
/// Plot of commanded and actual velocity, m/s or rad/s. The simulation logs
/// e.g. `"velocity/commanded_x_mps"`, `"velocity/actual_x_mps"`.
pub const VELOCITY: &str = "velocity";
/// Plot of the gravity the robot feels, with the target as a reference, m/s².
pub const GRAVITY: &str = "gravity";
/// Plot of the power terms, W. The simulation logs e.g. `"power/total_w"`.
pub const POWER: &str = "power";

/// How a rig engineer reads the plots: the column a group sits in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotColumn {
    /// What the rig does to the robot: offload force, its errors.
    Forces,
    /// The rig's geometry and the robot's tracking and power.
    RigAndRobot,
}

/// One plot group: name, view title, column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlotGroup {
    /// The group name, the first part of its series' names.
    pub name: &'static str,
    /// The view's title, with the unit.
    pub title: &'static str,
    /// Where the view is laid out.
    pub column: PlotColumn,
}

/// The plot groups the blueprint lays out, in order within each column.
pub const PLOT_GROUPS: [PlotGroup; 8] = [
    PlotGroup {
        name: OFFLOAD,
        title: "offload force [N]",
        column: PlotColumn::Forces,
    },
    PlotGroup {
        name: OFFLOAD_ERROR,
        title: "offload error F_req − F_v [N]",
        column: PlotColumn::Forces,
    },
    PlotGroup {
        name: TILT_ERRORS,
        title: "rope tilt errors F_ε,r, F_ε,z (paper) [N]",
        column: PlotColumn::Forces,
    },
    PlotGroup {
        name: SPRINGS,
        title: "spring extension [m]",
        column: PlotColumn::Forces,
    },
    PlotGroup {
        name: RADIAL_OFFSET,
        title: "radial offset r [m]",
        column: PlotColumn::RigAndRobot,
    },
    PlotGroup {
        name: VELOCITY,
        title: "velocity: commanded, actual",
        column: PlotColumn::RigAndRobot,
    },
    PlotGroup {
        name: GRAVITY,
        title: "gravity felt [m/s²]",
        column: PlotColumn::RigAndRobot,
    },
    PlotGroup {
        name: POWER,
        title: "power [W]",
        column: PlotColumn::RigAndRobot,
    },
];

/// The short legend label of a series: known names get their symbol (e.g.
/// `"offload/tension_n"` → `"T"`), others their last part.
pub fn label(name: &str) -> &str {
    const LABELS: [(&str, &str); 20] = [
        (TENSION_N, "tension T"),
        (OFFLOAD_VERTICAL_N, "vertical F_v"),
        (REQUIRED_OFFLOAD_N, "required F_req"),
        (RATED_SPRING_FORCE_N, "rated springs"),
        (OFFLOAD_ERROR_N, "F_req − F_v"),
        (RADIAL_ERROR_N, "F_ε,r"),
        (GEOMETRIC_VERTICAL_ERROR_N, "F_ε,z"),
        (RADIAL_OFFSET_M, "r"),
        (SPRING_EXTENSION_M, "extension"),
        (EFFECTIVE_GRAVITY_MPS2, "felt"),
        (TARGET_GRAVITY_MPS2, "target"),
        ("power/total_w", "total"),
        ("power/joint_w", "joint"),
        ("power/winding_w", "winding"),
        ("velocity/commanded_x_mps", "cmd v_x"),
        ("velocity/actual_x_mps", "v_x"),
        ("velocity/commanded_y_mps", "cmd v_y"),
        ("velocity/actual_y_mps", "v_y"),
        ("velocity/commanded_yaw_radps", "cmd yaw rate"),
        ("velocity/actual_yaw_radps", "yaw rate"),
    ];
    LABELS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, l)| *l)
        .unwrap_or_else(|| name.rsplit('/').next().unwrap_or(name))
}

/// The group of a series name: the part before the first `/`.
pub fn group_of(name: &str) -> &str {
    name.split('/').next().unwrap_or(name)
}

/// Rope tension at the robot T, N.
pub const TENSION_N: &str = "offload/tension_n";
/// Vertical part of the rope force on the robot, the offload F_v, N:
/// `T (p_guide − p_attachment)_z / |p_guide − p_attachment|`.
pub const OFFLOAD_VERTICAL_N: &str = "offload/vertical_n";
/// Reference line: the required offload F_req = m (g − g_target), N.
pub const REQUIRED_OFFLOAD_N: &str = "offload/required_n";
/// Reference line: the springs' rated force, N.
pub const RATED_SPRING_FORCE_N: &str = "offload/rated_spring_n";
/// Offload error F_req − F_v, N: positive when the rope lifts less than
/// required. See the module docs for how it differs from
/// [`GEOMETRIC_VERTICAL_ERROR_N`].
pub const OFFLOAD_ERROR_N: &str = "offload_error/offload_error_n";
/// Horizontal (radial) error force F_ε,r = `|(F_rope)_xy|`, N (paper:
/// F_ε,r = F r/√(r² + h²)).
pub const RADIAL_ERROR_N: &str = "tilt_errors/radial_error_n";
/// The paper's geometric vertical error F_ε,z = T − F_v, N (paper:
/// F_ε,z = F (1 − h/√(r² + h²))): the lift lost to the rope's tilt alone.
pub const GEOMETRIC_VERTICAL_ERROR_N: &str = "tilt_errors/geometric_vertical_error_n";
/// Horizontal distance r between the guide exit and the attachment, m:
/// `r = |(p_attachment − p_guide)_xy|`.
pub const RADIAL_OFFSET_M: &str = "radial_offset/r_m";
/// Spring extension, m.
pub const SPRING_EXTENSION_M: &str = "springs/extension_m";
/// Gravity the robot feels, g − F_v / m, m/s².
pub const EFFECTIVE_GRAVITY_MPS2: &str = "gravity/effective_mps2";
/// Reference line: the target gravity, m/s².
pub const TARGET_GRAVITY_MPS2: &str = "gravity/target_mps2";

/// The series derived from the rope state: r, T, F_v, the offload error,
/// F_ε,r, F_ε,z and the spring extension.
pub fn rope_series(rope: &RopeFrame) -> [(&'static str, f64); 7] {
    let guide_from_attachment = rope.guide_exit_world_m - rope.attachment_world_m;
    let length_m = guide_from_attachment.norm();
    let vertical_n = if length_m > 0.0 {
        rope.tension_n * guide_from_attachment.z / length_m
    } else {
        0.0
    };
    [
        (RADIAL_OFFSET_M, guide_from_attachment.xy().norm()),
        (TENSION_N, rope.tension_n),
        (OFFLOAD_VERTICAL_N, vertical_n),
        (OFFLOAD_ERROR_N, -rope.error_force_world_n.z),
        (RADIAL_ERROR_N, rope.error_force_world_n.xy().norm()),
        (GEOMETRIC_VERTICAL_ERROR_N, rope.tension_n - vertical_n),
        (SPRING_EXTENSION_M, rope.spring_extension_m),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Vector3};
    use std::collections::HashMap;

    #[test]
    fn every_series_name_is_in_a_laid_out_group() {
        for name in [
            TENSION_N,
            OFFLOAD_VERTICAL_N,
            REQUIRED_OFFLOAD_N,
            RATED_SPRING_FORCE_N,
            OFFLOAD_ERROR_N,
            RADIAL_ERROR_N,
            GEOMETRIC_VERTICAL_ERROR_N,
            RADIAL_OFFSET_M,
            SPRING_EXTENSION_M,
            EFFECTIVE_GRAVITY_MPS2,
            TARGET_GRAVITY_MPS2,
        ] {
            assert!(
                PLOT_GROUPS.iter().any(|g| g.name == group_of(name)),
                "{name}"
            );
        }
    }

    #[test]
    fn rope_series_match_the_closed_forms() {
        // Attachment r = 0.15 m beside the guide, h = 1.9 m below it (paper's bound),
        // the required offload 124.08 N (rig walk) against a tension of 117.2 N.
        let (r_m, h_m, tension_n, required_n) = (0.15, 1.9, 117.2, 124.08);
        let length_m = f64::hypot(r_m, h_m);
        let guide = Point3::new(0.0, 0.0, 2.2);
        let attachment = Point3::new(r_m, 0.0, 2.2 - h_m);
        let rope_force = (guide - attachment) / length_m * tension_n;
        let rope = RopeFrame {
            guide_exit_world_m: guide,
            attachment_world_m: attachment,
            tension_n,
            error_force_world_n: rope_force - Vector3::z() * required_n,
            spring_extension_m: 0.4,
        };
        let values: HashMap<_, _> = rope_series(&rope).into_iter().collect();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(values[RADIAL_OFFSET_M], r_m));
        // Paper: F_ε,r = F r / sqrt(r² + h²), F_ε,z = F (1 − h / sqrt(r² + h²)).
        assert!(close(values[RADIAL_ERROR_N], tension_n * r_m / length_m));
        assert!(close(
            values[GEOMETRIC_VERTICAL_ERROR_N],
            tension_n * (1.0 - h_m / length_m)
        ));
        let vertical_n = tension_n * h_m / length_m;
        assert!(close(values[OFFLOAD_VERTICAL_N], vertical_n));
        // The offload error holds the tension's shortfall as well as the tilt.
        assert!(close(values[OFFLOAD_ERROR_N], required_n - vertical_n));
        assert!(close(
            values[OFFLOAD_ERROR_N],
            (required_n - tension_n) + values[GEOMETRIC_VERTICAL_ERROR_N]
        ));
        assert!(close(values[TENSION_N], tension_n));
        assert!(close(values[SPRING_EXTENSION_M], 0.4));
        // The paper's stated bound: F_r ≤ 9.27 N and F_z < 0.37 N at r = 0.15 m.
        assert!(values[RADIAL_ERROR_N] <= 9.27);
        assert!(values[GEOMETRIC_VERTICAL_ERROR_N] < 0.37);
    }
}
