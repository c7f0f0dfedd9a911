//! The ROS 2 parameter-file form:
//! `<node pattern>: ros__parameters: <nested map>`, nested keys joined
//! with `.`, as rcl_yaml_param_parser reads it.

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

fn to_value(file: &str, key: &str, node: &MarkedYamlOwned) -> Result<ParamValue, ParamError> {
    let line = Some(node.span.start.line());
    match &node.data {
        YamlDataOwned::Sequence(items) => {
            let scalars: Option<Vec<ScalarOwned>> = items.iter().map(scalar_of).collect();
            let Some(scalars) = scalars else {
                return Err(syntax(
                    file,
                    line,
                    key,
                    "arrays may hold only scalars (ROS 2 has no nested arrays)",
                ));
            };
            array_value(&scalars).ok_or_else(|| {
                syntax(
                    file,
                    line,
                    key,
                    "array elements must share one type (bool, integer, double or string)",
                )
            })
        }
        YamlDataOwned::Value(s) => {
            scalar_value(s).ok_or_else(|| syntax(file, line, key, "null is not a parameter value"))
        }
        YamlDataOwned::Representation(text, _, _) => Ok(ParamValue::String(text.clone())),
        YamlDataOwned::Tagged(..) => Err(syntax(file, line, key, "YAML tags are not supported")),
        YamlDataOwned::Alias(_) => Err(syntax(file, line, key, "YAML aliases are not supported")),
        _ => Err(syntax(file, line, key, "not a valid value")),
    }
}

fn scalar_value(s: &ScalarOwned) -> Option<ParamValue> {
    Some(match s {
        ScalarOwned::Null => return None,
        ScalarOwned::Boolean(b) => ParamValue::Bool(*b),
        ScalarOwned::Integer(i) => ParamValue::Integer(*i),
        ScalarOwned::FloatingPoint(f) => ParamValue::Double(f.into_inner()),
        ScalarOwned::String(s) => ParamValue::String(s.clone()),
    })
}

/// Every item through `f`, or `None` if one does not convert.
fn each<T>(items: &[ScalarOwned], f: impl Fn(&ScalarOwned) -> Option<T>) -> Option<Vec<T>> {
    items.iter().map(f).collect()
}

fn array_value(items: &[ScalarOwned]) -> Option<ParamValue> {
    if items.is_empty() {
        // An empty list has no element type; rcl treats `[]` as an empty string array,
        // a double array is what every array key here wants.
        return Some(ParamValue::DoubleArray(Vec::new()));
    }
    if let Some(v) = each(items, |s| match s {
        ScalarOwned::Boolean(b) => Some(*b),
        _ => None,
    }) {
        return Some(ParamValue::BoolArray(v));
    }
    if let Some(v) = each(items, |s| match s {
        ScalarOwned::Integer(i) => Some(*i),
        _ => None,
    }) {
        return Some(ParamValue::IntegerArray(v));
    }
    // Mixed `[1, 2.5]` is a double array, as users write tables.
    if let Some(v) = each(items, |s| match s {
        ScalarOwned::Integer(i) => Some(*i as f64),
        ScalarOwned::FloatingPoint(f) => Some(f.into_inner()),
        _ => None,
    }) {
        return Some(ParamValue::DoubleArray(v));
    }
    each(items, |s| match s {
        ScalarOwned::String(t) => Some(t.clone()),
        _ => None,
    })
    .map(ParamValue::StringArray)
}

/// Parses a value the way `-p name:=value` and `ros2 param set` do: as YAML.
pub fn parse_value(text: &str) -> Option<ParamValue> {
    let docs = MarkedYamlOwned::load_from_str(text).ok()?;
    let node = docs.first()?;
    match &node.data {
        YamlDataOwned::Mapping(_) => None,
        _ => to_value("", "", node).ok(),
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "/**:\n  ros__parameters:\n    machine:\n      mass_kg: 4000.0\n      list: [1, 2.5]\nplant_sim:\n  ros__parameters:\n    step_s: 0.001\n    machine:\n      mass_kg: 4100.0\n    model: elaborated\n";

    #[test]
    fn flattens_nested_keys_with_lines() {
        let f = ParamFile::parse(TEXT, "t.yaml").unwrap();
        assert_eq!(f.sections.len(), 2);
        let e = &f.sections[0].entries["machine.mass_kg"];
        assert_eq!(e.value, ParamValue::Double(4000.0));
        assert_eq!(e.origin.line, Some(4));
        assert_eq!(
            f.sections[0].entries["machine.list"].value,
            ParamValue::DoubleArray(vec![1.0, 2.5])
        );
    }

    #[test]
    fn node_section_overrides_wildcard() {
        let f = ParamFile::parse(TEXT, "t.yaml").unwrap();
        let p = f.for_node("/plant_sim");
        assert_eq!(p["machine.mass_kg"].value, ParamValue::Double(4100.0));
        assert_eq!(p["model"].value, ParamValue::String("elaborated".into()));
        let q = f.for_node("/cruise_controller");
        assert_eq!(q["machine.mass_kg"].value, ParamValue::Double(4000.0));
        assert!(!q.contains_key("step_s"));
    }

    #[test]
    fn patterns_follow_rcl() {
        assert!(node_matches("/**", "/plant_sim"));
        assert!(node_matches("/**", "/a/b/plant_sim"));
        assert!(node_matches("plant_sim", "/plant_sim"));
        assert!(!node_matches("plant_sim", "/ns/plant_sim"));
        assert!(node_matches("/ns/plant_sim", "/ns/plant_sim"));
        assert!(node_matches("/ns/*", "/ns/plant_sim"));
        assert!(!node_matches("/ns/*", "/other/plant_sim"));
        assert!(node_matches("/**/plant_sim", "/a/b/plant_sim"));
        assert!(!node_matches("/**/plant_sim", "/a/b/cruise"));
    }

    #[test]
    fn syntax_errors_carry_the_line() {
        let e = ParamFile::parse("plant_sim:\n  ros__parameters:\n    a: [1, 2\n", "bad.yaml")
            .unwrap_err();
        assert_eq!(e.file, "bad.yaml");
        assert!(e.line.is_some());
        let e = ParamFile::parse("plant_sim:\n  params:\n    a: 1\n", "bad.yaml").unwrap_err();
        assert_eq!(e.line, Some(2));
        let e = ParamFile::parse(
            "plant_sim:\n  ros__parameters:\n    a: 1\n    a: 2\n",
            "dup.yaml",
        )
        .unwrap_err();
        assert!(e.to_string().contains("dup.yaml:4"), "{e}");
        let e = ParamFile::parse(
            "plant_sim:\n  ros__parameters:\n    a: [[1], 2]\n",
            "n.yaml",
        )
        .unwrap_err();
        assert!(e.to_string().contains("nested"), "{e}");
    }

    #[test]
    fn comments_document_keys_or_their_table() {
        let text = "/**:\n  ros__parameters:\n    t:          # the table, bar\n      x: [1.0]\n      y: 2.0    # why \"#\" here\n    z: 1\n";
        let f = ParamFile::parse(text, "c.yaml").unwrap();
        let line = |k: &str| f.sections[0].entries[k].origin.line.unwrap();
        assert_eq!(
            f.comment_for(line("t.x")).as_deref(),
            Some("the table, bar")
        );
        assert_eq!(
            f.comment_for(line("t.y")).as_deref(),
            Some("why \"#\" here")
        );
        assert_eq!(f.comment_for(line("z")), None);
    }

    #[test]
    fn values_parse_as_yaml() {
        assert_eq!(parse_value("1.5"), Some(ParamValue::Double(1.5)));
        assert_eq!(parse_value("3"), Some(ParamValue::Integer(3)));
        assert_eq!(parse_value("true"), Some(ParamValue::Bool(true)));
        assert_eq!(
            parse_value("feedback_ff"),
            Some(ParamValue::String("feedback_ff".into()))
        );
        assert_eq!(
            parse_value("[1.0, 2.0]"),
            Some(ParamValue::DoubleArray(vec![1.0, 2.0]))
        );
        assert_eq!(parse_value("{a: 1}"), None);
    }
}
