//! The parameter file's tests: flattening, patterns, errors with lines,
//! comments, values.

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
    let e =
        ParamFile::parse("plant_sim:\n  ros__parameters:\n    a: [1, 2\n", "bad.yaml").unwrap_err();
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
