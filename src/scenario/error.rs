//! Errors from reading and validating a scenario.
//!
//! Every error says where the offending value came from (the file and its
//! 1-based line, or the `--set` argument that supplied it), the dotted path of
//! the field (`sim.dt_s`, `robot.ballast[0].mass_kg`), and what would have been
//! accepted (the allowed range, or the expected field names with a
//! "did you mean" suggestion).

use std::fmt;
use std::path::PathBuf;

/// Where a value in a scenario came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// A line of the scenario file (`origin` is the file name as given).
    File {
        /// The file name, or the built-in scenario's name.
        origin: String,
        /// 1-based line of the offending key or value; `None` where the value
        /// is absent from the file (a required field that was left out).
        line: Option<usize>,
    },
    /// A `--set PATH=VALUE` override from the command line.
    Override {
        /// The scenario the override was applied to.
        origin: String,
        /// The override exactly as given, `PATH=VALUE`.
        arg: String,
    },
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::File {
                origin,
                line: Some(line),
            } => write!(f, "{origin}, line {line}"),
            Location::File { origin, line: None } => write!(f, "{origin}"),
            Location::Override { origin, arg } => {
                write!(f, "`--set {arg}` (applied to {origin})")
            }
        }
    }
}

/// One field of a scenario that could not be accepted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// Where the value came from.
    pub location: Location,
    /// Dotted path of the field, e.g. `robot.ballast[0].mass_kg`; empty for
    /// the document's top level.
    pub field: String,
    /// What is wrong and what is allowed, e.g.
    /// "value 0.5 is out of range; allowed 0.0001 ..= 0.01 s".
    pub message: String,
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.location, self.message)
        } else {
            write!(
                f,
                "{}: field `{}`: {}",
                self.location, self.field, self.message
            )
        }
    }
}

/// A list of [`FieldError`]s, displayed one per line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldErrors(pub Vec<FieldError>);

impl fmt::Display for FieldErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, error) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{error}")?;
        }
        Ok(())
    }
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The scenario file could not be read.
    #[error("cannot read scenario file {}: {source}{hint}", path.display())]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
        /// What was perhaps meant (a built-in scenario's bare name), or empty.
        hint: String,
    },
    /// The file is not valid TOML.
    #[error("{origin}, line {line}, column {column}: invalid TOML{key}: {message}")]
    Syntax {
        /// The file name, or the built-in scenario's name.
        origin: String,
        /// 1-based line of the syntax error.
        line: usize,
        /// 1-based column (in characters) of the syntax error.
        column: usize,
        /// ` at key `sim.seed`` (or the table header) written on that line,
        /// or empty.
        key: String,
        /// The parser's description of the problem.
        message: String,
    },
    /// A `--set` argument is malformed (no `=`, an empty or unparsable
    /// path, or a path that runs through a value that is not a table).
    #[error("`--set {arg}`: {message}")]
    Override {
        /// The override exactly as given.
        arg: String,
        /// What is wrong with it and what form is expected.
        message: String,
    },
    /// There is no built-in scenario of that name.
    #[error("no built-in scenario named `{name}`{suggestion}; available: {available}")]
    UnknownBuiltin {
        /// The name asked for.
        name: String,
        /// " (did you mean `x`?)" or empty.
        suggestion: String,
        /// The built-in names, comma separated.
        available: String,
    },
    /// One or more fields have a wrong type, an unknown name, or a value out
    /// of its allowed range, or fields contradict each other.
    #[error("{0}")]
    Invalid(FieldErrors),
}

impl ScenarioError {
    /// The field errors, if this is an [`ScenarioError::Invalid`] error.
    pub fn field_errors(&self) -> &[FieldError] {
        match self {
            ScenarioError::Invalid(errors) => &errors.0,
            _ => &[],
        }
    }
}

/// A rule of a scenario that a field's value breaks, before it is tied to a
/// place in a file. [`crate::scenario::Scenario::validate`] returns these; the
/// loader turns each into a [`FieldError`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Violation {
    /// Dotted path of the field, e.g. `sim.dt_s`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "field `{}`: {}", self.field, self.message)
    }
}
