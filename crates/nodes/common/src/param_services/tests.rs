//! The parameter services' logic, on the shipped parameter file.

use super::*;
use std::collections::BTreeMap;
use std::path::Path;
use wl_msgs::rcl_interfaces::{self as rcl, parameter_type as pt};
use wl_params::{MachineConfig, ParamFile, ParamValue};

fn store(index: usize) -> ParamStore {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../..");
    let f = ParamFile::load(&root.join("config/iha_machine.yaml")).unwrap();
    let names = wl_params::NODE_NAMES.map(|n| format!("/{n}"));
    let none = BTreeMap::new();
    let files = [f];
    let l = MachineConfig::from_files(&files, &names, [&none, &none, &none, &none]).unwrap();
    ParamStore::new(index, &l.nodes[index], &l.config, &files)
}

fn double(name: &str, v: f64) -> rcl::Parameter {
    rcl::Parameter {
        name: name.into(),
        value: to_msg(&ParamValue::Double(v)),
    }
}

#[test]
fn descriptors_carry_type_range_and_the_file_comment() {
    let s = store(2);
    let d = &s.describe(&["regions.low.kp_per_mps".into()])[0];
    assert_eq!(d.type_, pt::DOUBLE);
    assert!(
        d.description.contains("thesis Table 4"),
        "{}",
        d.description
    );
    assert_eq!(d.floating_point_range[0].to_value, 100.0);
    assert!(!d.read_only);
    let m = &s.describe(&["regions.low.motor_speed_min_rpm".into()])[0];
    assert!(m.description.contains("Table 4"), "{}", m.description);
    assert!(m.additional_constraints.contains("contiguous"));
    let ro = &store(0).describe(&["machine.vehicle.mass_kg".into()])[0];
    assert!(ro.read_only && ro.description.contains("nearly 4 tons"));
    assert_eq!(
        s.describe(&["machine.vehicle.mass_kg".into()])[0].type_,
        pt::NOT_SET,
        "not read by the controller"
    );
    let aw = &s.describe(&["anti_windup".into()])[0];
    assert!(aw
        .additional_constraints
        .contains("back_calculation, conditional, none"));
    assert_eq!(s.describe(&["nope".into()])[0].type_, pt::NOT_SET);
    assert_eq!(s.get_types(&["use_sim_time".into()]), vec![pt::BOOL]);
}

#[test]
fn every_parameter_has_a_description() {
    for i in 0..4 {
        let s = store(i);
        for d in s.descriptors.values() {
            assert!(
                !d.description.is_empty(),
                "node {i}: {} undescribed",
                d.name
            );
        }
    }
}

#[test]
fn a_valid_set_changes_the_config_and_a_bad_one_keeps_the_old_values() {
    let mut s = store(2);
    let o = s.set(&[double("regions.low.kp_per_mps", 1.5)]);
    assert!(o.results[0].successful, "{:?}", o.results);
    assert_eq!(s.config().cruise.params.regions[0].gains.kp, 1.5);
    for (p, why) in [
        (double("regions.low.kp_per_mps", -1.0), "must be in"),
        (double("regions.low.motor_speed_max_rpm", 30.0), "overlap"),
        (
            rcl::Parameter {
                name: "regions.low.kp_per_mps".into(),
                value: to_msg(&ParamValue::Integer(2)),
            },
            "wrong parameter type",
        ),
        (double("period_s", 0.02), "read-only"),
        (double("nope", 1.0), "not declared"),
    ] {
        let o = s.set(std::slice::from_ref(&p));
        assert!(!o.results[0].successful, "{}", p.name);
        assert!(o.results[0].reason.contains(why), "{}", o.results[0].reason);
        assert!(o.changed.is_empty());
        assert_eq!(s.config().cruise.params.regions[0].gains.kp, 1.5);
        assert_eq!(
            s.get("regions.low.kp_per_mps"),
            Some(&ParamValue::Double(1.5))
        );
    }
}

#[test]
fn a_set_of_the_values_in_force_is_announced_but_costs_no_validation() {
    let mut s = store(2);
    let now = s.get("guard.deadman_timeout_s").cloned();
    assert_eq!(now, Some(ParamValue::Double(0.5)));
    for _ in 0..100 {
        let o = s.set_atomically(&[double("guard.deadman_timeout_s", 0.5)]);
        assert!(o.results[0].successful, "{:?}", o.results);
        // Announced as rclcpp does (a set is an event even when it keeps the value).
        assert_eq!(o.changed.len(), 1);
    }
    assert_eq!(s.validations(), 0, "no-op sets ran the whole check");
    // A change is checked, and one the rules refuse still is refused.
    assert!(s.set(&[double("guard.deadman_timeout_s", 0.6)]).results[0].successful);
    assert_eq!(s.validations(), 1);
    assert_eq!(s.config().cruise.params.guard.deadman_timeout_s, 0.6);
    let o = s.set(&[double("guard.safe_stroke", 1.0)]);
    assert!(!o.results[0].successful, "a full safe stroke was accepted");
}

#[test]
fn atomic_sets_are_all_or_nothing_and_plain_sets_go_one_by_one() {
    let mut s = store(2);
    // Moving a band edge needs both keys at once.
    let both = [
        double("regions.low.motor_speed_max_rpm", 30.0),
        double("regions.intermediate.motor_speed_min_rpm", 30.0),
    ];
    let o = s.set(&both);
    assert_eq!(
        o.results.iter().map(|r| r.successful).collect::<Vec<_>>(),
        [false, false],
        "one at a time the first overlaps and the second leaves a gap: {:?}",
        o.results
    );
    let mut s = store(2);
    let o = s.set_atomically(&[double("regions.low.kp_per_mps", 2.0), double("ti_s", 1.0)]);
    assert!(!o.results[0].successful);
    assert_eq!(
        s.config().cruise.params.regions[0].gains.kp,
        0.7267,
        "nothing applied"
    );
    let o = s.set_atomically(&both);
    assert!(o.results[0].successful, "{:?}", o.results);
    assert_eq!(o.changed.len(), 2);
    let r = &s.config().cruise.params.regions;
    assert_eq!(r[0].hi_rad_s, r[1].lo_rad_s);
}

#[test]
fn lists_follow_prefix_and_depth() {
    let s = store(2);
    let all = s.list(&[], 0);
    assert!(all.names.contains(&"regions.high.td_s".to_string()));
    let top = s.list(&[], 1);
    assert!(top.names.contains(&"period_s".to_string()));
    assert!(!top.names.iter().any(|n| n.contains('.')));
    let low = s.list(&["regions.low".into()], 1);
    assert_eq!(low.names.len(), 7, "{:?}", low.names);
    assert_eq!(low.prefixes, vec!["regions.low".to_string()]);
}

#[test]
fn the_gate_bounds_a_request_and_the_request_rate() {
    let ms = std::time::Duration::from_millis;
    let mut g = RequestGate::default();
    assert!(g.admit(ms(0), 3, 100).is_ok());
    let big = g.admit(ms(0), 100_000, 7_000_000);
    assert!(matches!(&big, Err(Gated::TooLarge(w)) if w.contains("at most 256 names")));
    assert!(matches!(
        g.admit(ms(0), 10, 70_000),
        Err(Gated::TooLarge(_))
    ));
    // 1000 requests in one second: the burst and the rate pass, the rest is dropped.
    let served = (0..1000)
        .filter(|k| g.admit(ms(1000 + k), 1, 40).is_ok())
        .count() as f64;
    assert!(
        served <= REQUEST_BURST + REQUESTS_PER_S + 1.0,
        "{served} served"
    );
    assert!(served >= REQUESTS_PER_S, "{served} served");
    assert!(g.dropped() >= 900);
    // After a quiet second the rate is back.
    assert!(g.admit(ms(3000), 1, 40).is_ok());
}

#[test]
fn a_run_time_set_gets_the_files_rules_and_names_the_rule() {
    let mut s = store(2);
    for (p, rule) in [
        (
            double("guard.safe_stroke", 1.0),
            "rule safe-stroke-standstill",
        ),
        (
            double("guard.setpoint_min_kmh", -50.0),
            "rule setpoint-reachable",
        ),
        (
            double("guard.setpoint_max_kmh", 43.0),
            "rule setpoint-reachable",
        ),
        // Forward-only strokes under the shipped reverse setpoints.
        (double("stroke_min", 0.0), "rule setpoint-reachable"),
        // A gain that makes the loop on the linearised plant unstable.
        (
            double("regions.low.kp_per_mps", 100.0),
            "rule gain-stability",
        ),
        (double("regions.high.td_s", 5.0), "rule gain-stability"),
        (double("gain_check.period_s", 0.02), "read-only"),
        (double("stroke_min", 2.0), "must be in"),
    ] {
        let o = s.set(std::slice::from_ref(&p));
        assert!(!o.results[0].successful, "{} accepted", p.name);
        assert!(
            o.results[0].reason.contains(rule),
            "{}",
            o.results[0].reason
        );
    }
    assert_eq!(s.config().cruise.params.guard.safe_stroke, 0.0);
    // Forward only, set consistently at once: accepted.
    let o = s.set_atomically(&[
        double("stroke_min", 0.0),
        double("guard.setpoint_min_kmh", 0.0),
    ]);
    assert!(o.results[0].successful, "{:?}", o.results);
    // What the largest request allowed costs the node's loop.
    let many: Vec<_> = (0..MAX_NAMES_PER_REQUEST)
        .map(|i| double("regions.low.kp_per_mps", 0.5 + 1e-3 * i as f64))
        .collect();
    let t = std::time::Instant::now();
    let o = s.set(&many);
    eprintln!(
        "a set of {} parameters took {:.1} ms",
        many.len(),
        t.elapsed().as_secs_f64() * 1e3
    );
    assert!(o.results.iter().all(|r| r.successful));
}

#[test]
fn values_convert_both_ways() {
    for v in [
        ParamValue::Bool(true),
        ParamValue::Integer(-3),
        ParamValue::Double(0.5),
        ParamValue::String("x".into()),
        ParamValue::DoubleArray(vec![1.0, 2.0]),
        ParamValue::StringArray(vec!["a".into()]),
    ] {
        assert_eq!(from_msg(&to_msg(&v)), Some(v));
    }
    assert_eq!(from_msg(&rcl::ParameterValue::default()), None);
}
