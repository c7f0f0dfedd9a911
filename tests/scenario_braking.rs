//! Braking on descents (docs/control.md, "Braking on descents"): the engine
//! absorbs what the grade feeds back through its motoring drag, and the
//! optimiser and the feed-forward know the power flows backwards.

use crate::util::{config, run_with, scenario};
use wl_model::units::{mps_to_kmh, rad_s_to_rpm};
use wl_sim::{Mode, Trace};

/// Largest |reference − speed| and largest engine speed while the machine
/// is on path positions `span`.
fn held(t: &Trace, span: std::ops::Range<f64>) -> (f64, f64) {
    t.samples
        .iter()
        .filter(|s| span.contains(&s.state.distance_m))
        .fold((0.0, 0.0), |(e, n), s| {
            (
                f64::max(
                    e,
                    mps_to_kmh(s.command.terms.reference_mps - s.state.speed_mps).abs(),
                ),
                f64::max(n, rad_s_to_rpm(s.state.engine_speed_rad_s)),
            )
        })
}

#[test]
fn a_10_degree_descent_at_10_kmh_is_held_within_1_kmh_with_the_engine_below_2600_rpm() {
    let c = config();
    let scn = scenario("descent_10deg");
    for mode in [Mode::FeedbackFf, Mode::Predictive] {
        let (err, rpm) = held(&run_with(&scn, &c, mode), 40.0..125.0);
        assert!(err < 1.0, "{mode:?}: {err} km/h off on the descent");
        assert!(rpm <= 2600.0, "{mode:?}: engine at {rpm} rpm");
    }
}

#[test]
fn the_grades_descents_are_held_and_slowing_down_no_longer_overspeeds_the_engine() {
    let c = config();
    let t = run_with(&scenario("grades"), &c, Mode::Predictive);
    let (err, _) = held(&t, 0.0..1e9);
    assert!(err < 1.0, "grades: {err} km/h off");
    let t = run_with(&scenario("flat_steps"), &c, Mode::FeedbackFf);
    let top = t
        .samples
        .iter()
        .map(|s| rad_s_to_rpm(s.state.engine_speed_rad_s))
        .fold(0.0, f64::max);
    // The 20 -> 9 km/h step motored it to 2585 rpm against a constant 20 N·m drag.
    assert!(top < 2300.0, "flat_steps: engine at {top} rpm");
}

/// Heat the service brakes took in over the run, in kJ.
fn brake_heat_kj(t: &Trace) -> f64 {
    t.samples.last().map_or(0.0, |s| s.brake_energy_j * 1e-3)
}

/// Descents beyond hydrostatic braking's two bounds (docs/control.md, "The
/// service brake"): 22° at 10 km/h needs more braking torque than the
/// relief's pressure gives, 20° at 20 km/h more power than the engine's drag
/// absorbs below 2600 rpm. Without the service brake the first runs away and
/// the second over-speeds the engine; with it both are held.
#[test]
fn descents_beyond_hydrostatic_braking_are_held_by_the_service_brake() {
    let c = config();
    let mut off = config();
    off.cruise.params.service_brake = wl_control::BrakeParams::off();
    for (name, span) in [
        ("descent_22deg", 40.0..125.0),
        ("descent_20deg_fast", 60.0..185.0),
    ] {
        let scn = scenario(name);
        for mode in [Mode::FeedbackFf, Mode::Predictive] {
            let with = run_with(&scn, &c, mode);
            let without = run_with(&scn, &off, mode);
            let ((err, rpm), heat) = (held(&with, span.clone()), brake_heat_kj(&with));
            let (err0, rpm0) = held(&without, span.clone());
            eprintln!(
                "{name} {mode:?}: with the service brake {err:.3} km/h, {rpm:.0} rpm, {heat:.1} kJ of brake heat; \
                 hydrostatic alone {err0:.3} km/h, {rpm0:.0} rpm"
            );
            assert!(err < 1.0, "{name} {mode:?}: {err} km/h off on the descent");
            assert!(rpm <= 2600.0, "{name} {mode:?}: engine at {rpm} rpm");
            assert!(heat > 50.0, "{name} {mode:?}: the brakes took {heat} kJ");
            assert_eq!(brake_heat_kj(&without), 0.0);
            assert!(
                err0 > 1.0 || rpm0 > 2600.0,
                "{name} {mode:?}: hydrostatic braking alone holds it ({err0} km/h, {rpm0} rpm): the scenario shows nothing"
            );
        }
    }
}

/// The service brake acts only where hydrostatic braking is at a bound:
/// level driving, the ramps, the 10° descent and the `grades` descents
/// never brake, so their runs are what they were without it.
#[test]
fn level_driving_and_the_descents_hydrostatic_braking_holds_never_brake() {
    let c = config();
    for (name, mode) in [
        ("flat_steps", Mode::FeedbackFf),
        ("ramp_10deg", Mode::FeedbackFf),
        ("descent_10deg", Mode::FeedbackFf),
        ("descent_10deg", Mode::Predictive),
        ("grades", Mode::Predictive),
    ] {
        let t = run_with(&scenario(name), &c, mode);
        let braked = t
            .samples
            .iter()
            .filter(|s| s.command.service_brake_nm != 0.0 || s.state.brake_torque_nm != 0.0)
            .count();
        assert_eq!(braked, 0, "{name} {mode:?}: {braked} samples braked");
        assert_eq!(brake_heat_kj(&t), 0.0, "{name} {mode:?}");
    }
}
