//! Physical component models of a gravity-offload rig: passive (springs,
//! counterweight) or active (a force-controlled winch).
//!
//! One module per physical component. Each has a parameter struct (serde,
//! documented defaults in SI units, validated on construction), a separate
//! state struct where it has dynamics, and force laws as pure functions that do
//! not depend on any physics engine.
//!
//! The `[rig]` section of a scenario file is [`RigParams`]; its imperfection
//! switches are [`RigSwitches`], listed once in [`switches::SWITCHES`]; every
//! failure is a [`RigError`].

pub mod counterweight;
pub mod error;
pub mod gantry;
pub mod guide;
pub mod load_cell;
pub mod off_vertical;
pub mod offload;
pub mod params;
pub mod rope;
pub mod spring;
pub mod switches;
pub mod system;
pub mod tension_control;
pub mod winch;

pub use error::RigError;
pub use params::{MountParams, OffloadKind, RigParams};
pub use switches::{RigSwitches, SWITCHES, SwitchSpec};
pub use system::{Attachment, Rig, RigEvent, RigOutput};
