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
