//! Issue #17: every number a user can give is validated before use, in one
//! notation. This test walks every numeric field of each shipped scenario as
//! `check` resolves it, sets it out of range on both sides (and NaN for
//! floats) with `--set`, and asserts that `check` exits 2 with a message that
//! names the `--set` argument, the field, the value and the allowed interval.
//!
//! Out of range on both sides: floats get -1e300 and 1e300 (beyond every
//! physical range the scenario allows), whole numbers -1 and 2⁶³ − 1 (the
//! largest a TOML file can hold). Elements of a list of numbers are set by
//! writing the whole list with one element changed.

use std::collections::BTreeMap;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_offload-twin");

/// Fields whose allowed range reaches the end of what TOML can write on one
/// side, so that no value beyond it exists: (field, the value not probed).
const FULL_RANGE: &[(&str, &str)] = &[
    // Seeds: [0, 2⁶³ − 1], the whole of TOML's non-negative integers.
    ("sim.seed", "9223372036854775807"),
];

/// One probe: the `--set` argument's path, the value written and, for an
/// element of a list of numbers, the path to report in messages.
struct Probe {
    scenario: String,
    field: String,
    set: String,
}

fn numeric_leaves(value: &toml::Value, path: &str, out: &mut Vec<(String, toml::Value)>) {
    match value {
        toml::Value::Integer(_) | toml::Value::Float(_) => {
            out.push((path.to_owned(), value.clone()))
        }
        toml::Value::Table(table) => {
            for (key, child) in table {
                let child_path = if path.is_empty() {
                    key.clone()
                } else {
                    format!("{path}.{key}")
                };
                numeric_leaves(child, &child_path, out);
            }
        }
        toml::Value::Array(items) => {
            for (i, child) in items.iter().enumerate() {
                numeric_leaves(child, &format!("{path}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// The resolved scenario as `check` prints it.
fn resolved(scenario: &str) -> toml::Table {
    let out = Command::new(BIN)
        .args(["check", scenario])
        .output()
        .expect("run check");
    assert!(
        out.status.success(),
        "{scenario}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    toml::from_str(&String::from_utf8_lossy(&out.stdout)).expect("check prints TOML")
}

fn toml_text(value: &toml::Value) -> String {
    match value {
        // `inf`, `nan` and exponents are valid TOML float literals.
        toml::Value::Float(x) if x.is_nan() => "nan".to_owned(),
        other => other.to_string(),
    }
}

/// The `--set` arguments that put `field` out of range, given its value in
/// the resolved `table`.
fn probes(scenario: &str, table: &toml::Table, field: &str, value: &toml::Value) -> Vec<Probe> {
    let bad: Vec<toml::Value> = match value {
        toml::Value::Float(_) => vec![f64::NAN, -1e300, 1e300]
            .into_iter()
            .map(toml::Value::Float)
            .collect(),
        _ => vec![toml::Value::Integer(-1), toml::Value::Integer(i64::MAX)],
    };
    let skipped = |v: &toml::Value| {
        FULL_RANGE
            .iter()
            .any(|(f, s)| *f == field && toml_text(v) == *s)
    };
    // An element of a list of numbers: write the whole list.
    let list = field
        .strip_suffix(']')
        .and_then(|f| f.rsplit_once('['))
        .and_then(|(parent, index)| Some((parent, index.parse::<usize>().ok()?)));
    let list = list.and_then(|(parent, index)| {
        let mut node = toml::Value::Table(table.clone());
        for key in parent.split('.') {
            let (key, idx) = match key.split_once('[') {
                Some((k, i)) => (k, Some(i.trim_end_matches(']').parse::<usize>().ok()?)),
                None => (key, None),
            };
            node = node.get(key)?.clone();
            if let Some(i) = idx {
                node = node.get(i)?.clone();
            }
        }
        let items = node.as_array()?.clone();
        items
            .iter()
            .all(|v| v.is_integer() || v.is_float())
            .then_some((parent.to_owned(), index, items))
    });
    bad.into_iter()
        .filter(|v| !skipped(v))
        .map(|v| {
            let set = match &list {
                Some((parent, index, items)) => {
                    let texts: Vec<String> = items
                        .iter()
                        .enumerate()
                        .map(|(i, item)| {
                            if i == *index {
                                toml_text(&v)
                            } else {
                                toml_text(item)
                            }
                        })
                        .collect();
                    format!("{parent}=[{}]", texts.join(", "))
                }
                None => format!("{field}={}", toml_text(&v)),
            };
            Probe {
                scenario: scenario.to_owned(),
                field: list
                    .as_ref()
                    .map_or_else(|| field.to_owned(), |(parent, _, _)| parent.clone()),
                set,
            }
        })
        .collect()
}

/// "allowed range [a, b] unit" or "(a, b)" and the mixed forms.
fn has_interval(message: &str) -> bool {
    let Some(at) = message.find("allowed range ") else {
        return false;
    };
    let rest = &message[at + "allowed range ".len()..];
    let (Some(open), Some(comma), Some(close)) =
        (rest.chars().next(), rest.find(", "), rest.find([']', ')']))
    else {
        return false;
    };
    matches!(open, '[' | '(') && comma < close
}

#[test]
fn every_numeric_field_out_of_range_on_both_sides_and_nan_is_exit_2_with_field_value_and_interval()
{
    // Every shipped scenario; a field present in several is probed in the
    // first that has it.
    let mut scenarios: Vec<String> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios"))
            .expect("scenarios/")
            .filter_map(|e| {
                let path = e.ok()?.path();
                (path.extension()? == "toml").then(|| path.to_str().map(str::to_owned))?
            })
            .collect();
    scenarios.sort();
    let mut fields: BTreeMap<String, Vec<Probe>> = BTreeMap::new();
    for scenario in &scenarios {
        let table = resolved(scenario);
        let mut leaves = Vec::new();
        numeric_leaves(&toml::Value::Table(table.clone()), "", &mut leaves);
        for (field, value) in leaves {
            if !fields.contains_key(&field) {
                let p = probes(scenario, &table, &field, &value);
                fields.insert(field, p);
            }
        }
    }
    let probes: Vec<&Probe> = fields.values().flatten().collect();
    eprintln!(
        "{} probes of {} numeric fields in {} scenarios",
        probes.len(),
        fields.len(),
        scenarios.len()
    );
    assert!(
        fields.len() > 80,
        "only {} numeric fields found",
        fields.len()
    );
    // The probes are independent processes: run them on a few threads.
    let failures: Vec<String> = std::thread::scope(|scope| {
        let chunks: Vec<&[&Probe]> = probes.chunks(probes.len().div_ceil(4)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                scope.spawn(move || {
                    let mut failures = Vec::new();
                    for p in chunk {
                        let out = Command::new(BIN)
                            .args(["check", &p.scenario, "--set", &p.set])
                            .output()
                            .expect("run check");
                        let stderr = String::from_utf8_lossy(&out.stderr);
                        let named = stderr.contains(&format!("`--set {}`", p.set))
                            && stderr.contains(&format!("`{}", p.field));
                        if out.status.code() != Some(2) || !named || !has_interval(&stderr) {
                            failures.push(format!(
                                "{} --set {}: exit {:?}: {}",
                                p.scenario,
                                p.set,
                                out.status.code(),
                                stderr.trim()
                            ));
                        }
                    }
                    failures
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("probe thread"))
            .collect()
    });
    assert!(
        failures.is_empty(),
        "{} of {} probes ({} fields) did not give exit 2 with field, value and interval:\n{}",
        failures.len(),
        probes.len(),
        fields.len(),
        failures.join("\n")
    );
}
