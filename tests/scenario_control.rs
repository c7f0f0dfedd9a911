//! The control stack held to what the thesis shows (docs/control.md),
//! all on the elaborated model with the shipped parameters.

use crate::util::{config, run_with, scenario, tuned};
use wl_control::AntiWindup;
use wl_model::units::mps_to_kmh;
use wl_sim::{summarize, Mode, Summary};

fn summary(name: &str, mode: Mode) -> Summary {
    let scn = scenario(name);
    summarize(
        &scn,
        &run_with(&scn, &config(), mode),
        mode.name(),
        "elaborated",
    )
}

#[test]
fn open_loop_misses_by_about_a_km_h_and_feedback_settles_below_0_1() {
    let ol = summary("flat_steps", Mode::OpenLoop);
    let at9 = ol
        .phases
        .iter()
        .find(|p| p.setpoint_kmh == 9.0)
        .expect("9 km/h phase");
    // Thesis fig. 41: about 1-1.5 km/h at low speed, from the optimiser's
    // constant efficiencies. Our constants are assumed, so "of that order":
    // between 0.5 and 2 km/h.
    assert!(
        (0.5..2.0).contains(&at9.mean_abs_error_kmh),
        "open loop at 9 km/h: {} km/h",
        at9.mean_abs_error_kmh
    );
    let fb = summary("flat_steps", Mode::Feedback);
    for p in &fb.phases {
        // Once settled (the last 5 s of each 20 s phase) the integrator removes it.
        assert!(
            p.mean_abs_error_kmh < 0.1,
            "feedback at {} km/h: {} km/h",
            p.setpoint_kmh,
            p.mean_abs_error_kmh
        );
        assert!(p.mean_abs_error_kmh < at9.mean_abs_error_kmh);
    }
}

#[test]
fn feedback_climbs_the_ramp_faster_than_open_loop() {
    let ol = summary("ramp_10deg", Mode::OpenLoop).segments[1]
        .traverse_s
        .expect("open loop climbs");
    let fb = summary("ramp_10deg", Mode::Feedback).segments[1]
        .traverse_s
        .expect("feedback climbs");
    // Thesis 5.2: 25 s against 29 s. The ordering must hold, by at least a second.
    assert!(fb + 1.0 < ol, "feedback {fb} s, open loop {ol} s");
}

fn dip(s: &Summary) -> f64 {
    s.phases[0].setpoint_kmh - s.segments[1].min_speed_kmh.expect("on the ramp")
}

#[test]
fn at_low_speed_feed_forward_shrinks_the_ramp_entry_dip() {
    // The pump has room at 5 km/h, so the pitch feed-forward acts before the
    // speed error builds up. With the tuned gains (config/tuned/gains.yaml) it
    // takes at least a third off the dip; the thesis's stiffer gains leave
    // feedback alone a dip of 0.09 km/h, which feed-forward still shrinks.
    let scn = scenario("ramp_10deg_low");
    for (name, c, factor) in [("thesis", config(), 1.0), ("tuned", tuned(), 0.67)] {
        let run = |mode: Mode| {
            dip(&summarize(
                &scn,
                &run_with(&scn, &c, mode),
                mode.name(),
                "elaborated",
            ))
        };
        let (fb, ff) = (run(Mode::Feedback), run(Mode::FeedbackFf));
        assert!(
            ff < factor * fb,
            "{name}: dip with ff {ff} km/h, without {fb} km/h"
        );
    }
}

#[test]
fn at_high_speed_the_pump_saturates_and_feed_forward_cannot_help() {
    let fb = summary("ramp_10deg_high", Mode::Feedback);
    let ff = summary("ramp_10deg_high", Mode::FeedbackFf);
    let ramp_time = fb.segments[1].traverse_s.expect("climbs");
    // Thesis 5.2: near full stroke, nothing is left for the feed-forward.
    assert!(
        fb.stroke_saturated_s > 0.5 * ramp_time,
        "saturated {} s of {ramp_time} s",
        fb.stroke_saturated_s
    );
    assert!(
        (dip(&ff) - dip(&fb)).abs() < 0.1 * dip(&fb),
        "dips {} vs {} km/h",
        dip(&ff),
        dip(&fb)
    );
}

#[test]
fn region_changes_do_not_jump_the_stroke() {
    let scn = scenario("flat_steps");
    let trace = run_with(&scn, &config(), Mode::Feedback);
    let mut switches = 0;
    for w in trace.samples.windows(2) {
        let (a, b) = (&w[0].command, &w[1].command);
        if a.terms.region != b.terms.region {
            switches += 1;
            // Trace samples are one control tick apart: the change across the
            // switch is the bumpless transfer plus one tick of normal motion.
            let jump = (b.stroke - a.stroke).abs();
            assert!(
                jump < 0.01,
                "stroke jumped {jump} at t = {} s",
                w[1].state.t_s
            );
        }
    }
    // flat_steps crosses 25 and 50 rpm up and down.
    assert!(switches >= 4, "only {switches} region changes");
}

#[test]
fn anti_windup_keeps_the_ramp_exit_overshoot_below_5_percent() {
    let scn = scenario("ramp_10deg_high");
    let mut overshoot = Vec::new();
    for aw in [
        AntiWindup::BackCalculation,
        AntiWindup::Conditional,
        AntiWindup::None,
    ] {
        let mut c = config();
        c.cruise.params.anti_windup = aw;
        let s = summarize(
            &scn,
            &run_with(&scn, &c, Mode::Feedback),
            "feedback",
            "elaborated",
        );
        overshoot.push(
            s.segments[1]
                .exit_overshoot_percent
                .expect("leaves the ramp"),
        );
    }
    assert!(
        overshoot[0] < 5.0 && overshoot[1] < 5.0,
        "with anti-windup: {overshoot:?} %"
    );
    // Without it the integrator winds up during the saturated climb.
    assert!(
        overshoot[2] > 2.0 * overshoot[0].max(overshoot[1]).max(1.0),
        "without: {overshoot:?} %"
    );
    let _ = mps_to_kmh(0.0);
}

/// Steady peak-to-peak pressure of `appendix_c` with the `overlays` of config/appendix_c/.
fn appendix_c_ripple_bar(overlays: &[&str]) -> f64 {
    let root = crate::util::root();
    let files: Vec<_> = overlays
        .iter()
        .map(|o| root.join(format!("config/{o}.yaml")))
        .collect();
    let c = wl_params::MachineConfig::load_with(&root.join("config/iha_machine.yaml"), &files)
        .expect("overlays load");
    let scn = scenario("appendix_c");
    let s = summarize(
        &scn,
        &run_with(&scn, &c, Mode::Feedback),
        "feedback",
        "elaborated",
    );
    s.phases[0].steady_dp_ripple_bar
}

/// Appendix C: the efficiency path (pressure up → assumed efficiency down →
/// stroke up → flow up → pressure up) is a positive pressure feedback. With
/// the inverse model linearised on Table 2's 60 % column it oscillates
/// unfiltered at 4°, 5 km/h (measured ≈100 bar peak-to-peak at 0.9 Hz); the
/// thesis's G1/G2 filters make it steady (≈0.1 bar). 50 bar / 2 bar leave a
/// factor 2 and 20 either way; the shipped slope is steady without filters
/// with the tuned gains (with the thesis's, the speed loop itself ripples
/// the pressure by about 12 bar there: printed, not asserted).
#[test]
fn appendix_c_unfiltered_pressure_loop_oscillates_and_the_filters_remove_it() {
    let unfiltered =
        appendix_c_ripple_bar(&["appendix_c/steep_efficiency", "appendix_c/no_filters"]);
    let filtered = appendix_c_ripple_bar(&["appendix_c/steep_efficiency"]);
    let shipped_unfiltered = appendix_c_ripple_bar(&["tuned/gains", "appendix_c/no_filters"]);
    println!(
        "shipped slope, unfiltered, thesis's gains: {} bar",
        appendix_c_ripple_bar(&["appendix_c/no_filters"])
    );
    assert!(unfiltered > 50.0, "unfiltered ripple {unfiltered} bar");
    assert!(filtered < 2.0, "filtered ripple {filtered} bar");
    assert!(
        shipped_unfiltered < 2.0,
        "shipped slope, unfiltered: {shipped_unfiltered} bar"
    );
}

/// Strokes of the cruise half at a steady 3 mm/s speed error (small enough
/// that the feedback stays inside its authority for the 4 s), with the whole
/// controller tripled (`set_params`: Kp, and Ki and Kd of the parallel form)
/// after 300 ticks when `retune`.
fn strokes_around_a_gain_change(retune: bool) -> Vec<f64> {
    let c = config();
    let mut half = wl_sim::CruiseHalf::new(
        Mode::Feedback,
        &c.plant.plant,
        &c.optimizer.params,
        &c.cruise.params,
        c.cruise.period_s,
    );
    let n = 2.0 / c.cruise.params.wheel_radius_m;
    let u = wl_sim::StackInput {
        t_s: 0.0,
        setpoint: wl_sim::GuardedSetpoint { mps: 2.003 },
        motor_speed_rad_s: [n; 4],
        engine_speed_rad_s: 150.0,
        dp_pa: 1.0e7,
        pitch_rad: 0.0,
        distance_m: f64::NAN,
        stroke: 0.4,
        imu_age_s: 0.0,
        state_fresh: true,
    };
    let opt = wl_control::OptimizerOutput {
        stroke: 0.4,
        engine_speed_rad_s: 150.0,
        ..Default::default()
    };
    let mut tuned = c.cruise.params.clone();
    assert_eq!(tuned.pid_form, wl_control::PidForm::Parallel);
    for r in &mut tuned.regions {
        r.gains.kp *= 3.0;
        r.gains.ti *= 3.0;
        r.gains.td *= 3.0;
    }
    (0..400)
        .map(|k| {
            if retune && k == 300 {
                half.set_params(&tuned);
            }
            let u = wl_sim::StackInput {
                t_s: k as f64 * c.cruise.period_s,
                ..u
            };
            half.step(&u, &opt).stroke
        })
        .collect()
}

#[test]
fn a_new_gain_acts_without_a_stroke_jump() {
    let old = strokes_around_a_gain_change(false);
    let new = strokes_around_a_gain_change(true);
    // Before the change the two runs are the same run.
    assert_eq!(old[..300], new[..300]);
    // At the change the stroke moves by no more than a normal tick does...
    let jump = (new[300] - new[299]).abs();
    assert!(jump < 0.01, "stroke jump {jump}");
    // ...and the tripled controller then acts: the stroke rises faster than
    // with the old gains (1.8× over this second: the integral rate triples,
    // the shaped reference's error shrinks meanwhile).
    let rise = |s: &[f64]| s[399] - s[300];
    assert!(
        rise(&new) > 1.5 * rise(&old),
        "new gains act: rise {} vs {}",
        rise(&new),
        rise(&old)
    );
}

/// Thesis 3.4 (figs. 32-35) as it ran it: feedback only, the engine near
/// 1000 rpm at the ramp's foot, the pressure rising from the level-ground
/// value to about 250 bar in about 2 s. The rise is set by the grade
/// transition (terrain.transition_m): with a sharp joint, felt over one
/// wheelbase, it takes 0.8 s.
#[test]
fn the_thesis_ramp_entry_starts_near_1000_rpm_and_the_pressure_rises_in_about_2_s() {
    let scn = scenario("ramp_entry_thesis");
    let entry = |scn: &wl_sim::Scenario| {
        let trace = run_with(scn, &config(), Mode::Feedback);
        let s = &trace.samples;
        let i0 = s
            .iter()
            .position(|x| x.input.pitch_rad > 1e-4)
            .expect("reaches the ramp");
        let bar = |x: &wl_sim::Sample| x.state.dp_pa() / 1e5;
        let level = bar(&s[i0]);
        let t0 = s[i0].state.t_s;
        let on: Vec<f64> = s
            .iter()
            .filter(|x| x.state.t_s > t0 + 15.0 && x.state.t_s < t0 + 20.0)
            .map(bar)
            .collect();
        let ramp = on.iter().sum::<f64>() / on.len() as f64;
        let t = |f: &dyn Fn(f64) -> bool| {
            s[i0..]
                .iter()
                .find(|x| f(bar(x)))
                .map(|x| x.state.t_s)
                .expect("crosses")
        };
        let rise = t(&|p| p > 0.98 * ramp) - t(&|p| p > level + 3.0);
        let dip = s[i0..]
            .iter()
            .filter(|x| x.state.t_s < t0 + 10.0)
            .map(|x| mps_to_kmh(x.setpoint_mps - x.state.speed_mps))
            .fold(0.0, f64::max);
        let rpm = s[i0].state.engine_speed_rad_s * 30.0 / std::f64::consts::PI;
        (t0, rpm, level, ramp, rise, dip)
    };
    let (t0, rpm, level, ramp, rise, dip) = entry(&scn);
    eprintln!(
        "ramp entry at {t0:.2} s, engine {rpm:.0} rpm, Δp {level:.1} -> {ramp:.1} bar in {rise:.2} s, dip {dip:.3} km/h"
    );
    assert!((22.0..25.0).contains(&t0), "entry at {t0} s (thesis: 23 s)");
    assert!((950.0..1050.0).contains(&rpm), "engine {rpm} rpm at entry");
    assert!(
        level < 35.0 && (225.0..275.0).contains(&ramp),
        "{level} -> {ramp} bar"
    );
    assert!(
        (1.5..2.5).contains(&rise),
        "pressure rise {rise} s (thesis: about 2 s)"
    );
    let mut sharp = scn.clone();
    sharp.terrain = sharp.terrain.clone().with_transition(0.0);
    let (_, _, _, _, sharp_rise, _) = entry(&sharp);
    eprintln!("sharp joint: the pressure rises in {sharp_rise:.2} s");
    assert!(
        sharp_rise < 0.7 * rise,
        "sharp joint: rise {sharp_rise} s against {rise} s with the curve"
    );
}
