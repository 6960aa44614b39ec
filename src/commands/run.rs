//! `offload-twin run [FILE] [--out DIR] [--duration-s S] [--no-record] [--set PATH=VALUE]...`:
//! run one scenario (the built-in rig walk without FILE), print a short
//! summary table, and write `DIR/summary.json`, `DIR/timeseries.csv` and
//! `DIR/recording.rrd`.
//!
//! Exit codes: 0 the run completed, 1 the simulation blew up (the message
//! gives the time and the cause; the files so far are kept), 2 bad input.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::figures::Figure;
use crate::scenario::{OverrideArgs, Scenario};
use crate::sim::{self, RunOptions, SimError, Summary};

/// Arguments of `run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// The scenario file, or the name of a built-in scenario; without it the
    /// paper's lunar rig walk (`magnecko-moon-rig-walk`).
    pub file: Option<PathBuf>,
    /// Output folder (default: the scenario's `output.dir`, `runs/<name>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run length in seconds instead of the scenario's `sim.duration_s`.
    #[arg(long = "duration-s", value_name = "S")]
    pub duration_s: Option<f64>,
    /// Do not write `recording.rrd`.
    #[arg(long = "no-record")]
    pub no_record: bool,
    /// Field overrides.
    #[command(flatten)]
    pub overrides: OverrideArgs,
}

/// `value` with `decimals` decimals and the unit of `figure` (from the
/// figure registry).
fn with_unit(figure: Figure, value: f64, decimals: usize) -> String {
    format!("{value:.decimals$} {}", figure.unit())
}

/// The summary as a short table, one quantity per line; the figures carry
/// their units from [`crate::figures`].
pub fn summary_table(s: &Summary) -> String {
    use Figure as F;
    let mut rows: Vec<(&str, String)> = vec![
        (
            "scenario",
            format!("{} ({}, {})", s.scenario, s.mode, s.controller),
        ),
        ("duration", with_unit(F::DurationS, s.duration_s, 3)),
        (
            "fell",
            match s.fall_time_s {
                Some(t) => format!("yes, at {t:.3} s"),
                None => "no".to_owned(),
            },
        ),
        (
            "mean power",
            match (s.mean_power_w, s.mean_winding_power_w) {
                (Some(total), Some(winding)) => format!(
                    "{} (joint {}, winding {})",
                    with_unit(F::MeanPowerW, total, 2),
                    with_unit(F::MeanJointPowerW, s.mean_joint_power_w, 2),
                    with_unit(F::MeanWindingPowerW, winding, 2)
                ),
                _ => format!(
                    "joint {}; winding loss not configured (no motor data), so no total",
                    with_unit(F::MeanJointPowerW, s.mean_joint_power_w, 2)
                ),
            },
        ),
        (
            "velocity error",
            format!(
                "{:.3} ± {}",
                s.velocity_error_mean_mps,
                with_unit(F::VelocityErrorStdMps, s.velocity_error_std_mps, 3)
            ),
        ),
        (
            "settled",
            match (
                s.settled_mean_power_w,
                s.settled_velocity_error_mean_mps,
                s.settled_velocity_error_std_mps,
            ) {
                (Some(p), Some(e), Some(sd)) => format!(
                    "t > {} s: power {p:.2} W, velocity error {e:.4} m/s, spread {sd:.4} m/s \
                     (walk criterion: both < 0.05)",
                    crate::sim::metrics::SETTLE_S
                ),
                _ => "– (the run is no longer than the settling time)".to_owned(),
            },
        ),
        (
            "effective gravity",
            format!(
                "{} (target {:.3})",
                with_unit(F::EffectiveGravityMps2, s.effective_gravity_mps2, 3),
                s.target_gravity_mps2
            ),
        ),
    ];
    rows.insert(
        5,
        (
            "forward velocity",
            format!(
                "{:.3} m/s (mean of the second half)",
                s.forward_velocity_mean_mps
            ),
        ),
    );
    if let (Some(h), Some(p)) = (s.base_height_error_mean_m, s.pitch_error_mean_rad) {
        rows.insert(
            6,
            (
                "pose error",
                format!(
                    "height {h:.4} m, pitch {p:.4} rad, yaw rate {:.3} rad/s (means)",
                    s.yaw_rate_error_mean_radps
                ),
            ),
        );
    }
    if s.mode == "rig" {
        rows.extend([
            (
                "offload",
                format!(
                    "mean {}, min {}, max {} (required {})",
                    with_unit(F::MeanOffloadN, s.mean_offload_n, 2),
                    with_unit(F::MinOffloadN, s.min_offload_n, 2),
                    with_unit(F::MaxOffloadN, s.max_offload_n, 2),
                    with_unit(F::RequiredOffloadN, s.required_offload_n, 2)
                ),
            ),
            (
                "max radial offset r",
                with_unit(F::MaxRadialOffsetM, s.max_radial_offset_m, 4),
            ),
            (
                "max tilt F_ε,r / F_ε,z",
                format!(
                    "{} / {}",
                    with_unit(F::MaxRadialErrorN, s.max_radial_error_n, 3),
                    with_unit(
                        F::MaxGeometricVerticalErrorN,
                        s.max_geometric_vertical_error_n,
                        3
                    )
                ),
            ),
            (
                "max |offload error|",
                format!(
                    "{} (required − vertical force)",
                    with_unit(F::MaxAbsOffloadErrorN, s.max_abs_offload_error_n, 2)
                ),
            ),
        ]);
    }
    if let Some(w) = &s.winch {
        rows.push((
            "winch",
            format!(
                "set point {:.2} N; drew {} ({}); saturated {} times, {}{}",
                w.set_point_n,
                with_unit(F::WinchEnergyJ, w.energy_drawn_j, 1),
                with_unit(F::WinchMeanPowerW, w.mean_electrical_power_w, 2),
                w.saturations,
                with_unit(F::WinchSaturatedS, w.saturated_s, 3),
                w.first_saturation_s
                    .map_or(String::new(), |t| format!(", first at {t:.3} s"))
            ),
        ));
    }
    for x in &s.joint_speed_over_limit {
        rows.push((
            "velocity limit",
            format!(
                "{} reached {:.2} rad/s, over its {:.2} rad/s limit for {:.3} s (reported, not enforced)",
                x.joint, x.max_speed_radps, x.limit_radps, x.time_over_s
            ),
        ));
    }
    rows.push((
        "speed",
        format!(
            "{:.0} steps/s, {:.1}x real time",
            s.steps_per_s, s.real_time_factor
        ),
    ));
    if let Some(b) = &s.blow_up {
        rows.push(("STOPPED", format!("at {:.4} s: {}", b.t_s, b.cause)));
    }
    let width = rows.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
    rows.iter()
        .map(|(k, v)| format!("  {k:<width$}  {v}\n"))
        .collect()
}

fn run_inner(args: &RunArgs) -> Result<(ExitCode, PathBuf), anyhow::Error> {
    let scenario = Scenario::open(args.file.as_deref(), &args.overrides.set)?;
    let out: PathBuf = args
        .out
        .clone()
        .unwrap_or_else(|| scenario.output.dir.clone());
    let record = scenario.output.record && !args.no_record;
    let files = written_files(&out, scenario.output.timeseries, record);
    // Files this run will not write but an earlier run left in `out`: say so,
    // so that nobody reads an old time series next to a new summary.
    for note in stale_files(&out, scenario.output.timeseries, record) {
        crate::errln!("{note}");
    }
    let opts = RunOptions {
        duration_s: args.duration_s,
        ..RunOptions::to_dir(&out, record)
    };
    match sim::run_scenario(&scenario, &opts) {
        Ok(result) => {
            crate::outln!("{}", setup_line(&result.notes));
            crate::out!("{}", summary_table(&result.summary));
            let s = &result.summary;
            if s.mode == "rig" {
                let off =
                    (s.effective_gravity_mps2 - s.target_gravity_mps2) / s.target_gravity_mps2;
                if off.abs() > crate::sim::build::GRAVITY_WARNING_FRACTION {
                    crate::errln!(
                        "warning: the effective gravity on the rig was {:.3} m/s², {:+.1} % off the target {:.3} m/s²",
                        s.effective_gravity_mps2,
                        100.0 * off,
                        s.target_gravity_mps2
                    );
                }
            }
            crate::out!("{files}");
            Ok((ExitCode::SUCCESS, out))
        }
        Err(SimError::BlowUp {
            t_s,
            cause,
            partial,
        }) => {
            if let Some(partial) = partial {
                crate::out!("{}", summary_table(&partial.summary));
                crate::out!("{files}");
            }
            crate::errln!("error: simulation stopped at t = {t_s:.4} s: {cause}");
            crate::errln!("(everything up to then is kept in {})", out.display());
            Ok((ExitCode::from(1), out))
        }
        Err(e) if e.is_bad_input() => Err(e.into()),
        Err(e) => {
            crate::errln!("error: {e}");
            Ok((ExitCode::from(1), out))
        }
    }
}

/// One line summing up what building the run did (URDF repairs, feet,
/// warnings), or that there was nothing to say.
pub fn setup_line(notes: &[String]) -> String {
    if notes.is_empty() {
        "  set-up             no repairs, no warnings".to_owned()
    } else {
        format!("  set-up             {}", notes.join("; "))
    }
}

/// The "wrote FILE" lines for the files a run writes into `out`: the
/// summary always, the time series only with `output.timeseries`, the
/// recording only when recording.
fn written_files(out: &Path, timeseries: bool, record: bool) -> String {
    let mut lines = format!(
        "wrote {} (timing: {})\n",
        out.join(sim::SUMMARY_FILE).display(),
        out.join(sim::TIMING_FILE).display()
    );
    if timeseries {
        lines += &format!("wrote {}\n", out.join(sim::TIMESERIES_FILE).display());
    }
    if record {
        let rrd = out.join(sim::RECORDING_FILE);
        lines += &format!("wrote {}  (view: rerun {})\n", rrd.display(), rrd.display());
    }
    lines
}

/// A note for each output file that exists in `out` from an earlier run but
/// that this run will not write (its output switched off). The files are
/// left alone: they are the user's.
fn stale_files(out: &Path, timeseries: bool, record: bool) -> Vec<String> {
    [
        (
            sim::TIMESERIES_FILE,
            timeseries,
            "output.timeseries = false",
        ),
        (sim::RECORDING_FILE, record, "no recording"),
    ]
    .into_iter()
    .filter(|(file, written, _)| !written && out.join(file).exists())
    .map(|(file, _, why)| {
        format!(
            "note: {} is from an earlier run ({why} in this one); it is not updated",
            out.join(file).display()
        )
    })
    .collect()
}

/// Run `run`.
pub fn run(args: &RunArgs) -> ExitCode {
    match run_inner(args) {
        Ok((code, _)) => code,
        Err(error) => {
            crate::errln!("error: {}", crate::console::error_text(&error));
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_files_written_are_reported() {
        let out = Path::new("runs/x");
        let all = written_files(out, true, true);
        for file in [sim::SUMMARY_FILE, sim::TIMESERIES_FILE, sim::RECORDING_FILE] {
            assert!(all.contains(file), "{all}");
        }
        let summary_only = written_files(out, false, false);
        assert_eq!(summary_only.lines().count(), 1, "{summary_only}");
        assert!(summary_only.contains(sim::SUMMARY_FILE));
        assert!(!written_files(out, false, true).contains(sim::TIMESERIES_FILE));
    }

    #[test]
    fn files_left_by_an_earlier_run_are_noted_when_not_rewritten() {
        let out = std::env::temp_dir().join(format!("ot-stale-{}", std::process::id()));
        std::fs::create_dir_all(&out).unwrap();
        assert!(
            stale_files(&out, false, false).is_empty(),
            "nothing there yet"
        );
        std::fs::write(out.join(sim::TIMESERIES_FILE), "t_s\n").unwrap();
        std::fs::write(out.join(sim::RECORDING_FILE), "").unwrap();
        let notes = stale_files(&out, false, true);
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(notes[0].contains(sim::TIMESERIES_FILE), "{notes:?}");
        assert_eq!(stale_files(&out, false, false).len(), 2);
        assert!(stale_files(&out, true, true).is_empty(), "both rewritten");
        std::fs::remove_dir_all(&out).unwrap();
    }
}
