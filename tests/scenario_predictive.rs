//! What docs/control.md shows of the look-ahead mode, on the elaborated model
//! with the shipped parameters (the figures are in docs/control.md).

use crate::util::{config, run_with, scenario};
use wl_control::SteadyInverse;
use wl_model::units::{deg_to_rad, kmh_to_mps};
use wl_sim::metrics::{grade_metrics, GradeMetrics};
use wl_sim::{summarize, Mode, Summary};

fn run(name: &str, mode: Mode) -> (Summary, GradeMetrics) {
    let scn = scenario(name);
    let trace = run_with(&scn, &config(), mode);
    let s = summarize(&scn, &trace, mode.name(), "elaborated");
    let g = grade_metrics(&scn, &trace);
    (s, g)
}

fn dip(g: &GradeMetrics) -> f64 {
    g.max_dip_kmh.expect("the run reaches a grade")
}

#[test]
fn predictive_at_most_halves_the_ramp_entry_dip_at_every_speed() {
    // 5, 9, 13 and 18 km/h: the low, intermediate and high gain regions,
    // 18 km/h being the fastest the machine holds on 10° (19.1 at full stroke).
    for name in [
        "ramp_10deg_low",
        "ramp_10deg_mid",
        "ramp_10deg",
        "ramp_10deg_fast",
    ] {
        let (_, ff) = run(name, Mode::FeedbackFf);
        let (sp, pr) = run(name, Mode::Predictive);
        assert!(
            dip(&pr) <= 0.5 * dip(&ff),
            "{name}: dip predictive {} km/h, feedback_ff {} km/h",
            dip(&pr),
            dip(&ff)
        );
        let overshoot = sp.segments[1]
            .exit_overshoot_percent
            .expect("leaves the ramp");
        assert!(overshoot < 5.0, "{name}: exit overshoot {overshoot} %");
        let (e_pr, e_ff) = (
            pr.mean_abs_error_kmh.expect("on the ramp"),
            ff.mean_abs_error_kmh.expect("on the ramp"),
        );
        assert!(e_pr < e_ff, "{name}: mean |error| {e_pr} vs {e_ff} km/h");
    }
}

#[test]
fn at_22_kmh_the_climb_is_a_flow_limit_no_mode_removes() {
    let (ff, _) = run("ramp_10deg_high", Mode::FeedbackFf);
    let (pr, _) = run("ramp_10deg_high", Mode::Predictive);
    let (a, b) = (
        ff.segments[1].min_speed_kmh.expect("climbs"),
        pr.segments[1].min_speed_kmh.expect("climbs"),
    );
    // Full stroke at 2200 rpm holds 19.1 km/h on 10°: both end up there.
    assert!(a < 19.3 && b < 19.3, "feedback_ff {a}, predictive {b} km/h");
    assert!((a - b).abs() < 0.5, "feedback_ff {a}, predictive {b} km/h");
}

#[test]
fn on_the_grades_predictive_keeps_moving_on_13_degrees() {
    let (ff, _) = run("grades", Mode::FeedbackFf);
    let (pr, _) = run("grades", Mode::Predictive);
    let up_13 = |s: &Summary| {
        s.segments
            .iter()
            .find(|g| g.name == "up_13")
            .expect("segment up_13")
            .clone()
    };
    // With the thesis's gains (the default) feedback_ff climbs 13° at 5 km/h
    // too (with the old m/s reading of Table 4 it stopped there and the
    // droop guard kept the engine alive: tests/safety.rs holds the guard);
    // neither leaves the relief open for long (the pump's cut-off).
    assert!(!ff.engine_stalled, "the droop guard keeps the engine alive");
    assert!(ff.relief_open_s < 2.0 && pr.relief_open_s < 2.0);
    assert!(!pr.engine_stalled);
    let min = up_13(&pr).min_speed_kmh.expect("on up_13");
    assert!(min > 4.5, "predictive's slowest on 13°: {min} km/h");
    assert!(pr.segments.iter().all(|g| g.exit_s.is_some()));
}

#[test]
fn fourteen_degrees_at_5_kmh_needs_more_than_the_relief() {
    // Why the grades stop at 13°: the steady state on 14° at 5 km/h asks
    // the motors for more pressure than the relief allows (Table 3's low
    // efficiency at 20 rpm), at 9 km/h it fits.
    let c = config();
    let inv = SteadyInverse::new(&c.plant.plant);
    let relief = c.plant.plant.circuit.relief_pressure_pa;
    assert!(inv.load_pressure_pa(kmh_to_mps(5.0), deg_to_rad(14.0)) > relief);
    assert!(inv.load_pressure_pa(kmh_to_mps(5.0), deg_to_rad(13.0)) < relief);
    assert!(inv.load_pressure_pa(kmh_to_mps(9.0), deg_to_rad(14.0)) < relief);
}

#[test]
fn with_a_wrong_map_predictive_is_no_worse_than_feedback_ff() {
    let (_, ff) = run("ramp_10deg", Mode::FeedbackFf);
    for name in [
        "ramp_10deg_map_steep",
        "ramp_10deg_map_shallow",
        "ramp_10deg_map_late",
        "ramp_10deg_map_early",
    ] {
        let (s, pr) = run(name, Mode::Predictive);
        assert!(
            dip(&pr) <= dip(&ff),
            "{name}: dip {} vs feedback_ff {} km/h",
            dip(&pr),
            dip(&ff)
        );
        assert!(pr.mean_abs_error_kmh <= ff.mean_abs_error_kmh, "{name}");
        let overshoot = s.segments[1].exit_overshoot_percent.expect("leaves");
        assert!(overshoot < 5.0, "{name}: exit overshoot {overshoot} %");
    }
}

#[test]
fn min_fuel_burns_no_more_than_lowest_rpm_at_equal_tracking() {
    // On this machine the two choose the same engine speeds (docs/control.md:
    // at a given power the BSFC map favours load over speed and Table 2
    // favours stroke), so the fuel is the same; min_fuel must never cost more
    // or track worse.
    let lowest = config();
    let mut fuel = config();
    fuel.optimizer.params.strategy = wl_control::Strategy::MinFuel;
    for (name, mode) in [
        ("flat_steps", Mode::FeedbackFf),
        ("ramp_10deg", Mode::FeedbackFf),
        ("ramp_10deg", Mode::Predictive),
    ] {
        let scn = scenario(name);
        let a = summarize(&scn, &run_with(&scn, &lowest, mode), "", "");
        let b = summarize(&scn, &run_with(&scn, &fuel, mode), "", "");
        assert!(
            b.fuel_g <= a.fuel_g * 1.001,
            "{name} {mode:?}: min_fuel {} g, lowest_rpm {} g",
            b.fuel_g,
            a.fuel_g
        );
        let err = |s: &Summary| s.phases.iter().map(|p| p.mean_abs_error_kmh).sum::<f64>();
        assert!((err(&a) - err(&b)).abs() < 0.01, "{name} {mode:?}");
        assert!(a.fuel_g > 50.0, "{name}: fuel is counted ({} g)", a.fuel_g);
    }
}
