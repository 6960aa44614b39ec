//! `[environment]`: the gravity the robot lives in, and whether the rig is
//! there to make Earth gravity feel like another one.

use serde::{Deserialize, Serialize};

use super::validate::{Bound, Checker};

/// Standard gravity on Earth, m/s²: the robot crate's one definition, the value
/// the seed paper uses for g_E (paper, gravity-levels table: Earth 9.81 m/s²). In
/// mode `rig` every link feels this gravity; the rig takes part of it off the
/// base.
pub use robot::EARTH_GRAVITY_MPS2;

/// Lunar surface gravity, m/s² (paper, gravity-levels table: Moon 1.62).
pub const MOON_GRAVITY_MPS2: f64 = 1.62;

/// Highest gravity accepted in mode `ideal`, m/s²: above the paper's
/// super-Earth level (19.62 m/s²) with margin.
pub const MAX_IDEAL_GRAVITY_MPS2: f64 = 30.0;

/// Lowest gravity accepted (ideal gravity, rig target), m/s²: the
/// controllers scale their gaits and capture points with gravity and need it
/// positive (the runner refuses 0), and the walk controller's gait
/// adaptation is floored here; below it, a subnormal gravity such as 5e-324
/// made the walk output NaN.
pub const MIN_GRAVITY_MPS2: f64 = 1e-3;

/// The environment of a run, as validated.
///
/// In a file:
///
/// ```toml
/// [environment]
/// mode = "ideal"          # or "rig"
/// gravity_mps2 = 1.62     # mode "ideal" only; default 9.81
/// # target_gravity_mps2 = 1.62   # mode "rig" only; required there
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "EnvironmentFile", into = "EnvironmentFile")]
pub enum Environment {
    /// Uniform gravity on every link and no rig.
    Ideal {
        /// Gravity along −z on every link, m/s². Default 9.81
        /// ([`EARTH_GRAVITY_MPS2`]); allowed range [0.001, 30].
        gravity_mps2: f64,
    },
    /// Earth gravity ([`EARTH_GRAVITY_MPS2`]) on every link, plus the
    /// offload rig on the base, which is meant to make the robot feel
    /// `target_gravity_mps2`.
    Rig {
        /// The gravity the rig is meant to simulate, m/s². Required; allowed
        /// range [0.001, 9.81). Used to judge the rig (effective against target
        /// gravity) and by gravity-scaled controllers; the physics itself
        /// only sees Earth gravity and the rope.
        target_gravity_mps2: f64,
    },
}

impl Default for Environment {
    /// Mode `ideal` at Earth gravity.
    fn default() -> Self {
        Environment::Ideal {
            gravity_mps2: EARTH_GRAVITY_MPS2,
        }
    }
}

impl Environment {
    /// The gravity every link feels in the simulation, m/s² (along −z).
    pub fn world_gravity_mps2(&self) -> f64 {
        match *self {
            Environment::Ideal { gravity_mps2 } => gravity_mps2,
            Environment::Rig { .. } => EARTH_GRAVITY_MPS2,
        }
    }

    /// The gravity the run is meant to represent, m/s²: the world gravity in
    /// mode `ideal`, the rig's target in mode `rig`.
    pub fn target_gravity_mps2(&self) -> f64 {
        match *self {
            Environment::Ideal { gravity_mps2 } => gravity_mps2,
            Environment::Rig {
                target_gravity_mps2,
            } => target_gravity_mps2,
        }
    }

    /// Whether the offload rig is part of the run.
    pub fn has_rig(&self) -> bool {
        matches!(self, Environment::Rig { .. })
    }

    pub(crate) fn check(&self, c: &mut Checker) {
        match *self {
            Environment::Ideal { gravity_mps2 } => c.closed(
                "environment.gravity_mps2",
                gravity_mps2,
                MIN_GRAVITY_MPS2,
                MAX_IDEAL_GRAVITY_MPS2,
                "m/s²",
            ),
            Environment::Rig {
                target_gravity_mps2,
            } => c.interval(
                "environment.target_gravity_mps2",
                target_gravity_mps2,
                (MIN_GRAVITY_MPS2, Bound::Closed),
                (EARTH_GRAVITY_MPS2, Bound::Open),
                &format!(
                    "m/s² (the rig can only take gravity away from Earth's {EARTH_GRAVITY_MPS2})"
                ),
            ),
        }
    }
}

/// The two modes of `[environment]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnvironmentMode {
    /// Uniform gravity, no rig.
    #[default]
    Ideal,
    /// Earth gravity plus the offload rig.
    Rig,
}

/// `[environment]` as written in a file: one flat table, so that every field
/// error carries its own path and line.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct EnvironmentFile {
    mode: EnvironmentMode,
    #[serde(skip_serializing_if = "Option::is_none")]
    gravity_mps2: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    target_gravity_mps2: Option<f64>,
}

impl TryFrom<EnvironmentFile> for Environment {
    type Error = String;

    /// `gravity_mps2` is the gravity on every link and `target_gravity_mps2`
    /// the gravity the run stands for, in both modes. Each mode fixes one of
    /// them (rig: the world has Earth gravity; ideal: the target is the world
    /// gravity), so the other field may be given only with that value; this
    /// lets `--set environment.mode=...` switch a file's mode.
    fn try_from(file: EnvironmentFile) -> Result<Self, Self::Error> {
        match file.mode {
            EnvironmentMode::Ideal => {
                let gravity_mps2 = file.gravity_mps2.unwrap_or(EARTH_GRAVITY_MPS2);
                match file.target_gravity_mps2 {
                    Some(target) if target != gravity_mps2 => Err(format!(
                        "mode \"ideal\" simulates `gravity_mps2` = {gravity_mps2} m/s² itself, \
                         so `target_gravity_mps2` = {target} contradicts it; \
                         use mode \"rig\" for a rig that targets {target} m/s²"
                    )),
                    _ => Ok(Environment::Ideal { gravity_mps2 }),
                }
            }
            EnvironmentMode::Rig => {
                if let Some(gravity) = file.gravity_mps2
                    && gravity != EARTH_GRAVITY_MPS2
                {
                    return Err(format!(
                        "mode \"rig\" always has Earth gravity, {EARTH_GRAVITY_MPS2} m/s², on every \
                         link, so `gravity_mps2` = {gravity} contradicts it; set \
                         `target_gravity_mps2`, allowed range [{MIN_GRAVITY_MPS2}, {EARTH_GRAVITY_MPS2}) m/s²"
                    ));
                }
                match file.target_gravity_mps2 {
                    Some(target_gravity_mps2) => Ok(Environment::Rig {
                        target_gravity_mps2,
                    }),
                    None => Err(format!(
                        "mode \"rig\" needs `target_gravity_mps2`, \
                         allowed range [{MIN_GRAVITY_MPS2}, {EARTH_GRAVITY_MPS2}) m/s²"
                    )),
                }
            }
        }
    }
}

impl From<Environment> for EnvironmentFile {
    fn from(environment: Environment) -> Self {
        match environment {
            Environment::Ideal { gravity_mps2 } => EnvironmentFile {
                mode: EnvironmentMode::Ideal,
                gravity_mps2: Some(gravity_mps2),
                target_gravity_mps2: None,
            },
            Environment::Rig {
                target_gravity_mps2,
            } => EnvironmentFile {
                mode: EnvironmentMode::Rig,
                gravity_mps2: None,
                target_gravity_mps2: Some(target_gravity_mps2),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rig_mode_feels_earth_gravity_and_targets_its_own() {
        let env = Environment::Rig {
            target_gravity_mps2: MOON_GRAVITY_MPS2,
        };
        assert_eq!(env.world_gravity_mps2(), EARTH_GRAVITY_MPS2);
        assert_eq!(env.target_gravity_mps2(), MOON_GRAVITY_MPS2);
        assert!(env.has_rig());
    }

    #[test]
    fn rig_target_must_be_below_earth_gravity() {
        for bad in [0.0, EARTH_GRAVITY_MPS2, 12.0, -1.0] {
            let mut c = Checker::default();
            Environment::Rig {
                target_gravity_mps2: bad,
            }
            .check(&mut c);
            assert_eq!(c.violations.len(), 1, "target {bad} accepted");
            assert_eq!(c.violations[0].field, "environment.target_gravity_mps2");
        }
        let mut c = Checker::default();
        Environment::Rig {
            target_gravity_mps2: 3.73,
        }
        .check(&mut c);
        assert!(c.violations.is_empty());
    }

    #[test]
    fn the_other_modes_field_must_agree_with_this_mode() {
        let file = |mode, gravity_mps2, target_gravity_mps2| EnvironmentFile {
            mode,
            gravity_mps2,
            target_gravity_mps2,
        };
        use EnvironmentMode::{Ideal, Rig};
        // Contradictions.
        assert!(Environment::try_from(file(Ideal, None, Some(1.62))).is_err());
        assert!(Environment::try_from(file(Rig, Some(1.62), Some(1.62))).is_err());
        assert!(Environment::try_from(file(Rig, None, None)).is_err());
        // Agreements: the rig's world is at 9.81, the ideal target is the world.
        assert_eq!(
            Environment::try_from(file(Rig, Some(9.81), Some(1.62))),
            Ok(Environment::Rig {
                target_gravity_mps2: 1.62
            })
        );
        assert_eq!(
            Environment::try_from(file(Ideal, Some(1.62), Some(1.62))),
            Ok(Environment::Ideal { gravity_mps2: 1.62 })
        );
    }
}
