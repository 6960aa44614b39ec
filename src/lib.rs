//! offload-twin: the coupled rig + robot simulation, scenarios and the command
//! line behind the `offload-twin` binary.

pub mod bench;
pub mod calibrate;
pub mod cli;
pub mod commands;
pub mod console;
pub mod figures;
pub mod gap;
pub mod import;
pub mod optimize;
pub mod plot;
pub mod record;
pub mod scenario;
pub mod sim;
pub mod sweep;
