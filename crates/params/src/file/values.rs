//! YAML values as ROS 2 parameter values: scalars, arrays of one type,
//! and a value given on its own (`-p name:=value`).

use super::{scalar_of, syntax};
use crate::error::ParamError;
use crate::value::ParamValue;
use saphyr::{LoadableYamlNode, MarkedYamlOwned, ScalarOwned, YamlDataOwned};

/// A YAML node (a scalar or an array of one type) as a parameter value;
/// `file` and `key` name it in errors.
pub(super) fn to_value(
    file: &str,
    key: &str,
    node: &MarkedYamlOwned,
) -> Result<ParamValue, ParamError> {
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
