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

/// The built-in name `spec` stands for: only the bare name itself. A path
/// (`scenarios/NAME.toml`, `NAME.toml`) is a file, never a built-in, so a
/// missing file is an error rather than a silent fallback.
pub fn find(spec: &str) -> Option<&'static str> {
    BUILTIN_SCENARIOS
        .iter()
        .map(|(name, _)| *name)
        .find(|name| *name == spec)
}

/// The built-in scenario whose name is the file stem of `path`, for the
/// hint of a missing file (`scenarios/NAME.toml` when the bare `NAME` was
/// meant).
pub fn named_like(path: &std::path::Path) -> Option<&'static str> {
    let stem = path.file_stem()?.to_str()?;
    BUILTIN_SCENARIOS
        .iter()
        .map(|(name, _)| *name)
        .find(|name| *name == stem)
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
