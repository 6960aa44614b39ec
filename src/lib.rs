//! offload-twin: the coupled rig + robot simulation, scenarios and the command
//! line behind the `offload-twin` binary.

pub mod bench_cmd;
pub mod calibrate;
pub mod calibrate_cmd;
pub mod check_cmd;
pub mod cli;
pub mod errors_cmd;
pub mod gap;
pub mod gap_cmd;
pub mod identify_cmd;
pub mod merge_cmd;
pub mod plot;
pub mod plot_cmd;
pub mod record;
pub mod robot_cmd;
pub mod run_cmd;
pub mod scenario;
pub mod sim;
pub mod sweep;
pub mod sweep_cmd;
