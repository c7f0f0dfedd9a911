//! The parameter file: every bad value is refused with file, line and key.

use crate::util::root;
use wl_params::{MachineConfig, ParamErrorKind, ParamFile};

fn shipped() -> String {
    std::fs::read_to_string(root().join("config/iha_machine.yaml")).expect("readable")
}

fn load(text: &str) -> Result<MachineConfig, wl_params::ParamError> {
    MachineConfig::from_file(&ParamFile::parse(text, "bad.yaml")?)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle in file")
        + 1
}

#[test]
fn shipped_file_loads_and_every_key_is_read() {
    let c = load(&shipped()).expect("shipped config is valid");
    assert_eq!(c.plant.step_s, 1e-3);
    assert_eq!(c.cruise.params.regions.len(), 3);
}

#[test]
fn out_of_range_names_file_line_and_key() {
    let t = shipped().replace("relief_bar: 350.0", "relief_bar: -3.0");
    let e = load(&t).unwrap_err();
    assert_eq!(e.key, "machine.circuit.relief_bar");
    assert_eq!(e.line, Some(line_of(&t, "relief_bar: -3.0")));
    assert!(matches!(e.kind, ParamErrorKind::OutOfRange { .. }));
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!(
            "bad.yaml:{}: machine.circuit.relief_bar = -3: must be in (20, 700]",
            e.line.unwrap_or(0)
        )),
        "{msg}"
    );
}

#[test]
fn missing_key_is_named() {
    let t = shipped().replace("        mass_kg: 4000.0", "");
    let e = load(&t).unwrap_err();
    assert_eq!(e.key, "machine.vehicle.mass_kg");
    assert_eq!(e.kind, ParamErrorKind::Missing);
}

#[test]
fn unknown_key_is_a_typo_with_its_line() {
    let t = shipped().replace("rolling_resistance: 0.02", "rolling_resistence: 0.02");
    let e = load(&t).unwrap_err();
    // The real key is then missing; fix that and the typo is reported as unknown.
    assert_eq!(e.key, "machine.vehicle.rolling_resistance");
    let t2 = shipped().replace(
        "rolling_resistance: 0.02",
        "rolling_resistance: 0.02\n        rolling_resistence: 0.02",
    );
    let e = load(&t2).unwrap_err();
    assert_eq!(e.key, "machine.vehicle.rolling_resistence");
    assert_eq!(e.kind, ParamErrorKind::Unknown);
    assert_eq!(e.line, Some(line_of(&t2, "rolling_resistence")));
}

#[test]
fn non_finite_and_wrong_type_are_refused() {
    let e = load(&shipped().replace("mass_kg: 4000.0", "mass_kg: .nan")).unwrap_err();
    assert!(matches!(e.kind, ParamErrorKind::NonFinite(_)), "{e}");
    let e = load(&shipped().replace("mass_kg: 4000.0", "mass_kg: heavy")).unwrap_err();
    assert!(
        matches!(
            e.kind,
            ParamErrorKind::WrongType {
                expected: "double",
                ..
            }
        ),
        "{e}"
    );
    let e = load(&shipped().replace("mass_kg: 4000.0", "mass_kg: -4000.0")).unwrap_err();
    assert!(matches!(e.kind, ParamErrorKind::OutOfRange { .. }), "{e}");
}

#[test]
fn table_of_the_wrong_shape_and_overlapping_bands_are_refused() {
    let e = load(&shipped().replacen(
        "values: [0.90, 0.9700, 0.9874, 0.9800,",
        "values: [0.90, 0.9700, 0.9874,",
        1,
    ))
    .unwrap_err();
    assert_eq!(e.key, "machine.motor.volumetric_efficiency.values");
    let t = shipped().replacen("motor_speed_min_rpm: 25.0", "motor_speed_min_rpm: 20.0", 1);
    let e = load(&t).unwrap_err();
    assert_eq!(e.key, "regions.intermediate.motor_speed_min_rpm");
    assert!(e.to_string().contains("overlap"), "{e}");
}

#[test]
fn inconsistent_values_are_refused() {
    let e = load(&shipped().replace("speed_min_rpm: 1000.0", "speed_min_rpm: 2300.0")).unwrap_err();
    assert_eq!(e.key, "machine.engine.speed_min_rpm");
    let e = load(&shipped().replace("plant_sim:", "plant_simm:")).unwrap_err();
    assert!(
        e.to_string().contains("plant_simm") || e.key == "model",
        "{e}"
    );
}

#[test]
fn an_overlay_overrides_its_keys_and_its_bad_values_name_the_overlay() {
    let mut f = ParamFile::parse(&shipped(), "base.yaml").expect("parses");
    let over = "power_optimizer:\n  ros__parameters:\n    stroke_max: 0.7\n";
    f.overlay(ParamFile::parse(over, "over.yaml").expect("parses"));
    let c = MachineConfig::from_file(&f).expect("valid");
    assert_eq!(c.optimizer.params.stroke_max, 0.7);
    // Keys the overlay does not name keep the base value.
    assert_eq!(c.cruise.params.regions.len(), 3);

    let mut f = ParamFile::parse(&shipped(), "base.yaml").expect("parses");
    let bad = "power_optimizer:\n  ros__parameters:\n    stroke_max: 1.7\n";
    f.overlay(ParamFile::parse(bad, "over.yaml").expect("parses"));
    let e = MachineConfig::from_file(&f).unwrap_err();
    assert_eq!(e.key, "stroke_max");
    assert_eq!((e.file.as_str(), e.line), ("over.yaml", Some(3)));
}

/// Each hostile value: the key it is reported against and its line.
fn refused_at(t: &str, needle: &str, key: &str) -> wl_params::ParamError {
    let e = load(t).expect_err("refused");
    assert_eq!(e.key, key, "{e}");
    assert_eq!(e.line, Some(line_of(t, needle)), "{e}");
    assert!(
        e.to_string()
            .starts_with(&format!("bad.yaml:{}: ", line_of(t, needle))),
        "{e}"
    );
    e
}

#[test]
fn hostile_values_name_file_line_and_key() {
    // A NaN gain.
    let t = shipped().replacen("kp_per_mps: 0.7267", "kp_per_mps: .nan", 1);
    let e = refused_at(&t, "kp_per_mps: .nan", "regions.low.kp_per_mps");
    assert!(matches!(e.kind, ParamErrorKind::NonFinite(_)), "{e}");
    // A negative mass.
    let t = shipped().replace("mass_kg: 4000.0", "mass_kg: -4000.0");
    refused_at(&t, "mass_kg: -4000.0", "machine.vehicle.mass_kg");
    // Overlapping bands.
    let t = shipped().replacen("motor_speed_min_rpm: 50.0", "motor_speed_min_rpm: 45.0", 1);
    let e = refused_at(
        &t,
        "motor_speed_min_rpm: 45.0",
        "regions.high.motor_speed_min_rpm",
    );
    assert!(e.to_string().contains("overlap"), "{e}");
    // A wrong type and an unknown key among the guard's settings.
    let t = shipped().replace("deadman_timeout_s: 0.5", "deadman_timeout_s: [0.5]");
    let e = refused_at(&t, "deadman_timeout_s: [0.5]", "guard.deadman_timeout_s");
    assert!(matches!(e.kind, ParamErrorKind::WrongType { .. }), "{e}");
    let t = shipped().replace(
        "      deadman_timeout_s: 0.5",
        "      deadman_timeout_s: 0.5\n      deadmen_timeout_s: 0.5",
    );
    let e = refused_at(&t, "deadmen_timeout_s", "guard.deadmen_timeout_s");
    assert_eq!(e.kind, ParamErrorKind::Unknown);
    // Inverted limits.
    let t = shipped().replace("setpoint_max_kmh: 25.0", "setpoint_max_kmh: -30.0");
    refused_at(&t, "setpoint_max_kmh: -30.0", "guard.setpoint_max_kmh");
    let t = shipped().replace("overspeed_hold_rpm: 2280.0", "overspeed_hold_rpm: 2100.0");
    refused_at(&t, "overspeed_hold_rpm: 2100.0", "guard.overspeed_hold_rpm");
    // A negative timeout.
    let t = shipped().replace("imu_timeout_s: 0.25", "imu_timeout_s: -0.25");
    refused_at(&t, "imu_timeout_s: -0.25", "guard.imu_timeout_s");
}

/// Values of the right type and range that are unsafe or inconsistent
/// together are refused from a file as at run time, naming the rule;
/// consistent reverse-drive values pass.
#[test]
fn unsafe_or_inconsistent_guard_values_are_refused_naming_the_rule() {
    let base = shipped();
    let set = |t: &str, from: &str, to: &str| {
        assert!(t.contains(from), "the shipped file has no {from:?}");
        t.replacen(from, to, 1)
    };
    let stroke_min = "stroke_min: -1.0 ";
    let sp_min = "setpoint_min_kmh: -25.0 ";
    let safe = "safe_stroke: 0.0 ";
    // A safe stroke that drives: the ramp "to the safe stroke" would go to full stroke.
    let t = set(&base, safe, "safe_stroke: 1.0 ");
    let e = refused_at(&t, "safe_stroke: 1.0", "guard.safe_stroke");
    assert!(e.to_string().contains("rule safe-stroke-standstill"), "{e}");
    let t = set(&base, safe, "safe_stroke: -0.5 ");
    refused_at(&t, "safe_stroke: -0.5", "guard.safe_stroke");
    // A small braking stroke inside the limits is a safe stroke ...
    assert!(load(&set(&base, safe, "safe_stroke: -0.02 ")).is_ok());
    // ... but not outside them (forward only: stroke_min 0, setpoints from 0).
    let fwd = set(
        &set(&base, stroke_min, "stroke_min: 0.0 "),
        sp_min,
        "setpoint_min_kmh: 0.0 ",
    );
    assert!(load(&fwd).is_ok(), "{:?}", load(&fwd).err());
    let t = set(&fwd, safe, "safe_stroke: -0.02 ");
    let e = refused_at(&t, "safe_stroke: -0.02", "guard.safe_stroke");
    assert!(
        e.to_string().contains("rule safe-stroke-within-limits"),
        "{e}"
    );
    // A reverse setpoint without a reverse stroke; beyond the reverse top speed.
    let t = set(&fwd, "setpoint_min_kmh: 0.0 ", "setpoint_min_kmh: -10.0 ");
    let e = refused_at(&t, "setpoint_min_kmh: -10.0", "guard.setpoint_min_kmh");
    assert!(e.to_string().contains("rule setpoint-reachable"), "{e}");
    let t = set(&base, sp_min, "setpoint_min_kmh: -50.0 ");
    refused_at(&t, "setpoint_min_kmh: -50.0", "guard.setpoint_min_kmh");
    // Reverse drive, consistent (as shipped): passes.
    assert!(load(&base).is_ok());
    // A top setpoint the stroke limit cannot reach.
    let t = set(&base, "setpoint_max_kmh: 25.0", "setpoint_max_kmh: 43.0");
    let e = refused_at(&t, "setpoint_max_kmh: 43.0", "guard.setpoint_max_kmh");
    assert!(e.to_string().contains("rule setpoint-reachable"), "{e}");
    // Inverted stroke limits.
    let t = set(&base, stroke_min, "stroke_min: 1.0 ");
    refused_at(&t, "stroke_max: 1.0", "stroke_max");
}

/// Rule gain-stability: gains that leave a region's closed loop on the
/// linearised plant unstable, or within 0.5 dB of it, are refused from a
/// file naming the rule and the region; the thesis's Table 4 (the default,
/// 0.9 dB in the high region on the simplified model) and the tuned overlay
/// pass, on both vehicle models.
#[test]
fn gains_that_destabilise_the_loop_are_refused_naming_the_rule() {
    let base = shipped();
    let tuned = std::fs::read_to_string(root().join("config/tuned/gains.yaml")).expect("overlay");
    let simplified = base.replacen("model: elaborated ", "model: simplified ", 1);
    for text in [&base, &simplified] {
        assert!(load(text).is_ok(), "{:?}", load(text).err());
        let mut f = ParamFile::parse(text, "machine.yaml").expect("parses");
        f.overlay(ParamFile::parse(&tuned, "gains.yaml").expect("parses"));
        assert!(MachineConfig::from_file(&f).is_ok());
    }
    let set = |t: &str, from: &str, to: &str| {
        assert!(t.contains(from), "the shipped file has no {from:?}");
        t.replacen(from, to, 1)
    };
    // kp 100 (in range) in the low region.
    let t = set(&base, "kp_per_mps: 0.7267 ", "kp_per_mps: 100.0 ");
    let e = refused_at(&t, "kp_per_mps: 100.0", "regions.low.kp_per_mps");
    assert!(e.to_string().contains("rule gain-stability"), "{e}");
    assert!(e.to_string().contains("region low"), "{e}");
    // A derivative 3x Table 4's in the high region: stable on the elaborated
    // model's plant, not on the simplified one's.
    let t = set(&base, "td_s: 0.3096 ", "td_s: 0.9288 ");
    assert!(load(&t).is_ok(), "{:?}", load(&t).err());
    let t = set(&simplified, "td_s: 0.3096 ", "td_s: 0.9288 ");
    let e = refused_at(&t, "kp_per_mps: 0.97 ", "regions.high.kp_per_mps");
    assert!(e.to_string().contains("rule gain-stability"), "{e}");
    // A plant sampled at another period than the controller's.
    let t = set(
        &base,
        "period_s: 0.01                     # assumed: 100 Hz\n    feedback",
        "period_s: 0.02                     # assumed: 100 Hz\n    feedback",
    );
    let e = refused_at(&t, "      period_s: 0.01", "gain_check.period_s");
    assert!(e.to_string().contains("rule gain-stability"), "{e}");
}
