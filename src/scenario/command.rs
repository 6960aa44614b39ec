//! `[command]`: what the controller is asked to do, as a piecewise-constant
//! schedule over time.
//!
//! ```toml
//! [[command.schedule]]
//! t_s = 0.0
//! vx_mps = 0.4
//!
//! [[command.schedule]]
//! t_s = 10.0
//! vx_mps = 0.0    # fields not named keep the previous entry's value
//! ```

use serde::{Deserialize, Serialize};

use super::validate::{Bound, Checker, num};

/// Base height commanded when no entry sets one, m: the start height of the
/// paper's base-pose protocol (0.32 m), also the nominal standing height of
/// the built-in Magnecko.
pub const DEFAULT_BASE_HEIGHT_M: f64 = 0.32;

/// Largest commanded planar speed along either axis, m/s.
pub const MAX_SPEED_MPS: f64 = 3.0;
/// Largest commanded yaw rate, rad/s.
pub const MAX_YAW_RATE_RADPS: f64 = 5.0;
/// Largest commanded base height, m.
pub const MAX_BASE_HEIGHT_M: f64 = 2.0;
/// Largest commanded pitch, rad.
pub const MAX_PITCH_RAD: f64 = std::f64::consts::FRAC_PI_2;

/// The command in force at one moment. Velocities are in the base frame
/// (paper: c_loco = (v_Bx, v_By, ψ̇_B)); height and pitch in the local
/// terrain frame (paper: c_base = (r_Bz, θ_B, ψ̇_B)). Walking controllers read
/// the velocities, the pose controller reads height, pitch and yaw rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseCommand {
    /// Forward velocity, m/s.
    pub vx_mps: f64,
    /// Leftward velocity, m/s.
    pub vy_mps: f64,
    /// Yaw rate about z, rad/s.
    pub yaw_rate_radps: f64,
    /// Base height above the floor, m.
    pub base_height_m: f64,
    /// Base pitch, rad (positive nose down, about the base y axis).
    pub pitch_rad: f64,
}

impl Default for BaseCommand {
    /// Stand still at [`DEFAULT_BASE_HEIGHT_M`], level.
    fn default() -> Self {
        BaseCommand {
            vx_mps: 0.0,
            vy_mps: 0.0,
            yaw_rate_radps: 0.0,
            base_height_m: DEFAULT_BASE_HEIGHT_M,
            pitch_rad: 0.0,
        }
    }
}

/// One `[[command.schedule]]` entry: from `t_s` on, the named fields take
/// these values; fields left out keep the previous entry's (the first entry's
/// start from [`BaseCommand::default`]). After loading every entry has every
/// field filled.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandEntry {
    /// Time from which this entry holds, s. Required; the first entry's is
    /// 0 and each later one is strictly greater.
    pub t_s: f64,
    /// Forward velocity, m/s; allowed range [−3, 3].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vx_mps: Option<f64>,
    /// Leftward velocity, m/s; allowed range [−3, 3].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vy_mps: Option<f64>,
    /// Yaw rate, rad/s; allowed range [−5, 5].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_rate_radps: Option<f64>,
    /// Base height, m; allowed range (0, 2].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_height_m: Option<f64>,
    /// Base pitch, rad; allowed range [−π/2, π/2].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch_rad: Option<f64>,
}

impl CommandEntry {
    /// Whether the entry names every field (as every entry does once the
    /// schedule is resolved).
    fn is_complete(&self) -> bool {
        self.vx_mps.is_some()
            && self.vy_mps.is_some()
            && self.yaw_rate_radps.is_some()
            && self.base_height_m.is_some()
            && self.pitch_rad.is_some()
    }

    /// This entry's values on top of `previous`.
    fn over(&self, previous: BaseCommand) -> BaseCommand {
        BaseCommand {
            vx_mps: self.vx_mps.unwrap_or(previous.vx_mps),
            vy_mps: self.vy_mps.unwrap_or(previous.vy_mps),
            yaw_rate_radps: self.yaw_rate_radps.unwrap_or(previous.yaw_rate_radps),
            base_height_m: self.base_height_m.unwrap_or(previous.base_height_m),
            pitch_rad: self.pitch_rad.unwrap_or(previous.pitch_rad),
        }
    }
}

/// `[command]`: the command schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CommandParams {
    /// The entries, in time order. Default: one entry at t = 0 that stands
    /// still at 0.32 m, level.
    pub schedule: Vec<CommandEntry>,
}

impl Default for CommandParams {
    fn default() -> Self {
        CommandParams {
            schedule: vec![CommandEntry::default()],
        }
    }
}

impl CommandParams {
    /// The command in force at time `t_s`: the last entry with
    /// `entry.t_s <= t_s` (the first entry before the schedule starts).
    pub fn at(&self, t_s: f64) -> BaseCommand {
        // Binary search (times increase strictly once validated), then fold
        // from the last entry that names every field: a long schedule costs
        // O(log n) per control step, not O(n).
        let end = self
            .schedule
            .partition_point(|e| e.t_s <= t_s)
            .max(1)
            .min(self.schedule.len());
        let mut start = end;
        while start > 0 {
            start -= 1;
            if self.schedule[start].is_complete() {
                break;
            }
        }
        self.schedule[start..end]
            .iter()
            .fold(BaseCommand::default(), |command, entry| entry.over(command))
    }

    /// Times at which the command changes, s, in order.
    pub fn change_times_s(&self) -> impl Iterator<Item = f64> + '_ {
        self.schedule.iter().map(|e| e.t_s)
    }

    /// Fill every field of every entry with the value in force there.
    /// The base height and pitch are filled in only when some entry gives
    /// one of them (a pose command); otherwise they stay out, and the pose
    /// errors are not reported.
    pub(crate) fn resolve(&mut self) {
        let pose = self.has_pose_command();
        let mut command = BaseCommand::default();
        for entry in &mut self.schedule {
            command = entry.over(command);
            *entry = CommandEntry {
                t_s: entry.t_s,
                vx_mps: Some(command.vx_mps),
                vy_mps: Some(command.vy_mps),
                yaw_rate_radps: Some(command.yaw_rate_radps),
                base_height_m: pose.then_some(command.base_height_m),
                pitch_rad: pose.then_some(command.pitch_rad),
            };
        }
    }

    /// Whether any entry commands a base height or pitch.
    pub fn has_pose_command(&self) -> bool {
        self.schedule
            .iter()
            .any(|e| e.base_height_m.is_some() || e.pitch_rad.is_some())
    }

    pub(crate) fn check(&self, c: &mut Checker) {
        if self.schedule.is_empty() {
            c.push(
                "command.schedule",
                "is empty; expected at least one entry, the first at t_s = 0",
            );
        }
        for (i, entry) in self.schedule.iter().enumerate() {
            let field = |name: &str| format!("command.schedule[{i}].{name}");
            if i == 0 {
                if entry.t_s != 0.0 {
                    c.push(
                        field("t_s"),
                        format!(
                            "value {} is out of range; allowed range [0, 0] s \
                             (the first entry starts the run)",
                            num(entry.t_s)
                        ),
                    );
                }
            } else {
                // Times increase strictly and lie within the longest run.
                c.interval(
                    &field("t_s"),
                    entry.t_s,
                    (self.schedule[i - 1].t_s, Bound::Open),
                    (crate::scenario::sim::MAX_DURATION_S, Bound::Closed),
                    "s (after the previous entry's time)",
                );
            }
            let mut optional =
                |name: &str, value: Option<f64>, lo: f64, hi: f64, open_lo: bool, unit: &str| {
                    if let Some(v) = value {
                        if open_lo {
                            c.open_closed(&field(name), v, lo, hi, unit);
                        } else {
                            c.closed(&field(name), v, lo, hi, unit);
                        }
                    }
                };
            optional(
                "vx_mps",
                entry.vx_mps,
                -MAX_SPEED_MPS,
                MAX_SPEED_MPS,
                false,
                "m/s",
            );
            optional(
                "vy_mps",
                entry.vy_mps,
                -MAX_SPEED_MPS,
                MAX_SPEED_MPS,
                false,
                "m/s",
            );
            optional(
                "yaw_rate_radps",
                entry.yaw_rate_radps,
                -MAX_YAW_RATE_RADPS,
                MAX_YAW_RATE_RADPS,
                false,
                "rad/s",
            );
            optional(
                "base_height_m",
                entry.base_height_m,
                0.0,
                MAX_BASE_HEIGHT_M,
                true,
                "m",
            );
            optional(
                "pitch_rad",
                entry.pitch_rad,
                -MAX_PITCH_RAD,
                MAX_PITCH_RAD,
                false,
                "rad",
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose_protocol() -> CommandParams {
        CommandParams {
            schedule: vec![
                CommandEntry {
                    t_s: 0.0,
                    base_height_m: Some(0.32),
                    pitch_rad: Some(0.0),
                    ..Default::default()
                },
                CommandEntry {
                    t_s: 5.0,
                    pitch_rad: Some(0.5),
                    ..Default::default()
                },
                CommandEntry {
                    t_s: 10.0,
                    pitch_rad: Some(0.0),
                    yaw_rate_radps: Some(0.5),
                    ..Default::default()
                },
            ],
        }
    }

    #[test]
    fn schedule_is_piecewise_constant_and_carries_unset_fields() {
        let schedule = pose_protocol();
        assert_eq!(schedule.at(0.0).pitch_rad, 0.0);
        assert_eq!(schedule.at(4.999).pitch_rad, 0.0);
        assert_eq!(schedule.at(5.0).pitch_rad, 0.5);
        let late = schedule.at(12.0);
        assert_eq!(late.pitch_rad, 0.0);
        assert_eq!(late.yaw_rate_radps, 0.5);
        assert_eq!(late.base_height_m, 0.32, "height carried from t = 0");
        assert_eq!(schedule.at(-1.0), schedule.at(0.0));
    }

    #[test]
    fn resolving_fills_every_field_without_changing_the_command() {
        let schedule = pose_protocol();
        let mut resolved = schedule.clone();
        resolved.resolve();
        for entry in &resolved.schedule {
            assert!(entry.vx_mps.is_some() && entry.pitch_rad.is_some());
        }
        for t_s in [0.0, 2.5, 5.0, 7.0, 10.0, 14.9] {
            assert_eq!(resolved.at(t_s), schedule.at(t_s), "t = {t_s}");
        }
    }

    #[test]
    fn times_must_start_at_zero_and_increase() {
        let mut schedule = pose_protocol();
        schedule.schedule[0].t_s = 1.0;
        schedule.schedule[2].t_s = 5.0;
        let mut c = Checker::default();
        schedule.check(&mut c);
        let fields: Vec<&str> = c.violations.iter().map(|v| v.field.as_str()).collect();
        assert_eq!(
            fields,
            ["command.schedule[0].t_s", "command.schedule[2].t_s"]
        );
    }
}
