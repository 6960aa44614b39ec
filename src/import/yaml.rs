//! Reading the YAML files an Isaac Lab export comes with.
//!
//! Isaac Lab dumps its configs with PyYAML, so `env.yaml` carries Python tags
//! (`!!python/tuple`, `!!python/object/apply:builtins.slice`, `!!python/name:…`).
//! `yaml-rust2` keeps the node under such a tag as the plain sequence, mapping
//! or string it tags, which is all the importer needs: a tuple reads as a list.
//! Errors name the file, the line (found by following the dotted path through
//! the text's keys) and the dotted field.

use std::path::{Path, PathBuf};

use yaml_rust2::{Yaml, YamlLoader};

use super::ImportError;

/// One loaded YAML document with its text (for line numbers).
#[derive(Debug, Clone)]
pub struct Doc {
    path: PathBuf,
    text: String,
    root: Yaml,
}

impl Doc {
    /// Read and parse `path`.
    pub fn load(path: &Path) -> Result<Self, ImportError> {
        let text = std::fs::read_to_string(path).map_err(|source| ImportError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, text)
    }

    /// Parse `text`, read from `path`.
    pub fn parse(path: &Path, text: String) -> Result<Self, ImportError> {
        let mut docs = YamlLoader::load_from_str(&text).map_err(|e| ImportError::Yaml {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        if docs.is_empty() {
            return Err(ImportError::Yaml {
                path: path.to_path_buf(),
                message: "the file holds no YAML document".into(),
            });
        }
        let root = docs.swap_remove(0);
        if root.as_hash().is_none() {
            return Err(ImportError::Yaml {
                path: path.to_path_buf(),
                message: "the top level is not a mapping of keys".into(),
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            text,
            root,
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The node at a dotted `field` path (`observations.policy`), if present and not null.
    pub fn get(&self, field: &str) -> Option<&Yaml> {
        get(&self.root, field)
    }

    /// The top-level node.
    pub fn root(&self) -> &Yaml {
        &self.root
    }

    /// An error about `field`, with its line when the key can be found.
    pub fn error(&self, field: &str, message: impl Into<String>) -> ImportError {
        ImportError::Field {
            path: self.path.clone(),
            line: line_of(&self.text, field),
            field: field.to_owned(),
            message: message.into(),
        }
    }

    /// The node at `field`, or an error saying it is missing.
    pub fn require(&self, field: &str) -> Result<&Yaml, ImportError> {
        self.get(field)
            .ok_or_else(|| self.error(field, "missing; the export must give it"))
    }

    /// A number at `field`.
    pub fn f64(&self, field: &str) -> Result<Option<f64>, ImportError> {
        match self.get(field) {
            None => Ok(None),
            Some(y) => as_f64(y)
                .map(Some)
                .ok_or_else(|| self.error(field, format!("expected a number, found {}", show(y)))),
        }
    }

    /// A list of numbers at `field`.
    pub fn f64_list(&self, field: &str) -> Result<Option<Vec<f64>>, ImportError> {
        match self.get(field) {
            None => Ok(None),
            Some(y) => as_f64_list(y).map(Some).ok_or_else(|| {
                self.error(
                    field,
                    format!("expected a list of numbers, found {}", show(y)),
                )
            }),
        }
    }
}

/// The node at a dotted path below `node`; `None` for a missing key or null.
pub fn get<'a>(node: &'a Yaml, field: &str) -> Option<&'a Yaml> {
    let mut n = node;
    for key in field.split('.') {
        n = n.as_hash()?.get(&Yaml::String(key.to_owned()))?;
    }
    if n.is_null() { None } else { Some(n) }
}

/// A number (integer or real).
pub fn as_f64(y: &Yaml) -> Option<f64> {
    match y {
        Yaml::Integer(i) => Some(*i as f64),
        Yaml::Real(_) => y.as_f64().filter(|v| v.is_finite()),
        _ => None,
    }
}

/// A list of numbers.
pub fn as_f64_list(y: &Yaml) -> Option<Vec<f64>> {
    y.as_vec()?.iter().map(as_f64).collect()
}

/// A list of strings, or one string as a list of one.
pub fn as_str_list(y: &Yaml) -> Option<Vec<String>> {
    match y {
        Yaml::String(s) => Some(vec![s.clone()]),
        Yaml::Array(a) => a.iter().map(|v| v.as_str().map(str::to_owned)).collect(),
        _ => None,
    }
}

/// The keys and values of a mapping, in file order (non-string keys skipped).
pub fn entries(y: &Yaml) -> Vec<(String, &Yaml)> {
    y.as_hash()
        .map(|h| {
            h.iter()
                .filter_map(|(k, v)| k.as_str().map(|k| (k.to_owned(), v)))
                .collect()
        })
        .unwrap_or_default()
}

/// A short rendering of a node for messages.
pub fn show(y: &Yaml) -> String {
    match y {
        Yaml::Real(s) | Yaml::String(s) => format!("`{s}`"),
        Yaml::Integer(i) => i.to_string(),
        Yaml::Boolean(b) => b.to_string(),
        Yaml::Array(a) => format!("a list of {}", a.len()),
        Yaml::Hash(h) => format!("a mapping of {} keys", h.len()),
        Yaml::Null => "null".into(),
        _ => "an unreadable value".into(),
    }
}

/// The 1-based line of the last key of a dotted path, following the keys
/// down the indentation (block style); `None` when not found.
pub fn line_of(text: &str, field: &str) -> Option<usize> {
    let mut start = 0usize;
    let mut min_indent = 0usize;
    let mut found = None;
    let lines: Vec<&str> = text.lines().collect();
    for key in field.split('.') {
        let mut hit = None;
        for (i, line) in lines.iter().enumerate().skip(start) {
            let trimmed = line.trim_start();
            let indent = line.len() - trimmed.len();
            if found.is_some() && indent < min_indent && !trimmed.is_empty() && i > start {
                // left the parent's block
                if !trimmed.starts_with('#') {
                    break;
                }
            }
            let bare = trimmed.trim_start_matches("- ");
            if bare.starts_with(&format!("{key}:")) || bare.starts_with(&format!("'{key}':")) {
                hit = Some((i, indent + 1));
                break;
            }
        }
        let (i, indent) = hit?;
        found = Some(i + 1);
        start = i + 1;
        min_indent = indent;
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "sim:\n  dt: 0.005\n  gravity: !!python/tuple\n  - 0.0\n  - 0.0\n  - -9.81\nactions:\n  joint_pos:\n    joint_ids: !!python/object/apply:builtins.slice [null, null, null]\n    func: !!python/name:isaaclab.envs.mdp:joint_pos ''\n    scale: 0.25\n";

    #[test]
    fn python_tags_read_as_plain_data() {
        let doc = Doc::parse(Path::new("env.yaml"), TEXT.to_owned()).unwrap();
        assert_eq!(doc.f64("sim.dt").unwrap(), Some(0.005));
        assert_eq!(
            doc.f64_list("sim.gravity").unwrap(),
            Some(vec![0.0, 0.0, -9.81])
        );
        assert_eq!(
            doc.get("actions.joint_pos.joint_ids")
                .and_then(|y| y.as_vec())
                .map(Vec::len),
            Some(3)
        );
        assert!(doc.get("actions.joint_pos.func").is_some());
        assert_eq!(doc.f64("actions.joint_pos.scale").unwrap(), Some(0.25));
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let doc = Doc::parse(Path::new("env.yaml"), TEXT.to_owned()).unwrap();
        let err = doc.f64_list("actions.joint_pos.scale").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("env.yaml, line 11"), "{text}");
        assert!(text.contains("actions.joint_pos.scale"), "{text}");
        assert_eq!(line_of(TEXT, "sim.gravity"), Some(3));
        assert_eq!(line_of(TEXT, "nothing.here"), None);
    }
}
