//! The run function of a real sweep: the coupled simulation of a prepared
//! run, reduced to its [`Figures`] (`sweep` and the tests use it; the runner
//! itself takes any function).

use crate::figures::Figures;
use crate::sim::{RunOptions, SimError};

use super::runner::PreparedRun;

/// Run one prepared run of a sweep with the coupled simulation and reduce it
/// to its figures. Nothing is written per run; a blow-up is a failed run too
/// (its message names the time and the cause).
pub fn simulate(run: &PreparedRun) -> Result<Figures, String> {
    let opts = RunOptions::default();
    crate::sim::run_scenario(&run.scenario, &opts)
        .map(|result| Figures::of_run(&run.scenario, &result))
        .map_err(|e: SimError| e.to_string())
}

/// Default worker count of `sweep` and `gap`: the available CPU cores.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
