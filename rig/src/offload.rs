//! Which offload architecture pulls on the rope (`rig.offload`).

use serde::{Deserialize, Serialize};

/// Which offload architecture pulls on the rope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OffloadKind {
    /// Constant-force spring pack (the paper's rig).
    #[default]
    Springs,
    /// A counterweight over a pulley (design alternative).
    Counterweight,
    /// An active offload: a motorised winch holding the rope tension with a
    /// force controller (`rig::winch`, `rig::load_cell`,
    /// `rig::tension_control`), like NASA's ARGOS.
    Active,
    /// An ideal active offload: an exactly vertical constant force equal to the
    /// spring pack's rated force, no dynamics, no gantry.
    Ideal,
}
