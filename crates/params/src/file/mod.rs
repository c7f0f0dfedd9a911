//! The ROS 2 parameter-file form:
//! `<node pattern>: ros__parameters: <nested map>`, nested keys joined
//! with `.`, as rcl_yaml_param_parser reads it.

#[cfg(test)]
mod tests;
mod values;

pub use values::parse_value;
use values::to_value;

use crate::error::{ParamError, ParamErrorKind};
use crate::value::ParamValue;
use saphyr::{LoadableYamlNode, MarkedYamlOwned, ScalarOwned, YamlDataOwned};
use std::collections::BTreeMap;
use std::path::Path;

/// A value with the line it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The value.
    pub value: ParamValue,
    /// Where it was given: file (or override source) and 1-based line.
    pub origin: Origin,
}

/// Where a value was given.
#[derive(Debug, Clone, PartialEq)]
pub struct Origin {
    /// File path, or a label such as `<command line>`.
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
}

/// One `<pattern>: ros__parameters:` section.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Node pattern as written (`/**`, `plant_sim`, `/ns/plant_sim`, `/ns/*`).
    pub pattern: String,
    /// Line of the pattern.
    pub line: usize,
    /// Flattened parameters.
    pub entries: BTreeMap<String, Entry>,
}

/// A parsed parameter file.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamFile {
    /// Path as given (used in every error).
    pub path: String,
    /// Sections in file order.
    pub sections: Vec<Section>,
    /// The source lines, for the comments that document each key.
    pub lines: Vec<String>,
}

fn syntax(file: &str, line: Option<usize>, key: &str, msg: impl Into<String>) -> ParamError {
    ParamError {
        file: file.into(),
        line,
        key: key.into(),
        kind: ParamErrorKind::Syntax(msg.into()),
    }
}

fn scalar_of(node: &MarkedYamlOwned) -> Option<ScalarOwned> {
    match &node.data {
        YamlDataOwned::Value(s) => Some(s.clone()),
        YamlDataOwned::Representation(text, _, _) => Some(ScalarOwned::String(text.clone())),
        _ => None,
    }
}

impl ParamFile {
    /// Reads and parses a file.
    pub fn load(path: &Path) -> Result<Self, ParamError> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ParamError {
            file: label.clone(),
            line: None,
            key: String::new(),
            kind: ParamErrorKind::Io(e.to_string()),
        })?;
        Self::parse(&text, &label)
    }

    /// Parses file text; `label` names it in errors.
    pub fn parse(text: &str, label: &str) -> Result<Self, ParamError> {
        let lines: Vec<String> = text.lines().map(str::to_string).collect();
        let docs = MarkedYamlOwned::load_from_str(text)
            .map_err(|e| syntax(label, Some(e.marker().line()), "", e.info().to_string()))?;
        let mut sections = Vec::new();
        let Some(root) = docs.first() else {
            return Ok(Self {
                path: label.into(),
                sections,
                lines,
            });
        };
        if docs.len() > 1 {
            return Err(syntax(
                label,
                None,
                "",
                "a parameter file holds one YAML document",
            ));
        }
        let YamlDataOwned::Mapping(map) = &root.data else {
            if matches!(root.data, YamlDataOwned::Value(ScalarOwned::Null)) {
                return Ok(Self {
                    path: label.into(),
                    sections,
                    lines,
                });
            }
            return Err(syntax(
                label,
                Some(root.span.start.line()),
                "",
                "top level must map node names to `ros__parameters`",
            ));
        };
        for (k, v) in map {
            let line = k.span.start.line();
            let Some(ScalarOwned::String(pattern)) = scalar_of(k) else {
                return Err(syntax(label, Some(line), "", "node names must be strings"));
            };
            let YamlDataOwned::Mapping(inner) = &v.data else {
                return Err(syntax(
                    label,
                    Some(line),
                    &pattern,
                    "expected `ros__parameters:` under the node name",
                ));
            };
            let mut params = None;
            for (ik, iv) in inner {
                match scalar_of(ik) {
                    Some(ScalarOwned::String(s)) if s == "ros__parameters" => params = Some(iv),
                    _ => {
                        return Err(syntax(
                            label,
                            Some(ik.span.start.line()),
                            &pattern,
                            "only `ros__parameters` may sit under a node name",
                        ))
                    }
                }
            }
            let Some(params) = params else {
                return Err(syntax(
                    label,
                    Some(line),
                    &pattern,
                    "missing `ros__parameters:`",
                ));
            };
            let mut entries = BTreeMap::new();
            if !matches!(params.data, YamlDataOwned::Value(ScalarOwned::Null)) {
                flatten(label, "", params, &mut entries)?;
            }
            sections.push(Section {
                pattern,
                line,
                entries,
            });
        }
        Ok(Self {
            path: label.into(),
            sections,
            lines,
        })
    }

    /// Appends `other`'s sections: its values override this file's for the
    /// same node pattern, as a later `--params-file` does in rcl. The text
    /// kept is this file's, so [`Self::comment_for`] knows this file's lines
    /// only; entries keep their own file in their origin, which the merged
    /// path (`a + b`) never equals, so a lookup by origin finds no comment
    /// rather than a wrong one.
    pub fn overlay(&mut self, other: ParamFile) {
        self.path = format!("{} + {}", self.path, other.path);
        self.sections.extend(other.sections);
    }

    /// The comment that documents the key on 1-based `line`: its own
    /// trailing comment, else the nearest enclosing key's (a table's
    /// `values:` is documented on the table). The file's comments state
    /// unit and source of every value, so they are the descriptions.
    pub fn comment_for(&self, line: usize) -> Option<String> {
        let indent = |l: &str| l.len() - l.trim_start().len();
        let mut at = line.checked_sub(1)?;
        let mut depth = indent(self.lines.get(at)?);
        loop {
            let text = self.lines.get(at)?;
            if let Some(c) = trailing_comment(text) {
                return Some(c);
            }
            // Up to the enclosing key: the nearest line above indented less.
            loop {
                at = at.checked_sub(1)?;
                let l = &self.lines[at];
                let t = l.trim_start();
                if !t.is_empty() && !t.starts_with('#') && indent(l) < depth {
                    break;
                }
            }
            depth = indent(&self.lines[at]);
            if self.lines[at].trim_start().starts_with("ros__parameters") {
                return None;
            }
        }
    }

    /// Parameters for the node `fq_name` (e.g. `/plant_sim`, `/fleet/plant_sim`):
    /// every matching section, later and more specific ones overriding, as rcl does.
    pub fn for_node(&self, fq_name: &str) -> BTreeMap<String, Entry> {
        let mut matched: Vec<&Section> = self
            .sections
            .iter()
            .filter(|s| node_matches(&s.pattern, fq_name))
            .collect();
        // Wildcard sections first, so an exact node section wins.
        matched.sort_by_key(|s| !s.pattern.contains('*'));
        let mut out = BTreeMap::new();
        for s in matched {
            for (k, e) in &s.entries {
                out.insert(k.clone(), e.clone());
            }
        }
        out
    }
}

/// The comment after a value (`# …`), outside quotes.
fn trailing_comment(line: &str) -> Option<String> {
    let mut quote = None;
    let mut prev = ' ';
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), _) if c == q => quote = None,
            (None, '#') if prev.is_whitespace() => {
                let t = line[i + 1..].trim();
                return (!t.is_empty() && !line[..i].trim().is_empty()).then(|| t.to_string());
            }
            _ => {}
        }
        prev = c;
    }
    None
}

fn flatten(
    file: &str,
    prefix: &str,
    node: &MarkedYamlOwned,
    out: &mut BTreeMap<String, Entry>,
) -> Result<(), ParamError> {
    let line = Some(node.span.start.line());
    let YamlDataOwned::Mapping(map) = &node.data else {
        return Err(syntax(file, line, prefix, "parameters must be a mapping"));
    };
    for (k, v) in map {
        let kline = Some(k.span.start.line());
        let name = match scalar_of(k) {
            Some(ScalarOwned::String(s)) => s,
            Some(ScalarOwned::Integer(i)) => i.to_string(),
            _ => {
                return Err(syntax(
                    file,
                    kline,
                    prefix,
                    "parameter names must be strings",
                ))
            }
        };
        if name.is_empty() || name.contains(char::is_whitespace) {
            return Err(syntax(
                file,
                kline,
                &name,
                "parameter names may not be empty or hold spaces",
            ));
        }
        let full = if prefix.is_empty() {
            name
        } else {
            format!("{prefix}.{name}")
        };
        if let YamlDataOwned::Mapping(_) = v.data {
            flatten(file, &full, v, out)?;
            continue;
        }
        let value = to_value(file, &full, v)?;
        if out.contains_key(&full) {
            return Err(syntax(file, kline, &full, "given twice"));
        }
        out.insert(
            full,
            Entry {
                value,
                origin: Origin {
                    file: file.into(),
                    line: kline,
                },
            },
        );
    }
    Ok(())
}

/// Does the rcl node pattern match the fully qualified node name?
/// `*` matches one name token, `**` any number (also none).
pub fn node_matches(pattern: &str, fq_name: &str) -> bool {
    let pat = if pattern.starts_with('/') {
        pattern.to_string()
    } else {
        format!("/{pattern}")
    };
    let p: Vec<&str> = pat.split('/').filter(|t| !t.is_empty()).collect();
    let n: Vec<&str> = fq_name.split('/').filter(|t| !t.is_empty()).collect();
    fn m(p: &[&str], n: &[&str]) -> bool {
        match (p.first(), n.first()) {
            (None, None) => true,
            (Some(&"**"), _) => m(&p[1..], n) || (!n.is_empty() && m(p, &n[1..])),
            (Some(&"*"), Some(_)) => m(&p[1..], &n[1..]),
            (Some(a), Some(b)) if a == b => m(&p[1..], &n[1..]),
            _ => false,
        }
    }
    m(&p, &n)
}
