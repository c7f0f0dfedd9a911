//! ROS parameter values (`rcl_interfaces`) ↔ ours, and the labels and
//! ranges their descriptors carry.

use wl_msgs::rcl_interfaces::{self as rcl, parameter_type as pt};
use wl_params::{ParamValue, Range, Spec};

/// A ROS parameter value from ours.
pub fn to_msg(v: &ParamValue) -> rcl::ParameterValue {
    let mut m = rcl::ParameterValue::default();
    match v {
        ParamValue::Bool(b) => (m.type_, m.bool_value) = (pt::BOOL, *b),
        ParamValue::Integer(i) => (m.type_, m.integer_value) = (pt::INTEGER, *i),
        ParamValue::Double(d) => (m.type_, m.double_value) = (pt::DOUBLE, *d),
        ParamValue::String(s) => (m.type_, m.string_value) = (pt::STRING, s.clone()),
        ParamValue::BoolArray(a) => (m.type_, m.bool_array_value) = (pt::BOOL_ARRAY, a.clone()),
        ParamValue::IntegerArray(a) => {
            (m.type_, m.integer_array_value) = (pt::INTEGER_ARRAY, a.clone())
        }
        ParamValue::DoubleArray(a) => {
            (m.type_, m.double_array_value) = (pt::DOUBLE_ARRAY, a.clone())
        }
        ParamValue::StringArray(a) => {
            (m.type_, m.string_array_value) = (pt::STRING_ARRAY, a.clone())
        }
    }
    m
}

/// Ours from a ROS parameter value (`None`: not set, or a byte array,
/// which no key of the project holds).
pub fn from_msg(m: &rcl::ParameterValue) -> Option<ParamValue> {
    Some(match m.type_ {
        pt::BOOL => ParamValue::Bool(m.bool_value),
        pt::INTEGER => ParamValue::Integer(m.integer_value),
        pt::DOUBLE => ParamValue::Double(m.double_value),
        pt::STRING => ParamValue::String(m.string_value.clone()),
        pt::BOOL_ARRAY => ParamValue::BoolArray(m.bool_array_value.clone()),
        pt::INTEGER_ARRAY => ParamValue::IntegerArray(m.integer_array_value.clone()),
        pt::DOUBLE_ARRAY => ParamValue::DoubleArray(m.double_array_value.clone()),
        pt::STRING_ARRAY => ParamValue::StringArray(m.string_array_value.clone()),
        _ => return None,
    })
}

pub(super) fn type_code(v: &ParamValue) -> u8 {
    to_msg(v).type_
}

pub(super) fn type_label(code: u8) -> &'static str {
    match code {
        pt::BOOL => "bool",
        pt::INTEGER => "integer",
        pt::DOUBLE => "double",
        pt::STRING => "string",
        pt::BYTE_ARRAY => "byte_array",
        pt::BOOL_ARRAY => "bool_array",
        pt::INTEGER_ARRAY => "integer_array",
        pt::DOUBLE_ARRAY => "double_array",
        pt::STRING_ARRAY => "string_array",
        _ => "not set",
    }
}

/// The value in the type its spec asks for (a YAML `1` for a double key is `1.0`).
pub(super) fn normalised(v: &ParamValue, spec: Option<&Spec>) -> ParamValue {
    match (spec, v) {
        (Some(Spec::Double(_)), ParamValue::Integer(i)) => ParamValue::Double(*i as f64),
        (Some(Spec::DoubleArray { .. }), ParamValue::IntegerArray(a)) => {
            ParamValue::DoubleArray(a.iter().map(|&i| i as f64).collect())
        }
        _ => v.clone(),
    }
}

pub(super) fn range_text(r: &Range) -> String {
    format!("in {r}")
}

pub(super) fn float_range(r: &Range) -> Vec<rcl::FloatingPointRange> {
    if r.lo.is_finite() && r.hi.is_finite() {
        vec![rcl::FloatingPointRange {
            from_value: r.lo,
            to_value: r.hi,
            step: 0.0,
        }]
    } else {
        Vec::new()
    }
}
