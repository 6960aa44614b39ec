//! Names of the time series and of the plots they are drawn in.
//!
//! A series named `"<group>/<name>"` is logged to the entity
//! `<prefix>/plots/<group>/<name>`, and the blueprint draws each group listed in
//! [`PLOT_GROUPS`] in its own time-series view. Series in any other group still
//! appear, in the view titled "other".
//!
//! The rope series (`RADIAL_OFFSET_M` … `SPRING_EXTENSION_M`) are derived by the
//! recorder from [`super::RopeFrame`]; the power and velocity series are the
//! simulation's to provide, under the group names below.

/// Plot of the power terms, W. The simulation logs e.g. `"power/total_w"`,
/// `"power/joint_w"`, `"power/winding_w"`.
pub const POWER: &str = "power";
/// Plot of commanded and actual velocity, m/s or rad/s. The simulation logs e.g.
/// `"velocity/commanded_x_mps"`, `"velocity/actual_x_mps"`.
pub const VELOCITY: &str = "velocity";
/// Plot of the radial offset r between guide exit and attachment, m.
pub const RADIAL_OFFSET: &str = "radial_offset";
/// Plot of the horizontal error force F_r, N.
pub const RADIAL_FORCE: &str = "radial_force";
/// Plot of the vertical error force F_z, N.
pub const VERTICAL_FORCE: &str = "vertical_force";
/// Plot of the offload force (rope tension and its vertical part), N.
pub const OFFLOAD: &str = "offload";
/// Plot of the spring extension, m.
pub const SPRINGS: &str = "springs";

/// The plot groups the blueprint lays out, with their view titles, in order.
pub const PLOT_GROUPS: [(&str, &str); 7] = [
    (POWER, "power [W]"),
    (VELOCITY, "velocity: commanded and actual"),
    (RADIAL_OFFSET, "r: radial offset [m]"),
    (RADIAL_FORCE, "F_r: horizontal error force [N]"),
    (VERTICAL_FORCE, "F_z: vertical error force [N]"),
    (OFFLOAD, "offload force [N]"),
    (SPRINGS, "spring extension [m]"),
];

/// Horizontal distance r between the guide exit and the attachment, m:
/// `r = |(p_attachment − p_guide)_xy|`.
pub const RADIAL_OFFSET_M: &str = "radial_offset/r_m";
/// Horizontal error force F_r = `|(F_error)_xy|`, N (paper: F_r = F r/√(r²+h²)).
pub const RADIAL_FORCE_N: &str = "radial_force/f_r_n";
/// Vertical error force F_z = `−(F_error)_z`, N: positive when the rope lifts less
/// than the target (paper: F_z = F (1 − h/√(r²+h²)) at constant tension F).
pub const VERTICAL_FORCE_N: &str = "vertical_force/f_z_n";
/// Rope tension at the robot, N.
pub const TENSION_N: &str = "offload/tension_n";
/// Vertical part of the rope force on the robot, N: `T (p_guide − p_attachment)_z / |p_guide − p_attachment|`.
pub const OFFLOAD_VERTICAL_N: &str = "offload/vertical_n";
/// Spring extension, m.
pub const SPRING_EXTENSION_M: &str = "springs/extension_m";
