//! Safety under bad input and faults (issue 7, docs/safety.md): each fault
//! is injected in the batch simulator through a scenario's `faults:`
//! section (or a machine that differs from its model), and the guard's
//! detection, reaction and recovery are checked; then a seeded soak of
//! random setpoints, terrain and faults, in the batch simulator and through
//! the node set in lockstep.

use crate::util::lockstep::{differences, launch_lockstep, wheel_loader_bin, Table};
use crate::util::{config, scenario};
use wl_control::{Fault, Faults, GuardParams};
use wl_model::units::{kmh_to_mps, rad_s_to_rpm};
use wl_model::PlantParams;
use wl_params::MachineConfig;
use wl_sim::{
    Command, ControlStack, Driver, FaultKind, Injected, Mode, Observation, Sample, Scenario,
    Timing, Trace,
};

/// Runs `scn` through the control stack in `mode`, with its fault log.
fn run_logged(scn: &Scenario, c: &MachineConfig, mode: Mode) -> (Trace, Vec<(f64, Faults)>) {
    run_on(scn, c, &c.plant.plant, mode)
}

fn timing(c: &MachineConfig) -> Timing {
    Timing {
        step_s: c.plant.step_s,
        control_period_s: c.cruise.period_s,
    }
}

fn stack(c: &MachineConfig, mode: Mode) -> ControlStack {
    ControlStack::new(
        mode,
        &c.plant.plant,
        &c.optimizer.params,
        &c.cruise.params,
        c.cruise.period_s,
    )
}

/// Like [`run_logged`] with the world on `machine` while the controller
/// still believes `c`'s machine (a machine that differs from its model).
fn run_on(
    scn: &Scenario,
    c: &MachineConfig,
    machine: &PlantParams,
    mode: Mode,
) -> (Trace, Vec<(f64, Faults)>) {
    let mut s = stack(c, mode);
    let trace = wl_sim::run(scn, machine, timing(c), &mut s, &mut |_| {});
    (trace, s.fault_log().to_vec())
}

/// Is `f` active at `t_s` according to the log?
fn active(log: &[(f64, Faults)], f: Fault, t_s: f64) -> bool {
    log.iter()
        .rev()
        .find(|(t, _)| *t <= t_s + 1e-9)
        .is_some_and(|(_, fs)| fs.has(f))
}

/// Times at which `f` was raised (inactive → active).
fn raised(log: &[(f64, Faults)], f: Fault) -> Vec<f64> {
    let mut prev = false;
    let mut out = Vec::new();
    for (t, fs) in log {
        if fs.has(f) && !prev {
            out.push(*t);
        }
        prev = fs.has(f);
    }
    out
}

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
    let faults = "  - {kind: setpoint_invalid, from_s: 10, to_s: 10.3, value_kmh: .nan}\n  - {kind: setpoint_invalid, from_s: 11, to_s: 11.3, value_kmh: .inf}\n  - {kind: setpoint_invalid, from_s: 12, to_s: 12.3, value_kmh: -.inf}\n  - {kind: setpoint_invalid, from_s: 13, to_s: 13.3, value_kmh: 40}\n  - {kind: setpoint_invalid, from_s: 14, to_s: 14.3, value_kmh: -5}\n";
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

#[test]
fn safety_lost_state_holds_a_safe_stroke_and_resumes_without_a_jump() {
    let c = config();
    let g = &c.cruise.params.guard;
    let (tr, log) = run_logged(
        &flat(
            "state",
            60.0,
            15.0,
            "  - {kind: state_loss, from_s: 30, to_s: 34}\n",
        ),
        &c,
        Mode::FeedbackFf,
    );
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
    let expect = (before - g.safe_stroke_rate_per_s * (4.0 - g.state_timeout_s)).max(g.safe_stroke);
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
        setpoint_mps: 2.5,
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
            let step = g.safe_stroke_rate_per_s * p;
            let want = (last - step).max(g.safe_stroke);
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
    let c = config();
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
    let c = config();
    for name in [
        "ramp_10deg",
        "ramp_10deg_high",
        "ramp_10deg_low",
        "ramp_10deg_mid",
        "traction_loss",
        "turn",
        "flat_steps",
    ] {
        let scn = scenario(name);
        let (_, log) = run_logged(&scn, &c, scn.mode);
        for (t, f) in &log {
            // flat_steps' 20 -> 9 km/h step brakes on the engine: the guard acts there.
            let allowed = name == "flat_steps" && f.iter().all(|x| x == Fault::Overspeed);
            assert!(
                f.is_empty() || allowed,
                "{name}: {:?} at {t}",
                f.iter().collect::<Vec<_>>()
            );
        }
    }
}

/// What a soak found, for its report line.
struct SoakReport {
    /// Injected faults long enough to count, reported, by kind.
    counts: std::collections::BTreeMap<&'static str, usize>,
    /// How often each physical fault was raised.
    physical: Vec<(&'static str, usize)>,
    /// Worst relative residual of line A's flow balance.
    worst_flow: f64,
    /// Highest engine speed, rpm.
    max_rpm: f64,
    /// Distance driven.
    distance_m: f64,
    /// The guards' reports as read from the trace: (tick time, faults from then on).
    log: Vec<(f64, Faults)>,
}

/// The soak's checks, on a trace as `trace.csv` holds it (the batch run's
/// or the node set's): no value goes non-finite, the engine never stalls,
/// line A's flows balance at every sample, the relief energy never falls,
/// every engine speed above the hold speed is reported as an overspeed
/// (unless the controller is blind), every injected fault long enough to
/// count is reported inside its window, and the input faults are reported
/// only around their windows. The reports come from the trace's
/// `faults_reported` (a sample carries the command, and so the report, of
/// the tick before it).
fn soak_checks(scn: &Scenario, t: &Table, g: &GuardParams, tick: f64) -> SoakReport {
    let col = |n: &str| t.col(n);
    let (c_t, c_rpm, c_stall, c_relief_e, c_rep, c_dist) = (
        col("t_s"),
        col("engine_speed_rad_s"),
        col("engine_stalled"),
        col("relief_energy_j"),
        col("faults_reported"),
        col("distance_m"),
    );
    let flows = [
        "q_pump_m3_s",
        "q_motors_m3_s",
        "q_leak_a_m3_s",
        "q_relief_a_m3_s",
        "q_charge_a_m3_s",
        "q_compress_a_m3_s",
    ]
    .map(col);
    let mut log: Vec<(f64, Faults)> = Vec::new();
    for r in &t.rows {
        let f = Faults::from_bits(r[c_rep] as u16);
        if log.last().is_none_or(|l| l.1 != f) {
            // The tick's time (t_s, a sum of steps, drifts by rounding).
            log.push((((r[c_t] - tick) / tick).round() * tick, f));
        }
    }
    let mut worst = 0.0f64;
    for w in t.rows.windows(2) {
        let (r, x_t) = (&w[1], w[1][c_t]);
        if let Some(j) = r.iter().position(|v| !v.is_finite()) {
            panic!("{} is {} at {x_t}", t.cols[j], r[j]);
        }
        assert!(r[c_stall] == 0.0, "stalled at {x_t}");
        // Above the hold speed the guard reports it (unless it is blind).
        let blind = scn.faults.iter().any(|w| {
            w.kind == FaultKind::StateLoss && x_t >= w.from_s - tick && x_t <= w.to_s + 2.0 * tick
        });
        if r[c_rpm] > g.overspeed_hold_rad_s && !blind {
            assert!(
                active(&log, Fault::Overspeed, x_t - tick),
                "overspeed unreported at {x_t}"
            );
        }
        // Line A: pump = motors + leakage + relief − charge + compression.
        let [pump, motors, leak, relief, charge, compress] = flows.map(|j| r[j]);
        let residual = pump - motors - leak - relief + charge - compress;
        worst = worst.max(residual.abs() / pump.abs().max(motors.abs()).max(1e-4));
        // Energy: the relief only ever dissipates.
        assert!(
            r[c_relief_e] >= w[0][c_relief_e],
            "relief energy fell at {x_t}"
        );
    }
    assert!(worst < 1e-9, "worst flow-balance residual {worst}");

    // Every injected fault long enough to be one was reported during its
    // window; and the input faults were reported only around windows.
    let mut counts = std::collections::BTreeMap::new();
    for w in &scn.faults {
        let (fault, delay) = match w.kind {
            FaultKind::ImuDropout => (Fault::ImuStale, g.imu_timeout_s),
            FaultKind::SetpointLoss => (Fault::Deadman, g.deadman_timeout_s),
            FaultKind::SetpointInvalid => (Fault::SetpointRejected, 0.0),
            FaultKind::StateLoss => (Fault::StateLost, g.state_timeout_s),
        };
        if w.to_s - w.from_s <= delay + 2.0 * tick {
            continue;
        }
        let seen = ((w.from_s / tick) as u64..(w.to_s / tick) as u64)
            .any(|k| active(&log, fault, k as f64 * tick));
        assert!(
            seen,
            "{} at {}..{} not reported",
            w.kind.name(),
            w.from_s,
            w.to_s
        );
        *counts.entry(w.kind.name()).or_insert(0) += 1;
    }
    let covered = |kinds: &[FaultKind], t: f64, delay: f64| {
        scn.faults.iter().any(|w| {
            kinds.contains(&w.kind)
                && t >= w.from_s + delay - 2.0 * tick
                && t <= w.to_s + 2.0 * tick
        })
    };
    for (t, f) in &log {
        if f.has(Fault::ImuStale) {
            assert!(
                covered(&[FaultKind::ImuDropout], *t, g.imu_timeout_s),
                "imu_stale at {t}"
            );
        }
        if f.has(Fault::StateLost) {
            assert!(
                covered(&[FaultKind::StateLoss], *t, g.state_timeout_s),
                "state_lost at {t}"
            );
        }
        if f.has(Fault::Deadman) {
            let k = [FaultKind::SetpointLoss, FaultKind::SetpointInvalid];
            assert!(covered(&k, *t, g.deadman_timeout_s), "deadman at {t}");
        }
        if f.has(Fault::SetpointRejected) {
            assert!(
                covered(&[FaultKind::SetpointInvalid], *t, 0.0),
                "rejected at {t}"
            );
        }
    }
    // The trace also shows which windows were open (t_s, the plant's sum
    // of steps, may sit a rounding off the world's steps × step at an edge).
    let c_inj = col("faults_injected");
    for r in &t.rows {
        let edge = |e: f64| (e - r[c_t]).abs() < 1e-6;
        if scn.faults.iter().any(|w| edge(w.from_s) || edge(w.to_s)) {
            continue;
        }
        let open = Injected::from_bits(r[c_inj] as u8);
        for k in FaultKind::ALL {
            let want = scn.faults.iter().any(|w| w.kind == k && w.active(r[c_t]));
            assert_eq!(open.has(k), want, "{} at {}", k.name(), r[c_t]);
        }
    }
    let physical = [Fault::EngineDroop, Fault::ReliefOpen, Fault::Overspeed]
        .iter()
        .map(|f| (f.name(), raised(&log, *f).len()))
        .collect();
    SoakReport {
        counts,
        physical,
        worst_flow: worst,
        max_rpm: t
            .rows
            .iter()
            .map(|r| rad_s_to_rpm(r[c_rpm]))
            .fold(0.0, f64::max),
        distance_m: t.rows.last().map_or(0.0, |r| r[c_dist]),
        log,
    }
}

impl SoakReport {
    /// One line for the log.
    fn line(&self, scn: &Scenario) -> String {
        format!(
            "{} faults injected, reported: {:?}; physical faults raised: {:?}; worst flow residual {:.1e}; \
             engine max {:.0} rpm; distance {:.0} m",
            scn.faults.len(),
            self.counts,
            self.physical,
            self.worst_flow,
            self.max_rpm,
            self.distance_m
        )
    }
}

/// An environment variable's value, else `default`.
fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The soak scenario of `WL_SOAK_SEED` (default 7), `duration_s` long.
fn soak_scenario(duration_s: f64) -> (u64, String, Scenario) {
    let seed: u64 = env_or("WL_SOAK_SEED", 7);
    let text = wl_sim::soak::random_scenario(seed, duration_s);
    let scn = Scenario::parse(&text, "soak.yaml").expect("soak scenario parses");
    (seed, text, scn)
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

/// The same soak through the four nodes in lockstep (`launch --lockstep`):
/// the same checks on its `trace.csv`, and the batch run's trace to the
/// bit (but the feed-forward and stroke command's last bits, as in
/// `conventions_lockstep_*`). CI runs 120 simulated seconds;
/// `WL_SOAK_NODES_S` sets the length, `WL_SOAK_BIN` another `wheel-loader`
/// (e.g. `target/release/wheel-loader`, its nodes beside it).
#[test]
fn safety_soak_through_the_node_set_in_lockstep_equals_the_batch_soak() {
    let duration_s: f64 = env_or("WL_SOAK_NODES_S", 120.0);
    let (seed, text, scn) = soak_scenario(duration_s);
    let c = config();
    let dir = std::env::temp_dir().join(format!("wl-soak-nodes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let path = dir.join("soak.yaml");
    std::fs::write(&path, &text).expect("scenario written");
    let bin =
        std::env::var_os("WL_SOAK_BIN").map_or_else(wheel_loader_bin, std::path::PathBuf::from);
    let wall = std::time::Instant::now();
    let nodes = Table::parse(&launch_lockstep(&bin, &path, &dir.join("out")));
    let wall_s = wall.elapsed().as_secs_f64();
    let report = soak_checks(&scn, &nodes, &c.cruise.params.guard, c.cruise.period_s);
    let batch = Table::from_trace(&run_logged(&scn, &c, scn.mode).0);
    let diff = differences(&nodes, &batch);
    for (col, d) in &diff {
        assert!(
            (col == "ff_term" || col == "stroke_cmd") && *d <= 1e-12,
            "{col} differs from the batch run by {d}"
        );
    }
    eprintln!(
        "soak through the node set, seed {seed}: {duration_s} s simulated in {wall_s:.1} s wall ({}); {}; vs batch {diff:?}",
        bin.display(),
        report.line(&scn)
    );
    assert!(
        report.counts.len() == 4,
        "every kind injected: {:?}",
        report.counts
    );
    let _ = std::fs::remove_dir_all(&dir);
}
