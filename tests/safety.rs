//! Safety under bad input and faults (docs/safety.md): each fault
//! is injected in the batch simulator through a scenario's `faults:`
//! section (or a machine that differs from its model), and the guard's
//! detection, reaction and recovery are checked; then a seeded soak of
//! random setpoints, terrain and faults in the batch simulator (the same
//! soak through the node set in lockstep is in tests/soak_nodes.rs, of the
//! `dds` test target).

use crate::util::lockstep::Table;
use crate::util::soak::{
    active, env_or, raised, run_logged, run_on, soak_checks, soak_scenario, stack, timing,
};
use crate::util::{config, scenario, tuned};
use wl_control::Fault;
use wl_model::units::{kmh_to_mps, rad_s_to_rpm};
use wl_params::MachineConfig;
use wl_sim::{Command, ControlStack, Driver, Mode, Observation, Sample, Scenario, Trace};

fn at(tr: &Trace, t_s: f64) -> &Sample {
    let i = tr
        .samples
        .partition_point(|s| s.state.t_s < t_s - 1e-9)
        .min(tr.samples.len() - 1);
    &tr.samples[i]
}

fn between(tr: &Trace, from_s: f64, to_s: f64) -> impl DoubleEndedIterator<Item = &Sample> {
    tr.samples
        .iter()
        .filter(move |s| s.state.t_s >= from_s && s.state.t_s < to_s)
}

fn flat(name: &str, duration_s: f64, kmh: f64, faults: &str) -> Scenario {
    let text = format!(
        "name: {name}\nduration_s: {duration_s}\nsetpoint:\n  - {{t_s: 0, speed_kmh: {kmh}}}\nfaults:\n{faults}"
    );
    Scenario::parse(&text, &format!("{name}.yaml")).expect("test scenario parses")
}

fn max_rpm(tr: &Trace) -> f64 {
    tr.samples
        .iter()
        .map(|s| rad_s_to_rpm(s.state.engine_speed_rad_s))
        .fold(0.0, f64::max)
}

#[test]
fn safety_invalid_setpoints_are_rejected_and_the_last_valid_one_stands() {
    let c = config();
    let faults = "  - {kind: setpoint_invalid, from_s: 10, to_s: 10.3, value_kmh: .nan}\n  - {kind: setpoint_invalid, from_s: 11, to_s: 11.3, value_kmh: .inf}\n  - {kind: setpoint_invalid, from_s: 12, to_s: 12.3, value_kmh: -.inf}\n  - {kind: setpoint_invalid, from_s: 13, to_s: 13.3, value_kmh: 40}\n  - {kind: setpoint_invalid, from_s: 14, to_s: 14.3, value_kmh: -30}\n";
    let (bad, log) = run_logged(&flat("bad_sp", 20.0, 9.0, faults), &c, Mode::FeedbackFf);
    let (good, _) = run_logged(&flat("good_sp", 20.0, 9.0, "  []\n"), &c, Mode::FeedbackFf);
    // The machine does exactly what it did without them.
    for (b, g) in bad.samples.iter().zip(&good.samples) {
        assert_eq!(b.command.stroke, g.command.stroke, "at {}", b.state.t_s);
        assert_eq!(b.command.engine_speed_rad_s, g.command.engine_speed_rad_s);
    }
    // Each window was reported while it lasted, and only then.
    for from in [10.0, 11.0, 12.0, 13.0, 14.0] {
        assert!(
            active(&log, Fault::SetpointRejected, from + 0.1),
            "at {from}"
        );
        assert!(
            !active(&log, Fault::SetpointRejected, from + 0.5),
            "after {from}"
        );
    }
    assert_eq!(raised(&log, Fault::SetpointRejected).len(), 5);
    assert!(
        !log.iter().any(|(_, f)| f.has(Fault::Deadman)),
        "0.3 s < deadman"
    );
}

#[test]
fn safety_setpoint_loss_trips_the_deadman_and_only_a_fresh_setpoint_recovers() {
    let c = config();
    let g = &c.cruise.params.guard;
    // Lost for 8 s, then 2 s of NaN setpoints: no valid one until t = 30.
    let faults = "  - {kind: setpoint_loss, from_s: 20, to_s: 28}\n  - {kind: setpoint_invalid, from_s: 28, to_s: 30}\n";
    let (tr, log) = run_logged(&flat("deadman", 60.0, 9.0, faults), &c, Mode::FeedbackFf);
    let tripped = raised(&log, Fault::Deadman);
    assert_eq!(tripped.len(), 1, "{tripped:?}");
    let t_trip = tripped[0];
    // The last valid setpoint came at the tick before 20 s.
    let due = 20.0 - c.cruise.period_s + g.deadman_timeout_s;
    assert!(
        t_trip > due && t_trip <= due + c.cruise.period_s + 1e-9,
        "tripped at {t_trip}"
    );
    assert!(
        active(&log, Fault::Deadman, 29.99),
        "a NaN setpoint does not recover"
    );
    assert!(
        !active(&log, Fault::Deadman, 30.0),
        "the fresh setpoint at 30 s does"
    );
    // Ramp to standstill: the reference falls, never faster than its limit.
    let a_max = c.cruise.params.reference_max_accel_mps2;
    let refs: Vec<(f64, f64)> = between(&tr, t_trip, 30.0)
        .map(|s| (s.state.t_s, s.command.terms.reference_mps))
        .collect();
    for w in refs.windows(2) {
        let slope = (w[1].1 - w[0].1) / (w[1].0 - w[0].0);
        assert!(
            slope <= 1e-9 && slope >= -a_max - 1e-6,
            "{slope} at {}",
            w[1].0
        );
    }
    assert!(
        at(&tr, 20.4).command.terms.reference_mps > 2.49,
        "held before the timeout"
    );
    assert!(
        at(&tr, 29.9).state.speed_mps < 0.1,
        "standstill: {}",
        at(&tr, 29.9).state.speed_mps
    );
    // Recovered: back at 9 km/h.
    let v = at(&tr, 59.0).state.speed_mps;
    assert!((v - kmh_to_mps(9.0)).abs() < 0.02 * kmh_to_mps(9.0), "{v}");
}

#[test]
fn safety_stale_imu_fades_the_feed_forward_out_and_back_in() {
    let c = config();
    let g = &c.cruise.params.guard;
    let mut scn = scenario("ramp_10deg");
    let text = "  - {kind: imu_dropout, from_s: 30, to_s: 35}\n";
    scn.faults = flat("imu", 60.0, 13.0, text).faults;
    let (tr, log) = run_logged(&scn, &c, Mode::FeedbackFf);
    let ff = |t: f64| at(&tr, t).command.terms.ff;
    let full = ff(29.9);
    assert!(full > 0.05, "feed-forward on the ramp: {full}");
    assert!(active(&log, Fault::ImuStale, 30.0 + g.imu_timeout_s + 0.02));
    assert!(!active(&log, Fault::ImuStale, 35.02));
    // Half-way through the fade, about half the feed-forward; then none.
    let half = ff(30.0 + g.imu_timeout_s + 0.5 * g.ff_fade_time_s);
    assert!((half / full - 0.5).abs() < 0.1, "{half} of {full}");
    assert_eq!(ff(30.0 + g.imu_timeout_s + g.ff_fade_time_s + 0.05), 0.0);
    // Faded, never stepped (at most one fade increment of the term a tick).
    let max_step = between(&tr, 29.0, 38.0)
        .zip(between(&tr, 29.0, 38.0).skip(1))
        .map(|(a, b)| (b.command.terms.ff - a.command.terms.ff).abs())
        .fold(0.0, f64::max);
    assert!(
        max_step < 2.0 * full * c.cruise.period_s / g.ff_fade_time_s,
        "{max_step}"
    );
    // Back in after the IMU returns, feedback carried on meanwhile.
    assert!(
        (ff(35.0 + g.ff_fade_time_s + 0.2) / ff(35.0 + g.ff_fade_time_s + 0.2).max(full) - 1.0)
            .abs()
            < 0.2
    );
    let v = at(&tr, 34.9).state.speed_mps;
    assert!(
        (v - kmh_to_mps(13.0)).abs() < kmh_to_mps(1.5),
        "{v} m/s on the ramp blind"
    );
}

/// The largest stroke-command step between two ticks in `[from_s, to_s]`,
/// and when.
fn largest_stroke_step(tr: &Trace, from_s: f64, to_s: f64) -> (f64, f64) {
    let ss: Vec<&Sample> = between(tr, from_s, to_s).collect();
    ss.windows(2)
        .map(|w| {
            (
                (w[1].command.stroke - w[0].command.stroke).abs(),
                w[1].state.t_s,
            )
        })
        .fold((0.0, f64::NAN), |a, b| if b.0 > a.0 { b } else { a })
}

/// Run with the tuned gains (config/tuned/gains.yaml): the 0.02 bound is
/// the swash plate's own rate (2/s). The safe stop eases out
/// (`guard.safe_stroke_ease_s`), so the machine comes to rest without
/// rolling back (the plain ramp ended at full braking pressure and the oil
/// spring sent it back at 1.25 km/h), and while the resume's rate limit
/// holds the stroke the controller tracks it (it wound up against it and
/// fell 0.056 in a tick at the limit's release). With the thesis's gains
/// the largest step, printed, is 0.0225 (their Kd on the restarted
/// reference's jerk; docs/control.md "Tuned gains").
#[test]
fn safety_lost_state_holds_a_safe_stroke_and_resumes_without_a_jump() {
    let scn = flat(
        "state",
        60.0,
        15.0,
        "  - {kind: state_loss, from_s: 30, to_s: 34}\n",
    );
    let (thesis, _) = run_logged(&scn, &config(), Mode::FeedbackFf);
    let (ds, t) = largest_stroke_step(&thesis, 29.0, 40.0);
    println!("thesis's gains: largest stroke step {ds:.4} at {t:.2} s");
    let c = tuned();
    let g = &c.cruise.params.guard;
    let (tr, log) = run_logged(&scn, &c, Mode::FeedbackFf);
    let (ds, t) = largest_stroke_step(&tr, 29.0, 40.0);
    println!("tuned gains: largest stroke step {ds:.4} at {t:.2} s");
    // The safe stop comes to rest without rolling back (it rolled back at
    // 1.25 km/h when the ramp ended at full braking pressure).
    let back = between(&tr, 30.0, 34.0)
        .map(|s| s.state.speed_mps)
        .fold(f64::INFINITY, f64::min);
    assert!(back > -kmh_to_mps(0.05), "rolled back at {back} m/s");
    let lost = raised(&log, Fault::StateLost);
    assert_eq!(lost.len(), 1);
    assert!(
        (lost[0] - (30.0 + g.state_timeout_s)).abs() < 0.011,
        "{lost:?}"
    );
    assert!(!active(&log, Fault::StateLost, 34.0));
    // (A sample carries the command of the tick before it.)
    let before = at(&tr, 30.0).command.stroke;
    // Held while within the timeout, then ramped toward the safe stroke.
    let at_timeout = at(&tr, 30.0 + g.state_timeout_s).command.stroke;
    assert!((at_timeout - before).abs() < 1e-12);
    let end = at(&tr, 33.99).command.stroke;
    let expect = wl_control::guard::safe_stop_stroke(g, before, 4.0 - g.state_timeout_s);
    assert!((end - expect).abs() < 0.01, "{end} vs {expect}");
    // No jump anywhere: the stroke command moves at most a few per cent a
    // tick, the engine-speed command around the loss at most at the
    // engine's own rate.
    let step = c.plant.plant.engine.rate_limit_rad_s2 * c.cruise.period_s;
    let ss: Vec<&Sample> = between(&tr, 29.0, 40.0).collect();
    for w in ss.windows(2) {
        let ds = (w[1].command.stroke - w[0].command.stroke).abs();
        let dn = (w[1].command.engine_speed_rad_s - w[0].command.engine_speed_rad_s).abs();
        assert!(ds < 0.02, "stroke step {ds} at {}", w[1].state.t_s);
        // Where the optimiser itself moves the command it may move faster.
        let limit = if w[1].state.t_s < 34.5 {
            step + 1e-9
        } else {
            5.0
        };
        assert!(
            dn <= limit,
            "engine command step {dn} rad/s at {}",
            w[1].state.t_s
        );
    }
    assert!(
        max_rpm(&tr) < rad_s_to_rpm(g.overspeed_hold_rad_s),
        "{}",
        max_rpm(&tr)
    );
    let v = at(&tr, 59.0).state.speed_mps;
    assert!(
        (v - kmh_to_mps(15.0)).abs() < 0.02 * kmh_to_mps(15.0),
        "recovered: {v}"
    );
}

/// A node that gets no state for a period ticks without one
/// (`CruiseHalf::step_without_state`, the cruise_controller's watchdog):
/// exactly what the batch simulator's `state_loss` does with the last
/// state replayed stale, so both hold, then ramp to the safe stroke.
#[test]
fn safety_a_period_without_state_is_the_batch_state_loss() {
    let c = config();
    let g = &c.cruise.params.guard;
    let p = c.cruise.period_s;
    let new = || {
        wl_sim::CruiseHalf::new(
            Mode::FeedbackFf,
            &c.plant.plant,
            &c.optimizer.params,
            &c.cruise.params,
            p,
        )
    };
    assert!(new().step_without_state(0.0).is_none(), "nothing to hold");
    let mut u = wl_sim::StackInput {
        t_s: 0.0,
        setpoint: wl_sim::GuardedSetpoint { mps: 2.5 },
        motor_speed_rad_s: [2.5 / c.cruise.params.wheel_radius_m; 4],
        engine_speed_rad_s: 120.0,
        dp_pa: 80e5,
        pitch_rad: 0.0,
        distance_m: f64::NAN,
        stroke: 0.45,
        imu_age_s: 0.0,
        state_fresh: true,
    };
    let opt = wl_control::OptimizerOutput {
        stroke: 0.4,
        engine_speed_rad_s: 125.0,
        ..Default::default()
    };
    let (mut node, mut batch) = (new(), new());
    for k in 0..100 {
        u.t_s = k as f64 * p;
        assert_eq!(node.step(&u, &opt), batch.step(&u, &opt));
    }
    let (t0, s0) = (u.t_s, node.step_without_state(u.t_s + p).map(|c| c.stroke));
    let s0 = s0.expect("a command");
    let mut stale = u;
    let _ = batch.step(
        &{
            stale.t_s = t0 + p;
            stale.state_fresh = false;
            stale
        },
        &opt,
    );
    let mut last = s0;
    for k in 2..300 {
        let t = t0 + k as f64 * p;
        let a = node.step_without_state(t).expect("a command");
        stale.t_s = t;
        assert_eq!(a, batch.step(&stale, &opt), "at {t}");
        assert_eq!(node.faults(), batch.faults());
        let lost = t - t0 > g.state_timeout_s;
        assert_eq!(node.faults().has(Fault::StateLost), lost, "at {t}");
        if lost {
            let step = wl_control::guard::safe_stop_step(g, last - g.safe_stroke, p);
            let want = last - step;
            assert!(
                (a.stroke - want).abs() < 1e-12,
                "{} vs {want} at {t}",
                a.stroke
            );
        } else {
            assert_eq!(a.stroke, s0, "held at {t}");
        }
        last = a.stroke;
    }
}

/// Restarts the whole control stack (both nodes) at `at_s`.
struct Restarting {
    c: MachineConfig,
    s: ControlStack,
    at_s: f64,
    done: bool,
}

impl Driver for Restarting {
    fn command(&mut self, obs: &Observation) -> Command {
        if !self.done && obs.t_s >= self.at_s {
            self.s = stack(&self.c, Mode::FeedbackFf);
            self.done = true;
        }
        self.s.command(obs)
    }
}

#[test]
fn safety_a_restarted_controller_starts_bumpless_from_the_measured_state() {
    let c = config();
    for (name, t) in [("ramp_10deg", 35.0), ("flat_steps", 70.0)] {
        let scn = scenario(name);
        let mut d = Restarting {
            c: c.clone(),
            s: stack(&c, Mode::FeedbackFf),
            at_s: t,
            done: false,
        };
        let tr = wl_sim::run(&scn, &c.plant.plant, timing(&c), &mut d, &mut |_| {});
        let (before, after) = (at(&tr, t - 0.01), at(&tr, t + 0.001));
        let ds = (after.command.stroke - before.command.stroke).abs();
        let dn = rad_s_to_rpm(
            (after.command.engine_speed_rad_s - before.command.engine_speed_rad_s).abs(),
        );
        assert!(ds < 0.02, "{name}: stroke jumps by {ds} at the restart");
        // The new optimiser starts at the measured engine speed, below the
        // old command by the governor's droop at most.
        let e = &c.plant.plant.engine;
        let droop = rad_s_to_rpm(e.droop * e.speed_max_rad_s);
        assert!(
            dn < droop,
            "{name}: engine command jumps by {dn} rpm (droop {droop})"
        );
        let ss: Vec<&Sample> = between(&tr, t, t + 5.0).collect();
        for w in ss.windows(2) {
            let ds = (w[1].command.stroke - w[0].command.stroke).abs();
            assert!(ds < 0.02, "{name}: stroke step {ds} at {}", w[1].state.t_s);
        }
    }
}

#[test]
fn safety_engine_droop_backs_the_stroke_off_before_a_stall() {
    let c = config();
    // The machine's engine gives half its torque (a clogged filter); the
    // optimiser still believes the full curve.
    let mut weak = c.plant.plant.clone();
    let e = &weak.engine.torque_curve_nm;
    weak.engine.torque_curve_nm =
        wl_model::map::Curve::new(e.x().to_vec(), e.y().iter().map(|y| 0.5 * y).collect())
            .expect("curve");
    let scn = scenario("ramp_10deg");
    let (tr, log) = run_on(&scn, &c, &weak, Mode::FeedbackFf);
    let stall = rad_s_to_rpm(c.plant.plant.engine.stall_speed_rad_s);
    assert!(
        !tr.samples.iter().any(|s| s.state.engine_stalled),
        "stalled"
    );
    let min = tr
        .samples
        .iter()
        .map(|s| rad_s_to_rpm(s.state.engine_speed_rad_s))
        .fold(f64::INFINITY, f64::min);
    assert!(min > stall + 200.0, "lowest {min} rpm, stall at {stall}");
    assert!(
        !raised(&log, Fault::EngineDroop).is_empty(),
        "droop reported"
    );
    // Without the back-off the same engine stalls.
    let mut off = c.clone();
    off.cruise.params.guard.droop_fraction = f64::INFINITY;
    let (tr, _) = run_on(&scn, &off, &weak, Mode::FeedbackFf);
    assert!(
        tr.samples.iter().any(|s| s.state.engine_stalled),
        "the test must stall unguarded"
    );
}

#[test]
fn safety_relief_open_too_long_is_reported() {
    let c = config();
    let g = &c.cruise.params.guard;
    let text = "name: wall\nduration_s: 30\nterrain:\n  segments:\n    - {length_m: 20, slope_deg: 0}\n    - {length_m: 200, slope_deg: 20}\nsetpoint:\n  - {t_s: 0, speed_kmh: 15}\n";
    let (tr, log) = run_logged(
        &Scenario::parse(text, "wall.yaml").expect("parses"),
        &c,
        Mode::FeedbackFf,
    );
    let t = *raised(&log, Fault::ReliefOpen).first().expect("reported");
    let near = g.relief_pressure_pa - g.relief_margin_pa;
    let since = between(&tr, 0.0, t)
        .rev()
        .take_while(|s| s.out.dp_pa.abs() >= near)
        .count() as f64
        * c.cruise.period_s;
    assert!(
        since >= g.relief_warn_s - 0.02,
        "reported {since} s after it opened"
    );
    // The thesis ramp only touches the relief briefly: no report.
    let (_, log) = run_logged(&scenario("ramp_10deg"), &c, Mode::FeedbackFf);
    assert!(raised(&log, Fault::ReliefOpen).is_empty());
}

#[test]
fn safety_overspeed_guard_keeps_the_engine_below_its_hold_speed() {
    // An engine without motoring drag (only the auxiliaries' 20 N·m): the
    // shipped one's drag holds flat_steps' 20 -> 9 km/h step
    // unguarded (2204 rpm), so the guard is tested where engine braking is weak.
    let mut c = config();
    c.plant.plant.engine.motoring_torque_nm =
        wl_model::map::Curve::new(vec![0.0, 1000.0], vec![0.0, 0.0]).expect("a curve");
    let g = &c.cruise.params.guard;
    let scn = scenario("flat_steps");
    let (tr, log) = run_logged(&scn, &c, Mode::FeedbackFf);
    let hold = rad_s_to_rpm(g.overspeed_hold_rad_s);
    assert!(max_rpm(&tr) < hold, "{} rpm", max_rpm(&tr));
    assert!(!raised(&log, Fault::Overspeed).is_empty(), "reported");
    let mut off = c.clone();
    off.cruise.params.guard.overspeed_start_rad_s = f64::INFINITY;
    off.cruise.params.guard.overspeed_hold_rad_s = f64::INFINITY;
    let (tr, _) = run_logged(&scn, &off, Mode::FeedbackFf);
    assert!(
        max_rpm(&tr) > hold + 100.0,
        "unguarded: {} rpm",
        max_rpm(&tr)
    );
}

#[test]
fn safety_shipped_scenarios_raise_no_false_alarm() {
    // With the thesis's gains (the default) and the tuned ones.
    for (name, c) in [("thesis", config()), ("tuned", tuned())] {
        no_false_alarm(name, &c);
    }
}

fn no_false_alarm(gains: &str, c: &MachineConfig) {
    for name in [
        "ramp_10deg",
        "ramp_10deg_high",
        "ramp_10deg_low",
        "ramp_10deg_mid",
        "traction_loss",
        "turn",
        "flat_steps",
        "ramp_entry_thesis",
    ] {
        let scn = scenario(name);
        let (_, log) = run_logged(&scn, c, scn.mode);
        for (t, f) in &log {
            // flat_steps' 20 -> 9 km/h step brakes on the engine: the guard acts there.
            let allowed = name == "flat_steps" && f.iter().all(|x| x == Fault::Overspeed);
            assert!(
                f.is_empty() || allowed,
                "{gains}, {name}: {:?} at {t}",
                f.iter().collect::<Vec<_>>()
            );
        }
    }
}

#[test]
fn safety_soak_random_setpoints_terrain_and_faults() {
    // CI runs 10 simulated minutes; WL_SOAK_S=3600 runs the full hour.
    let duration_s: f64 = env_or("WL_SOAK_S", 600.0);
    let (seed, _, scn) = soak_scenario(duration_s);
    let c = config();
    let wall = std::time::Instant::now();
    let (tr, log) = run_logged(&scn, &c, scn.mode);
    let wall_s = wall.elapsed().as_secs_f64();
    let table = Table::from_trace(&tr);
    drop(tr);
    let report = soak_checks(&scn, &table, &c.cruise.params.guard, c.cruise.period_s);
    // The trace's faults_reported is the stack's own fault log, tick for tick.
    assert_eq!(report.log.len(), log.len(), "fault changes");
    for (a, b) in report.log.iter().zip(&log) {
        assert!((a.0 - b.0).abs() < 1e-9 && a.1 == b.1, "{a:?} vs {b:?}");
    }
    eprintln!(
        "soak seed {seed}: {duration_s} s simulated in {wall_s:.1} s wall; {}",
        report.line(&scn)
    );
    assert!(
        report.counts.len() == 4,
        "every kind injected: {:?}",
        report.counts
    );
}
