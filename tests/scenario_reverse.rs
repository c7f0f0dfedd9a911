//! Both directions: negative setpoints drive backwards through the same
//! optimiser, gain regions, feed-forward and guards (docs/control.md,
//! "Both directions"); elaborated model, shipped parameters.

use crate::util::{config, run_with, scenario};
use wl_model::units::mps_to_kmh;
use wl_sim::{Mode, Scenario, Trace};

fn parse(text: &str) -> Scenario {
    Scenario::parse(text, "inline").expect("scenario parses")
}

/// `flat_steps` with every setpoint negated: the machine backs through the
/// same steps.
fn flat_steps_backwards() -> Scenario {
    let path = crate::util::root().join("config/scenarios/flat_steps.yaml");
    let text = std::fs::read_to_string(path).expect("readable");
    parse(&text.replace("speed_kmh: ", "speed_kmh: -"))
}

#[test]
fn reverse_on_level_ground_is_the_mirror_image_of_forward() {
    let c = config();
    let fwd = run_with(&scenario("flat_steps"), &c, Mode::FeedbackFf);
    let rev = run_with(&flat_steps_backwards(), &c, Mode::FeedbackFf);
    assert_eq!(fwd.samples.len(), rev.samples.len());
    let (mut dv, mut de, mut dp) = (0.0f64, 0.0f64, 0.0f64);
    for (f, r) in fwd.samples.iter().zip(&rev.samples) {
        dv = dv.max((f.state.speed_mps + r.state.speed_mps).abs());
        de = de.max((f.state.engine_speed_rad_s - r.state.engine_speed_rad_s).abs());
        dp = dp.max((f.out.dp_pa + r.out.dp_pa).abs());
    }
    // Speed, pressure and stroke change sign, the engine does not: the
    // optimiser, the gain regions (on |motor speed|), the PID and the
    // shaper all mirror. (Only the first steps differ, where both lines
    // start at charge pressure and the valves' tie-break picks line A.)
    assert!(
        mps_to_kmh(dv) < 0.01,
        "speed differs by {} km/h",
        mps_to_kmh(dv)
    );
    assert!(de < 0.1, "engine differs by {de} rad/s");
    assert!(dp < 1e5, "pressure differs by {} bar", dp / 1e5);
    let last = rev.samples.last().expect("samples");
    assert!(
        last.state.x_m < -150.0,
        "odometry went backwards: {}",
        last.state.x_m
    );
    assert!(last.state.wheel_speed_rad_s.iter().all(|w| *w < 0.0));
}

/// Largest change of the stroke command between two control ticks.
fn largest_stroke_step(t: &Trace) -> (f64, f64) {
    let mut worst = (0.0, 0.0);
    for w in t.samples.windows(2) {
        let d = (w[1].command.stroke - w[0].command.stroke).abs();
        if d > worst.0 {
            worst = (d, w[1].state.t_s);
        }
    }
    worst
}

const SHUTTLE: &str = "name: shuttle\nduration_s: 40\nmode: feedback_ff\nsetpoint:\n  - {t_s: 0, speed_kmh: 9}\n  - {t_s: 15, speed_kmh: -9}\n";

#[test]
fn a_shuttle_passes_through_standstill_under_the_shaper_limits_without_a_stroke_jump() {
    // The tuned gains: with the thesis's (the default) the derivative on the
    // km/h error swings the feedback across its whole ±0.2 authority within
    // a few ticks when the wheels' deceleration kinks (0.23 a tick here,
    // 0.13 in a plain forward stop from 9 km/h), direction change or not.
    let c = crate::util::tuned();
    let cp = &c.cruise.params;
    let t = run_with(&parse(SHUTTLE), &c, Mode::FeedbackFf);
    // No jump: the largest change a tick (0.055) is the derivative's answer
    // to the motors' breakaway friction (Table 3, first column) reversing
    // as the wheels pass zero, which the swash plate's rate limit (0.02 a
    // tick) smooths. A controller that flipped its integrator or its
    // stroke limits with the direction would step by twice its integral
    // (here at the 0.2 authority) or more.
    let (jump, at) = largest_stroke_step(&t);
    assert!(
        jump < 0.5 * cp.feedback_authority,
        "stroke step {jump} at {at} s"
    );
    // Decelerate, stop, reverse: the speed changes sign once, no chatter at
    // standstill (the stroke may brake through zero before it: both ways
    // are open once the setpoint points backwards).
    let speed_sign_changes = t
        .samples
        .windows(2)
        .filter(|w| w[0].state.speed_mps * w[1].state.speed_mps < 0.0)
        .count();
    assert_eq!(speed_sign_changes, 1, "speed");
    // The reference decelerates, passes zero once and accelerates backwards,
    // within the acceleration and jerk limits.
    let refs: Vec<(f64, f64)> = t
        .samples
        .iter()
        .map(|s| (s.state.t_s, s.command.terms.reference_mps))
        .collect();
    let crossings = refs
        .windows(2)
        .filter(|w| w[0].1 > 0.0 && w[1].1 <= 0.0)
        .count();
    assert_eq!(crossings, 1, "the reference crosses zero once");
    let period = c.cruise.period_s;
    for w in refs.windows(3) {
        let a0 = (w[1].1 - w[0].1) / period;
        let a1 = (w[2].1 - w[1].1) / period;
        assert!(
            a1.abs() <= cp.reference_max_accel_mps2 + 1e-9,
            "accel {a1} at {}",
            w[2].0
        );
        assert!(
            (a1 - a0).abs() <= cp.reference_max_jerk_mps3 * period + 1e-9,
            "jerk at {}",
            w[2].0
        );
    }
    // The machine follows: settled backwards at 9 km/h in the last 5 s.
    let tail: Vec<f64> = t
        .samples
        .iter()
        .filter(|s| s.state.t_s > 35.0)
        .map(|s| mps_to_kmh(s.state.speed_mps))
        .collect();
    let worst = tail.iter().map(|v| (v + 9.0).abs()).fold(0.0, f64::max);
    assert!(worst < 0.1, "backwards at 9 km/h within {worst} km/h");
    let top_rpm = t
        .samples
        .iter()
        .map(|s| s.state.engine_speed_rad_s * 30.0 / std::f64::consts::PI)
        .fold(0.0, f64::max);
    assert!(top_rpm < 2250.0, "engine at {top_rpm} rpm");
}

/// Down a 4° grade forwards, stop on the level, then back up it.
const BACK_UP: &str = "name: back_up\nduration_s: 90\nmode: feedback_ff\nterrain:\n  segments:\n    - {name: start, length_m: 20, slope_deg: 0}\n    - {name: grade, length_m: 30, slope_deg: -4}\n    - {name: bottom, length_m: 60, slope_deg: 0}\nsetpoint:\n  - {t_s: 0, speed_kmh: 5}\n  - {t_s: 45, speed_kmh: -5}\n";

/// Up the same grade forwards.
const DRIVE_UP: &str = "name: drive_up\nduration_s: 45\nmode: feedback_ff\nterrain:\n  segments:\n    - {name: start, length_m: 30, slope_deg: 0}\n    - {name: grade, length_m: 30, slope_deg: 4}\n    - {name: top, length_m: 60, slope_deg: 0}\nsetpoint:\n  - {t_s: 0, speed_kmh: 5}\n";

/// Mean (ff, i, Δp, engine speed) over the samples at path positions `span`
/// after `t_from`.
fn on_grade(t: &Trace, span: std::ops::Range<f64>, t_from: f64) -> [f64; 4] {
    let rows: Vec<[f64; 4]> = t
        .samples
        .iter()
        .filter(|s| span.contains(&s.state.distance_m) && s.state.t_s > t_from)
        .map(|s| {
            [
                s.command.terms.ff,
                s.command.terms.i,
                s.out.dp_pa,
                s.state.engine_speed_rad_s,
            ]
        })
        .collect();
    assert!(rows.len() > 100, "{} samples on the grade", rows.len());
    let mut m = [0.0; 4];
    for r in &rows {
        for k in 0..4 {
            m[k] += r[k] / rows.len() as f64;
        }
    }
    m
}

#[test]
fn backing_up_a_grade_is_the_mirror_image_of_driving_up_it() {
    let c = config();
    for mode in [Mode::FeedbackFf, Mode::Predictive] {
        let back = run_with(&parse(BACK_UP), &c, mode);
        let up = run_with(&parse(DRIVE_UP), &c, mode);
        // It did back up the whole grade.
        let end = back.samples.last().expect("samples").state.distance_m;
        assert!(end < 15.0, "backed to {end} m");
        // The last 10 m of each climb, settled: the grade forwards is −4°
        // under the machine, +4° for the reversing machine, so the
        // feed-forward, the integrator and the pressure change sign, the
        // engine does not.
        let b = on_grade(&back, 20.0..30.0, 45.0);
        let u = on_grade(&up, 50.0..60.0, 0.0);
        assert!(b[0] < -0.05, "{mode:?}: feed-forward backing up {}", b[0]);
        assert!(
            (b[0] + u[0]).abs() < 2e-3,
            "{mode:?}: ff {} vs {}",
            b[0],
            u[0]
        );
        assert!(
            (b[1] + u[1]).abs() < 5e-3,
            "{mode:?}: integral {} vs {}",
            b[1],
            u[1]
        );
        assert!(
            (b[2] + u[2]).abs() < 2e5,
            "{mode:?}: Δp {} vs {}",
            b[2],
            u[2]
        );
        assert!(
            (b[3] - u[3]).abs() < 0.5,
            "{mode:?}: engine {} vs {}",
            b[3],
            u[3]
        );
    }
}

#[test]
fn backwards_the_controller_and_the_optimiser_command_the_mirrored_stroke() {
    let c = config();
    let (p, o) = (&c.cruise.params, &c.optimizer.params);
    let inv = wl_control::SteadyInverse::new(&c.plant.plant);
    let facts = wl_control::MachineFacts::from_plant(&c.plant.plant);
    let run = |dir: f64| {
        let mut x = wl_control::CruiseState::bumpless(p, 2.0 * dir, 0.5 * dir, 0.5 * dir);
        let mut os = wl_control::OptimizerState::settled(o, 150e5 * dir);
        let mut out = Vec::new();
        for k in 0..300 {
            let (n, oo) =
                wl_control::optimizer::step(o, &facts, &os, 2.5 * dir, 150e5 * dir, 150.0);
            os = n;
            let u = wl_control::CruiseInput {
                setpoint_mps: 2.5 * dir,
                motor_speed_rad_s: (2.0 + 0.001 * k as f64) * dir / 0.65,
                // Uphill in the direction of travel.
                pitch_rad: 0.1 * dir,
                engine_speed_rad_s: 150.0,
                open_loop_stroke: oo.stroke,
                feedback: true,
                feed_forward: true,
                feed_forward_stroke: None,
                ff_weight: 1.0,
            };
            let (n, co) = wl_control::cruise::step(p, &inv, &x, &u, 0.01);
            x = n;
            out.push((oo.stroke, oo.engine_speed_rad_s, co.ff, co.stroke));
        }
        out
    };
    let (f, b) = (run(1.0), run(-1.0));
    for (f, b) in f.iter().zip(&b) {
        assert_eq!((f.0, f.1, f.2, f.3), (-b.0, b.1, -b.2, -b.3));
    }
    // An uphill in the direction of travel adds stroke that way.
    assert!(
        f.iter().all(|x| x.2 > 0.0),
        "feed-forward forwards {:?}",
        f[0]
    );
}

#[test]
fn backing_with_a_yaw_rate_turns_the_machine_the_way_asked() {
    let c = config();
    let mut w = wl_sim::World::new(Scenario::flat("w", 20.0), c.plant.plant.clone(), 1e-3)
        .with_max_articulation(c.plant.max_articulation_rad);
    w.set_command(
        wl_sim::Command {
            engine_speed_rad_s: 150.0,
            stroke: -0.5,
            service_brake_nm: 0.0,
            terms: wl_sim::ControlTerms::default(),
        },
        0.0,
    );
    // REP 103: angular.z > 0 turns counter-clockwise, in reverse too.
    w.set_operator(0.0, 0.1);
    w.advance_to(10.0);
    let x = w.state();
    assert!(x.speed_mps < -1.0, "{}", x.speed_mps);
    assert!(x.yaw_rad > 0.3, "{}", x.yaw_rad);
    assert!(x.x_m < -5.0, "{}", x.x_m);
    assert!(
        w.input().articulation_rad < 0.0,
        "the frame bends the other way"
    );
}
