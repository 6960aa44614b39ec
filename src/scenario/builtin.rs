//! The scenario files in `scenarios/`, built into the binary so that a run
//! needs no file.

use super::error::ScenarioError;
use super::loader::did_you_mean;

/// The scenario used when a command is given no file: the paper's lunar rig
/// walk.
pub const DEFAULT_SCENARIO: &str = "magnecko-moon-rig-walk";

/// Every built-in scenario: its name and the text of `scenarios/NAME.toml`.
pub const BUILTIN_SCENARIOS: &[(&str, &str)] = &[
    (
        "magnecko-earth-walk",
        include_str!("../../scenarios/magnecko-earth-walk.toml"),
    ),
    (
        "magnecko-moon-ideal-walk",
        include_str!("../../scenarios/magnecko-moon-ideal-walk.toml"),
    ),
    (
        "magnecko-moon-rig-walk",
        include_str!("../../scenarios/magnecko-moon-rig-walk.toml"),
    ),
    (
        "magnecko-moon-rig-pose",
        include_str!("../../scenarios/magnecko-moon-rig-pose.toml"),
    ),
];

/// The built-in name `spec` stands for: the name itself, or a
/// `scenarios/NAME.toml`-style path to one.
pub fn find(spec: &str) -> Option<&'static str> {
    let stem = std::path::Path::new(spec).file_stem()?.to_str()?;
    BUILTIN_SCENARIOS
        .iter()
        .map(|(name, _)| *name)
        .find(|name| *name == spec || *name == stem)
}

/// The text of a built-in scenario.
pub fn text(name: &str) -> Result<&'static str, ScenarioError> {
    BUILTIN_SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
        .ok_or_else(|| {
            let names = BUILTIN_SCENARIOS.iter().map(|(n, _)| *n);
            ScenarioError::UnknownBuiltin {
                name: name.to_owned(),
                suggestion: did_you_mean(name, names.clone())
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default(),
                available: names.collect::<Vec<_>>().join(", "),
            }
        })
}
