//! Reading a scenario: parse the TOML keeping spans, apply `--set`
//! overrides, deserialize with the field path of any error, and tie every
//! error to the file line or the `--set` argument it came from.

use std::fmt;
use std::ops::Range;

use toml_edit::{Document, DocumentMut, Item, Table, Value};

use super::error::{FieldError, FieldErrors, Location, ScenarioError, Violation};

/// One step of a dotted field path: a table key or an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    /// A key of a table.
    Key(String),
    /// An index into an array.
    Index(usize),
}

/// A dotted field path such as `robot.ballast[0].mass_kg`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FieldPath(pub Vec<Segment>);

impl FieldPath {
    /// Parse `a.b[2].c`. Keys are bare TOML keys (letters, digits, `_`, `-`).
    pub fn parse(text: &str) -> Result<FieldPath, String> {
        let mut segments = Vec::new();
        if text.trim().is_empty() {
            return Err("the field path is empty".to_owned());
        }
        for part in text.trim().split('.') {
            let (key, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if key.is_empty()
                || !key
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(format!(
                    "`{part}` is not a field name; expected a path like `sim.dt_s` \
                     or `command.schedule[1].vx_mps`"
                ));
            }
            segments.push(Segment::Key(key.to_owned()));
            while !rest.is_empty() {
                let close = rest
                    .find(']')
                    .ok_or_else(|| format!("`{part}` lacks a `]`"))?;
                let index = rest[1..close].parse::<usize>().map_err(|_| {
                    format!(
                        "`{}` is not an array index; expected `[0]`, `[1]`, …",
                        &rest[..=close]
                    )
                })?;
                segments.push(Segment::Index(index));
                rest = &rest[close + 1..];
                if !rest.is_empty() && !rest.starts_with('[') {
                    return Err(format!("`{part}`: expected `.` or `[` after `]`"));
                }
            }
        }
        Ok(FieldPath(segments))
    }

    /// Whether `self` is `other` or one of its ancestors.
    pub fn is_prefix_of(&self, other: &FieldPath) -> bool {
        other.0.len() >= self.0.len() && other.0[..self.0.len()] == self.0[..]
    }

    fn with_key(&self, key: &str) -> FieldPath {
        let mut path = self.clone();
        path.0.push(Segment::Key(key.to_owned()));
        path
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, segment) in self.0.iter().enumerate() {
            match segment {
                Segment::Key(key) if i == 0 => write!(f, "{key}")?,
                Segment::Key(key) => write!(f, ".{key}")?,
                Segment::Index(index) => write!(f, "[{index}]")?,
            }
        }
        Ok(())
    }
}

/// A parsed `--set PATH=VALUE`.
#[derive(Debug, Clone)]
pub struct Override {
    /// The argument as given.
    pub arg: String,
    /// The field it sets.
    pub path: FieldPath,
    value: Value,
}

impl Override {
    /// Parse `PATH=VALUE`. The value is read as a TOML value (`0.001`,
    /// `true`, `"text"`, `[1, 2]`, `{ a = 1 }`); what does not parse as one is
    /// taken as a string, so `--set robot.urdf=robots/x.urdf` needs no quotes.
    pub fn parse(arg: &str) -> Result<Override, ScenarioError> {
        let bad = |message: String| ScenarioError::Override {
            arg: arg.to_owned(),
            message,
        };
        let (path, value) = arg
            .split_once('=')
            .ok_or_else(|| bad("expected `PATH=VALUE`, e.g. `--set sim.dt_s=0.001`".to_owned()))?;
        let path = FieldPath::parse(path).map_err(bad)?;
        let value_text = value.trim();
        let digits = value_text.strip_prefix(['-', '+']).unwrap_or(value_text);
        let looks_integer = !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit());
        let value = match value_text.parse::<Value>() {
            Ok(value) => value,
            // A whole number that TOML cannot hold is an error, not a string.
            Err(_) if looks_integer => {
                return Err(bad(format!(
                    "value {value_text} is out of range; allowed range [{}, {}] \
                     (TOML integers are 64-bit signed)",
                    i64::MIN,
                    i64::MAX
                )));
            }
            Err(_) => Value::from(value_text),
        };
        Ok(Override {
            arg: arg.to_owned(),
            path,
            value,
        })
    }

    fn apply(&self, doc: &mut DocumentMut) -> Result<(), ScenarioError> {
        set_in_item(doc.as_item_mut(), &self.path.0, self.value.clone()).map_err(|message| {
            ScenarioError::Override {
                arg: self.arg.clone(),
                message,
            }
        })
    }
}

/// Set `value` at `path` below `item`, creating missing tables on the way.
fn set_in_item(item: &mut Item, path: &[Segment], value: Value) -> Result<(), String> {
    let Some((first, rest)) = path.split_first() else {
        return Ok(());
    };
    match first {
        Segment::Key(key) => {
            let inline_parent = item.is_value();
            let table = item
                .as_table_like_mut()
                .ok_or_else(|| format!("cannot set `{key}` inside a value that is not a table"))?;
            if rest.is_empty() {
                table.insert(key, Item::Value(value));
                return Ok(());
            }
            if table.get(key).is_none() {
                if let [Segment::Index(index)] = rest {
                    // A list the file does not write has its default, which
                    // this layer does not know: one element cannot be set.
                    return Err(format!(
                        "`{key}` is not written in the file, so it has its default; \
                         to change element [{index}] set the whole list, e.g. `{key}=[…]`"
                    ));
                }
                let new = if let Some(Segment::Index(_)) = rest.first() {
                    if inline_parent {
                        Item::Value(Value::Array(toml_edit::Array::new()))
                    } else {
                        Item::ArrayOfTables(toml_edit::ArrayOfTables::new())
                    }
                } else if inline_parent {
                    Item::Value(Value::InlineTable(toml_edit::InlineTable::new()))
                } else {
                    let mut new = Table::new();
                    new.set_implicit(true);
                    Item::Table(new)
                };
                table.insert(key, new);
            }
            let child = table
                .get_mut(key)
                .ok_or_else(|| format!("cannot create table `{key}`"))?;
            set_in_item(child, rest, value)
        }
        Segment::Index(index) => {
            let index = *index;
            if let Some(tables) = item.as_array_of_tables_mut() {
                let len = tables.len();
                if rest.is_empty() {
                    return Err(format!(
                        "entry [{index}] is a table; set one of its fields instead"
                    ));
                }
                if index == len {
                    tables.push(Table::new());
                }
                let table = tables.get_mut(index).ok_or_else(|| {
                    format!("index [{index}] is past the {len} entries (use [{len}] to add one)")
                })?;
                let mut child = Item::Table(std::mem::take(table));
                let result = set_in_item(&mut child, rest, value);
                if let Item::Table(t) = child {
                    *table = t;
                }
                result
            } else if let Some(array) = item.as_array_mut() {
                let len = array.len();
                if index > len {
                    return Err(format!("index [{index}] is past the {len} elements"));
                }
                if rest.is_empty() {
                    if index < len {
                        array.replace(index, value);
                    } else {
                        array.push(value);
                    }
                    return Ok(());
                }
                if index == len {
                    array.push(toml_edit::InlineTable::new());
                }
                let element = array
                    .get_mut(index)
                    .ok_or_else(|| format!("index [{index}] is past the {len} elements"))?;
                let mut child = Item::Value(element.clone());
                set_in_item(&mut child, rest, value)?;
                if let Item::Value(v) = child {
                    *element = v;
                }
                Ok(())
            } else {
                Err(format!(
                    "index [{index}] applied to something that is not an array"
                ))
            }
        }
    }
}

/// A node of the spanned document: tables, array-of-tables entries and
/// inline values are different types in `toml_edit`.
#[derive(Clone, Copy)]
enum Node<'a> {
    Item(&'a Item),
    Table(&'a Table),
    Value(&'a Value),
}

impl<'a> Node<'a> {
    /// The child at `segment` and the span to report for it (the key's
    /// span for table entries).
    fn child(self, segment: &Segment) -> Option<(Option<Range<usize>>, Node<'a>)> {
        match segment {
            Segment::Key(key) => {
                let table: &dyn toml_edit::TableLike = match self {
                    Node::Item(item) => item.as_table_like()?,
                    Node::Table(table) => table,
                    Node::Value(value) => value.as_inline_table()?,
                };
                let (k, v) = table.get_key_value(key)?;
                Some((k.span().or_else(|| v.span()), Node::Item(v)))
            }
            Segment::Index(index) => match self {
                Node::Item(item) => {
                    if let Some(tables) = item.as_array_of_tables() {
                        let table = tables.get(*index)?;
                        Some((table.span(), Node::Table(table)))
                    } else {
                        let value = item.as_array()?.get(*index)?;
                        Some((value.span(), Node::Value(value)))
                    }
                }
                Node::Value(value) => {
                    let value = value.as_array()?.get(*index)?;
                    Some((value.span(), Node::Value(value)))
                }
                Node::Table(_) => None,
            },
        }
    }
}

/// The parsed file with its spans, the overrides applied to it, and the
/// document that results.
pub struct Source<'a> {
    /// File name or built-in name, for messages.
    pub origin: &'a str,
    spanned: Document<String>,
    /// Byte offset of the start of every line of the file, for finding a
    /// span's line in O(log n) (a file with many errors stays linear).
    line_starts: Vec<usize>,
    /// The overrides, in order.
    pub overrides: Vec<Override>,
    /// The file with the overrides applied, ready to deserialize.
    pub merged: DocumentMut,
}

impl<'a> Source<'a> {
    /// Parse `text` and apply `overrides` to it.
    pub fn parse(text: &str, origin: &'a str, overrides: &[String]) -> Result<Self, ScenarioError> {
        let spanned = Document::parse(text.to_owned()).map_err(|e| {
            let (line, column) = e
                .span()
                .map(|span| line_column(text, span.start))
                .unwrap_or((1, 1));
            let mut message = e.message().trim().to_owned();
            if message.contains("overflow") {
                message.push_str(&format!(
                    " (TOML integers are 64-bit signed: [{}, {}])",
                    i64::MIN,
                    i64::MAX
                ));
            }
            ScenarioError::Syntax {
                origin: origin.to_owned(),
                line,
                column,
                key: syntax_context(text, line),
                message,
            }
        })?;
        let overrides = overrides
            .iter()
            .map(|arg| Override::parse(arg))
            .collect::<Result<Vec<_>, _>>()?;
        let mut merged = spanned.clone().into_mut();
        for o in &overrides {
            o.apply(&mut merged)?;
        }
        let line_starts = line_starts(text);
        Ok(Source {
            origin,
            spanned,
            line_starts,
            overrides,
            merged,
        })
    }

    /// Whether the value at `path` (or one of its ancestors) was set by an
    /// override.
    pub fn overridden(&self, path: &FieldPath) -> bool {
        self.overrides.iter().any(|o| o.path.is_prefix_of(path))
    }

    /// Where the value at `path` came from: the last override that set it or
    /// an ancestor (or, for a path absent from the file, a descendant), else
    /// the line of the deepest part of the path the file has.
    pub fn locate(&self, path: &FieldPath) -> Location {
        let (found_all, span) = self.find_span(path);
        let blamed = self
            .overrides
            .iter()
            .rev()
            .find(|o| o.path.is_prefix_of(path) || (!found_all && path.is_prefix_of(&o.path)));
        if let Some(o) = blamed {
            return Location::Override {
                origin: self.origin.to_owned(),
                arg: o.arg.clone(),
            };
        }
        Location::File {
            origin: self.origin.to_owned(),
            line: span.map(|s| line_of(&self.line_starts, s.start)),
        }
    }

    /// The span of the deepest part of `path` present in the file, and
    /// whether the whole path is present.
    fn find_span(&self, path: &FieldPath) -> (bool, Option<Range<usize>>) {
        let mut node = Node::Item(self.spanned.as_item());
        let mut span = None;
        for segment in &path.0 {
            match node.child(segment) {
                Some((s, child)) => {
                    span = s.or(span);
                    node = child;
                }
                None => return (false, span),
            }
        }
        (true, span)
    }

    /// Turn a deserialization error into a located field error.
    pub fn deserialize_error(
        &self,
        error: serde_path_to_error::Error<toml_edit::de::Error>,
    ) -> ScenarioError {
        let mut path = FieldPath(
            error
                .path()
                .iter()
                .filter_map(|segment| match segment {
                    serde_path_to_error::Segment::Map { key } => Some(Segment::Key(key.clone())),
                    serde_path_to_error::Segment::Seq { index } => Some(Segment::Index(*index)),
                    _ => None,
                })
                .collect(),
        );
        let raw = error.inner().message().trim().to_owned();
        let message = match parse_unknown(&raw) {
            Some(unknown) => {
                // serde_path_to_error records an unknown field's own key; an
                // error raised after buffering (a `try_from` table) does not.
                if unknown.is_field && path.0.last() != Some(&Segment::Key(unknown.name.clone())) {
                    path = path.with_key(&unknown.name);
                }
                unknown.describe()
            }
            None => plain_type_words(&raw),
        };
        let location = self.locate(&path);
        // A table-level error in the file may come from an override inside
        // the table (`--set environment.mode=rig`): say so.
        let mut message = message;
        if matches!(location, Location::File { .. }) {
            for o in self.overrides.iter().filter(|o| path.is_prefix_of(&o.path)) {
                message.push_str(&format!(" (with `--set {}`)", o.arg));
            }
        }
        ScenarioError::Invalid(FieldErrors(vec![FieldError {
            location,
            field: path.to_string(),
            message,
        }]))
    }

    /// Turn validation violations into located field errors.
    pub fn violation_errors(&self, violations: Vec<Violation>) -> ScenarioError {
        ScenarioError::Invalid(FieldErrors(
            violations
                .into_iter()
                .map(|v| {
                    let location = match FieldPath::parse(&v.field) {
                        Ok(path) => self.locate(&path),
                        Err(_) => Location::File {
                            origin: self.origin.to_owned(),
                            line: None,
                        },
                    };
                    FieldError {
                        location,
                        field: v.field,
                        message: v.message,
                    }
                })
                .collect(),
        ))
    }
}

/// The key (dotted, with its table) written on 1-based `line` of `text`,
/// for a syntax error's message: ` at key `sim.seed``, or ` in table header
/// `[sim`` for a header line, or empty when the line holds neither.
pub fn syntax_context(text: &str, line: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let Some(here) = line.checked_sub(1).and_then(|i| lines.get(i)) else {
        return String::new();
    };
    let here = here.trim();
    let shorten = |s: &str| -> String {
        let s = s.trim();
        if s.chars().count() > 60 {
            format!("{}…", s.chars().take(60).collect::<String>())
        } else {
            s.to_owned()
        }
    };
    if here.starts_with('[') {
        return format!(" in table header `{}`", shorten(here));
    }
    let Some((key, _)) = here.split_once('=') else {
        return String::new();
    };
    let key = shorten(key);
    if key.is_empty() {
        return String::new();
    }
    let table = lines[..line - 1]
        .iter()
        .rev()
        .map(|l| l.trim())
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_owned());
    match table {
        Some(t) if !t.is_empty() => format!(" at key `{}.{key}`", shorten(&t)),
        _ => format!(" at key `{key}`"),
    }
}

/// Byte offsets at which the lines of `text` start (the first is 0).
fn line_starts(text: &str) -> Vec<usize> {
    std::iter::once(0)
        .chain(text.match_indices('\n').map(|(i, _)| i + 1))
        .collect()
}

/// 1-based line of byte `offset`, given the [`line_starts`] of the text.
fn line_of(line_starts: &[usize], offset: usize) -> usize {
    line_starts.partition_point(|&start| start <= offset).max(1)
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// serde's type names in words a user reads: "expected usize" becomes
/// "expected a whole number in [0, 9223372036854775807]", "expected f64"
/// "expected a number"; a whole number outside its type ("invalid value:
/// integer `-1`, expected u32") is put in the scenario's one notation,
/// "value -1 is out of range; allowed range [0, 4294967295] (whole numbers)".
fn plain_type_words(message: &str) -> String {
    const WHOLE: [(&str, &str); 4] = [
        ("usize", "[0, 9223372036854775807]"),
        ("u64", "[0, 9223372036854775807]"),
        ("u32", "[0, 4294967295]"),
        ("u8", "[0, 255]"),
    ];
    if let Some(rest) = message.strip_prefix("invalid value: integer `")
        && let Some((value, expected)) = rest.split_once("`, expected ")
        && let Some(range) = WHOLE
            .iter()
            .find(|(rust, _)| *rust == expected)
            .map(|(_, range)| *range)
            .or_else(|| expected.strip_prefix("a whole number in "))
    {
        return format!("value {value} is out of range; allowed range {range} (whole numbers)");
    }
    let mut text = message.to_owned();
    for (rust, words) in [
        (
            "expected usize",
            "expected a whole number in [0, 9223372036854775807]",
        ),
        (
            "expected u64",
            "expected a whole number in [0, 9223372036854775807]",
        ),
        ("expected u32", "expected a whole number in [0, 4294967295]"),
        ("expected u8", "expected a whole number in [0, 255]"),
        ("expected i64", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected a boolean", "expected `true` or `false`"),
    ] {
        if text.ends_with(rust) {
            text.truncate(text.len() - rust.len());
            text.push_str(words);
        }
    }
    text
}

/// An "unknown field" or "unknown variant" error from serde, taken apart.
struct Unknown {
    is_field: bool,
    name: String,
    expected: Vec<String>,
}

impl Unknown {
    fn describe(&self) -> String {
        let what = if self.is_field { "field" } else { "value" };
        let suggestion = did_you_mean(&self.name, self.expected.iter().map(String::as_str))
            .map(|s| format!(" (did you mean `{s}`?)"))
            .unwrap_or_default();
        let expected = if self.expected.is_empty() {
            "none are allowed here".to_owned()
        } else {
            let list: Vec<String> = self.expected.iter().map(|e| format!("`{e}`")).collect();
            format!(
                "expected {}: {}",
                if self.is_field { "fields" } else { "one of" },
                list.join(", ")
            )
        };
        format!("unknown {what} `{}`{suggestion}; {expected}", self.name)
    }
}

/// Read serde's `unknown field `x`, expected one of `a`, `b`` (and the
/// `unknown variant` form) back into its parts.
fn parse_unknown(message: &str) -> Option<Unknown> {
    let (is_field, rest) = if let Some(rest) = message.strip_prefix("unknown field `") {
        (true, rest)
    } else if let Some(rest) = message.strip_prefix("unknown variant `") {
        (false, rest)
    } else {
        return None;
    };
    let (name, expected) = rest.split_once('`')?;
    let expected = expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_owned)
        .collect();
    Some(Unknown {
        is_field,
        name: name.to_owned(),
        expected,
    })
}

/// The expected name closest to `given`, if one is close enough to be a
/// plausible typo (Jaro-Winkler similarity of at least 0.7).
pub fn did_you_mean<'e>(
    given: &str,
    expected: impl IntoIterator<Item = &'e str>,
) -> Option<&'e str> {
    expected
        .into_iter()
        .map(|e| (strsim::jaro_winkler(given, e), e))
        .filter(|(score, _)| *score >= 0.7)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, e)| e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_paths_round_trip_through_text() {
        for text in ["sim.dt_s", "robot.ballast[0].mass_kg", "a[1][2].b"] {
            assert_eq!(FieldPath::parse(text).unwrap().to_string(), text);
        }
        for bad in ["", "sim..dt", "a[x]", "a[1", "a[1]b", "sp ace"] {
            assert!(FieldPath::parse(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn unknown_field_message_is_taken_apart() {
        let u = parse_unknown("unknown field `dtt`, expected one of `dt_s`, `duration_s`, `seed`")
            .unwrap();
        assert!(u.is_field);
        assert_eq!(u.name, "dtt");
        assert_eq!(u.expected, ["dt_s", "duration_s", "seed"]);
        let u = parse_unknown("unknown variant `wlk`, expected `walk` or `pose`").unwrap();
        assert_eq!(u.expected, ["walk", "pose"]);
        assert!(u.describe().contains("did you mean `walk`?"));
    }

    #[test]
    fn did_you_mean_picks_the_closest_and_refuses_far_ones() {
        let expected = ["dt_s", "duration_s", "seed", "articulation"];
        assert_eq!(did_you_mean("dt", expected), Some("dt_s"));
        assert_eq!(did_you_mean("duraton_s", expected), Some("duration_s"));
        assert_eq!(did_you_mean("zzzzzz", expected), None);
    }

    #[test]
    fn lines_and_columns_are_one_based() {
        let text = "a = 1\nbb = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        assert_eq!(line_column(text, 9), (2, 4));
        let starts = line_starts(text);
        for offset in 0..text.len() {
            assert_eq!(line_of(&starts, offset), line_column(text, offset).0);
        }
    }

    #[test]
    fn overrides_create_tables_and_index_arrays_of_tables() {
        let text = "[[command.schedule]]\nt_s = 0.0\n";
        let sets = [
            "sim.dt_s=0.001".to_owned(),
            "command.schedule[0].vx_mps=0.4".to_owned(),
            "command.schedule[1].t_s=5".to_owned(),
            "robot.remove_links=[\"battery\"]".to_owned(),
            "output.dir=runs/x y".to_owned(),
        ];
        let source = Source::parse(text, "t.toml", &sets).unwrap();
        let merged = &source.merged;
        assert_eq!(merged["sim"]["dt_s"].as_float(), Some(0.001));
        let schedule = merged["command"]["schedule"].as_array_of_tables().unwrap();
        assert_eq!(schedule.get(0).unwrap()["vx_mps"].as_float(), Some(0.4));
        assert_eq!(schedule.get(1).unwrap()["t_s"].as_integer(), Some(5));
        assert_eq!(merged["output"]["dir"].as_str(), Some("runs/x y"));
        assert!(source.overridden(&FieldPath::parse("sim.dt_s").unwrap()));
        assert!(!source.overridden(&FieldPath::parse("sim.seed").unwrap()));
    }

    #[test]
    fn malformed_overrides_are_rejected_naming_the_argument() {
        let text = "[sim]\ndt_s = 0.002\n";
        for bad in [
            "sim.dt_s",
            "=3",
            "sim.dt_s.x=1",
            "command.schedule[3].t_s=1",
        ] {
            match Source::parse(text, "t.toml", &[bad.to_owned()]) {
                Err(ScenarioError::Override { arg, .. }) => assert_eq!(arg, bad),
                Err(other) => panic!("{bad}: wrong error {other}"),
                Ok(_) => panic!("{bad}: accepted"),
            }
        }
    }

    #[test]
    fn values_are_located_on_their_key_line_or_at_the_override() {
        let text = "name = \"x\"\n\n[sim]\ndt_s = 0.5\n\n[[command.schedule]]\nt_s = 0.0\n[[command.schedule]]\nt_s = 1.0\n";
        let source = Source::parse(text, "t.toml", &["sim.seed=3".to_owned()]).unwrap();
        let at = |p: &str| source.locate(&FieldPath::parse(p).unwrap());
        let line = |p: &str| match at(p) {
            Location::File { line, .. } => line,
            other => panic!("{p}: {other:?}"),
        };
        assert_eq!(line("sim.dt_s"), Some(4));
        assert_eq!(line("sim.duration_s"), Some(3), "absent field: its table");
        assert_eq!(line("command.schedule[1].t_s"), Some(9));
        assert_eq!(line("command.schedule[1].vx_mps"), Some(8));
        assert!(matches!(at("sim.seed"), Location::Override { .. }));
    }
}
